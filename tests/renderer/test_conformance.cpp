// raycast-gpu against the CPU reference on the device the tests run on (lavapipe here), with
// validation layers on. The per-pixel tolerance comes from cpu/bounds.cpp (derivation there
// and in docs/CONFORMANCE.md); no pixel outside the flagged set may exceed it.
#include "renderer/conformance.h"
#include <gtest/gtest.h>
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
    EXPECT_GT(r.max_abs, 0.0) << c.name << ": identical images suggest the GPU path did not run";
}

INSTANTIATE_TEST_SUITE_P(AllCases, Conformance, ::testing::Range(0, int(conformance_cases(8, kData).size())));

// The check can fail: a GPU image of a view turned by a quarter of a degree, or (ray casting)
// with every ray's samples moved by a random fraction of a step (jitter), must not pass as the
// reference's.
TEST_F(Conformance, WrongImagesFail) {
    for (const ConformanceCase& c : conformance_cases(48, kData)) {
        if (c.name.find("inside") != std::string::npos || !c.data_file.empty()) continue;
        Scene turned = c.scene;
        turned.camera.azimuth_deg += 0.25;
        EXPECT_GT(run_conformance_case(ctx, c, "", &turned).failing_pixels, 0) << c.name << " turned";
        if (c.scene.render.jitter || c.scene.render.method != "raycast-gpu") continue;  // slicing takes no jitter
        Scene shifted = c.scene;
        shifted.render.jitter = true;
        EXPECT_GT(run_conformance_case(ctx, c, "", &shifted).failing_pixels, 0) << c.name << " jittered";
    }
}
