#pragma once
// User errors (bad file, bad scene, bad option) are exceptions that reach main() and become
// one line on stderr and a non-zero exit. Programming and Vulkan errors abort instead (VK_CHECK).
#include <stdexcept>
#include <string>

namespace sc {

struct UserError : std::runtime_error {
    using std::runtime_error::runtime_error;
};

// "where: what", e.g. "scene.json: render.step: must be > 0".
[[noreturn]] inline void fail(const std::string& where, const std::string& what) {
    throw UserError(where + ": " + what);
}

}  // namespace sc
