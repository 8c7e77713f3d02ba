#include "cpu/metrics.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;

// SSIM is 1 for identical images, falls for noise and for a shifted copy, and stays in [-1, 1];
// for a constant offset d on a flat image its luminance term is (2m(m+d) + C1)/(m^2 + (m+d)^2 + C1).
TEST(Metrics, SsimBehaves) {
    int w = 32, h = 32;
    std::vector<double> a(size_t(w * h)), shifted(a.size()), flat(a.size(), 0.5), offset(a.size(), 0.6);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            a[size_t(y * w + x)] = 0.5 + 0.4 * std::sin(x * 0.5) * std::cos(y * 0.3);
            shifted[size_t(y * w + x)] = 0.5 + 0.4 * std::sin((x + 2) * 0.5) * std::cos(y * 0.3);
        }
    EXPECT_NEAR(ssim(a, a, w, h), 1.0, 1e-12);
    double s = ssim(a, shifted, w, h);
    EXPECT_LT(s, 0.9);
    EXPECT_GT(s, -1.0);
    double c1 = 1e-4, expected = (2 * 0.5 * 0.6 + c1) / (0.25 + 0.36 + c1);
    EXPECT_NEAR(ssim(flat, offset, w, h), expected, 1e-9);
}
