#include "cpu/filter.h"
#include <gtest/gtest.h>

using namespace sc;

// A 3x3x3 grid whose value at (i,j,k) is i + 10 j + 100 k: every filter that reproduces linear
// functions must return exactly that at any point inside.
static double linear(int i, int j, int k) { return i + 10.0 * j + 100.0 * k; }

TEST(Filter, TrilinearHandComputed) {
    glm::ivec3 n(3);
    EXPECT_DOUBLE_EQ(sample_trilinear<double>(linear, n, {0.5, 0.5, 0.5}), 55.5);
    EXPECT_DOUBLE_EQ(sample_trilinear<double>(linear, n, {1.25, 0.0, 2.0}), 201.25);
    // A checkerboard of 0/1 at the cell centre averages the 8 corners: 0.5.
    auto checker = [](int i, int j, int k) { return double((i + j + k) & 1); };
    EXPECT_DOUBLE_EQ(sample_trilinear<double>(checker, n, {0.5, 0.5, 0.5}), 0.5);
    // At (0.25, 0, 0): 0.75 * 0 + 0.25 * 1.
    EXPECT_DOUBLE_EQ(sample_trilinear<double>(checker, n, {0.25, 0, 0}), 0.25);
}

TEST(Filter, NearestRoundsHalfUp) {
    glm::ivec3 n(3);
    EXPECT_DOUBLE_EQ(sample_nearest<double>(linear, n, {0.49, 1.5, 1.51}), 0 + 20 + 200);
}

TEST(Filter, CatmullRomInterpolatesAndReproducesLines) {
    glm::ivec3 n(6);
    EXPECT_DOUBLE_EQ(sample_tricubic<double>(linear, n, {2, 3, 1}), 2 + 30 + 100);  // passes through voxels
    // Inside (away from the clamped border) Catmull-Rom reproduces linear functions exactly.
    EXPECT_NEAR(sample_tricubic<double>(linear, n, {2.3, 2.7, 1.5}), 2.3 + 27 + 150, 1e-12);
    // Hand-computed 1D: values 0, 0, 1, 0 at offsets -1..2, t = 0.5: weight of tap +1 is
    // 0.5 * (-3/8 + 1 + 1/2) = 0.5625.
    auto spike = [](int i, int, int) { return i == 3 ? 1.0 : 0.0; };
    EXPECT_DOUBLE_EQ(sample_tricubic<double>(spike, n, {2.5, 2, 2}), 0.5625);
    glm::dvec4 w = catmull_rom_weights(0.3);
    EXPECT_NEAR(w.x + w.y + w.z + w.w, 1.0, 1e-15);
}
