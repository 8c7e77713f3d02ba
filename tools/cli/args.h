#pragma once
// Numbers on the command line: one parser for every option, so that a bad value is always a
// one-line UserError naming the option (never std::invalid_argument escaping to terminate).
#include "cpu/error.h"
#include <cmath>
#include <cstdlib>
#include <string>

namespace sc {

// A finite decimal number, the whole text.
inline double parse_number(const std::string& option, const std::string& text) {
    char* end = nullptr;
    double d = std::strtod(text.c_str(), &end);
    if (text.empty() || end == text.c_str() || *end || !std::isfinite(d)) throw UserError(option + ": '" + text + "' is not a number");
    return d;
}

// An integer in [lo, hi], the whole text.
inline long parse_integer(const std::string& option, const std::string& text, long lo, long hi) {
    char* end = nullptr;
    long n = std::strtol(text.c_str(), &end, 10);
    if (text.empty() || end == text.c_str() || *end) throw UserError(option + ": '" + text + "' is not an integer");
    if (n < lo || n > hi) throw UserError(option + ": " + text + " must lie in " + std::to_string(lo) + ".." + std::to_string(hi));
    return n;
}

}  // namespace sc
