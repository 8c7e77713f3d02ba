// The exact X-ray integrals of cpu/reference/exact.h against closed forms: fields the trilinear
// filter reproduces exactly (linear, multilinear), mu clamped at zero, the nearest-voxel field
// along a row of voxels, and the limit of the sampled sums as the step shrinks.
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/field.h"
#include "cpu/geometry.h"
#include "cpu/reference/exact.h"
#include "cpu/reference/raycast.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <cmath>
#include <functional>

using namespace sc;

namespace {

Volume field_volume(glm::ivec3 dims, glm::dvec3 spacing, const std::function<double(int, int, int)>& f) {
    Volume v = float_volume(dims, spacing);
    auto data = float_voxels(v);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) data[voxel_index(v, i, j, k)] = float(f(i, j, k));
    return v;
}

// Oblique rays through the box, orthographic and perspective, from a 7 x 5 camera.
std::vector<std::pair<Ray, bool>> rays(const Volume& v) {
    std::vector<std::pair<Ray, bool>> out;
    for (bool perspective : {false, true}) {
        Camera cam;
        cam.perspective = perspective;
        cam.azimuth_deg = 37;
        cam.elevation_deg = 23;
        CameraFrame f = make_frame(cam, v, 7, 5);
        for (int y = 0; y < 5; ++y)
            for (int x = 0; x < 7; ++x) out.push_back({pixel_ray(f, x, y), perspective});
    }
    return out;
}

// ∫ h(t) dt over [a, b] for a cubic h, exactly: two-point Gauss-Legendre.
double gauss2(const std::function<double(double)>& h, double a, double b) {
    double m = 0.5 * (a + b), r = 0.5 * (b - a) / std::sqrt(3.0);
    return 0.5 * (b - a) * (h(m - r) + h(m + r));
}

}  // namespace

// Linear and multilinear voxel values: the trilinear field is that polynomial, so along a ray mu
// is a polynomial of degree 1 or 3 and Gauss-Legendre gives the integral exactly. The two agree to
// the rounding of the voxels' float storage and of the per-cell sums (1e-9 relative).
TEST(ExactIntegrals, TrilinearExactIsTheIntegralOfPolynomialFields) {
    const glm::ivec3 dims(9, 7, 6);
    const glm::dvec3 spacing(1.0, 1.5, 2.0);
    const XrayMapping x{0.01, 0.0};
    // Each polynomial at a continuous index; the voxels hold it at integers.
    const std::vector<std::function<double(glm::dvec3)>> fields = {
        [](glm::dvec3 c) { return 1 + 0.5 * c.x + 0.25 * c.y + 2.0 * c.z; },
        [](glm::dvec3 c) { return c.x * (c.y + 1) * (c.z + 2); }};
    for (const auto& f : fields) {
        Volume v = field_volume(dims, spacing, [&](int i, int j, int k) { return f(glm::dvec3(i, j, k)); });
        for (auto [ray, perspective] : rays(v)) {
            Interval iv = ray_path(ray, half_extent(v), perspective);
            if (iv.empty()) continue;
            auto mu = [&](double t) { return x.mu_scale * f(world_to_index(v, ray.origin + t * ray.dir)); };
            double want = gauss2(mu, iv.t0, iv.t1);
            double got = trilinear_exact_integral(v, x, ray, half_extent(v), perspective, false);
            EXPECT_NEAR(got, want, 1e-9 * want) << (perspective ? "perspective" : "orthographic");
            // Pre-classified (the voxels' mu interpolated) is the same field here: mu is never negative.
            EXPECT_NEAR(trilinear_exact_integral(v, x, ray, half_extent(v), perspective, true), want, 1e-9 * want);
        }
    }
}

// mu = max(0, value - 4.5) for value = i: a kink where the ray crosses i = 4.5, inside a cell.
// The clamped integral in closed form: ∫ max(0, a + b t) dt.
TEST(ExactIntegrals, TrilinearExactSplitsCellsWhereMuReachesZero) {
    Volume v = field_volume({10, 4, 4}, glm::dvec3(1.0), [](int i, int, int) { return double(i); });
    const XrayMapping x{1.0, -4.5};
    for (auto [ray, perspective] : rays(v)) {
        Interval iv = ray_path(ray, half_extent(v), perspective);
        if (iv.empty()) continue;
        // value along the ray: c.x(t) = a + b t.
        double a = world_to_index(v, ray.origin).x - 4.5, b = ray.dir.x / v.spacing.x;
        auto F = [&](double t) { return a * t + 0.5 * b * t * t; };
        double want = 0;
        double root = b != 0 ? -a / b : iv.t0;
        double lo = iv.t0, hi = iv.t1;
        if (b > 0) lo = std::max(lo, root);
        if (b < 0) hi = std::min(hi, root);
        if (b == 0 && a <= 0) hi = lo;
        if (hi > lo) want = F(hi) - F(lo);
        EXPECT_NEAR(trilinear_exact_integral(v, x, ray, half_extent(v), perspective, false), want, 1e-10 * std::max(1.0, want));
    }
}

