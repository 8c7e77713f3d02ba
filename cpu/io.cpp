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

void write_text_atomically(const std::string& path, const std::string& text, const std::string& what) {
    std::string tmp = temporary_path_for(path);
    {
        std::ofstream f(tmp, std::ios::binary);
        f << text;
        f.flush();
        if (!f) {
            std::error_code ignore;
            fs::remove(tmp, ignore);
            fail(path, "cannot write the " + what + " (disk full, or no permission?)");
        }
    }
    std::error_code ec;
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        fail(path, "cannot move the " + what + " into place: " + ec.message());
    }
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
