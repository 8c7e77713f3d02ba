// Gradient shading (render.shading, cpu/field.h): the lighting formula, the gradient of a field
// the filter reproduces exactly, a shaded image in closed form, and the refusals.
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/reference/raycast.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;
using json = nlohmann::json;

namespace {

// v = a . (i, j, k): trilinear interpolation reproduces it exactly, and so do central differences,
// one-sided at the border too.
Volume ramp(glm::ivec3 dims, glm::dvec3 spacing, glm::dvec3 a, double base) {
    Volume v = float_volume(dims, spacing);
    auto data = float_voxels(v);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) data[voxel_index(v, i, j, k)] = float(base + a.x * i + a.y * j + a.z * k);
    return v;
}

// The ramp's values are multiples of 2^-8 below 4, so each is a float exactly.
const glm::dvec3 kSlope{0.0625, 0.03125, -0.046875};
const glm::ivec3 kDims{9, 7, 8};
const glm::dvec3 kSpacing{1.5, 1.0, 2.0};

Scene ramp_scene(json render) {
    render["early_termination"] = false;
    // One colour and opacity over the ramp's values: every sample classifies alike.
    json j = {{"volume", {{"phantom", "shepp-logan"}}},
              {"transfer_function", {{"points", {{0, 0.9, 0.6, 0.3, 0.2}, {4, 0.9, 0.6, 0.3, 0.2}}}}},
              {"camera", {{"projection", "orthographic"}, {"azimuth_deg", 25}, {"elevation_deg", 35}}},
              {"render", render},
              {"output", {{"width", 12}, {"height", 10}}}};
    return parse_scene(j, "shading");
}

}  // namespace

// x = |n . dir|: lit along the view C (ambient + diffuse) + a specular, across it C ambient, at
// 60 degrees C (ambient + diffuse / 2) + a specular 2^-shininess; unlit at or below the threshold;
// the gradient opacity scales colour and opacity. Double arithmetic of a few terms: 1e-15.
TEST(Shading, ASampleFollowsBlinnPhong) {
    Shading sh;
    sh.composite = true;
    sh.ambient = 0.2, sh.diffuse = 0.5, sh.specular = 0.3, sh.shininess = 4;
    const glm::dvec4 s{0.3, 0.2, 0.1, 0.5};
    const glm::dvec3 dir{0, 0, 1};
    auto expect = [&](glm::dvec4 got, glm::dvec3 c, double a) {
        for (int i = 0; i < 3; ++i) EXPECT_NEAR(got[i], c[i], 1e-15) << "channel " << i;
        EXPECT_NEAR(got.a, a, 1e-15);
    };
    const glm::dvec3 c(s);
    expect(shade_sample(sh, s, {0, 0, -3}, dir), c * 0.7 + 0.5 * 0.3, 0.5);  // two-sided: against the view
    expect(shade_sample(sh, s, {2, 0, 0}, dir), c * 0.2, 0.5);
    expect(shade_sample(sh, s, {std::sqrt(3.0), 0, 1}, dir), c * (0.2 + 0.25) + 0.5 * 0.3 / 16, 0.5);
    sh.gradient_threshold = 3;
    expect(shade_sample(sh, s, {0, 0, -3}, dir), c, 0.5);  // |g| = 3 is not above 3
    sh.gradient_threshold = 0;
    sh.opacity_lo = 1, sh.opacity_hi = 5;
    expect(shade_sample(sh, s, {0, 0, 3}, dir), (c * 0.7 + 0.5 * 0.3) * 0.5, 0.25);
    expect(shade_sample(sh, s, {0, 0, 0.5}, dir), glm::dvec3(0), 0);  // below lo: transparent
    // Iso keeps its opaque colour's formula; a vanishing gradient lights it as along the view.
    const glm::dvec3 iso = shade(sh, {0.4, 0.4, 0.4}, {0, 0, 0}, dir);
    EXPECT_NEAR(iso.x, 0.4 * 0.7 + 0.3, 1e-15);
}

// Field::gradient of a linear field on an anisotropic grid is a / spacing everywhere, border
// voxels included (double rounding of values below 4 over distances of a voxel: 1e-12).
TEST(Shading, TheGradientOfARampIsExact) {
    Volume v = ramp(kDims, kSpacing, kSlope, 1.0);
    Scene s = ramp_scene({{"method", "raycast-cpu"}});
    Field f = make_field(s, v, sample_distance(s, v));
    const glm::dvec3 want = kSlope / kSpacing;
    for (glm::dvec3 c : {glm::dvec3(0), glm::dvec3(8, 6, 7), glm::dvec3(3.3, 2.7, 5.1), glm::dvec3(0.4, 6, 3.9)}) {
        glm::dvec3 g = f.gradient(c);
        for (int a = 0; a < 3; ++a) EXPECT_NEAR(g[a], want[a], 1e-12) << "axis " << a << " at " << c.x << "," << c.y << "," << c.z;
    }
}

