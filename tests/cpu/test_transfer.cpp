#include "cpu/field.h"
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

// Every preset is a valid transfer function (two or more points, strictly increasing values,
// colours and opacities in [0, 1]) and means what its name says: the CT presets (in Hounsfield
// units) leave air (-1000 HU) and lung (-700 HU) clear; ct-bone shows cortical bone (1000 HU) far
// more opaque than soft tissue (40 HU); ct-soft-tissue shows soft tissue; the phantom preset shows
// the skull (2.0); marschner-lobb peaks at its isovalue 0.5.
TEST(Transfer, PresetsAreValidAndMeanTheirNames) {
    for (auto& name : tf_preset_names()) {
        TransferFunction tf = tf_preset(name);
        ASSERT_GE(tf.points.size(), 2u) << name;
        for (size_t i = 0; i < tf.points.size(); ++i) {
            if (i) {
                EXPECT_GT(tf.points[i].value, tf.points[i - 1].value) << name << " point " << i;
            }
            for (int c = 0; c < 4; ++c) {
                EXPECT_GE(tf.points[i].rgba[c], 0.0) << name;
                EXPECT_LE(tf.points[i].rgba[c], 1.0) << name;
            }
        }
    }
    auto alpha = [](const char* preset, double value) { return evaluate(tf_preset(preset), value).a; };
    for (const char* ct : {"ct-bone", "ct-soft-tissue"}) {
        EXPECT_EQ(alpha(ct, -1000), 0.0) << ct << ": air";
        EXPECT_EQ(alpha(ct, -700), 0.0) << ct << ": lung";
    }
    EXPECT_GT(alpha("ct-bone", 1000), 10 * alpha("ct-bone", 40));
    EXPECT_GT(alpha("ct-soft-tissue", 40), 0.0);
    EXPECT_GT(alpha("phantom", 2.0), 0.0);
    EXPECT_EQ(alpha("phantom", 0.0), 0.0);
    EXPECT_GT(alpha("marschner-lobb", 0.5), alpha("marschner-lobb", 0.3));
    EXPECT_GT(alpha("marschner-lobb", 0.5), alpha("marschner-lobb", 0.7));
    EXPECT_THROW(tf_preset("nope"), std::runtime_error);
}
