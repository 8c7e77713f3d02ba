#include "cpu/geometry.h"
#include <gtest/gtest.h>

using namespace sc;

TEST(RayBox, ThroughTheCentre) {
    Interval iv = ray_box({{0, -10, 0}, {0, 1, 0}}, {1, 2, 3});
    EXPECT_DOUBLE_EQ(iv.t0, 8);
    EXPECT_DOUBLE_EQ(iv.t1, 12);
}

TEST(RayBox, StartsInside) {
    Interval iv = ray_box({{0.5, 0, 0}, {1, 0, 0}}, {1, 1, 1});
    EXPECT_DOUBLE_EQ(iv.t0, -1.5);  // the line enters behind the origin; perspective clamps to 0
    EXPECT_DOUBLE_EQ(iv.t1, 0.5);
}

TEST(RayBox, Misses) {
    EXPECT_TRUE(ray_box({{0, -10, 1.5}, {0, 1, 0}}, {1, 1, 1}).empty());   // parallel slab outside
    EXPECT_TRUE(ray_box({{5, -10, 0}, glm::normalize(glm::dvec3(0.1, 1, 0))}, {1, 1, 1}).empty());
}

TEST(RayBox, GrazesAnEdge) {
    // Along the edge x = 1, z = 1 of the unit box: inside the closed box for t in [9, 11].
    Interval iv = ray_box({{1, -10, 1}, {0, 1, 0}}, {1, 1, 1});
    EXPECT_FALSE(iv.empty());
    EXPECT_DOUBLE_EQ(iv.t0, 9);
    EXPECT_DOUBLE_EQ(iv.t1, 11);
    // Diagonally past the vertical edge x = y = 1: touches the box in one point, at t = 5.
    // (Exactly representable numbers; ray_box does not need a unit direction.)
    Interval corner = ray_box({{-4, 6, 0}, {1, -1, 0}}, {1, 1, 1});
    EXPECT_FALSE(corner.empty());
    EXPECT_NEAR(corner.t0, 5.0, 1e-12);
    EXPECT_NEAR(corner.t1 - corner.t0, 0.0, 1e-12);
}

TEST(SampleRange, IntegerPlanesInside) {
    SampleRange r = sample_range({-1.0, 1.0}, 0.5, 0.0);
    EXPECT_EQ(r.first, -2);  // both end planes lie on the box faces and are sampled
    EXPECT_EQ(r.last, 2);
    SampleRange j = sample_range({-1.0, 1.0}, 0.5, 0.25);
    EXPECT_EQ(j.first, -2);  // (k + 0.25) * 0.5 >= -1  ->  k >= -2.25
    EXPECT_EQ(j.last, 1);
}
