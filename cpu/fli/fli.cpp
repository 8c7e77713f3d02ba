#include "cpu/checksum.h"
#include "cpu/fli/fli.h"
#include "cpu/error.h"
#include <zlib.h>
#include <algorithm>
#include <cmath>
#include <numbers>

namespace sc {

FliGrid fli_grid(const FliParams& p, glm::ivec3 dims) {
    FliGrid g;
    g.stride = p.block - p.overlap;
    for (int a = 0; a < 3; ++a) g.blocks[a] = dims[a] / g.stride + 1;
    return g;
}

void check_fli_params(const FliParams& p, glm::ivec3 dims) {
    if (p.block < 2) fail("--block", "must be at least 2 voxels, got " + std::to_string(p.block));
    if (p.overlap < 0 || p.overlap >= p.block)
        fail("--overlap", "must lie in [0, block) (" + std::to_string(p.block) + "), got " + std::to_string(p.overlap));
    if (p.res_theta < 2) fail("--theta", "needs at least 2 directions (both poles), got " + std::to_string(p.res_theta));
    if (p.res_phi < 1) fail("--phi", "needs at least 1 direction, got " + std::to_string(p.res_phi));
    if (p.directions == FliDirections::Octahedral && p.res_phi < 2)
        fail("--phi", "the octahedral grid needs at least 2 points per side, got " + std::to_string(p.res_phi));
    if (p.res_theta > 100000 || p.res_phi > 100000) fail("--theta", "resolution beyond 100000");
    if (!(p.threshold >= 0) || !std::isfinite(p.threshold)) fail("--threshold", "must be a non-negative number");
    if (p.quantize != 0 && p.quantize != 8 && p.quantize != 16) fail("--quantize", "must be 8 or 16 (bits), got " + std::to_string(p.quantize));
    for (int a = 0; a < 3; ++a)
        if (p.block > dims[a])
            fail("--block", std::to_string(p.block) + " voxels is larger than the volume (" + std::to_string(dims.x) + "x" +
                                std::to_string(dims.y) + "x" + std::to_string(dims.z) + ")");
}

size_t fli_direction_count(const FliParams& p) { return size_t(p.res_theta) * size_t(p.res_phi); }

glm::dvec3 fli_direction(const FliParams& p, int i, int j) {
    if (p.directions == FliDirections::Octahedral) {
        // The square [-1,1]^2, turned 45 degrees, is the diamond |x| + |y| <= 1 of the octahedron's
        // upper half; z = 1 - |x| - |y| lifts it onto the octahedron, normalising onto the sphere.
        double s = 2.0 * i / (p.res_theta - 1) - 1, t = 2.0 * j / (p.res_phi - 1) - 1;
        double x = 0.5 * (s + t), y = 0.5 * (s - t);
        return glm::normalize(glm::dvec3(x, y, 1 - std::abs(x) - std::abs(y)));
    }
    // Spherical coordinates as in eq. 4.6: x = sin(theta) cos(phi), y = sin(theta) sin(phi), z = cos(theta).
    double theta = i * std::numbers::pi / (p.res_theta - 1), phi = j * std::numbers::pi / p.res_phi;
    return {std::sin(theta) * std::cos(phi), std::sin(theta) * std::sin(phi), std::cos(theta)};
}

glm::dvec2 fli_grid_coordinates(const FliParams& p, glm::dvec3 d) {
    if (p.directions == FliDirections::Octahedral) {
        if (d.z < 0) d = -d;
        glm::dvec3 q = d / (std::abs(d.x) + std::abs(d.y) + d.z);
        double s = q.x + q.y, t = q.x - q.y;
        return {(s + 1) * 0.5 * (p.res_theta - 1), (t + 1) * 0.5 * (p.res_phi - 1)};
    }
    double theta = std::acos(std::clamp(d.z, -1.0, 1.0)), phi = std::atan2(d.y, d.x);
    if (phi < 0) phi += std::numbers::pi, theta = std::numbers::pi - theta;
    return {theta / std::numbers::pi * (p.res_theta - 1), phi / std::numbers::pi * p.res_phi};
}

FliEstimate fli_estimate(const FliParams& p, glm::ivec3 dims, double sample_spacing_voxels) {
    FliGrid g = fli_grid(p, dims);
    FliEstimate e;
    e.chords = uint64_t(g.block_count()) * fli_direction_count(p);
    // A chord through a c^3 block is at most c sqrt(3) voxels long, at least c; take the mean of
    // a chord through a cube's centre over all directions, about 1.21 c (numerically, for a cube).
    double per_chord = std::ceil(1.21 * p.block / sample_spacing_voxels);
    e.samples = uint64_t(double(e.chords) * per_chord);
    e.bytes = e.chords * sizeof(float);
    return e;
}

uint32_t volume_checksum(const Volume& vol) {
    uint32_t crc = crc32_of(&vol.dims, sizeof vol.dims);
    crc = crc32_of(&vol.spacing, sizeof vol.spacing, crc);
    // Over the values as float, whatever the stored type: the checksum databases have always had.
    std::vector<float> chunk;
    const size_t n = voxel_count(vol), per = size_t(1) << 16;
    for (size_t first = 0; first < n; first += per) {
        chunk.resize(std::min(per, n - first));
        for (size_t i = 0; i < chunk.size(); ++i) chunk[i] = float(voxel_value(vol, first + i));
        crc = crc32_of(chunk.data(), chunk.size() * sizeof(float), crc);
    }
    return crc;
}

uint64_t fli_bytes(const FliDatabase& db) {
    return (db.means.size() + db.slot.size() + db.values.size() + db.code_lo.size() + db.code_step.size()) * 4 + db.codes.size();
}

const char* layout_name(FliLayout l) { return l == FliLayout::PositionFirst ? "position-first" : "direction-first"; }

}  // namespace sc
