// The GPU paths (raycast-gpu, and the slicing paths that take its samples) against the CPU
// reference on the device the tests run on (lavapipe here), with validation layers on. The
// per-pixel tolerance comes from cpu/reference/bounds.cpp (derivation there and in docs/CONFORMANCE.md); no
// pixel outside the flagged set may exceed it. And determinism on one device.
#include "renderer/conformance.h"
#include "cpu/formats/loaders.h"
#include "cpu/reference/raycast.h"
#include "renderer/render.h"
#include <gtest/gtest.h>
#include <glm/gtc/matrix_transform.hpp>
#include <cctype>
#include <cmath>
#include <cstring>
#include <filesystem>

using namespace sc;

class Conformance : public ::testing::TestWithParam<int> {
  protected:
    static Context ctx;
    static void SetUpTestSuite() { create_context(ctx, -1, true); }
    static void TearDownTestSuite() { destroy_context(ctx); }
};
Context Conformance::ctx;

static const std::string kData = std::string(SLICECAST_SOURCE_DIR) + "/../shared/data";

TEST_P(Conformance, GpuWithinBoundOfCpu) {
    auto cases = conformance_cases(64, kData);
    const ConformanceCase& c = cases.at(size_t(GetParam()));
    std::filesystem::create_directories("conformance-failures");
    ConformanceResult r = run_conformance_case(ctx, c, "conformance-failures");
    if (r.skipped) GTEST_SKIP() << c.data_file << " is absent (../shared/data): " << c.name << " not tested";
    std::printf("%s: max abs %.3g, rmse %.3g, worst err/bound %.3f, flagged %.2f%%\n", r.name.c_str(), r.max_abs, r.rmse,
                r.worst_ratio, 100 * r.flagged_fraction);
    EXPECT_EQ(r.validation_errors, 0) << c.name;
    EXPECT_EQ(r.failing_pixels, 0) << c.name << ": pixels beyond the bound (images in build/tests/conformance-failures)";
    EXPECT_LE(r.flagged_fraction, kMaxFlaggedFraction) << c.name;
    EXPECT_LE(std::abs(r.bias), r.bias_bound) << c.name << ": a systematic error (kBiasConfidence in renderer/conformance.h)";
    EXPECT_TRUE(r.passed) << c.name;
    EXPECT_GT(r.max_abs, 0.0) << c.name << ": identical images suggest the GPU path did not run";
}

// Each case is named by its index and what it renders (ctest -R selects by method, mode or volume).
static std::string case_name(const ::testing::TestParamInfo<int>& info) {
    static const std::vector<ConformanceCase> cases = conformance_cases(8, kData);
    std::string name = std::to_string(info.param) + "_";
    for (char ch : cases.at(size_t(info.param)).name) {
        const char c = std::isalnum((unsigned char)ch) ? ch : '_';
        if (c != '_' || name.back() != '_') name += c;
    }
    if (name.back() == '_') name.pop_back();
    return name;
}
INSTANTIATE_TEST_SUITE_P(AllCases, Conformance, ::testing::Range(0, int(conformance_cases(8, kData).size())), case_name);

// The check can fail: a GPU image of a view turned by a quarter of a degree, or (ray casting)
// with every ray's samples moved by a random fraction of a step (jitter), must not pass as the
// reference's.
TEST_F(Conformance, WrongImagesFail) {
    for (const ConformanceCase& c : conformance_cases(48, kData)) {
        if (c.name.find("inside") != std::string::npos || !c.data_file.empty()) continue;
        Scene turned = c.scene;
        turned.camera.azimuth_deg += 0.25;
        turned.camera.primary_deg += 0.25;  // a detector's
        // A matrix camera's world turned about z: P [Rz | 0] = [M Rz | p].
        turned.camera.matrix_m = turned.camera.matrix_m * glm::dmat3(glm::rotate(glm::dmat4(1.0), glm::radians(0.25), glm::dvec3(0, 0, 1)));
        std::vector<Scene> wrong = {turned};
        if (!c.scene.render.jitter && c.scene.render.method == "raycast-gpu") {  // slicing takes no jitter
            Scene shifted = c.scene;
            shifted.render.jitter = true;
            wrong.push_back(shifted);
        }
        const std::vector<ConformanceResult> r = run_conformance_variants(ctx, c, wrong);
        EXPECT_GT(r[0].failing_pixels, 0) << c.name << " turned";
        if (r.size() > 1) {
            EXPECT_GT(r[1].failing_pixels, 0) << c.name << " jittered";
        }
    }
}