// A knee (xray.model water-bone): mu = max(0, value - 4.5) up to value 6.5, slope 3 beyond, for
// value = i; in closed form the clamped line plus 2 times the part of value - 6.5 above zero.
TEST(ExactIntegrals, TrilinearExactBendsAtTheKnee) {
    Volume v = field_volume({10, 4, 4}, glm::dvec3(1.0), [](int i, int, int) { return double(i); });
    XrayMapping x{1.0, -4.5};
    x.knee = 6.5;
    x.mu_scale_above = 3.0;
    EXPECT_EQ(mu_of(x, 8.0), 2.0 + 3.0 * 1.5);
    int crossing = 0;
    for (auto [ray, perspective] : rays(v)) {
        Interval iv = ray_path(ray, half_extent(v), perspective);
        if (iv.empty()) continue;
        const double b = ray.dir.x / v.spacing.x;
        // ∫ max(0, a + b t) dt over the path, a the value less `at` at t = 0.
        auto clipped = [&](double at) {
            const double a = world_to_index(v, ray.origin).x - at;
            auto F = [&](double t) { return a * t + 0.5 * b * t * t; };
            double lo = iv.t0, hi = iv.t1, root = b != 0 ? -a / b : iv.t0;
            if (b > 0) lo = std::max(lo, root);
            if (b < 0) hi = std::min(hi, root);
            if (b == 0 && a <= 0) hi = lo;
            return hi > lo ? F(hi) - F(lo) : 0.0;
        };
        const double want = clipped(4.5) + 2.0 * clipped(6.5);
        crossing += clipped(6.5) > 0;
        EXPECT_NEAR(trilinear_exact_integral(v, x, ray, half_extent(v), perspective, false), want, 1e-10 * std::max(1.0, want));
    }
    EXPECT_GE(crossing, 5);  // rays that reach past the knee (8 of the 70 here)
    // Siddon along the row of centres j = k = 1: each voxel's bent mu over its cell, half a cell at the ends.
    double want = 0;
    for (int i = 0; i < 10; ++i) want += (i <= 4 ? 0.0 : i <= 6 ? i - 4.5 : 2.0 + 3.0 * (i - 6.5)) * (i == 0 || i == 9 ? 0.5 : 1.0);
    EXPECT_NEAR(siddon_integral(v, x, Ray{{-100, -0.5, -0.5}, {1, 0, 0}}, half_extent(v), false), want, 1e-12 * want);
}

// Siddon along a row of voxel centres: each voxel's value over its cell, the two end voxels over
// half a cell (the box ends at their centres).
TEST(ExactIntegrals, SiddonAlongARowIsTheSumOverCells) {
    Volume v = field_volume({8, 3, 3}, glm::dvec3(0.7, 1, 1), [](int i, int j, int k) { return 1.0 + i * i + j + k; });
    const XrayMapping x{0.02, 0.01};
    Ray ray{{-100, 0, 0}, {1, 0, 0}};  // through the centres of row j = k = 1
    double want = 0;
    for (int i = 0; i < 8; ++i) want += mu_of(x, voxel(v, i, 1, 1)) * 0.7 * (i == 0 || i == 7 ? 0.5 : 1.0);
    uint64_t cells = 0;
    EXPECT_NEAR(siddon_integral(v, x, ray, half_extent(v), false, &cells), want, 1e-12 * want);
    EXPECT_EQ(cells, 8u);
}

