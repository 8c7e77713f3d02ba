#pragma once
// Reconstruction filters over a regular grid (thesis section 2.2). `fetch(i, j, k)` returns the
// voxel value (scalar or vector); indices passed to it are clamped to the grid. `c` is a
// continuous voxel index (voxel centres at integers).
#include <glm/glm.hpp>
#include <algorithm>
#include <cmath>

namespace sc {

inline int clamp_index(int i, int n) { return std::clamp(i, 0, n - 1); }

// Nearest: the voxel whose centre is closest, ties upward (floor(c + 0.5)), as a nearest sampler does.
template <class T, class Fetch>
T sample_nearest(const Fetch& fetch, glm::ivec3 n, glm::dvec3 c) {
    return T(fetch(clamp_index(int(std::floor(c.x + 0.5)), n.x), clamp_index(int(std::floor(c.y + 0.5)), n.y),
                   clamp_index(int(std::floor(c.z + 0.5)), n.z)));
}

template <class T, class Fetch>
T sample_trilinear(const Fetch& fetch, glm::ivec3 n, glm::dvec3 c) {
    glm::dvec3 f = glm::floor(c), w = c - f;
    glm::ivec3 i0(f);
    auto at = [&](int dx, int dy, int dz) {
        return T(fetch(clamp_index(i0.x + dx, n.x), clamp_index(i0.y + dy, n.y), clamp_index(i0.z + dz, n.z)));
    };
    T x00 = at(0, 0, 0) * (1 - w.x) + at(1, 0, 0) * w.x, x10 = at(0, 1, 0) * (1 - w.x) + at(1, 1, 0) * w.x;
    T x01 = at(0, 0, 1) * (1 - w.x) + at(1, 0, 1) * w.x, x11 = at(0, 1, 1) * (1 - w.x) + at(1, 1, 1) * w.x;
    T y0 = x00 * (1 - w.y) + x10 * w.y, y1 = x01 * (1 - w.y) + x11 * w.y;
    return y0 * (1 - w.z) + y1 * w.z;
}

// Catmull-Rom weights for the four taps at offsets -1, 0, 1, 2 (Catmull & Rom 1974; the
// interpolating cubic of Keys 1981 with a = -0.5): the filter passes through the voxel values.
inline glm::dvec4 catmull_rom_weights(double t) {
    double t2 = t * t, t3 = t2 * t;
    return {0.5 * (-t3 + 2 * t2 - t), 0.5 * (3 * t3 - 5 * t2 + 2), 0.5 * (-3 * t3 + 4 * t2 + t), 0.5 * (t3 - t2)};
}

template <class T, class Fetch>
T sample_tricubic(const Fetch& fetch, glm::ivec3 n, glm::dvec3 c) {
    glm::dvec3 f = glm::floor(c);
    glm::ivec3 i0(f);
    glm::dvec4 wx = catmull_rom_weights(c.x - f.x), wy = catmull_rom_weights(c.y - f.y), wz = catmull_rom_weights(c.z - f.z);
    T sum = T(0);
    for (int dz = 0; dz < 4; ++dz)
        for (int dy = 0; dy < 4; ++dy) {
            T row = T(0);
            for (int dx = 0; dx < 4; ++dx)
                row += T(fetch(clamp_index(i0.x + dx - 1, n.x), clamp_index(i0.y + dy - 1, n.y),
                               clamp_index(i0.z + dz - 1, n.z))) * wx[dx];
            sum += row * (wy[dy] * wz[dz]);
        }
    return sum;
}

}  // namespace sc
