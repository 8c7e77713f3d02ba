#include "tests/exact.h"
#include "cpu/camera.h"
#include "cpu/phantom.h"
#include "cpu/reference/analytic.h"
#include "cpu/reference/raycast.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>

using namespace sc;

static Scene scene_from(nlohmann::json j) { return parse_scene(j, "test"); }

static Volume constant_volume(glm::ivec3 n, double spacing, float value) {
    Volume v = float_volume(n, glm::dvec3(spacing));
    std::ranges::fill(float_voxels(v), value);
    return v;
}

// Opacity correction: on a homogeneous volume seen along an axis, the samples at k*delta cover
// the box length L with L/delta + 1 samples (both faces lie on sample planes), so the exact
// opacity is 1 - (1 - a)^((L + delta)/u). Steps 0.5 and 0.25 therefore differ by exactly the
// change of that exponent, (0.25 voxel)/u, and by nothing else.
TEST(Raycast, OpacityCorrectionHoldsTheImageSteady) {
    Volume vol = constant_volume({33, 33, 33}, 1.0, 0.5f);
    double a = 0.05, u = 1.0, L = 32;
    double alpha[2];
    for (int i = 0; i < 2; ++i) {
        double step = i == 0 ? 0.5 : 0.25;
        Scene s = scene_from({{"volume", {{"phantom", "shepp-logan"}}},
                              {"transfer_function", {{"points", {{0, 1, 1, 1, a}, {1, 1, 1, 1, a}}}, {"opacity_unit_mm", u}}},
                              {"camera", {{"projection", "orthographic"}, {"height_mm", 8}}},
                              {"render", {{"method", "raycast-cpu"}, {"step", step}, {"early_termination", false}}},
                              {"output", {{"width", 4}, {"height", 4}}}});
        Image img = raycast_cpu(s, vol);
        alpha[i] = img.at(1, 1, 3);
        double expected = 1 - std::pow(1 - a, (L + step) / u);
        EXPECT_NEAR(alpha[i], expected, 1e-6) << "step " << step << " (float output: 1e-6)";
    }
    double derivative = -std::log(1 - a) / u * std::pow(1 - a, (L + 0.25) / u);  // d alpha / d L
    EXPECT_LT(std::abs(alpha[0] - alpha[1]), derivative * 0.25 + 2e-6);
    // In optical depth -ln(1 - alpha): corrected, the steps differ by 0.25 mm of path; without
    // correction (a per sample) they would differ by 64 samples' worth, over 100 times more.
    double depth0 = -std::log(1 - alpha[0]), depth1 = -std::log(1 - alpha[1]);
    double uncorrected = -std::log(1 - a) * ((4 * L + 1) - (2 * L + 1));
    EXPECT_GT(uncorrected, 100 * std::abs(depth0 - depth1));
}

// X-ray images of the Shepp-Logan phantom against the exact chord integrals. The error is the
// phantom's discretisation (each ellipsoid edge blurred over one voxel, so the error falls about
// as 1/n) plus the Riemann sum. Measured relative L1 error, orthographic / perspective:
// 64^3 1.9% / 2.5%, 128^3 0.87% / 0.98%, 256^3 0.44% / 0.52%. Asserted: it falls at each
// doubling, and stays under 1% at 256^3 (a factor two over the measurement).
static double xray_relative_error(int n, bool perspective) {
    Volume vol = make_phantom("shepp-logan", glm::ivec3(n), 256);
    Scene s = scene_from({{"volume", {{"phantom", "shepp-logan"}}},
                          {"camera", {{"projection", perspective ? "perspective" : "orthographic"},
                                      {"azimuth_deg", 20}, {"elevation_deg", 10}, {"distance_mm", 800}, {"fov_deg", 25}}},
                          {"xray", {{"mu_scale", 0.01}}},
                          {"render", {{"method", "raycast-cpu"}, {"mode", "xray"}, {"step", 0.5}}},
                          {"output", {{"width", 40}, {"height", 40}}}});
    return xray_relative_l1(raycast_cpu(s, vol), s, vol, 0.01);
}

TEST(Analytic, SheppLoganXrayConverges) {
    for (bool persp : {false, true}) {
        double e64 = xray_relative_error(64, persp), e128 = xray_relative_error(128, persp), e256 = xray_relative_error(256, persp);
        std::printf("shepp-logan xray %s: relative L1 error 64^3 %.4g, 128^3 %.4g, 256^3 %.4g\n",
                    persp ? "perspective" : "orthographic", e64, e128, e256);
        EXPECT_LT(e128, e64);
        EXPECT_LT(e256, e128);
        EXPECT_LT(e256, 0.01);
    }
}

// The two exact computations, the library's (render.method analytic) and the test's own, agree.
TEST(Analytic, LibraryAndTestAgreeOnTheExactImage) {
    Scene s = scene_from({{"volume", {{"phantom", "shepp-logan"}, {"size", {64, 64, 64}}}},
                          {"camera", {{"azimuth_deg", 20}, {"elevation_deg", 10}, {"distance_mm", 800}}},
                          {"xray", {{"mu_scale", 0.01}}},
                          {"render", {{"method", "analytic"}, {"mode", "xray"}}},
                          {"output", {{"width", 32}, {"height", 32}}}});
    Image img = shepp_logan_xray_image(s);
    Volume shape = make_phantom("shepp-logan", glm::ivec3(2), 256);  // the same box
    CameraFrame f = make_frame(s.camera, shape, 32, 32);
    for (int v = 0; v < 32; ++v)
        for (int u = 0; u < 32; ++u) {
            Ray r = pixel_ray(f, u, v);
            ASSERT_NEAR(img.at(u, v, 0), 0.01 * exact_integral(r.origin, r.dir, 256), 1e-6) << u << "," << v;  // float output
        }
}
