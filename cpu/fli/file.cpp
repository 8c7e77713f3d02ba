#include "cpu/fli/file.h"
#include <cmath>
#include "cpu/checksum.h"
#include "cpu/error.h"
#include "cpu/io.h"
#include <nlohmann/json.hpp>
#include <zlib.h>
#include <bit>
#include <cstdio>
#include <cstring>

namespace sc {
namespace {

static_assert(std::endian::native == std::endian::little, "the database stores little-endian arrays as they are in memory");

constexpr char kMagic[8] = {'S', 'C', 'F', 'L', 'I', 'D', 'B', '\0'};

template <class T>
void append(std::string& out, const T* data, size_t count) {
    out.append(reinterpret_cast<const char*>(data), count * sizeof(T));
}

nlohmann::json header_of(const FliDatabase& db) {
    const FliParams& p = db.params;
    return {{"block", p.block}, {"overlap", p.overlap}, {"res_theta", p.res_theta}, {"res_phi", p.res_phi},
            {"threshold", p.threshold}, {"layout", layout_name(p.layout)}, {"filter", filter_name(p.filter)},
            {"directions", p.directions == FliDirections::Octahedral ? "octahedral" : "theta-phi"}, {"dims", {db.dims.x, db.dims.y, db.dims.z}},
            {"spacing", {db.spacing.x, db.spacing.y, db.spacing.z}}, {"mu_scale", db.xray.mu_scale},
            {"mu_offset", db.xray.mu_offset}, {"mu_knee", std::isfinite(db.xray.knee) ? nlohmann::json(db.xray.knee) : nlohmann::json()},
            {"mu_scale_above", db.xray.mu_scale_above}, {"volume_crc32", db.volume_crc},
            {"blocks", {db.grid.blocks.x, db.grid.blocks.y, db.grid.blocks.z}}, {"stored_blocks", db.stored_blocks},
            {"quantize", p.quantize}, {"domain", p.cells_domain ? "voxel-cells" : "voxel-centres"}};
}

}  // namespace

void write_fli(const FliDatabase& db, const std::string& path) {
    std::string header = header_of(db).dump();
    std::string out(kMagic, sizeof kMagic);
    uint32_t version = kFliVersion, header_bytes = uint32_t(header.size());
    append(out, &version, 1);
    append(out, &header_bytes, 1);
    out += header;
    append(out, db.means.data(), db.means.size());
    append(out, db.slot.data(), db.slot.size());
    append(out, db.values.data(), db.values.size());
    append(out, db.code_lo.data(), db.code_lo.size());
    append(out, db.code_step.data(), db.code_step.size());
    append(out, db.codes.data(), db.codes.size());
    uint32_t crc = crc32_of(out.data(), out.size());
    append(out, &crc, 1);

    check_writable(path);
    write_file_atomically(path, out, "database");
}

FliDatabase read_fli(const std::string& path) {
    std::string file = read_file(path, path);
    if (file.size() < 16 || std::memcmp(file.data(), kMagic, sizeof kMagic) != 0) fail(path, "not a slicecast fragmented-line database");
    uint32_t version, header_bytes;
    std::memcpy(&version, file.data() + 8, 4);
    std::memcpy(&header_bytes, file.data() + 12, 4);
    if (version != kFliVersion)
        fail(path, "database version " + std::to_string(version) + "; this slicecast reads version " + std::to_string(kFliVersion) +
                       " (rebuild it with slicecast fli build)");
    if (16 + size_t(header_bytes) > file.size()) fail(path, "truncated in its header");
    nlohmann::json h = try_parse_json(file.substr(16, header_bytes));
    if (h.is_discarded() || !h.is_object()) fail(path, "header: not valid JSON");
    FliDatabase db;
    try {
        FliParams& p = db.params;
        p.block = h.at("block"), p.overlap = h.at("overlap"), p.res_theta = h.at("res_theta"), p.res_phi = h.at("res_phi");
        p.threshold = h.at("threshold");
        std::string layout = h.at("layout"), filter = h.at("filter");
        if (layout != "position-first" && layout != "direction-first") fail(path, "header: layout: unknown '" + layout + "'");
        if (filter != "tricubic" && filter != "trilinear") fail(path, "header: filter: unknown '" + filter + "'");
        p.layout = layout == "position-first" ? FliLayout::PositionFirst : FliLayout::DirectionFirst;
        p.filter = filter == "tricubic" ? Filter::Tricubic : Filter::Trilinear;
        db.dims = {h.at("dims")[0], h.at("dims")[1], h.at("dims")[2]};
        db.spacing = {h.at("spacing")[0], h.at("spacing")[1], h.at("spacing")[2]};
        db.xray.mu_scale = h.at("mu_scale"), db.xray.mu_offset = h.at("mu_offset");
        // Databases from before xray.model have no knee (null: none).
        if (h.contains("mu_knee") && !h["mu_knee"].is_null()) db.xray.knee = h["mu_knee"], db.xray.mu_scale_above = h.at("mu_scale_above");
        db.volume_crc = h.at("volume_crc32");
        db.stored_blocks = h.at("stored_blocks");
        p.quantize = h.value("quantize", 0);
        std::string dirs = h.at("directions");
        if (dirs != "theta-phi" && dirs != "octahedral") fail(path, "directions: unknown parameterisation '" + dirs + "'");
        p.directions = dirs == "octahedral" ? FliDirections::Octahedral : FliDirections::ThetaPhi;
        // Databases from before volume.domain cover the centres' box.
        std::string domain = h.value("domain", "voxel-centres");
        if (domain != "voxel-centres" && domain != "voxel-cells") fail(path, "header: domain: unknown '" + domain + "'");
        p.cells_domain = domain == "voxel-cells";
    } catch (const nlohmann::json::exception& e) {
        fail(path, std::string("header: ") + e.what());
    }
    check_fli_params(db.params, db.dims);
    db.grid = fli_grid(db.params, db.dims);
    size_t nb = db.grid.block_count(), nd = fli_direction_count(db.params);
    if (db.stored_blocks > nb) fail(path, "header: stored_blocks exceeds the block count");
    size_t q = size_t(db.params.quantize / 8);
    size_t stored_bytes = q ? db.stored_blocks * (8 + nd * q) : db.stored_blocks * nd * 4;
    size_t expected = 16 + header_bytes + nb * 8 + stored_bytes + 4;
    if (file.size() != expected)
        fail(path, (file.size() < expected ? "truncated: " : "trailing bytes: ") + std::to_string(file.size()) + " bytes, expected " +
                       std::to_string(expected));
    uint32_t stored_crc, crc = crc32_of(file.data(), file.size() - 4);
    std::memcpy(&stored_crc, file.data() + file.size() - 4, 4);
    if (crc != stored_crc) fail(path, "checksum mismatch: the file is corrupt");
    const char* at = file.data() + 16 + header_bytes;
    // Each array in file order; an empty one copies nothing (memcpy may not take a null pointer,
    // as an empty vector's data() can be, even for zero bytes: C11 7.24.1).
    auto take = [&](auto& v, size_t count) {
        v.resize(count);
        if (count) std::memcpy(v.data(), at, count * sizeof(v[0]));
        at += count * sizeof(v[0]);
    };
    take(db.means, nb);
    take(db.slot, nb);
    if (!q) {
        take(db.values, db.stored_blocks * nd);
    } else {
        take(db.code_lo, db.stored_blocks);
        take(db.code_step, db.stored_blocks);
        take(db.codes, db.stored_blocks * nd * q);
    }
    for (uint32_t s : db.slot)
        if (s != FliDatabase::kCompressed && s >= db.stored_blocks) fail(path, "block table points beyond the stored blocks");
    return db;
}

void check_fli_matches(const FliDatabase& db, const Volume& vol, const XrayMapping& xray, bool cells_domain, const std::string& where) {
    if (db.params.cells_domain != cells_domain)
        fail(where, std::string("the database was built for volume.domain ") + (db.params.cells_domain ? "voxel-cells" : "voxel-centres") +
                        ", the scene asks for " + (cells_domain ? "voxel-cells" : "voxel-centres") + "; rebuild it or set the scene's to match");
    if (db.dims != vol.dims || db.volume_crc != volume_checksum(vol))
        fail(where, "the database was built from another volume (checksum differs); rebuild it with slicecast fli build");
    if (db.xray.mu_scale != xray.mu_scale || db.xray.mu_offset != xray.mu_offset || db.xray.knee != xray.knee ||
        (std::isfinite(xray.knee) && db.xray.mu_scale_above != xray.mu_scale_above))
        fail(where, "the database was built for another X-ray mapping (mu_scale " + std::to_string(db.xray.mu_scale) +
                        ", mu_offset " + std::to_string(db.xray.mu_offset) + "); rebuild it or set xray to match");
}

}  // namespace sc
