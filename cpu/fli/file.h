#pragma once
// The fragmented-line database file (docs/FLI.md, "File"): a magic, a version, a JSON header with
// every parameter and the checksum of the volume and mapping it was built from, the arrays, and
// a CRC-32 of everything before it. Written to a temporary file and renamed.
#include "cpu/fli/fli.h"
#include <string>

namespace sc {

constexpr uint32_t kFliVersion = 1;

void write_fli(const FliDatabase& db, const std::string& path);
// Throws UserError naming the file and what is wrong: not a database, another version,
// truncated, corrupt.
FliDatabase read_fli(const std::string& path);

// Refuses (UserError naming `where`) a database built from another volume, X-ray mapping or volume.domain.
void check_fli_matches(const FliDatabase& db, const Volume& vol, const XrayMapping& xray, bool cells_domain, const std::string& where);

}  // namespace sc
