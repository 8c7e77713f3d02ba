#pragma once
// The fragmented-line database (thesis sections 4.2 and 4.3.3): for small overlapping blocks of
// the volume and a grid of directions, the X-ray line integral along the chord through each
// block's centre. Plain data and the index arithmetic shared by building, storing and rendering.
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cstdint>
#include <string>
#include <vector>

namespace sc {

enum class FliLayout { DirectionFirst, PositionFirst };

// How directions are gridded. ThetaPhi: the thesis's spherical coordinates (section 4.2.1),
// dense at the poles. Octahedral: the hemisphere z >= 0 folded onto a square (the octahedral map
// of Praun & Hoppe 2003, as used for normal encoding by Cigolle et al. 2014), nearly uniform in
// solid angle; res_theta x res_phi grid points over the square, edges included.
enum class FliDirections { ThetaPhi, Octahedral };

struct FliParams {
    int block = 4;        // c: block edge in voxels
    int overlap = 2;      // o: voxels shared by neighbouring blocks; stride c - o
    int res_theta = 32;   // directions: theta in [0, pi], res_theta samples, both poles included
    int res_phi = 32;     // phi in [0, pi), res_phi samples; the other half by symmetry
    double threshold = 0; // variance below which a block keeps only its mean (eq. 4.13); 0: off
    FliLayout layout = FliLayout::DirectionFirst;
    Filter filter = Filter::Trilinear;  // reconstruction along each chord
    FliDirections directions = FliDirections::ThetaPhi;
    // Entries of a stored block as 8- or 16-bit codes between its smallest and largest entry
    // (error at most (max - min) / (2 (2^bits - 1))); 0: floats. Beyond the thesis (section 6.2).
    int quantize = 0;
    // volume.domain "voxel-cells": the chords, and the rays that read them, run through the box of
    // whole voxel cells (border values held to its faces) instead of the centres' box.
    bool cells_domain = false;
};

// The box the database's chords and its renderer's rays are cut to (cpu/field.h, domain_half_extent).
inline glm::dvec3 fli_domain_half(const FliParams& p, glm::ivec3 dims, glm::dvec3 spacing) {
    return glm::dvec3(dims - 1) * 0.5 * spacing + (p.cells_domain ? 0.5 * spacing : glm::dvec3(0.0));
}

// Where the blocks are: n_a = v_a / (c - o) + 1 per axis (eq. 4.8-4.10, integer division), block
// b's centre at voxel index b (c - o), so the blocks also overlap the volume's border.
struct FliGrid {
    glm::ivec3 blocks{0};
    int stride = 0;
    size_t block_count() const { return size_t(blocks.x) * blocks.y * blocks.z; }
};
FliGrid fli_grid(const FliParams& p, glm::ivec3 dims);

// Checks the parameters against the volume; throws UserError naming the option.
void check_fli_params(const FliParams& p, glm::ivec3 dims);

// The unit direction of grid point (i, j). ThetaPhi: theta_i = i pi/(res_theta - 1),
// phi_j = j pi/res_phi. Octahedral: square coordinates s = 2i/(res_theta - 1) - 1,
// t = 2j/(res_phi - 1) - 1, unfolded to the hemisphere z >= 0.
glm::dvec3 fli_direction(const FliParams& p, int i, int j);

// The continuous grid coordinates (i, j) of a direction; d and -d share their chords, so a
// direction outside the stored half of the sphere is replaced by its opposite first. For
// ThetaPhi, j may reach res_phi (phi = pi), which is grid point (res_theta - 1 - i, 0).
glm::dvec2 fli_grid_coordinates(const FliParams& p, glm::dvec3 d);
size_t fli_direction_count(const FliParams& p);

// Linear index of (block, direction) in the uncompressed layouts of section 4.2.2:
// position-first ((z n_y + y) n_x + x) res_theta res_phi + theta res_phi + phi,
// direction-first ((theta res_phi + phi) n_z + z) n_y + y) n_x + x.
inline size_t fli_index(FliLayout layout, size_t block, size_t dir, size_t blocks, size_t dirs) {
    return layout == FliLayout::PositionFirst ? block * dirs + dir : dir * blocks + block;
}

// The thesis's estimates (sections 4.2.1, 4.2.2): chord samples, bytes uncompressed.
struct FliEstimate {
    uint64_t chords = 0;        // n_x n_y n_z res_theta res_phi
    uint64_t samples = 0;       // chords times the samples along one chord
    uint64_t bytes = 0;         // chords * sizeof(float)
};
FliEstimate fli_estimate(const FliParams& p, glm::ivec3 dims, double sample_spacing_voxels);

// A built database in memory. Each entry is the mean of mu along the chord's part inside the
// reconstruction domain (the line integral divided by that length), so that a renderer scales it
// by the length of ray it stands for.
struct FliDatabase {
    FliParams params;
    FliGrid grid;
    glm::ivec3 dims{0};
    glm::dvec3 spacing{1};
    XrayMapping xray;
    uint32_t volume_crc = 0;         // of dims, spacing and voxel values
    std::vector<float> means;        // per block: the mean over directions
    std::vector<uint32_t> slot;      // per block: index among stored blocks, or kCompressed
    std::vector<float> values;       // stored blocks' entries, in params.layout over the stored blocks
    std::vector<float> code_lo, code_step;  // quantised: per stored block, entry = lo + code * step
    std::vector<uint8_t> codes;             // quantised: the codes, 1 or 2 bytes each, in params.layout
    size_t stored_blocks = 0;
    static constexpr uint32_t kCompressed = 0xffffffffu;
};

// The entry for (block, direction), whether stored or compressed to its mean.
inline float fli_value(const FliDatabase& db, size_t block, size_t dir) {
    uint32_t s = db.slot[block];
    if (s == FliDatabase::kCompressed) return db.means[block];
    size_t i = fli_index(db.params.layout, s, dir, db.stored_blocks, fli_direction_count(db.params));
    if (db.params.quantize == 0) return db.values[i];
    unsigned code = db.params.quantize == 8 ? db.codes[i] : unsigned(db.codes[2 * i]) | unsigned(db.codes[2 * i + 1]) << 8;
    return db.code_lo[s] + float(code) * db.code_step[s];
}

// Bytes the database holds in memory (and, with its header, on disk).
uint64_t fli_bytes(const FliDatabase& db);

// Checksum that ties a database to its volume (CRC-32 of dims, spacing and values).
uint32_t volume_checksum(const Volume& vol);

const char* layout_name(FliLayout l);

}  // namespace sc
