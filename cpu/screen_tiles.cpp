#include "cpu/screen_tiles.h"
#include <algorithm>
#include <cmath>

namespace sc {

namespace {

double cross(glm::dvec2 o, glm::dvec2 a, glm::dvec2 b) { return (a.x - o.x) * (b.y - o.y) - (a.y - o.y) * (b.x - o.x); }

// Andrew's monotone chain: the convex hull, counter-clockwise, without collinear points.
std::vector<glm::dvec2> convex_hull(std::vector<glm::dvec2> p) {
    std::sort(p.begin(), p.end(), [](glm::dvec2 a, glm::dvec2 b) { return a.x < b.x || (a.x == b.x && a.y < b.y); });
    std::vector<glm::dvec2> h(2 * p.size());
    size_t k = 0;
    for (size_t i = 0; i < p.size(); ++i) {  // lower chain
        while (k >= 2 && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
        h[k++] = p[i];
    }
    for (size_t i = p.size() - 1, lower = k + 1; i-- > 0;) {  // upper chain
        while (k >= lower && cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
        h[k++] = p[i];
    }
    h.resize(k > 0 ? k - 1 : 0);
    return h;
}

// Whether the convex polygon and the rectangle [lo, hi] overlap: no separating axis among the
// rectangle's two and the polygon's edge normals.
bool overlaps(const std::vector<glm::dvec2>& poly, glm::dvec2 lo, glm::dvec2 hi) {
    glm::dvec2 plo(INFINITY), phi(-INFINITY);
    for (glm::dvec2 p : poly) plo = glm::min(plo, p), phi = glm::max(phi, p);
    if (phi.x < lo.x || plo.x > hi.x || phi.y < lo.y || plo.y > hi.y) return false;
    const glm::dvec2 corners[4] = {lo, {hi.x, lo.y}, hi, {lo.x, hi.y}};
    for (size_t i = 0; i < poly.size(); ++i) {
        const glm::dvec2 a = poly[i], b = poly[(i + 1) % poly.size()];
        const glm::dvec2 outward(b.y - a.y, a.x - b.x);  // counter-clockwise polygon
        bool all_outside = true;
        for (glm::dvec2 c : corners) all_outside = all_outside && glm::dot(c - a, outward) > 0;
        if (all_outside) return false;
    }
    return true;
}

}  // namespace

std::vector<glm::ivec2> tiles_meeting_box(const RayCamera& cam, glm::dvec3 half, glm::ivec2 tile) {
    const int cols = (cam.width + tile.x - 1) / tile.x, rows = (cam.height + tile.y - 1) / tile.y;
    std::vector<glm::ivec2> all;
    all.reserve(size_t(cols) * rows);
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) all.push_back({c, r});
    // A point's coordinates along the camera's forward, right and up: p - eye = a f + b r + c u.
    const glm::dmat3 axes(cam.forward, cam.right, cam.up);
    if (!(std::abs(glm::determinant(axes)) > 1e-12) || !(cam.lens > 0)) return all;
    const glm::dmat3 to_axes = glm::inverse(axes);
    const double aspect = double(cam.width) / cam.height;
    std::vector<glm::dvec2> image;  // the corners' images in pixel units, pixel (u, v)'s centre at (u, v)
    for (int i = 0; i < 8; ++i) {
        const glm::dvec3 corner((i & 1) ? half.x : -half.x, (i & 2) ? half.y : -half.y, (i & 4) ? half.z : -half.z);
        const glm::dvec3 c = to_axes * (corner - cam.eye);
        const double depth = cam.perspective ? c.x : 1.0;
        if (!(depth > 1e-9 * glm::length(corner - cam.eye))) return all;
        const double x = c.y / (cam.lens * depth), y = c.z / (cam.lens * depth);
        image.push_back({(x / aspect + 1.0) * 0.5 * cam.width - 0.5, (1.0 - y) * 0.5 * cam.height - 0.5});
    }
    const std::vector<glm::dvec2> hull = convex_hull(image);
    if (hull.size() < 3) return all;
    std::vector<glm::ivec2> out;
    for (glm::ivec2 t : all) {
        // The tile's pixel centres, a pixel wider on every side.
        const glm::dvec2 lo = glm::dvec2(t * tile) - 1.0, hi = glm::dvec2(t * tile + tile);
        if (overlaps(hull, lo, hi)) out.push_back(t);
    }
    return out;
}

}  // namespace sc
