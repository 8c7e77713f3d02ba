#include "cpu/slicing/mesh.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include <algorithm>
#include <cmath>

namespace sc {

SliceGeometry slice_geometry(const std::string& m) {
    if (m == "slices-va3d") return SliceGeometry::Va3d;
    if (m == "slices-va3d-clip") return SliceGeometry::Va3dClip;
    if (m == "shells") return SliceGeometry::Shells;
    if (m == "slices-oa2d") return SliceGeometry::Oa2d;
    if (m == "slices-oa2d-trilinear") return SliceGeometry::Oa2dTrilinear;
    throw UserError("render.method: '" + m + "' is not a slicing method");
}

glm::dvec3 texcoord_of(const Volume& vol, glm::dvec3 p) { return (world_to_index(vol, p) + 0.5) / glm::dvec3(vol.dims); }

double coverage_margin(const CameraFrame& f, glm::dvec3 half, bool object_aligned) {
    double pixel;
    if (f.perspective) {
        // Adjacent pixels' rays at depth s lie s lens |lens_x| 2 / H apart (and likewise along y).
        double far = 0;
        for (int c = 0; c < 8; ++c)
            far = std::max(far, lens_coords(f, glm::dvec3((c & 1 ? 1 : -1) * half.x, (c & 2 ? 1 : -1) * half.y, (c & 4 ? 1 : -1) * half.z)).s);
        pixel = 2 * far * f.lens * std::max(glm::length(f.lens_x), glm::length(f.lens_y)) / f.height;
    } else {
        pixel = 2 * f.half_height_mm / f.height;
    }
    return pixel * (object_aligned ? std::sqrt(3.0) : 1.0);
}

double longest_segment(const Scene& s, const Volume& vol, const CameraFrame& f, double cap) {
    const SliceGeometry g = slice_geometry(s.render.method);
    const bool stacks = g == SliceGeometry::Oa2d || g == SliceGeometry::Oa2dTrilinear;
    const int a = choose_stack(f.forward).axis;
    glm::dvec3 normal = f.forward;
    if (stacks) normal = glm::dvec3(0), normal[a] = 1;
    const double spacing = stacks ? stack_spacing(s, vol, a, g == SliceGeometry::Oa2dTrilinear) : sample_distance(s, vol);
    double lo = 1, hi = -1;
    for (int corner = 0; corner < 4; ++corner) {
        double c = glm::dot(pixel_ray(f, corner & 1 ? f.width - 1 : 0, corner & 2 ? f.height - 1 : 0).dir, normal);
        lo = std::min(lo, c), hi = std::max(hi, c);
    }
    // Rays on both sides of the planes: some pixel's ray runs along them.
    if (lo <= 0 && hi >= 0) return cap;
    return std::min(spacing / std::min(std::abs(lo), std::abs(hi)), cap);
}

void check_slice_count(size_t n, const Scene& s) {
    if (n > kMaxSlices)
        throw UserError(s.path + ": render: this view needs " + std::to_string(n) + " slices, more than the " +
                        std::to_string(kMaxSlices) + " slicing draws per frame (raise render.step)");
}

SliceVertex slice_vertex(glm::dvec3 p, double w, glm::dvec3 attr, double attr_w) {
    return {glm::vec4(glm::vec3(p), float(w)), glm::vec4(glm::vec3(attr), float(attr_w))};
}

SliceMesh build_slice_mesh(SliceGeometry g, const Scene& s, const Volume& vol, const CameraFrame& f, const Box* region) {
    SliceMesh m;
    const Box box = region ? *region : Box{glm::dvec3(0), domain_half_extent(s, vol)};
    double delta = sample_distance(s, vol);
    m.spacing_mm = delta;
    m.reach_mm = coverage_margin(f, domain_half_extent(s, vol), g == SliceGeometry::Oa2d || g == SliceGeometry::Oa2dTrilinear);
    switch (g) {
        case SliceGeometry::Va3d:
            if (!box.empty()) build_view_aligned(m, s, vol, f, delta, box);
            break;
        case SliceGeometry::Va3dClip:
            if (!box.empty()) build_clipped_quads(m, s, vol, f, delta, box);
            else m.instances = 0;
            break;
        case SliceGeometry::Shells: build_shells(m, s, vol, f, delta); break;
        case SliceGeometry::Oa2d:
        case SliceGeometry::Oa2dTrilinear:
            if (!box.empty()) build_object_aligned(m, s, vol, f, g == SliceGeometry::Oa2dTrilinear, box);
            break;
    }
    return m;
}

}  // namespace sc
