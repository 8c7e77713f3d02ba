#pragma once
// A scalar volume on a regular grid, axis-aligned and centred on the world origin
// (docs/CONVENTIONS.md, "Space and voxels"). Values are kept as read, as float.
#include <glm/glm.hpp>
#include <cstdint>
#include <string>
#include <vector>

namespace sc {

struct Volume {
    glm::ivec3 dims{0};              // voxels per axis, x fastest in memory
    glm::dvec3 spacing{1.0};         // mm between voxel centres
    std::vector<float> data;         // dims.x * dims.y * dims.z values
    std::string voxel_type = "float32";  // the type in the file, for `info`
    std::string source;              // file name or phantom description
    std::vector<std::string> warnings;
};

inline size_t voxel_index(const Volume& v, int i, int j, int k) {
    return (size_t(k) * size_t(v.dims.y) + size_t(j)) * size_t(v.dims.x) + size_t(i);
}
inline float voxel(const Volume& v, int i, int j, int k) { return v.data[voxel_index(v, i, j, k)]; }

// Half the size of the reconstruction domain: the box between the outermost voxel centres.
inline glm::dvec3 half_extent(const Volume& v) { return glm::dvec3(v.dims - 1) * 0.5 * v.spacing; }

// Continuous voxel index of a world point: voxel (i,j,k) sits at ((i - (n-1)/2) s, ...).
inline glm::dvec3 world_to_index(const Volume& v, glm::dvec3 p) {
    return p / v.spacing + glm::dvec3(v.dims - 1) * 0.5;
}

struct ValueRange { float min = 0, max = 0; };
ValueRange value_range(const Volume& v);

// Rejects dimensions that are not positive, whose product overflows, or whose float copy would
// exceed `budget_bytes`. Names `where` in the error.
size_t checked_voxel_count(glm::ivec3 dims, const std::string& where);

// The largest volume slicecast loads, in bytes of float voxels. SLICECAST_MEMORY_BUDGET_MB overrides.
size_t memory_budget_bytes();

}  // namespace sc
