#pragma once
// Ray-box intersection by the slab method (Kay & Kajiya 1986), for the axis-aligned box
// |p_a| <= half_a centred on the origin.
#include "cpu/camera.h"

namespace sc {

struct Interval {
    double t0 = 0, t1 = -1;
    bool empty() const { return !(t1 >= t0); }
};

// The parameter range of origin + t*dir inside the closed box; empty when the ray misses.
// A ray that only touches an edge or a corner gets t0 == t1.
Interval ray_box(const Ray& ray, glm::dvec3 half);

// The same for the box lo <= p <= hi.
Interval ray_aabb(const Ray& ray, glm::dvec3 lo, glm::dvec3 hi);

// The part of a pixel's ray inside the box: under perspective only what lies in front of the eye
// (t >= 0), since the ray starts there.
Interval ray_path(const Ray& ray, glm::dvec3 half, bool perspective);

// The sample indices k with t_k = (k + offset)*delta in [t0, t1], offset in [0, 1) (jitter).
struct SampleRange { long long first = 0, last = -1; };
SampleRange sample_range(Interval iv, double delta, double offset);

// The samples a ray takes (docs/CONVENTIONS.md, "Samples"): orthographic rays are lines through
// the box; perspective rays start at the eye and take only samples strictly in front of it
// (k + offset > 0), the spheres a shell renderer can draw.
SampleRange ray_samples(const Ray& ray, glm::dvec3 half, double delta, double offset, bool perspective);

}  // namespace sc
