#pragma once
// Files as every command reads and writes them: whole reads whose errors name the file, writes
// through a temporary renamed into place (a reader never sees a partial file), and the check,
// before any work, that an output can be written.
#include <string>

namespace sc {

// The whole file; a UserError naming `where` when it is a folder, missing or unreadable.
std::string read_file(const std::string& path, const std::string& where);
// The temporary name an output is written under before it is renamed into place.
std::string temporary_path_for(const std::string& path);
// Writes `text` to `path` through a temporary file renamed into place, so that a reader never sees
// a partial file; a failed write (disk full) removes the temporary and throws UserError naming
// `path` and `what` it is.
void write_text_atomically(const std::string& path, const std::string& text, const std::string& what);
// Checks, before any work, that `path` can be written: its folder exists or can be made, and is
// writable. Throws UserError naming the path.
void check_writable(const std::string& path);

}  // namespace sc
