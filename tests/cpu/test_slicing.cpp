#include "cpu/geometry.h"
#include "cpu/phantom.h"
#include "cpu/field.h"
#include "cpu/slicing/mesh.h"
#include "cpu/slicing/geometry.h"
#include <gtest/gtest.h>
#include <cmath>
#include <random>

using namespace sc;

// Cross-section area of the box |p_a| <= h_a by the plane n.p = d, independently of the polygon:
// the derivative in d of the volume of {p in box: n.p <= d}, which for n with no zero component
// is sum over corners v of (-1)^(upper coordinates of v) max(0, d - n.v')^2 / (2 n1 n2 n3) in the
// frame where the box is [0, 2h] and n >= 0 (Barnes, "The volume of a box cut by a plane").
static double exact_area(glm::dvec3 n, double d, glm::dvec3 h) {
    glm::dvec3 m = glm::abs(n);
    double d0 = d + glm::dot(m, h);  // shift the box to [0, 2h]
    double sum = 0;
    for (int c = 0; c < 8; ++c) {
        glm::dvec3 v((c & 1) * 2 * h.x, (c >> 1 & 1) * 2 * h.y, (c >> 2 & 1) * 2 * h.z);
        int upper = (c & 1) + (c >> 1 & 1) + (c >> 2 & 1);
        double t = std::max(0.0, d0 - glm::dot(m, v));
        sum += (upper % 2 ? -1 : 1) * t * t;
    }
    return sum / (2 * m.x * m.y * m.z);
}

static bool on_box_surface(glm::dvec3 p, glm::dvec3 h) {
    double worst = 0;
    for (int a = 0; a < 3; ++a) {
        if (std::abs(p[a]) > h[a] * (1 + 1e-12)) return false;
        worst = std::max(worst, std::abs(p[a]) / h[a]);
    }
    return std::abs(worst - 1) <= 1e-12;
}

TEST(Slicing, PolygonsLieOnPlaneAndBoxWithTheExactArea) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-1, 1);
    glm::dvec3 h(31.5, 20, 12.25);
    int polygons = 0;
    for (int trial = 0; trial < 200; ++trial) {
        glm::dvec3 n = glm::normalize(glm::dvec3(u(rng), u(rng), u(rng)));
        for (double d : slice_offsets(n, h, 1.7)) {
            auto poly = slice_polygon(n, d, h);
            if (poly.empty()) continue;
            ++polygons;
            ASSERT_GE(poly.size(), 3u);
            ASSERT_LE(poly.size(), 6u);
            for (auto& p : poly) {
                EXPECT_NEAR(glm::dot(n, p), d, 1e-12 * 64) << "vertex off its plane";
                EXPECT_TRUE(on_box_surface(p, h)) << "vertex off the box surface";
            }
            // Ordered: every turn has the same sense about n (a convex polygon).
            for (size_t i = 0; i < poly.size(); ++i) {
                glm::dvec3 e0 = poly[(i + 1) % poly.size()] - poly[i], e1 = poly[(i + 2) % poly.size()] - poly[(i + 1) % poly.size()];
                EXPECT_GE(glm::dot(glm::cross(e0, e1), n), -1e-9);
            }
            double area = exact_area(n, d, h);
            EXPECT_NEAR(polygon_area(poly, n), area, 1e-9 * std::max(1.0, area));
        }
    }
    EXPECT_GT(polygons, 1000);
}

TEST(Slicing, AxisAlignedAndCornerOnViews) {
    glm::dvec3 h(2, 3, 4);
    // Along z: every slice is the full 4 x 6 rectangle, the end faces included.
    auto offsets = slice_offsets({0, 0, 1}, h, 0.5);
    EXPECT_DOUBLE_EQ(offsets.front(), 4.0);
    EXPECT_DOUBLE_EQ(offsets.back(), -4.0);
    for (double d : offsets) {
        auto poly = slice_polygon({0, 0, 1}, d, h);
        ASSERT_EQ(poly.size(), 4u) << d;
        EXPECT_NEAR(polygon_area(poly, {0, 0, 1}), 24.0, 1e-12);
    }
    // Corner-on (along the diagonal): a plane through a corner only touches it; the middle
    // slice of a cube is a regular hexagon of side sqrt(2) * half.
    glm::dvec3 n = glm::normalize(glm::dvec3(1, 1, 1)), c(1, 1, 1);
    EXPECT_TRUE(slice_polygon(n, glm::dot(n, c), c).empty());
    auto hex = slice_polygon(n, 0.0, c);
    ASSERT_EQ(hex.size(), 6u);
    double side = std::sqrt(2.0);
    EXPECT_NEAR(polygon_area(hex, n), 1.5 * std::sqrt(3.0) * side * side, 1e-12);
    // A plane through an edge of the box (x = 2, y = 3 edge) seen along (1,1,0): a degenerate segment.
    glm::dvec3 m = glm::normalize(glm::dvec3(1, 1, 0));
    EXPECT_TRUE(slice_polygon(m, glm::dot(m, glm::dvec3(2, 3, 0)), h).empty());
}

