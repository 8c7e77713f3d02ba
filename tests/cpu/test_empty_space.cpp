// The bricks of empty-space skipping against brute force: each brick's range over exactly the
// voxels [b*size - 1, (b+1)*size + 1], and each brick's distance to the nearest brick unlike it
// in the max norm (positive for empty bricks, negative for the others).
#include "cpu/empty_space.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <random>

using namespace sc;

// Each brick's range against brute force over exactly its voxels, in the volume's values.
static void expect_ranges_match(const Volume& vol, const BrickRanges& r, int size) {
    for (int a = 0; a < 3; ++a) EXPECT_EQ(r.bricks[a], std::max(1, (vol.dims[a] - 1 + size - 1) / size));
    for (int bz = 0; bz < r.bricks.z; ++bz)
        for (int by = 0; by < r.bricks.y; ++by)
            for (int bx = 0; bx < r.bricks.x; ++bx) {
                glm::ivec3 b(bx, by, bz), lo = glm::max(b * size - 1, glm::ivec3(0)), hi = glm::min((b + 1) * size + 1, vol.dims - 1);
                double mn = INFINITY, mx = -INFINITY;
                for (int k = lo.z; k <= hi.z; ++k)
                    for (int j = lo.y; j <= hi.y; ++j)
                        for (int i = lo.x; i <= hi.x; ++i) mn = std::min(mn, voxel(vol, i, j, k)), mx = std::max(mx, voxel(vol, i, j, k));
                glm::vec2 got = r.range[(size_t(bz) * r.bricks.y + by) * r.bricks.x + bx];
                ASSERT_EQ(got.x, mn) << vol.voxel_type << " size " << size << " brick " << bx << " " << by << " " << bz;
                ASSERT_EQ(got.y, mx) << vol.voxel_type << " size " << size << " brick " << bx << " " << by << " " << bz;
            }
}

// The stored types with a value map, a negative scale among them (the range's ends swap): the
// ranges are of the values, each voxel's value as voxel() gives it (all exact in float here).
TEST(EmptySpace, RangesOfStoredTypesMatchBruteForce) {
    std::mt19937 rng(11);
    const glm::ivec3 dims(19, 10, 7);
    const size_t count = size_t(dims.x) * dims.y * dims.z;
    Volume a;
    std::vector<int16_t> s16(count);
    for (int16_t& v : s16) v = int16_t(int(rng() % 4001) - 2000);
    a.dims = dims, a.voxels = Voxels<int16_t>(std::move(s16)), a.scale = -0.5, a.offset = 3, a.voxel_type = "int16";
    Volume b;
    std::vector<uint8_t> u8(count);
    for (uint8_t& v : u8) v = uint8_t(rng() % 256);
    b.dims = dims, b.voxels = Voxels<uint8_t>(std::move(u8)), b.scale = 4, b.offset = -100, b.voxel_type = "uint8";
    for (const Volume* vol : {&a, &b})
        for (int size : {1, 3, 4, 8}) expect_ranges_match(*vol, brick_ranges(*vol, size), size);
}

TEST(EmptySpace, RangesAndDistancesMatchBruteForce) {
    Volume vol = float_volume({23, 9, 14});
    std::span<float> data = float_voxels(vol);
    std::mt19937 rng(5);
    // Scattered values in the low-x third, zeros elsewhere: occupied and empty bricks at every size.
    for (int k = 0; k < 14; ++k)
        for (int j = 0; j < 9; ++j)
            for (int i = 0; i < 7; ++i)
                if (rng() % 9 == 0) data[voxel_index(vol, i, j, k)] = float(rng() % 100);
    for (int size : {1, 2, 4, 5}) {
        BrickRanges r = brick_ranges(vol, size);
        expect_ranges_match(vol, r, size);
        Scene s;
        s.render.mode = Mode::Xray;
        s.xray = {1.0, -50.0};  // mu > 0 only above 50
        Occupancy o = occupancy(r, s);
        size_t empty = 0;
        for (size_t b = 0; b < o.distance.size(); ++b) {
            glm::ivec3 p(int(b % size_t(r.bricks.x)), int(b / size_t(r.bricks.x) % size_t(r.bricks.y)), int(b / size_t(r.bricks.x * r.bricks.y)));
            bool occupied = r.range[b].y > 50;
            empty += !occupied;
            int nearest = INT32_MAX;  // to the nearest brick unlike this one
            for (size_t q = 0; q < o.distance.size(); ++q)
                if ((r.range[q].y > 50) != occupied) {
                    glm::ivec3 c(int(q % size_t(r.bricks.x)), int(q / size_t(r.bricks.x) % size_t(r.bricks.y)), int(q / size_t(r.bricks.x * r.bricks.y)));
                    glm::ivec3 d = glm::abs(c - p);
                    nearest = std::min(nearest, std::max({d.x, d.y, d.z}));
                }
            if (nearest == INT32_MAX) nearest = std::max({r.bricks.x, r.bricks.y, r.bricks.z}) + 1;
            ASSERT_EQ(o.distance[b], occupied ? -nearest : nearest) << "size " << size << " brick " << b;
        }
        EXPECT_EQ(o.empty, empty);
        EXPECT_GT(empty, 0u);
        EXPECT_LT(empty, o.distance.size());
    }
}
