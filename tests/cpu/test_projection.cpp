// camera.projection "detector" and "matrix" (docs/CONVENTIONS.md, "Projection geometry"): the
// descriptions of one geometry cast the same rays and give the same image, a point projects to
// the pixel P says, and bad geometry is refused with one line.
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/poses.h"
#include "cpu/reference/raycast.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <cmath>
#include <fstream>

using namespace sc;
using nlohmann::json;

namespace {

json phantom_xray(int w, int h) {
    return {{"volume", {{"phantom", "shepp-logan"}, {"size", {33, 33, 33}}, {"extent_mm", 256}}},
            {"render", {{"method", "raycast-cpu"}, {"mode", "xray"}, {"step", 0.5}}},
            {"output", {{"width", w}, {"height", h}}}};
}

// The C-arm's basis written out here, apart from cpu/camera.cpp: primary a about z from the
// posterior source, then secondary b toward the head.
struct Basis {
    glm::dvec3 f, u, v;
};
Basis carm_basis(double a_deg, double b_deg) {
    const double a = a_deg * M_PI / 180, b = b_deg * M_PI / 180;
    glm::dvec3 f(std::sin(a) * std::cos(b), -std::cos(a) * std::cos(b), std::sin(b));
    glm::dvec3 u(-std::cos(a), -std::sin(a), 0);
    return {f, u, glm::cross(f, u)};  // v = f x u: down the image when u is right and f into it
}

// P = K [R | -R S] (Hartley & Zisserman, eq. 6.11): R's rows u, v, f; focal lengths in pixels
// SID / spacing; principal point the image centre less offset / spacing.
std::vector<double> projection_matrix(const Basis& c, glm::dvec3 source, double sid, glm::ivec2 px, glm::dvec2 sp, glm::dvec2 off) {
    const double fu = sid / sp.x, fv = sid / sp.y, cu = px.x / 2.0 - off.x / sp.x, cv = px.y / 2.0 - off.y / sp.y;
    const glm::dvec3 rows[3] = {fu * c.u + cu * c.f, fv * c.v + cv * c.f, c.f};
    std::vector<double> P;
    for (const glm::dvec3& r : rows) P.insert(P.end(), {r.x, r.y, r.z, -glm::dot(r, source)});
    return P;
}

glm::dvec2 project(const std::vector<double>& P, glm::dvec3 x) {
    double q[3];
    for (int r = 0; r < 3; ++r) q[r] = P[size_t(4 * r)] * x.x + P[size_t(4 * r + 1)] * x.y + P[size_t(4 * r + 2)] * x.z + P[size_t(4 * r + 3)];
    return {q[0] / q[2], q[1] / q[2]};
}

std::string refusal(const json& j, const std::vector<std::string>& sets = {}) {
    try {
        parse_scene(j, "s.json", sets);
    } catch (const UserError& e) {
        return e.what();
    }
    return "(accepted)";
}

// Largest angle (radians) between the two frames' rays and largest distance between their origins.
std::pair<double, double> ray_difference(const CameraFrame& a, const CameraFrame& b) {
    double angle = 0, origin = 0;
    for (int v = 0; v < a.height; ++v)
        for (int u = 0; u < a.width; ++u) {
            Ray ra = pixel_ray(a, u, v), rb = pixel_ray(b, u, v);
            angle = std::max(angle, glm::length(ra.dir - rb.dir));
            origin = std::max(origin, glm::length(ra.origin - rb.origin));
        }
    return {angle, origin};
}

}  // namespace

