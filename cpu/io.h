#pragma once
// Files as every command reads and writes them: whole reads whose errors name the file, writes
// through a temporary renamed into place (a reader never sees a partial file), and the check,
// before any work, that an output can be written.
#include <nlohmann/json.hpp>
#include <functional>
#include <string>

namespace sc {

// The whole file; a UserError naming `where` when it is a folder, missing or unreadable.
std::string read_file(const std::string& path, const std::string& where);
// The JSON value of `text`; a UserError naming `where` when it is not JSON (a syntax error, or a
// number beyond the range of a double, which nlohmann reports by an exception even when asked
// not to throw).
nlohmann::json parse_json(const std::string& text, const std::string& where);
// The same, or a discarded value (is_discarded()) where `text` is not JSON.
nlohmann::json try_parse_json(const std::string& text);

// The temporary name an output is written under before it is renamed into place.
std::string temporary_path_for(const std::string& path);
// Runs write(temporary) (an empty string for success, else what went wrong), then renames the
// temporary into place; on any failure removes it and throws a UserError naming `path` and `what`.
void write_through_temporary(const std::string& path, const std::string& what, const std::function<std::string(const std::string&)>& write);
// Writes `bytes` to `path` through a temporary file renamed into place, so that a reader never sees
// a partial file; a failed write (disk full) removes the temporary and throws UserError naming
// `path` and `what` it is.
void write_file_atomically(const std::string& path, const std::string& bytes, const std::string& what);
// Checks, before any work, that `path` can be written: its folder exists or can be made, and is
// writable. Throws UserError naming the path.
void check_writable(const std::string& path);

}  // namespace sc
