// The geometry of registration (cpu/registration.h): the pose parameters, the error measure, the
// coarse levels' cameras and targets, and INIT.json.
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/phantom.h"
#include "cpu/registration.h"
#include <gtest/gtest.h>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>

using namespace sc;
using nlohmann::json;

namespace {

double max_abs(const glm::dmat4& a, const glm::dmat4& b) {
    double m = 0;
    for (int c = 0; c < 4; ++c)
        for (int r = 0; r < 4; ++r) m = std::max(m, std::abs(a[c][r] - b[c][r]));
    return m;
}

}  // namespace

// Zero parameters keep the start; a rotation turns about the centre (which stays put) by |r|
// degrees about r; the translation is added after; the error of a pure translation is its length.
TEST(RegistrationGeometry, PoseParameters) {
    const glm::dmat4 start = moved_pose({10, -20, 5, 3, 4, 5}, glm::dmat4(1.0), glm::dvec3(1, 2, 3));
    EXPECT_LT(max_abs(moved_pose({0, 0, 0, 0, 0, 0}, start, {7, 8, 9}), start), 1e-15);
    const glm::dvec3 c(40, -30, 12);
    const glm::dmat4 m = moved_pose({0, 0, 30, 0, 0, 0}, glm::dmat4(1.0), c);
    const glm::dvec3 moved_centre(m * glm::dvec4(c, 1.0));
    EXPECT_LT(glm::length(moved_centre - c), 1e-12);
    // 30 degrees about z, right-handed: x turns toward y.
    const glm::dvec3 x(m * glm::dvec4(c + glm::dvec3(1, 0, 0), 1.0));
    EXPECT_NEAR(x.x - c.x, std::cos(std::numbers::pi / 6), 1e-12);
    EXPECT_NEAR(x.y - c.y, std::sin(std::numbers::pi / 6), 1e-12);
    // The angle is |r| whatever the axis: trace R = 1 + 2 cos(angle).
    const glm::dmat4 q = moved_pose({3, 4, 12, 0, 0, 0}, glm::dmat4(1.0), c);
    EXPECT_NEAR(q[0][0] + q[1][1] + q[2][2], 1 + 2 * std::cos(13.0 * std::numbers::pi / 180), 1e-12);
    const glm::dmat4 t = moved_pose({0, 0, 0, 3, 4, 12}, glm::dmat4(1.0), c);
    const Volume vol = make_phantom("shepp-logan", {16, 16, 16}, 100.0);
    VolumeSpec spec;
    const std::vector<glm::dvec3> points = error_points(vol, spec);
    ASSERT_EQ(points.size(), 27u);
    EXPECT_NEAR(mean_target_error(glm::dmat4(1.0), t, points), 13.0, 1e-12);
    // The points span the box's inner half: corners at half the half-extent.
    EXPECT_NEAR(points[0].x, -0.5 * half_extent(vol).x, 1e-12);
    EXPECT_NEAR(points[26].z, 0.5 * half_extent(vol).z, 1e-12);
}