// One C-arm view given four ways: orbit (azimuth = primary + 180, elevation = -secondary, the
// vertical field of view the detector's height subtends), detector with angles, detector with the
// same pose as a 4 x 4 transform, and the matrix P = K [R | t] built here. Rays agree to double
// rounding; the images then differ by at most what moving each sample by that much can change.
TEST(Projection, EveryDescriptionOfOneViewIsTheSame) {
    const int W = 40, H = 30;
    const double sid = 750, sad = 500, a = 30, b = 10, pixel = 9;
    const Basis c = carm_basis(a, b);
    const glm::dvec3 source = -sad * c.f;

    json orbit = phantom_xray(W, H);
    orbit["camera"] = {{"projection", "perspective"}, {"azimuth_deg", a + 180}, {"elevation_deg", -b}, {"distance_mm", sad},
                       {"fov_deg", 2 * std::atan(0.5 * H * pixel / sid) * 180 / M_PI}};
    json detector = phantom_xray(W, H);
    detector["camera"] = {{"projection", "detector"}, {"source_to_detector_mm", sid}, {"source_to_isocenter_mm", sad},
                          {"detector", {{"pixels", {W, H}}, {"spacing_mm", {pixel, pixel}}}}, {"primary_deg", a}, {"secondary_deg", b}};
    json posed = detector;
    posed["camera"].erase("primary_deg");
    posed["camera"].erase("secondary_deg");
    // Columns u, v, f (the C-arm frame's x, y, z), translation the isocentre (the world origin).
    posed["camera"]["pose"] = {{c.u.x, c.v.x, c.f.x, 0}, {c.u.y, c.v.y, c.f.y, 0}, {c.u.z, c.v.z, c.f.z, 0}, {0, 0, 0, 1}};
    json matrix = phantom_xray(W, H);
    matrix["camera"] = {{"projection", "matrix"}, {"matrix", projection_matrix(c, source, sid, {W, H}, {pixel, pixel}, {0, 0})}};

    const Scene reference = parse_scene(orbit, "orbit");
    const Volume vol = load_scene_volume(reference.volume);
    const CameraFrame want = make_frame(reference.camera, vol, W, H);
    const Image want_image = raycast_cpu(reference, vol);
    for (const auto& [name, j] : {std::pair<const char*, json>{"detector", detector}, {"pose", posed}, {"matrix", matrix}}) {
        const Scene s = parse_scene(j, name);
        ASSERT_EQ(s.output.width, W);
        ASSERT_EQ(s.output.height, H);
        const CameraFrame got = make_frame(s.camera, vol, W, H);
        const auto [angle, origin] = ray_difference(want, got);
        EXPECT_LT(angle, 1e-13) << name;
        EXPECT_LT(origin, 1e-10) << name;
        // Each sample moves by at most T angle + origin (T: the farthest sample, under sad plus the
        // box's half diagonal); the trilinear field of mu changes by at most G per mm (G: the
        // largest difference of neighbouring voxels times mu_scale over the spacing, times sqrt 3
        // for a diagonal move); N samples of weight delta. A sample entering or leaving at a face
        // adds delta mu there, and the phantom vanishes on its faces. 1e-12 for the sums' rounding.
        const double T = sad + 0.5 * std::sqrt(3.0) * 256, spacing = 256.0 / 32, delta = 0.5 * spacing;
        const double G = std::sqrt(3.0) * s.xray.mu_scale * 2.0 / spacing;  // densities in [0, 2]: neighbours differ by at most 2
        const double N = std::ceil(std::sqrt(3.0) * 256 / delta) + 1;
        const double bound = N * delta * G * (T * angle + origin) + 1e-12;
        const Image img = raycast_cpu(s, vol);
        double worst = 0;
        for (size_t p = 0; p < img.pixels.size(); p += 2) worst = std::max(worst, double(std::abs(img.pixels[p] - want_image.pixels[p])));
        EXPECT_LE(worst, bound) << name;
    }
}