// The bound sees the shading. On the phantoms with the shader filtering the volume itself
// (render.volume_fetch buffer, float weights), a GPU image lit with the diffuse coefficient 0.02
// lower, or with the shininess a quarter lower (24), must fail against the reference. Elsewhere
// the diffuse coefficient 0.1 lower must: where the sampler filters, the bound leaves room for
// its 8-bit weights (subTexelPrecisionBits) in every gradient tap, which may turn the normal by
// asin(dg/|g|), dg/|g| measured 0.08 at the median on lidc2 and 0.05 on Marschner-Lobb (fields
// whose second differences are as large as their first; 0.024 and 0.004 with the shader's
// weights); and on CT the unlit sample's own bound (its position's float error times CT's steep
// cells) is as large as a 0.02 change. Pre-integrated segments carry their table's slopes times
// both ends' errors, a larger bound: there 0.2 lower (measured worst error / bound at 0.1 lower:
// 0.90 on lidc2 under perspective, 1.09 to 1.89 elsewhere). A gradient opacity whose ramp ends a
// quarter higher must fail.
TEST_F(Conformance, WrongShadingFails) {
    int fine = 0, coarse = 0;
    for (const ConformanceCase& c : conformance_cases(48, kData)) {
        if (!c.scene.render.shading.composite || (!c.data_file.empty() && !std::filesystem::exists(c.data_file))) continue;
        const bool precise = c.scene.render.volume_buffer && c.data_file.empty();
        const double lower = precise ? 0.02 : c.scene.render.pre_integrated ? 0.2 : 0.1;
        // The alterations and what each is, rendered against one reference.
        std::vector<Scene> wrong;
        std::vector<std::string> what;
        char diffuse[64];
        std::snprintf(diffuse, sizeof diffuse, "diffuse %.2f lower", lower);
        wrong.push_back(c.scene), what.push_back(diffuse);
        wrong.back().render.shading.diffuse -= lower;
        if (precise) {
            wrong.push_back(c.scene), what.push_back("shininess a quarter lower");
            wrong.back().render.shading.shininess *= 0.75;
        }
        if (c.scene.render.shading.opacity_hi > 0) {
            wrong.push_back(c.scene), what.push_back("gradient opacity's ramp a quarter higher");
            wrong.back().render.shading.opacity_hi *= 1.25;
        }
        const std::vector<ConformanceResult> r = run_conformance_variants(ctx, c, wrong);
        for (size_t k = 0; k < r.size(); ++k) {
            std::printf("%s: worst error / bound, %s: %.2f\n", c.name.c_str(), what[k].c_str(), r[k].worst_ratio);
            EXPECT_GT(r[k].failing_pixels, 0) << c.name << " " << what[k];
        }
        ++(precise ? fine : coarse);
    }
    EXPECT_EQ(fine, 2);
    EXPECT_GE(coarse, 8);
}

// The voxel-cells cases see the half voxel past the centres: the same path rendering the
// voxel-centres box must fail against the reference in voxel-cells.
TEST_F(Conformance, VoxelCellsAreNotVoxelCentres) {
    int compared = 0;
    for (const ConformanceCase& c : conformance_cases(48, kData)) {
        if (!c.scene.volume.cells_domain) continue;
        if (!std::filesystem::exists(c.data_file)) GTEST_SKIP() << c.data_file << " is absent";
        Scene centres = c.scene;
        centres.volume.cells_domain = false;
        EXPECT_GT(run_conformance_case(ctx, c, "", &centres).failing_pixels, 0) << c.name;
        ++compared;
    }
    EXPECT_EQ(compared, 8);
}

