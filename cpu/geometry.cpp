#include "cpu/geometry.h"
#include <cmath>
#include <limits>

namespace sc {

Interval ray_box(const Ray& ray, glm::dvec3 half) {
    Interval iv{-std::numeric_limits<double>::infinity(), std::numeric_limits<double>::infinity()};
    for (int a = 0; a < 3; ++a) {
        if (ray.dir[a] == 0.0) {
            // Parallel to the slab: inside it or a miss, for every t.
            if (std::abs(ray.origin[a]) > half[a]) return {};
            continue;
        }
        double ta = (-half[a] - ray.origin[a]) / ray.dir[a], tb = (half[a] - ray.origin[a]) / ray.dir[a];
        if (ta > tb) std::swap(ta, tb);
        iv.t0 = std::max(iv.t0, ta);
        iv.t1 = std::min(iv.t1, tb);
    }
    return iv;
}

Interval ray_aabb(const Ray& ray, glm::dvec3 lo, glm::dvec3 hi) {
    glm::dvec3 centre = 0.5 * (lo + hi);
    return ray_box({ray.origin - centre, ray.dir}, 0.5 * (hi - lo));
}

SampleRange sample_range(Interval iv, double delta, double offset) {
    if (iv.empty()) return {};
    return {(long long)std::ceil(iv.t0 / delta - offset), (long long)std::floor(iv.t1 / delta - offset)};
}

Interval ray_path(const Ray& ray, glm::dvec3 half, bool perspective) {
    Interval iv = ray_box(ray, half);
    if (perspective) iv.t0 = std::max(iv.t0, 0.0);
    return iv;
}

SampleRange ray_samples(const Ray& ray, glm::dvec3 half, double delta, double offset, bool perspective) {
    Interval iv = ray_path(ray, half, perspective);
    if (!perspective) return sample_range(iv, delta, offset);
    SampleRange r = sample_range(iv, delta, offset);
    r.first = std::max(r.first, offset > 0 ? 0LL : 1LL);
    return r;
}

}  // namespace sc