// On the ramp every sample has one gradient and one classified value, so each lit sample is
// c L + a specular P with L and P constant: the composite is L times the unlit colour plus
// specular P times the unlit opacity, and the opacity is unchanged. Post, pre, and pre-integrated
// (each segment and end piece lit at its sample, one colour and gradient throughout). Both images are
// floats: 4e-7 for numbers up to 1. A threshold above |g| leaves the image unlit, bit for bit.
TEST(Shading, ARampRendersInClosedForm) {
    Volume v = ramp(kDims, kSpacing, kSlope, 1.0);
    const json sh = {{"ambient", 0.15}, {"diffuse", 0.6}, {"specular", 0.25}, {"shininess", 5}};
    for (const char* cls : {"post", "pre", "pre-integrated"}) {
        const json base = {{"method", "raycast-cpu"}, {"classification", cls}};
        Scene flat = ramp_scene(base);
        json lit_render = base;
        lit_render["shading"] = sh;
        Scene lit = ramp_scene(lit_render);
        const Image u = raycast_cpu(flat, v), l = raycast_cpu(lit, v);
        const glm::dvec3 g = kSlope / kSpacing, dir = make_frame(lit.camera, v, 12, 10).forward;
        const double x = std::abs(glm::dot(glm::normalize(g), dir)), L = 0.15 + 0.6 * x, P = std::pow(x, 5.0);
        double covered = 0;
        for (int py = 0; py < 10; ++py)
            for (int px = 0; px < 12; ++px) {
                const double a = u.at(px, py, 3);
                covered += a > 0;
                for (int c = 0; c < 3; ++c) EXPECT_NEAR(l.at(px, py, c), L * u.at(px, py, c) + 0.25 * P * a, 4e-7) << cls << " pixel " << px << "," << py;
                EXPECT_EQ(l.at(px, py, 3), u.at(px, py, 3));
            }
        EXPECT_GT(covered, 40) << "the box covers 46 of the 120 pixels";
        lit_render["shading"]["gradient_threshold"] = glm::length(g) * 1.01;
        EXPECT_EQ(raycast_cpu(ramp_scene(lit_render), v).pixels, u.pixels) << cls << ": above the threshold nothing is lit";
    }
}

TEST(Shading, BadSettingsAreRefused) {
    auto refuse = [](json render, const std::string& want) {
        json j = {{"volume", {{"phantom", "shepp-logan"}}}, {"render", render}};
        try {
            parse_scene(j, "s.json");
            ADD_FAILURE() << "accepted: " << render.dump();
        } catch (const UserError& e) {
            EXPECT_NE(std::string(e.what()).find(want), std::string::npos) << e.what();
        }
    };
    refuse({{"mode", "xray"}, {"shading", json::object()}}, "s.json: render.shading: mode xray is not shaded");
    refuse({{"mode", "mip"}, {"shading", json::object()}}, "render.shading: mode mip");
    refuse({{"shading", {{"model", "phong"}}}}, "render.shading.model: 'phong' is not one of blinn-phong");
    refuse({{"shading", {{"diffuse", 1.5}}}}, "render.shading.diffuse: must lie in [0, 1]");
    refuse({{"shading", {{"shininess", 0.5}}}}, "render.shading.shininess: must lie in [1, 1024]");
    refuse({{"shading", {{"gradient_threshold", -1}}}}, "render.shading.gradient_threshold: must be at least 0");
    refuse({{"shading", {{"gradient_opacity", {5, 5}}}}}, "render.shading.gradient_opacity: needs 0 <= lo < hi");
    refuse({{"shading", {{"gradient_opacity", 5}}}}, "render.shading.gradient_opacity: must be [lo, hi]");
    refuse({{"shading", {{"light", "head"}}}}, "render.shading.light: unknown key");
    refuse({{"shading", "on"}}, "render.shading: must be an object");
    // Iso takes the coefficients; composite is lit only where shading is given.
    Scene iso = parse_scene({{"volume", {{"phantom", "shepp-logan"}}}, {"render", {{"mode", "iso"}, {"shading", {{"ambient", 0.3}}}}}}, "s");
    EXPECT_FALSE(iso.render.shading.composite);
    EXPECT_EQ(iso.render.shading.ambient, 0.3);
    EXPECT_FALSE(parse_scene({{"volume", {{"phantom", "shepp-logan"}}}}, "s").render.shading.composite);
}