// The renderer's ray through pixel (i, j) is the ray that P, built here, maps to (i + 1/2, j + 1/2),
// with the principal point moved off the centre and an isocentre off the origin; and a one-voxel
// marker at the isocentre, moved half a pixel by offset_mm onto a pixel centre, is brightest
// there, in both the detector and the matrix description.
TEST(Projection, APointProjectsToThePixelPSays) {
    const int W = 48, H = 36;
    const double sid = 450, sad = 300, su = 1.5, sv = 2.0;
    const glm::dvec2 off(-0.5 * su, -0.5 * sv);  // principal point (W/2 + 1/2, H/2 + 1/2): the centre of pixel (24, 18)
    const Basis c = carm_basis(20, 15);
    // A 33^3 volume of 2 mm, zero but for voxel (20, 9, 14), at (20 - 16, 9 - 16, 14 - 16) * 2 mm.
    Volume vol = float_volume({33, 33, 33}, glm::dvec3(2.0));
    float_voxels(vol)[voxel_index(vol, 20, 9, 14)] = 1.0f;
    const glm::dvec3 marker(8, -14, -4);
    const std::vector<double> P = projection_matrix(c, marker - sad * c.f, sid, {W, H}, {su, sv}, off);
    ASSERT_LT(glm::length(project(P, marker) - glm::dvec2(24.5, 18.5)), 1e-9);  // the set-up itself

    json detector = {{"volume", {{"phantom", "shepp-logan"}}},
                     {"render", {{"method", "raycast-cpu"}, {"mode", "xray"}, {"step", 0.1}}},
                     {"camera", {{"projection", "detector"}, {"source_to_detector_mm", sid}, {"source_to_isocenter_mm", sad},
                                 {"detector", {{"pixels", {W, H}}, {"spacing_mm", {su, sv}}, {"offset_mm", {off.x, off.y}}}},
                                 {"primary_deg", 20}, {"secondary_deg", 15}, {"target_mm", {marker.x, marker.y, marker.z}}}}};
    json matrix = detector;
    matrix["camera"] = {{"projection", "matrix"}, {"matrix", P}};
    matrix["output"] = {{"width", W}, {"height", H}};
    for (const auto& [name, j] : {std::pair<const char*, json>{"detector", detector}, {"matrix", matrix}}) {
        const Scene s = parse_scene(j, name);
        const CameraFrame f = make_frame(s.camera, vol, W, H);
        double worst = 0;
        for (int v = 0; v < H; ++v)
            for (int u = 0; u < W; ++u) {
                const Ray r = pixel_ray(f, u, v);
                for (double t : {150.0, 300.0, 420.0}) worst = std::max(worst, glm::length(project(P, r.origin + t * r.dir) - glm::dvec2(u + 0.5, v + 0.5)));
            }
        EXPECT_LT(worst, 1e-9) << name << ": pixels off by up to " << worst;
        const Image img = raycast_cpu(s, vol);
        int best = 0;
        for (int p = 0; p < W * H; ++p)
            if (img.pixels[size_t(2 * p)] > img.pixels[size_t(2 * best)]) best = p;
        EXPECT_EQ(best % W, 24) << name;
        EXPECT_EQ(best / W, 18) << name;
        EXPECT_GT(img.pixels[size_t(2 * best)], 0.0f) << name;
    }
}

