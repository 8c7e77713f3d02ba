// shells: spheres around the eye, the perspective ray caster's sample surfaces.
#include "cpu/slicing/mesh.h"
#include "cpu/field.h"
#include "cpu/error.h"
#include <algorithm>
#include <cmath>

namespace sc {

std::vector<double> shell_radii(glm::dvec3 eye, glm::dvec3 half, double delta) {
    // Nearest and farthest points of the box from the eye.
    glm::dvec3 nearest = glm::clamp(eye, -half, half), far_corner;
    for (int a = 0; a < 3; ++a) far_corner[a] = eye[a] > 0 ? -half[a] : half[a];
    double r0 = glm::length(eye - nearest), r1 = glm::length(eye - far_corner);
    std::vector<double> out;
    for (long long k = (long long)std::floor(r1 / delta); k >= std::max(1LL, (long long)std::ceil(r0 / delta)); --k)
        out.push_back(double(k) * delta);
    return out;
}

ScreenRect box_screen_rect(const CameraFrame& f, glm::dvec3 half) {
    double aspect = double(f.width) / f.height;
    double px = 2.0 * aspect / f.width, py = 2.0 / f.height;  // one pixel
    ScreenRect full{-aspect - px, aspect + px, -1 - py, 1 + py};
    bool inside = std::abs(f.eye.x) <= half.x && std::abs(f.eye.y) <= half.y && std::abs(f.eye.z) <= half.z;
    if (inside) return full;
    ScreenRect r{INFINITY, -INFINITY, INFINITY, -INFINITY};
    for (int c = 0; c < 8; ++c) {
        const LensCoords q = lens_coords(f, glm::dvec3((c & 1 ? 1 : -1) * half.x, (c & 2 ? 1 : -1) * half.y, (c & 4 ? 1 : -1) * half.z));
        if (q.s <= 0) return full;  // a corner behind the eye: its projection is unbounded
        r = {std::min(r.x0, q.x), std::max(r.x1, q.x), std::min(r.y0, q.y), std::max(r.y1, q.y)};
    }
    return {std::max(r.x0 - px, full.x0), std::min(r.x1 + px, full.x1), std::max(r.y0 - py, full.y0), std::min(r.y1 + py, full.y1)};
}

std::vector<glm::dvec3> shell_directions(const CameraFrame& f, int columns, int rows, ScreenRect rect) {
    std::vector<glm::dvec3> dirs;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < columns; ++i) {
            double x = rect.x0 + (rect.x1 - rect.x0) * i / (columns - 1), y = rect.y1 - (rect.y1 - rect.y0) * j / (rows - 1);
            dirs.push_back(lens_direction(f, x, y));
        }
    return dirs;
}

// Spherical shells (section 3.2.6): one grid of directions over the screen rectangle the box
// covers, drawn once per radius (instance), far to near. Fragments outside the box are discarded.
void build_shells(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta) {
    if (!f.perspective) throw UserError(s.path + ": render.method: shells need a perspective camera");
    const glm::dvec3 domain = domain_half_extent(s, vol);  // volume.domain: the box the shells cover
    auto radii = shell_radii(f.eye, domain, delta);
    check_slice_count(radii.size(), s);
    ScreenRect rect = box_screen_rect(f, domain);
    double pixel = 2.0 / f.height;  // image-plane units per pixel
    int cols = std::clamp(int(std::ceil((rect.x1 - rect.x0) / pixel / kShellCellPixels)), 1, 256) + 1;
    int rows = std::clamp(int(std::ceil((rect.y1 - rect.y0) / pixel / kShellCellPixels)), 1, 256) + 1;
    auto dirs = shell_directions(f, cols, rows, rect);
    // Unit directions: interpolated over a flat facet (perspective-correct), they stay parallel
    // to the point of the facet under the pixel, that is to the pixel's ray.
    for (const glm::dvec3& d : dirs) m.vertices.push_back(slice_vertex(f.eye + glm::normalize(d), 0, glm::normalize(d)));
    // Per radius, only the cells whose patch of the sphere can meet the box grown by the
    // coverage margin: the patch lies in the ball around its centre point through its farthest
    // corner (a small convex spherical quad is farthest from its centre at a corner).
    glm::dvec3 half = domain + m.reach_mm;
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

}  // namespace sc