// Every sample the orthographic ray caster takes lies on one of the slice planes and inside its
// polygon: the slices cover the box, for random and for axis-aligned and corner-on views.
TEST(Slicing, SlicesCoverTheRayCastersSamples) {
    std::mt19937 rng(5);
    std::uniform_real_distribution<double> u(-1, 1);
    glm::dvec3 h(10, 7, 5);
    double delta = 0.75;
    std::vector<glm::dvec3> views = {{0, 1, 0}, {1, 0, 0}, {0, 0, 1}, glm::normalize(glm::dvec3(1, 1, 1))};
    for (int i = 0; i < 20; ++i) views.push_back(glm::normalize(glm::dvec3(u(rng), u(rng), u(rng))));
    for (glm::dvec3 n : views) {
        auto offsets = slice_offsets(n, h, delta);
        glm::dvec3 helper = std::abs(n.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        glm::dvec3 a = glm::normalize(glm::cross(helper, n)), b = glm::cross(n, a);
        for (int r = 0; r < 200; ++r) {
            glm::dvec3 origin = 14.0 * (u(rng) * a + u(rng) * b);  // on the plane through the origin
            Ray ray{origin, n};
            SampleRange range = sample_range(ray_box(ray, h), delta, 0);
            for (long long k = range.first; k <= range.last; ++k) {
                double d = double(k) * delta;
                auto it = std::find_if(offsets.begin(), offsets.end(), [&](double o) { return std::abs(o - d) < 1e-9; });
                ASSERT_NE(it, offsets.end()) << "no slice at offset " << d;
                auto poly = slice_polygon(n, d, h);
                glm::dvec3 p = origin + d * n;
                if (poly.empty()) continue;  // a touching plane: the sample sits on an edge or corner
                bool inside = true;
                for (size_t i = 0; i < poly.size(); ++i) {
                    glm::dvec3 e = poly[(i + 1) % poly.size()] - poly[i];
                    inside &= glm::dot(glm::cross(e, p - poly[i]), n) >= -1e-9 * glm::length(e);
                }
                EXPECT_TRUE(inside) << "sample outside its slice polygon";
            }
        }
    }
}

TEST(Slicing, StackChoiceAndShells) {
    EXPECT_EQ(choose_stack({0.1, -0.9, 0.2}).axis, 1);
    EXPECT_FALSE(choose_stack({0.1, -0.9, 0.2}).descending);
    EXPECT_TRUE(choose_stack({0.8, 0.1, 0.2}).descending);
    // Eye 10 from a box of half 1 on the x axis: shells from 9 to sqrt(11^2 + 2) at delta 1.
    auto radii = shell_radii({10, 0, 0}, {1, 1, 1}, 1.0);
    EXPECT_DOUBLE_EQ(radii.front(), 11.0);
    EXPECT_DOUBLE_EQ(radii.back(), 9.0);
    // Eye inside: shells start at radius delta.
    EXPECT_DOUBLE_EQ(shell_radii({0, 0, 0}, {1, 1, 1}, 0.25).back(), 0.25);
}

// The shell tessellation covers every sample of the perspective ray caster: for random pixels,
// each sample inside the box lies on a shell whose draw includes the grid cell under the pixel.
TEST(Slicing, ShellCellsCoverTheRayCastersSamples) {
    nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {32, 32, 32}}}},
                        {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"distance_mm", 500}, {"fov_deg", 40}}},
                        {"render", {{"method", "shells"}, {"step", 1.0}}},
                        {"output", {{"width", 96}, {"height", 64}}}};
    Scene s = parse_scene(j, "test");
    Volume vol = make_phantom("shepp-logan", s.volume.size, 256);
    CameraFrame f = make_frame(s.camera, vol, 96, 64);
    SliceMesh m = build_slice_mesh(SliceGeometry::Shells, s, vol, f);
    ASSERT_FALSE(m.draws.empty());
    auto screen = [&](glm::dvec3 d) {  // image-plane coordinates of a direction
        double z = glm::dot(d, f.forward);
        return glm::dvec2(glm::dot(d, f.right) / (z * f.tan_half_fov), glm::dot(d, f.up) / (z * f.tan_half_fov));
    };
    double delta = sample_distance(s, vol);
    std::mt19937 rng(11);
    int checked = 0;
    for (int trial = 0; trial < 300; ++trial) {
        int u = int(rng() % 96), v = int(rng() % 64);
        Ray ray = pixel_ray(f, u, v);
        glm::dvec2 q = screen(ray.dir);
        SampleRange range = ray_samples(ray, half_extent(vol), delta, 0, true);
        for (long long k = range.first; k <= range.last; ++k) {
            double r = double(k) * delta;
            auto draw = std::find_if(m.draws.begin(), m.draws.end(), [&](const DrawRange& d) {
                return std::abs(m.first_offset - d.instance * delta - r) < 1e-6;
            });
            ASSERT_NE(draw, m.draws.end()) << "no shell of radius " << r;
            bool covered = false;
            for (uint32_t t = draw->first_index; t < draw->first_index + draw->index_count && !covered; t += 3) {
                glm::dvec2 a = screen(glm::dvec3(m.vertices[m.indices[t]].attr)), b = screen(glm::dvec3(m.vertices[m.indices[t + 1]].attr)),
                           c = screen(glm::dvec3(m.vertices[m.indices[t + 2]].attr));
                auto edge = [](glm::dvec2 p0, glm::dvec2 p1, glm::dvec2 p) { return (p1.x - p0.x) * (p.y - p0.y) - (p1.y - p0.y) * (p.x - p0.x); };
                double e0 = edge(a, b, q), e1 = edge(b, c, q), e2 = edge(c, a, q);
                covered = (e0 >= -1e-12 && e1 >= -1e-12 && e2 >= -1e-12) || (e0 <= 1e-12 && e1 <= 1e-12 && e2 <= 1e-12);
            }
            EXPECT_TRUE(covered) << "pixel (" << u << ", " << v << ") sample " << k << " not covered by its shell";
            ++checked;
        }
    }
    EXPECT_GT(checked, 1000);
}