// A source inside the volume is allowed: rays start at the source, as the orbit camera's do when
// it is inside; the detector then sees the same image as that orbit camera.
// The slicing paths project with lens_coords (cpu/camera.h): a point on a pixel's ray has that
// pixel centre's image coordinates, whatever the pinhole (orbit, C-arm with an offset principal
// point and non-square pixels, a skewed matrix), and its depth s grows along the ray.
TEST(Projection, LensCoordinatesInvertThePixelRays) {
    json carm = phantom_xray(24, 16);
    carm["camera"] = {{"projection", "detector"}, {"source_to_detector_mm", 1200}, {"source_to_isocenter_mm", 1000},
                      {"detector", {{"pixels", {24, 16}}, {"spacing_mm", {2, 3}}, {"offset_mm", {10, -7}}}},
                      {"primary_deg", 30}, {"secondary_deg", -15}};
    json skew = phantom_xray(24, 16);
    skew["camera"] = {{"projection", "matrix"}, {"matrix", {{900, 90, 12, 3000}, {5, -880, 8, 2500}, {0.01, 0.02, 1, 1000}}}};
    json orbit = phantom_xray(24, 16);
    orbit["camera"] = {{"projection", "perspective"}, {"fov_deg", 40}, {"distance_mm", 800}, {"azimuth_deg", 20}, {"elevation_deg", 10}};
    for (const json& j : {carm, skew, orbit}) {
        const Scene s = parse_scene(j, "s.json");
        const CameraFrame f = make_frame(s.camera, Volume{}, 24, 16);
        for (int v : {0, 7, 15})
            for (int u : {0, 11, 23}) {
                const Ray r = pixel_ray(f, u, v);
                const double x = (2.0 * (u + 0.5) / 24 - 1) * 1.5, y = 1 - 2.0 * (v + 0.5) / 16;
                const LensCoords a = lens_coords(f, r.origin + 300.0 * r.dir), b = lens_coords(f, r.origin + 900.0 * r.dir);
                // Double rounding through a 3 x 3 inverse of entries up to ~1e3: far below 1e-9.
                EXPECT_NEAR(a.x, x, 1e-9);
                EXPECT_NEAR(a.y, y, 1e-9);
                EXPECT_NEAR(b.x, x, 1e-9);
                EXPECT_GT(a.s, 0);
                EXPECT_NEAR(b.s / a.s, 3.0, 1e-9);
            }
    }
}

TEST(Projection, ASourceInsideTheVolumeRendersFromTheSource) {
    const int W = 24, H = 24;
    json orbit = phantom_xray(W, H);
    orbit["camera"] = {{"projection", "perspective"}, {"azimuth_deg", 180}, {"distance_mm", 60},
                       {"fov_deg", 2 * std::atan(0.5 * H * 10.0 / 200) * 180 / M_PI}};
    json detector = phantom_xray(W, H);
    detector["camera"] = {{"projection", "detector"}, {"source_to_detector_mm", 200}, {"source_to_isocenter_mm", 60},
                          {"detector", {{"pixels", {W, H}}, {"spacing_mm", {10, 10}}}}};
    const Scene so = parse_scene(orbit, "orbit"), sd = parse_scene(detector, "detector");
    const Volume vol = load_scene_volume(so.volume);
    const Image a = raycast_cpu(so, vol), b = raycast_cpu(sd, vol);
    const auto [angle, origin] = ray_difference(make_frame(so.camera, vol, W, H), make_frame(sd.camera, vol, W, H));
    EXPECT_LT(angle, 1e-13);
    EXPECT_LT(origin, 1e-10);
    double worst = 0, total = 0;
    for (size_t p = 0; p < a.pixels.size(); p += 2) worst = std::max(worst, double(std::abs(a.pixels[p] - b.pixels[p]))), total += a.pixels[p];
    EXPECT_GT(total, 0.0);
    // The first test's bound: N samples of weight delta, G per mm, each moved by T angle + origin
    // (T under 60 mm plus the box's half diagonal), 1e-12 for the sums' rounding.
    const double T = 60 + 0.5 * std::sqrt(3.0) * 256, spacing = 256.0 / 32, delta = 0.5 * spacing;
    const double G = std::sqrt(3.0) * so.xray.mu_scale * 2.0 / spacing, N = std::ceil(std::sqrt(3.0) * 256 / delta) + 1;
    EXPECT_LE(worst, N * delta * G * (T * angle + origin) + 1e-12);
}