// The limits of the sampled sums: raycast-cpu's Riemann sum at step Δ differs from the exact
// integral of the same field by at most Δ times the field's total variation along the ray plus
// its largest value (one sample's worth at each end); both shrink with Δ. On the Shepp-Logan
// phantom, at steps 0.05 and 0.005 voxel, every pixel of the sampled image comes within that bound
// of the exact one, and the worst error falls with the step.
TEST(ExactIntegrals, SampledSumsConvergeToTheExactIntegrals) {
    for (const char* integration : {"siddon", "trilinear-exact"}) {
        const bool nearest = std::string(integration) == "siddon";
        auto scene = [&](nlohmann::json render) {
            nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {20, 20, 20}}}},
                                {"camera", {{"azimuth_deg", 31}, {"elevation_deg", 17}, {"projection", "orthographic"}}},
                                {"render", render},
                                {"output", {{"width", 24}, {"height", 24}}}};
            return parse_scene(j, "exact");
        };
        Scene exact_scene = scene({{"method", "raycast-cpu"}, {"mode", "xray"}, {"integration", integration}});
        Volume v = load_scene_volume(exact_scene.volume);
        Image exact = raycast_cpu(exact_scene, v);
        double worst[2] = {0, 0};
        int n = 0;
        for (double step : {0.05, 0.005}) {
            Scene s = scene({{"method", "raycast-cpu"}, {"mode", "xray"}, {"step", step}, {"skip_empty", false},
                             {"filter", nearest ? "nearest" : "trilinear"}});
            Image sampled = raycast_cpu(s, v);
            const double delta = sample_distance(s, v);
            // The phantom's mu lies in [0, 2] * mu_scale; along a ray through at most 3 * 20 cells
            // the total variation of the nearest field is at most 60 jumps of that range, and of
            // the trilinear field no more.
            const double mu_max = 2 * s.xray.mu_scale, bound = delta * mu_max * (60 + 2) + 1e-6;
            for (size_t p = 0; p < exact.pixels.size(); p += 2) {
                double e = std::abs(double(sampled.pixels[p]) - double(exact.pixels[p]));
                ASSERT_LE(e, bound) << integration << " step " << step << " pixel " << p / 2;
                worst[n] = std::max(worst[n], e);
            }
            ++n;
        }
        EXPECT_GT(worst[0], 0.0) << integration;
        EXPECT_LT(worst[1], worst[0] / 4) << integration << ": " << worst[0] << " then " << worst[1];
    }
}

// volume.domain "voxel-cells": each voxel a cell of its spacing. A constant volume seen along an
// axis: L = mu n s in the cells domain, mu (n - 1) s between centres; the sampled sum takes the
// samples k Δ in the closed box, so it differs from that by at most one sample, mu Δ.
TEST(ExactIntegrals, VoxelCellsReachHalfAVoxelPastTheCentres) {
    for (const char* domain : {"voxel-centres", "voxel-cells"})
        for (const char* integration : {"sampled", "siddon", "trilinear-exact"}) {
            nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {6, 5, 4}}, {"domain", domain}}},
                                {"camera", {{"azimuth_deg", 0}, {"elevation_deg", 0}, {"projection", "orthographic"}}},
                                {"render", {{"method", "raycast-cpu"}, {"mode", "xray"}, {"integration", integration}, {"skip_empty", false}}},
                                {"xray", {{"mu_scale", 0.0}, {"mu_offset", 0.02}}},
                                {"output", {{"width", 3}, {"height", 3}}}};
            if (std::string(integration) == "sampled") j["render"]["step"] = 0.25;
            Scene s = parse_scene(j, "cells");
            Volume v = load_scene_volume(s.volume);
            Image img = raycast_cpu(s, v);
            // Azimuth 0 looks along y (docs/CONVENTIONS.md): n = 5 voxels of v.spacing.y.
            const bool cells = std::string(domain) == "voxel-cells";
            const double want = 0.02 * (cells ? 5 : 4) * v.spacing.y, L = img.at(1, 1, 0);
            const double tolerance = std::string(integration) == "sampled" ? 0.02 * sample_distance(s, v) + 1e-6 : 1e-6 * want;
            EXPECT_NEAR(L, want, tolerance) << domain << " " << integration;
        }
}

TEST(ExactIntegrals, SceneRefusesWhatDoesNotApply) {
    auto refused = [](nlohmann::json render) {
        try {
            parse_scene({{"volume", {{"phantom", "shepp-logan"}}}, {"render", render}}, "s");
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string("(accepted)");
    };
    EXPECT_NE(refused({{"integration", "siddon"}}).find("mode xray only"), std::string::npos);
    EXPECT_NE(refused({{"integration", "siddon"}, {"mode", "xray"}, {"method", "slices-va3d"}}).find("raycast-cpu and raycast-gpu only"),
              std::string::npos);
    EXPECT_NE(refused({{"integration", "siddon"}, {"mode", "xray"}, {"method", "raycast-cpu"}, {"filter", "nearest"}}).find("render.filter"),
              std::string::npos);
    EXPECT_NE(refused({{"integration", "exact"}}).find("render.integration"), std::string::npos);
}
