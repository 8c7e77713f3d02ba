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

TEST_P(Conformance, GpuWithinBoundOfCpu) {
    auto cases = conformance_cases(64);
    const ConformanceCase& c = cases.at(size_t(GetParam()));
    std::filesystem::create_directories("conformance-failures");
    ConformanceResult r = run_conformance_case(ctx, c, "conformance-failures");
    std::printf("%s: max abs %.3g, rmse %.3g, worst err/bound %.3f, flagged %.2f%%\n", r.name.c_str(), r.max_abs, r.rmse,
                r.worst_ratio, 100 * r.flagged_fraction);
    EXPECT_EQ(r.validation_errors, 0) << c.name;
    EXPECT_EQ(r.failing_pixels, 0) << c.name << ": pixels beyond the bound (images in build/tests/conformance-failures)";
    EXPECT_LE(r.flagged_fraction, kMaxFlaggedFraction) << c.name;
    EXPECT_GT(r.max_abs, 0.0) << c.name << ": identical images suggest the GPU path did not run";
}

INSTANTIATE_TEST_SUITE_P(AllCases, Conformance, ::testing::Range(0, int(conformance_cases(8).size())));
