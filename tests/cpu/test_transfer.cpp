#include "cpu/raycast.h"
#include "cpu/transfer.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;

TEST(Transfer, PiecewiseLinearAndClamped) {
    TransferFunction tf{{{0, {0, 0, 0, 0}}, {10, {1, 0.5, 0, 0.8}}}, 1.0};
    EXPECT_DOUBLE_EQ(evaluate(tf, 5).r, 0.5);
    EXPECT_DOUBLE_EQ(evaluate(tf, 5).a, 0.4);
    EXPECT_DOUBLE_EQ(evaluate(tf, -3).a, 0.0);
    EXPECT_DOUBLE_EQ(evaluate(tf, 30).g, 0.5);
}

TEST(Transfer, OpacityCorrection) {
    // Two half-length samples compound to one full-length sample exactly.
    double a = 0.3, half = correct_opacity(a, 0.5, 1.0);
    EXPECT_NEAR(1 - (1 - half) * (1 - half), a, 1e-15);
    EXPECT_DOUBLE_EQ(correct_opacity(1.0, 0.1, 1.0), 1.0);
    EXPECT_DOUBLE_EQ(correct_opacity(0.0, 3.0, 1.0), 0.0);
}

TEST(Transfer, ResamplingError) {
    // A piecewise-linear function sampled at table entries is exact at entries and wrong only in
    // the cells that contain a control point, by at most |slope change| * h / 4 (the kink midway).
    TransferFunction tf{{{0, {0, 0, 0, 0}}, {0.3, {1, 1, 1, 1}}, {1, {0, 0, 0, 0}}}, 1.0};
    int n = 101;  // h = 0.01; the kink at 0.3 lies on an entry: exact everywhere
    TfTable t = resample(tf, n, Classified::Mip, 1.0);
    double worst = 0;
    for (int i = 0; i <= 10000; ++i) {
        double v = i / 10000.0;
        worst = std::max(worst, std::abs(lookup(t, v).a - evaluate(tf, v).a));
    }
    EXPECT_LT(worst, 1e-6) << "float storage of entries only";
    TransferFunction off{{{0, {0, 0, 0, 0}}, {0.305, {1, 1, 1, 1}}, {1, {0, 0, 0, 0}}}, 1.0};
    TfTable t2 = resample(off, n, Classified::Mip, 1.0);
    double slope_change = 1 / 0.305 + 1 / 0.695, h = 0.01, worst2 = 0;
    for (int i = 0; i <= 10000; ++i) {
        double v = i / 10000.0;
        worst2 = std::max(worst2, std::abs(lookup(t2, v).a - evaluate(off, v).a));
    }
    EXPECT_LE(worst2, slope_change * h / 4 + 1e-6);
    EXPECT_GT(worst2, 0.5 * slope_change * h / 4) << "the kink's error must show";
}

TEST(Transfer, PresetsExistAndUnknownFails) {
    for (auto& name : tf_preset_names()) EXPECT_FALSE(tf_preset(name).points.empty()) << name;
    EXPECT_THROW(tf_preset("nope"), std::runtime_error);
}
