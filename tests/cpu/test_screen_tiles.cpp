// The tiles raycast-gpu dispatches (cpu/screen_tiles.h): every pixel whose ray meets the box lies
// in a listed tile, checked pixel by pixel with the rays of glsl/ray.glsl's camera_ray (in double)
// against cpu/geometry.h's ray_box, and tiles far from the box are left out.
#include "cpu/geometry.h"
#include "cpu/screen_tiles.h"
#include <gtest/gtest.h>
#include <set>

using namespace sc;

namespace {

// The pixels whose rays meet the box, as tiles; and how many tiles the image has.
std::set<std::pair<int, int>> hit_tiles(const RayCamera& c, glm::dvec3 half, glm::ivec2 tile) {
    std::set<std::pair<int, int>> hit;
    const double aspect = double(c.width) / c.height;
    for (int v = 0; v < c.height; ++v)
        for (int u = 0; u < c.width; ++u) {
            const double x = (2.0 * (u + 0.5) / c.width - 1.0) * aspect, y = 1.0 - 2.0 * (v + 0.5) / c.height;
            Ray r;
            if (c.perspective) {
                r = {c.eye, glm::normalize(c.forward + c.lens * (x * c.right + y * c.up))};
            } else {
                const glm::dvec3 q = c.eye + c.lens * (x * c.right + y * c.up);
                r = {q - glm::dot(q, c.forward) * c.forward, c.forward};
            }
            if (!ray_path(r, half, c.perspective).empty()) hit.insert({u / tile.x, v / tile.y});
        }
    return hit;
}

// Checks the listed tiles against the pixels; returns how many tiles were listed.
size_t check(const RayCamera& c, glm::dvec3 half, glm::ivec2 tile, const char* what) {
    const std::vector<glm::ivec2> listed = tiles_meeting_box(c, half, tile);
    std::set<std::pair<int, int>> set;
    for (glm::ivec2 t : listed) set.insert({t.x, t.y});
    EXPECT_EQ(set.size(), listed.size()) << what << ": a tile listed twice";
    const auto hit = hit_tiles(c, half, tile);
    for (const auto& t : hit) EXPECT_TRUE(set.count(t)) << what << ": tile " << t.first << ", " << t.second << " holds a ray that meets the box";
    const size_t cols = size_t((c.width + tile.x - 1) / tile.x), rows = size_t((c.height + tile.y - 1) / tile.y);
    EXPECT_LE(listed.size(), cols * rows) << what;
    std::printf("%s: %zu of %zu tiles listed, %zu hold a ray that meets the box\n", what, listed.size(), cols * rows, hit.size());
    return listed.size();
}

RayCamera orbit(bool perspective, double azimuth, double elevation, double distance, double lens, int w, int h) {
    RayCamera c;
    c.perspective = perspective;
    const double a = glm::radians(azimuth), e = glm::radians(elevation);
    c.forward = -glm::dvec3(std::cos(e) * std::sin(a), -std::cos(e) * std::cos(a), std::sin(e));
    c.right = glm::normalize(glm::cross(c.forward, glm::dvec3(0, 0, 1)));
    c.up = glm::cross(c.right, c.forward);
    c.eye = -distance * c.forward;
    c.lens = lens, c.width = w, c.height = h;
    return c;
}

}  // namespace

TEST(ScreenTiles, OrthographicListsEveryTileARayMeets) {
    const glm::dvec3 half(40, 30, 25);
    // Framed loosely (half height 90 mm), so that tiles are left out; odd sizes leave part tiles.
    const size_t a = check(orbit(false, 30, 20, 500, 90, 130, 97), half, {8, 8}, "orthographic 30/20");
    EXPECT_LT(a, size_t(17 * 13)) << "tiles far from the box are left out";
    check(orbit(false, 0, 0, 500, 50, 64, 64), half, {8, 8}, "orthographic face-on");
    check(orbit(false, 75, -60, 500, 60, 100, 60), half, {16, 4}, "orthographic 75/-60, tiles 16 x 4");
}

TEST(ScreenTiles, PerspectiveListsEveryTileARayMeets) {
    const glm::dvec3 half(40, 30, 25);
    const size_t a = check(orbit(true, 30, 20, 400, std::tan(glm::radians(15.0)), 120, 90), half, {8, 8}, "perspective 30/20");
    EXPECT_LT(a, size_t(15 * 12)) << "tiles far from the box are left out";
    check(orbit(true, 200, 40, 150, std::tan(glm::radians(40.0)), 77, 64), half, {8, 8}, "perspective close");
}

TEST(ScreenTiles, EveryTileWhereTheEyeIsInsideOrTheCornersBehind) {
    const glm::dvec3 half(40, 30, 25);
    RayCamera inside = orbit(true, 30, 20, 10, std::tan(glm::radians(30.0)), 64, 48);
    EXPECT_EQ(check(inside, half, {8, 8}, "eye inside the box"), size_t(8 * 6));
    RayCamera beside = orbit(true, 0, 0, 0, std::tan(glm::radians(30.0)), 64, 48);  // beside the box: corners behind the eye
    beside.eye = {60, 0, 0};
    EXPECT_EQ(check(beside, half, {8, 8}, "corners behind the eye"), size_t(8 * 6));
    RayCamera flat = orbit(false, 0, 0, 500, 50, 64, 48);
    flat.up = flat.right;  // singular axes
    EXPECT_EQ(tiles_meeting_box(flat, half, {8, 8}).size(), size_t(8 * 6));
}

TEST(ScreenTiles, NoTileWhereTheBoxIsOutOfView) {
    RayCamera c = orbit(false, 0, 0, 500, 20, 64, 64);
    c.eye += 200.0 * c.right;  // the box lies 200 mm to the left of a 40 mm wide view
    EXPECT_EQ(check(c, glm::dvec3(10), {8, 8}, "box out of view"), 0u);
}