// Binned by f, a detector's projection is the fine one with its u and v rows divided by f: a
// coarse pixel's centre (i + 1/2) is the centre of its f fine pixels ((f i + f/2) / f). The same
// for a projection matrix; an orbit camera's image shrinks; sizes that f does not divide are refused.
TEST(RegistrationGeometry, BinnedCamerasSeeTheSameDetector) {
    const Volume vol = make_phantom("shepp-logan", {16, 16, 16}, 100.0);
    json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {16, 16, 16}}, {"extent_mm", 100}}},
              {"camera", {{"projection", "detector"}, {"source_to_isocenter_mm", 700}, {"source_to_detector_mm", 1100},
                          {"detector", {{"pixels", {24, 16}}, {"spacing_mm", {1.5, 2}}, {"offset_mm", {7, -3}}}}, {"primary_deg", 35},
                          {"secondary_deg", -10}}},
              {"render", {{"mode", "xray"}}}};
    const Scene s = parse_scene(j, "binning");
    const glm::dmat4x3 fine = detector_matrix(s.camera, vol);
    for (int f : {2, 4, 8}) {
        const Scene b = binned_scene(s, {f, 2.0});
        EXPECT_EQ(b.output.width, 24 / f);
        EXPECT_EQ(b.output.height, 16 / f);
        EXPECT_EQ(b.render.step, 2.0);
        const glm::dmat4x3 coarse = detector_matrix(b.camera, vol);
        // Equal up to scale: compare after normalising by the w row's norm.
        auto w_norm = [](const glm::dmat4x3& p) { return std::sqrt(p[0][2] * p[0][2] + p[1][2] * p[1][2] + p[2][2] * p[2][2]); };
        for (int c = 0; c < 4; ++c)
            for (int r = 0; r < 3; ++r) {
                const double want = fine[c][r] / (r < 2 ? f : 1) / w_norm(fine), got = coarse[c][r] / w_norm(coarse);
                EXPECT_NEAR(got, want, 1e-12 * (1 + std::abs(want))) << "f " << f << " column " << c << " row " << r;
            }
    }
    EXPECT_THROW(binned_scene(s, {3, 1.0}), UserError);
    json m = {{"volume", {{"phantom", "shepp-logan"}, {"size", {16, 16, 16}}}},
              {"camera", {{"projection", "matrix"}, {"matrix", {{900, 10, 40, 5000}, {5, 30, 910, 4000}, {0.01, 1, 0.02, 800}}}}},
              {"render", {{"mode", "xray"}}},
              {"output", {{"width", 32}, {"height", 24}}}};
    const Scene ms = parse_scene(m, "matrix");
    const Scene mb = binned_scene(ms, {4, 1.0});
    for (int c = 0; c < 3; ++c) {
        EXPECT_DOUBLE_EQ(mb.camera.matrix_m[c][0], ms.camera.matrix_m[c][0] / 4);
        EXPECT_DOUBLE_EQ(mb.camera.matrix_m[c][1], ms.camera.matrix_m[c][1] / 4);
        EXPECT_DOUBLE_EQ(mb.camera.matrix_m[c][2], ms.camera.matrix_m[c][2]);
    }
    EXPECT_DOUBLE_EQ(mb.camera.matrix_p.x, ms.camera.matrix_p.x / 4);
    EXPECT_DOUBLE_EQ(mb.camera.matrix_p.z, ms.camera.matrix_p.z);
    EXPECT_EQ(mb.output.width, 8);
    json o = m;
    o["camera"] = {{"projection", "perspective"}};
    const Scene ob = binned_scene(parse_scene(o, "orbit"), {2, 1.0});
    EXPECT_EQ(ob.output.width, 16);
    EXPECT_EQ(ob.output.height, 12);
}

// Blocks average L; a block with one invalid pixel is invalid.
TEST(RegistrationGeometry, BinnedTargets) {
    Target t;
    t.width = 4, t.height = 2;
    t.line_integral = {1, 2, 3, 4, 5, 6, 7, 8};
    t.valid = {1, 1, 1, 0, 1, 1, 1, 1};
    t.valid_count = 7;
    const Target b = binned_target(t, 2);
    ASSERT_EQ(b.width, 2);
    ASSERT_EQ(b.height, 1);
    EXPECT_FLOAT_EQ(b.line_integral[0], (1 + 2 + 5 + 6) / 4.0f);
    EXPECT_EQ(b.valid[0], 1);
    EXPECT_EQ(b.valid[1], 0);
    EXPECT_EQ(b.valid_count, 1u);
}

// INIT.json: the matrix, or an object with "transform" (a RESULT.json); anything else one line.
TEST(RegistrationGeometry, InitFiles) {
    const std::filesystem::path dir = std::filesystem::temp_directory_path() / "slicecast_init_test";
    std::filesystem::create_directories(dir);
    auto write = [&](const std::string& name, const std::string& text) {
        std::ofstream((dir / name).string()) << text;
        return (dir / name).string();
    };
    const std::string rows = "[[0,-1,0,5],[1,0,0,6],[0,0,1,7],[0,0,0,1]]";
    for (const std::string& path : {write("bare.json", rows), write("result.json", "{\"transform\": " + rows + ", \"drrs\": 3}")}) {
        const glm::dmat4 m = read_rigid_transform(path);
        EXPECT_EQ(m[0][1], 1.0);   // row 1, column 0
        EXPECT_EQ(m[1][0], -1.0);  // row 0, column 1
        EXPECT_EQ(m[3][2], 7.0);
    }
    auto refused = [&](const std::string& path, const std::string& words) {
        try {
            read_rigid_transform(path);
            ADD_FAILURE() << "not refused: " << path;
        } catch (const UserError& e) {
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
            EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
        }
    };
    refused(write("scaled.json", "[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), "transform: must be rigid");
    refused(write("mirror.json", "[[-1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"), "must be rigid");
    refused(write("short.json", "[1,0,0,0,0,1,0,0,0,0,1,0]"), "a 4 x 4 rigid transform");
    refused(write("none.json", "{\"pose\": 1}"), "transform: missing");
    refused(write("text.json", "not json"), "text.json");
    refused((dir / "absent.json").string(), "absent.json");
    std::filesystem::remove_all(dir);
}