// The signed-bias check can fail where the per-pixel bound cannot: every pixel of a GPU image moved
// the same way by a third of its own bound stays within that bound (on the cases whose worst
// pixel uses less than two thirds of it), yet its mean error is a systematic one.
TEST_F(Conformance, ABiasWithinThePixelBoundsFails) {
    int tried = 0;
    for (const ConformanceCase& c : conformance_cases(48, kData)) {
        if (!c.data_file.empty() || c.scene.render.method != "raycast-gpu") continue;
        Volume vol = load_scene_volume(c.scene.volume);
        Image g = render_on(ctx, c.scene, vol), ref = raycast_cpu(c.scene, vol);
        ConformanceBound b = conformance_bound(c.scene, vol, device_precision(ctx, c.scene, vol));
        ConformanceResult honest;
        compare_with_bound(g, ref, b, honest);
        ASSERT_TRUE(honest.passed) << c.name;
        if (honest.worst_ratio > 2.0 / 3.0) continue;
        // The shift's mean must exceed the allowed bias by more than the honest image's own bias
        // (at most bias_bound) to be certain to show; where a few pixels hold most of the bound
        // (nearest filtering) it does not, and the check is rightly blind to a shift that small.
        double shift = 0;
        size_t compared = 0;
        for (size_t p = 0; p < b.flags.size(); ++p)
            for (size_t ch = 0; !b.flags[p] && ch < g.channels.size(); ++ch, ++compared) shift += b.bound.pixels[p * g.channels.size() + ch] / 3;
        if (shift / double(compared) <= 2 * honest.bias_bound) continue;
        for (size_t i = 0; i < g.pixels.size(); ++i) g.pixels[i] += float(b.bound.pixels[i] / 3);
        ConformanceResult biased;
        compare_with_bound(g, ref, b, biased);
        // float rounding of the moved pixels may push one at exactly 1/3 + 2/3 of its bound over
        EXPECT_LE(biased.failing_pixels, honest.failing_pixels + 1) << c.name;
        EXPECT_FALSE(biased.passed) << c.name << ": bias " << biased.bias << ", allowed " << biased.bias_bound;
        ++tried;
    }
    EXPECT_GE(tried, 4) << "too few cases to show the check";
}

// Determinism: the same frame rendered twice on one device is bit-identical, by every GPU path
// and mode, both from one initialised renderer and from a fresh one (nothing in a frame may depend
// on timing, threads or memory left from an earlier frame).
TEST_F(Conformance, FramesAreBitIdenticalOnOneDevice) {
    for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells", "slices-oa2d", "slices-oa2d-trilinear"})
        for (const char* mode : {"composite", "xray", "mip", "iso"}) {
            nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {32, 32, 32}}}},
                                {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"distance_mm", 700}}},
                                {"render", {{"method", method}, {"mode", mode}, {"isovalue", 1.501}}},
                                {"output", {{"width", 40}, {"height", 32}}}};
            Scene s = parse_scene(j, "determinism");
            Volume vol = load_scene_volume(s.volume);
            Image a = render_on(ctx, s, vol), b = render_on(ctx, s, vol);
            ASSERT_EQ(a.pixels.size(), b.pixels.size());
            EXPECT_EQ(std::memcmp(a.pixels.data(), b.pixels.data(), a.pixels.size() * sizeof(float)), 0) << method << " " << mode << ", two inits";
            float sum = 0;
            for (float x : a.pixels) sum += std::abs(x);
            EXPECT_GT(sum, 0.0f) << method << " " << mode << ": an empty image proves nothing";
            if (std::string(method) == "raycast-gpu") {
                RaycastGpu gpu;
                init_raycast_gpu(ctx, gpu, s, vol);
                Image c = render_raycast_gpu(ctx, gpu, s, vol), d = render_raycast_gpu(ctx, gpu, s, vol);
                destroy_raycast_gpu(ctx, gpu);
                EXPECT_EQ(std::memcmp(c.pixels.data(), d.pixels.data(), c.pixels.size() * sizeof(float)), 0) << method << " " << mode;
            } else {
                SlicingGpu gpu;
                init_slicing(ctx, gpu, s, vol);
                Image c = render_slicing(ctx, gpu, s, vol), d = render_slicing(ctx, gpu, s, vol);
                destroy_slicing(ctx, gpu);
                EXPECT_EQ(std::memcmp(c.pixels.data(), d.pixels.data(), c.pixels.size() * sizeof(float)), 0) << method << " " << mode;
            }
        }
    EXPECT_EQ(ctx.validation_errors, 0);
}