TEST(Projection, BadGeometryIsRefusedWithOneLine) {
    json j = phantom_xray(8, 8);
    j["camera"] = {{"projection", "detector"}, {"source_to_detector_mm", 1200}, {"source_to_isocenter_mm", 1000},
                   {"detector", {{"pixels", {8, 8}}, {"spacing_mm", {2, 2}}}}};
    EXPECT_EQ(refusal(j), "(accepted)");
    auto starts = [](const std::string& s, const std::string& prefix) { return s.rfind(prefix, 0) == 0; };
    EXPECT_TRUE(starts(refusal(j, {"camera.detector.pixels=[0,8]"}), "s.json: camera.detector.pixels: each must be an integer")) << refusal(j, {"camera.detector.pixels=[0,8]"});
    EXPECT_TRUE(starts(refusal(j, {"camera.detector.spacing_mm=[2,0]"}), "s.json: camera.detector.spacing_mm: each must be greater than 0"));
    EXPECT_TRUE(starts(refusal(j, {"camera.source_to_detector_mm=0"}), "s.json: camera.source_to_detector_mm: must be greater than 0"));
    EXPECT_TRUE(starts(refusal(j, {"camera.fov_deg=30"}), "s.json: camera.fov_deg: unknown key"));
    EXPECT_TRUE(starts(refusal(j, {"camera.pose=[[1,0,0,0],[0,1,0,0],[0,0,1,0]]"}), "s.json: camera.pose: must be a 4 x 4"));
    EXPECT_TRUE(starts(refusal(j, {"camera.pose=[[2,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]]"}), "s.json: camera.pose: must be rigid"));
    EXPECT_TRUE(starts(refusal(j, {"output.width=16"}), "s.json: output.width: differs from camera.detector.pixels"));
    EXPECT_TRUE(starts(refusal(j, {"render.method=slices-va3d"}), "s.json: camera.projection: detector:"));
    EXPECT_EQ(refusal(j, {"render.method=shells"}), "(accepted)");  // spheres round the source
    json m = phantom_xray(8, 8);
    m["camera"] = {{"projection", "matrix"}, {"matrix", {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 100}}}};
    EXPECT_EQ(refusal(m), "(accepted)");
    EXPECT_TRUE(starts(refusal(m, {"camera.matrix=[[1,0,0,0],[2,0,0,0],[0,0,1,100]]"}), "s.json: camera.matrix: its left 3 x 3 block is singular"));
    EXPECT_TRUE(starts(refusal(m, {"camera.matrix=[1,0,0,0,0,1,0,0,0,0,1]"}), "s.json: camera.matrix: must be a 3 x 4 projection matrix (12 numbers or 3 rows of 4) (got 11)"));
    // A number beyond double range: the --set value is not JSON (cpu/scene.cpp, apply_override).
    EXPECT_TRUE(starts(refusal(m, {"camera.matrix=[1,0,0,0,0,1,0,0,0,0,1,1e999]"}), "--set camera.matrix: invalid JSON"));
    // Non-finite numbers reach the parser from Python (JSON text cannot hold them).
    json inf = m;
    inf["camera"]["matrix"] = {1, 0, 0, 0, 0, 1, 0, 0, 0, 0, 1, std::nan("")};
    EXPECT_EQ(refusal(inf), "s.json: camera.matrix: must be finite");

    // Finite numbers whose rays overflow are refused when the camera is set up, not rendered.
    const Scene huge = parse_scene(j, "s.json", {"camera.detector.spacing_mm=[1e300,1e300]", "camera.source_to_detector_mm=1e-300"});
    try {
        make_frame(huge.camera, load_scene_volume(huge.volume), 8, 8);
        ADD_FAILURE() << "an overflowing geometry made a frame";
    } catch (const UserError& e) {
        EXPECT_TRUE(starts(e.what(), "camera.projection: detector: the geometry overflows")) << e.what();
    }

    // A pose file row of the wrong length is named by its row and field.
    const std::string csv = testing::TempDir() + "projection_poses.csv";
    std::ofstream(csv) << "name,matrix\na,1 0 0 0 0 1 0 0 0 0 1 100\nb,1 0 0 0 0 1 0 0 0 0 1\n";
    try {
        read_poses(csv, m);
        ADD_FAILURE() << "row b accepted";
    } catch (const UserError& e) {
        EXPECT_TRUE(starts(e.what(), csv + ": row 3: camera.matrix: must be a 3 x 4 projection matrix")) << e.what();
    }
}
