#include "cpu/io.h"
#include "cpu/error.h"
#include <cerrno>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <unistd.h>

namespace sc {
namespace fs = std::filesystem;

std::string read_file(const std::string& path, const std::string& where) {
    std::error_code ec;
    if (fs::is_directory(path, ec)) fail(where, "'" + path + "' is a folder, not a file");
    std::ifstream f(path, std::ios::binary);
    if (!f) fail(where, "cannot open '" + path + "': " + std::strerror(errno));
    std::ostringstream ss;
    ss << f.rdbuf();
    if (f.bad()) fail(where, "cannot read '" + path + "'");
    return ss.str();
}

nlohmann::json parse_json(const std::string& text, const std::string& where) {
    try {
        return nlohmann::json::parse(text);
    } catch (const nlohmann::json::exception& e) {
        fail(where, std::string("invalid JSON: ") + e.what());
    }
}

nlohmann::json try_parse_json(const std::string& text) {
    try {
        return nlohmann::json::parse(text, nullptr, false);
    } catch (const nlohmann::json::exception&) {
        return nlohmann::json(nlohmann::json::value_t::discarded);
    }
}

std::string temporary_path_for(const std::string& path) {
    fs::path p(path);
    // Keep the extension last: OpenImageIO picks the format from it.
    // Appended piece by piece: GCC 12 warns falsely (-Wrestrict, its bug 105329) on "." + string.
    std::string name = ".";
    name += p.stem().string();
    name += ".tmp";
    name += std::to_string(getpid());
    name += p.extension().string();
    return (p.parent_path() / name).string();
}

void write_through_temporary(const std::string& path, const std::string& what, const std::function<std::string(const std::string&)>& write) {
    std::string tmp = temporary_path_for(path);
    std::error_code ec;
    if (std::string error = write(tmp); !error.empty()) {
        fs::remove(tmp, ec);
        fail(path, "cannot write the " + what + ": " + error);
    }
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        fail(path, "cannot move the " + what + " into place: " + ec.message());
    }
}

void write_file_atomically(const std::string& path, const std::string& bytes, const std::string& what) {
    write_through_temporary(path, what, [&](const std::string& tmp) {
        std::ofstream f(tmp, std::ios::binary);
        f.write(bytes.data(), std::streamsize(bytes.size()));
        f.flush();
        return f ? std::string() : std::string("disk full, or no permission?");
    });
}

void check_writable(const std::string& path) {
    fs::path parent = fs::path(path).parent_path();
    if (parent.empty()) parent = ".";
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) fail(path, "cannot create folder '" + parent.string() + "': " + ec.message());
    if (access(parent.c_str(), W_OK) != 0) fail(path, "folder '" + parent.string() + "' is not writable");
    if (fs::is_directory(path, ec)) fail(path, "is a folder");
}

}  // namespace sc
