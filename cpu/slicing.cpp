#include "cpu/slicing.h"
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

StackChoice choose_stack(glm::dvec3 view_dir) {
    glm::dvec3 a = glm::abs(view_dir);
    int axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    return {axis, view_dir[axis] > 0};
}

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
        glm::dvec3 v = glm::dvec3((c & 1 ? 1 : -1) * half.x, (c & 2 ? 1 : -1) * half.y, (c & 4 ? 1 : -1) * half.z) - f.eye;
        double z = glm::dot(v, f.forward);
        if (z <= 0) return full;  // a corner behind the eye: its projection is unbounded
        double x = glm::dot(v, f.right) / (z * f.tan_half_fov), y = glm::dot(v, f.up) / (z * f.tan_half_fov);
        r = {std::min(r.x0, x), std::max(r.x1, x), std::min(r.y0, y), std::max(r.y1, y)};
    }
    return {std::max(r.x0 - px, full.x0), std::min(r.x1 + px, full.x1), std::max(r.y0 - py, full.y0), std::min(r.y1 + py, full.y1)};
}

std::vector<glm::dvec3> shell_directions(const CameraFrame& f, int columns, int rows, ScreenRect rect) {
    std::vector<glm::dvec3> dirs;
    for (int j = 0; j < rows; ++j)
        for (int i = 0; i < columns; ++i) {
            double x = rect.x0 + (rect.x1 - rect.x0) * i / (columns - 1), y = rect.y1 - (rect.y1 - rect.y0) * j / (rows - 1);
            dirs.push_back(f.forward + f.tan_half_fov * (x * f.right + y * f.up));
        }
    return dirs;
}

}  // namespace sc
