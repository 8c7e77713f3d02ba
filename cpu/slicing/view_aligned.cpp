// slices-va3d and slices-va3d-clip: planes facing the viewer through the 3D texture.
#include "cpu/slicing/mesh.h"
#include <algorithm>
#include <cmath>

namespace sc {

std::vector<glm::dvec3> slice_polygon(glm::dvec3 n, double d, glm::dvec3 half) {
    // Intersect the plane with each of the 12 edges of the box.
    std::vector<glm::dvec3> pts;
    for (int a = 0; a < 3; ++a) {
        int b = (a + 1) % 3, c = (a + 2) % 3;
        for (int sb = -1; sb <= 1; sb += 2)
            for (int sc = -1; sc <= 1; sc += 2) {
                glm::dvec3 p0(0), p1(0);
                p0[a] = -half[a], p1[a] = half[a];
                p0[b] = p1[b] = sb * half[b];
                p0[c] = p1[c] = sc * half[c];
                double f0 = glm::dot(n, p0) - d, f1 = glm::dot(n, p1) - d;
                if (f0 == 0 && f1 == 0) {  // the edge lies in the plane
                    pts.push_back(p0), pts.push_back(p1);
                } else if ((f0 <= 0 && f1 >= 0) || (f0 >= 0 && f1 <= 0)) {
                    glm::dvec3 p = p0 + (f0 / (f0 - f1)) * (p1 - p0);
                    p[a] = std::clamp(p[a], -half[a], half[a]);
                    pts.push_back(p);
                }
            }
    }
    // Corners where the plane passes through are found on three edges: keep one of each.
    double scale = std::max({half.x, half.y, half.z});
    std::vector<glm::dvec3> unique;
    for (const glm::dvec3& p : pts)
        if (std::none_of(unique.begin(), unique.end(), [&](const glm::dvec3& q) { return glm::length(p - q) <= 1e-12 * scale; }))
            unique.push_back(p);
    if (unique.size() < 3) return {};
    glm::dvec3 centre(0);
    for (const glm::dvec3& p : unique) centre += p;
    centre /= double(unique.size());
    // An in-plane basis (u, v) with u x v = n, for the angles around the centroid.
    glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    glm::dvec3 u = glm::normalize(glm::cross(helper, n)), v = glm::cross(n, u);
    std::sort(unique.begin(), unique.end(), [&](const glm::dvec3& p, const glm::dvec3& q) {
        return std::atan2(glm::dot(p - centre, v), glm::dot(p - centre, u)) <
               std::atan2(glm::dot(q - centre, v), glm::dot(q - centre, u));
    });
    if (polygon_area(unique, n) <= 1e-12 * scale * scale) return {};
    return unique;
}

double polygon_area(const std::vector<glm::dvec3>& poly, glm::dvec3 n) {
    glm::dvec3 sum(0);
    for (size_t i = 0; i < poly.size(); ++i) sum += glm::cross(poly[i], poly[(i + 1) % poly.size()]);
    return 0.5 * std::abs(glm::dot(sum, n));
}

std::vector<double> slice_offsets(glm::dvec3 n, glm::dvec3 half, double delta, double base, bool in_front_of_base) {
    // The box spans dot(n, p) in [-r, r] with r = sum |n_a| half_a.
    double r = std::abs(n.x) * half.x + std::abs(n.y) * half.y + std::abs(n.z) * half.z;
    long long first = (long long)std::ceil((-r - base) / delta), last = (long long)std::floor((r - base) / delta);
    if (in_front_of_base) first = std::max(first, 1LL);
    std::vector<double> out;
    for (long long k = last; k >= first; --k) out.push_back(base + double(k) * delta);
    return out;
}

// View-aligned polygons, one per sample plane, as triangle fans (section 3.3.8.5).
// Each polygon is the plane's section of the region (the box, or its part that may contribute)
// grown by the coverage margin; the planes are those that meet the region itself, each still at
// its offset base + k delta, so the samples are the same whatever the region.
void build_view_aligned(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta, const Box& region) {
    glm::dvec3 grown = region.half + m.reach_mm;
    m.normal = f.forward;
    double base = f.perspective ? glm::dot(f.forward, f.eye) : 0.0;
    double shift = glm::dot(f.forward, region.centre);  // plane offsets about the region's centre
    std::vector<double> offsets = slice_offsets(f.forward, region.half, delta, base - shift, f.perspective);
    check_slice_count(offsets.size(), s);
    for (double local : offsets) {
        double d = local + shift, k = std::round((d - base) / delta);
        auto poly = slice_polygon(f.forward, local, grown);
        for (size_t i = 1; i + 1 < poly.size(); ++i)
            for (glm::dvec3 p : {poly[0], poly[i], poly[i + 1]}) {
                p += region.centre;
                m.vertices.push_back(slice_vertex(p, 0, texcoord_of(vol, p), k));
            }
        m.slices += !poly.empty();
    }
}

// Full-size quads, one instance per sample plane; the vertex shader places them and clips
// them to the region (the box, or its part that may contribute) with gl_ClipDistance (section
// 3.3.8.4). As for the polygons, the planes are those that meet the region, each at its offset
// base + k delta.
void build_clipped_quads(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta, const Box& region) {
    (void)vol;
    double base = f.perspective ? glm::dot(f.forward, f.eye) : 0.0;
    double shift = glm::dot(f.forward, region.centre);
    auto offsets = slice_offsets(f.forward, region.half, delta, base - shift, f.perspective);
    check_slice_count(offsets.size(), s);
    double r = glm::length(region.half + m.reach_mm);  // a square of half-side r covers any cross-section of the grown region
    for (int q : {0, 1, 3, 0, 3, 2})
        m.vertices.push_back(slice_vertex({(q & 1 ? 1 : -1) * r, (q & 2 ? 1 : -1) * r, 0}, 0, glm::dvec3(0)));
    m.normal = f.forward;
    m.region = region;
    m.instances = uint32_t(offsets.size());
    m.slices = offsets.size();
    m.first_offset = offsets.empty() ? 0 : offsets.front() + shift;
}

}  // namespace sc
