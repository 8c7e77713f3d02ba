#include "cpu/slice_mesh.h"
#include "cpu/error.h"
#include "cpu/raycast.h"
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

double coverage_margin(const CameraFrame& f, const Volume& vol, bool object_aligned) {
    glm::dvec3 half = half_extent(vol);
    double pixel;
    if (f.perspective) {
        double far = 0;
        for (int c = 0; c < 8; ++c) {
            glm::dvec3 corner((c & 1 ? 1 : -1) * half.x, (c & 2 ? 1 : -1) * half.y, (c & 4 ? 1 : -1) * half.z);
            far = std::max(far, glm::dot(corner - f.eye, f.forward));
        }
        pixel = 2 * far * f.tan_half_fov / f.height;
    } else {
        pixel = 2 * f.half_height_mm / f.height;
    }
    return pixel * (object_aligned ? std::sqrt(3.0) : 1.0);
}

static void check_count(size_t n, const Scene& s) {
    if (n > kMaxSlices)
        throw UserError(s.path + ": render: this view needs " + std::to_string(n) + " slices, more than the " +
                        std::to_string(kMaxSlices) + " slicing draws per frame (raise render.step)");
}

static SliceVertex vertex(glm::dvec3 p, double w, glm::dvec3 attr, double attr_w = 0) {
    return {glm::vec4(glm::vec3(p), float(w)), glm::vec4(glm::vec3(attr), float(attr_w))};
}

// View-aligned polygons, one per sample plane, as triangle fans (section 3.3.8.5).
// Each polygon is the plane's section of the box grown by the coverage margin; the planes are
// those that meet the box itself.
static void view_aligned(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta) {
    glm::dvec3 half = half_extent(vol), grown = half + m.reach_mm;
    m.normal = f.forward;
    double base = f.perspective ? glm::dot(f.forward, f.eye) : 0.0;
    auto offsets = slice_offsets(f.forward, half, delta, base, f.perspective);
    check_count(offsets.size(), s);
    for (double d : offsets) {
        double k = std::round((d - base) / delta);
        auto poly = slice_polygon(f.forward, d, grown);
        for (size_t i = 1; i + 1 < poly.size(); ++i)
            for (const glm::dvec3& p : {poly[0], poly[i], poly[i + 1]}) m.vertices.push_back(vertex(p, 0, texcoord_of(vol, p), k));
        m.slices += !poly.empty();
    }
}

// Object-aligned rectangles at the layers of the stack most parallel to the view (section 3.2.2),
// or at `count` evenly spaced fractional layers for the two-layer interpolation (section 3.2.3).
static void object_aligned(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, bool trilinear) {
    StackChoice stack = choose_stack(f.forward);
    int a = stack.axis, b = (a + 1) % 3, c = (a + 2) % 3, layers = vol.dims[a];
    long long count = trilinear && s.render.slices > 0 ? s.render.slices : layers;
    check_count(size_t(count), s);
    glm::dvec3 half = half_extent(vol);
    m.stack_axis = a;
    m.normal = glm::dvec3(0);
    m.normal[a] = 1;
    m.spacing_mm = count > 1 ? (layers - 1) * vol.spacing[a] / double(count - 1) : vol.spacing[a];
    for (long long j = 0; j < count; ++j) {
        long long i = stack.descending ? count - 1 - j : j;  // far layers first
        double layer = count > 1 ? double(i) * (layers - 1) / double(count - 1) : 0.0;
        glm::dvec3 corner[4];
        for (int q = 0; q < 4; ++q) {
            corner[q][a] = (layer - (layers - 1) / 2.0) * vol.spacing[a];
            corner[q][b] = (q & 1 ? 1 : -1) * (half[b] + m.reach_mm);
            corner[q][c] = (q & 2 ? 1 : -1) * (half[c] + m.reach_mm);
        }
        auto v = [&](int q) {
            glm::dvec3 tc = texcoord_of(vol, corner[q]);
            return vertex(corner[q], layer, {tc[b], tc[c], layer});
        };
        for (int q : {0, 1, 3, 0, 3, 2}) m.vertices.push_back(v(q));
        ++m.slices;
    }
}

