#include "cpu/volume.h"
#include "cpu/error.h"
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <limits>

namespace sc {

Volume float_volume(glm::ivec3 dims, glm::dvec3 spacing) {
    Volume v;
    v.dims = dims;
    v.spacing = spacing;
    v.voxels = std::vector<float>(checked_voxel_count(dims, "volume"), 0.0f);
    return v;
}

std::span<float> float_voxels(Volume& v) {
    auto* f = std::get_if<Voxels<float>>(&v.voxels);
    if (!f || !f->writable()) throw std::logic_error("float_voxels: the volume does not own float32 voxels");
    return {f->writable(), f->size()};
}

ValueRange value_range(const Volume& v) {
    return std::visit(
        [&](const auto& d) -> ValueRange {
            if (d.empty()) return {};
            auto [lo, hi] = std::minmax_element(d.begin(), d.end());
            double a = double(*lo) * v.scale + v.offset, b = double(*hi) * v.scale + v.offset;
            return {std::min(a, b), std::max(a, b)};
        },
        v.voxels);
}

size_t memory_budget_bytes() {
    if (const char* s = std::getenv("SLICECAST_MEMORY_BUDGET_MB")) return size_t(std::atoll(s)) << 20;
    return size_t(8) << 30;  // 8 GiB: a third of a development machine's memory
}

size_t checked_voxel_count(glm::ivec3 dims, const std::string& where, size_t voxel_bytes) {
    size_t count = 1;
    for (int a = 0; a < 3; ++a) {
        if (dims[a] <= 0) fail(where, "sizes: every dimension must be positive, got " + std::to_string(dims[a]));
        if (count > std::numeric_limits<size_t>::max() / size_t(dims[a])) fail(where, "sizes: the voxel count overflows");
        count *= size_t(dims[a]);
    }
    if (count > memory_budget_bytes() / voxel_bytes)
        fail(where, "sizes: " + std::to_string(dims.x) + "x" + std::to_string(dims.y) + "x" + std::to_string(dims.z) +
                        " needs " + std::to_string(count * voxel_bytes >> 20) + " MiB, over the memory budget of " +
                        std::to_string(memory_budget_bytes() >> 20) + " MiB (SLICECAST_MEMORY_BUDGET_MB)");
    return count;
}

void set_patient_frame(Volume& v, glm::dvec3 origin, glm::dmat3 direction, const std::string& where) {
    for (int a = 0; a < 3; ++a) {
        const double len = glm::length(direction[a]);
        if (!(len > 0) || !std::isfinite(len) || !std::isfinite(origin[a]))
            fail(where, "axis " + std::to_string(a) + " of the orientation is zero or not finite");
        direction[a] /= len;
    }
    v.direction = direction;
    v.centre = origin + direction * half_extent(v);
}

bool rotated_axes(const Volume& v) {
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            if (a != b && std::abs(v.direction[a][b]) > 1e-6) return true;
    return false;
}

std::vector<std::string> frame_warnings(const Volume& v, bool patient_frame) {
    std::vector<std::string> out = v.warnings;
    if (!patient_frame && rotated_axes(v))
        out.push_back("the orientation has a rotation, not applied in the centred frame (volume.frame \"patient\" applies it)");
    return out;
}

bool orthonormal_axes(const Volume& v) {
    const glm::dmat3& d = v.direction;
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b)
            if (std::abs(glm::dot(d[a], d[b]) - (a == b ? 1.0 : 0.0)) > 1e-4) return false;
    return true;
}

}  // namespace sc