// Spherical shells (section 3.2.6): one grid of directions over the screen rectangle the box
// covers, drawn once per radius (instance), far to near. Fragments outside the box are discarded.
static void shells(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta) {
    if (!f.perspective) throw UserError(s.path + ": render.method: shells need a perspective camera");
    auto radii = shell_radii(f.eye, half_extent(vol), delta);
    check_count(radii.size(), s);
    ScreenRect rect = box_screen_rect(f, half_extent(vol));
    double pixel = 2.0 / f.height;  // image-plane units per pixel
    int cols = std::clamp(int(std::ceil((rect.x1 - rect.x0) / pixel / kShellCellPixels)), 1, 256) + 1;
    int rows = std::clamp(int(std::ceil((rect.y1 - rect.y0) / pixel / kShellCellPixels)), 1, 256) + 1;
    auto dirs = shell_directions(f, cols, rows, rect);
    // Unit directions: interpolated over a flat facet (perspective-correct), they stay parallel
    // to the point of the facet under the pixel, that is to the pixel's ray.
    for (const glm::dvec3& d : dirs) m.vertices.push_back(vertex(f.eye + glm::normalize(d), 0, glm::normalize(d)));
    // Per radius, only the cells whose patch of the sphere can meet the box grown by the
    // coverage margin: the patch lies in the ball around its centre point through its farthest
    // corner (a small convex spherical quad is farthest from its centre at a corner).
    glm::dvec3 half = half_extent(vol) + m.reach_mm;
    for (size_t k = 0; k < radii.size(); ++k) {
        DrawRange draw{uint32_t(m.indices.size()), 0, uint32_t(k)};
        for (int j = 0; j + 1 < rows; ++j)
            for (int i = 0; i + 1 < cols; ++i) {
                uint32_t v0 = uint32_t(j * cols + i), v1 = v0 + 1, v2 = v0 + uint32_t(cols), v3 = v2 + 1;
                glm::dvec3 c = glm::normalize(glm::normalize(dirs[v0]) + glm::normalize(dirs[v1]) + glm::normalize(dirs[v2]) +
                                              glm::normalize(dirs[v3]));
                double reach = 0;
                for (uint32_t v : {v0, v1, v2, v3}) reach = std::max(reach, glm::length(glm::normalize(dirs[v]) - c));
                glm::dvec3 centre = f.eye + radii[k] * c;
                if (glm::length(centre - glm::clamp(centre, -half, half)) > radii[k] * reach * 1.001 + 1e-9) continue;
                for (uint32_t v : {v0, v2, v1, v1, v2, v3}) m.indices.push_back(v);
            }
        draw.index_count = uint32_t(m.indices.size()) - draw.first_index;
        if (draw.index_count) m.draws.push_back(draw);
    }
    m.instances = uint32_t(radii.size());
    m.slices = radii.size();
    m.first_offset = radii.empty() ? 0 : radii.front();
    m.spacing_mm = delta;
}

// Full-size quads, one instance per sample plane; the vertex shader places them and clips
// them to the box with gl_ClipDistance (section 3.3.8.4).
static void clipped_quads(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta) {
    glm::dvec3 half = half_extent(vol);
    auto offsets = f.perspective ? slice_offsets(f.forward, half, delta, glm::dot(f.forward, f.eye), true)
                                 : slice_offsets(f.forward, half, delta);
    check_count(offsets.size(), s);
    double r = glm::length(half + m.reach_mm);  // a square of half-side r covers any cross-section of the grown box
    for (int q : {0, 1, 3, 0, 3, 2})
        m.vertices.push_back(vertex({(q & 1 ? 1 : -1) * r, (q & 2 ? 1 : -1) * r, 0}, 0, glm::dvec3(0)));
    m.normal = f.forward;
    m.instances = uint32_t(offsets.size());
    m.slices = offsets.size();
    m.first_offset = offsets.empty() ? 0 : offsets.front();
}

SliceMesh build_slice_mesh(SliceGeometry g, const Scene& s, const Volume& vol, const CameraFrame& f) {
    SliceMesh m;
    double delta = sample_distance(s, vol);
    m.spacing_mm = delta;
    m.reach_mm = coverage_margin(f, vol, g == SliceGeometry::Oa2d || g == SliceGeometry::Oa2dTrilinear);
    switch (g) {
        case SliceGeometry::Va3d: view_aligned(m, s, vol, f, delta); break;
        case SliceGeometry::Va3dClip: clipped_quads(m, s, vol, f, delta); break;
        case SliceGeometry::Shells: shells(m, s, vol, f, delta); break;
        case SliceGeometry::Oa2d: object_aligned(m, s, vol, f, false); break;
        case SliceGeometry::Oa2dTrilinear: object_aligned(m, s, vol, f, true); break;
    }
    return m;
}

}  // namespace sc
