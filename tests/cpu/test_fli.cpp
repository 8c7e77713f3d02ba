#include "tests/exact.h"
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/fli/build.h"
#include "cpu/fli/file.h"
#include "cpu/fli/render.h"
#include "cpu/geometry.h"
#include "cpu/phantom.h"
#include "cpu/reference/raycast.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <unistd.h>

using namespace sc;
namespace fs = std::filesystem;

static Volume constant_volume(glm::ivec3 n, glm::dvec3 spacing, float value) {
    Volume v = float_volume(n, spacing);
    std::ranges::fill(float_voxels(v), value);
    return v;
}

static Scene fli_scene(const std::string& db, bool perspective, const char* dir, const char* pos, int size = 24) {
    nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}}},
                        {"xray", {{"mu_scale", 0.01}}},
                        {"camera", {{"projection", perspective ? "perspective" : "orthographic"}, {"azimuth_deg", 37}, {"elevation_deg", 23}}},
                        {"render", {{"method", "fli"}, {"mode", "xray"}, {"step", 1.5},
                                    {"fli", {{"database", db}, {"direction_filter", dir}, {"position_filter", pos}}}}},
                        {"output", {{"width", size}, {"height", size}}}};
    return parse_scene(j, "test");
}

// Asserts every pixel of an fli image of a constant volume (mu per mm) equals mu times the
// pixel ray's path through the box (the cells' box with `cells`); returns how many rays hit it.
static int expect_density_times_path(const Image& img, const Scene& s, const Volume& vol, double mu, const std::string& what,
                                     bool cells = false) {
    CameraFrame f = make_frame(s.camera, vol, img.width, img.height);
    int hit = 0;
    for (int v = 0; v < img.height; ++v)
        for (int u = 0; u < img.width; ++u) {
            Ray r = pixel_ray(f, u, v);
            Interval iv = ray_box(r, half_extent(vol) + (cells ? 0.5 * vol.spacing : glm::dvec3(0)));
            if (s.camera.perspective) iv.t0 = std::max(iv.t0, 0.0);
            double expected = iv.empty() ? 0.0 : mu * (iv.t1 - iv.t0);
            hit += expected > 0;
            EXPECT_NEAR(img.at(u, v, 0), expected, 1e-6 * std::max(1.0, expected)) << what << " pixel " << u << "," << v;
            if (std::abs(img.at(u, v, 0) - expected) > 1e-6 * std::max(1.0, expected)) return hit;  // one report is enough
        }
    return hit;
}

// On a constant volume every block's mean mu is the density in every direction, so every ray's
// value is the density times its path through the box: the normalisation counts each stretch of
// ray once, whatever the overlap. Float storage of entries and the float image: 1e-6 relative.
TEST(Fli, ConstantVolumeGivesDensityTimesPathLength) {
    Volume vol = constant_volume({20, 16, 12}, {1.0, 1.5, 2.0}, 50.0f);
    XrayMapping xray{0.01, 0.0};
    for (FliLayout layout : {FliLayout::DirectionFirst, FliLayout::PositionFirst})
        for (double threshold : {0.0, 1e-9}) {
            FliParams p;
            p.block = 4, p.overlap = 2, p.res_theta = 7, p.res_phi = 6, p.layout = layout, p.threshold = threshold;
            FliDatabase db = build_fli(vol, xray, p, nullptr, nullptr);
            if (threshold > 0) {
                EXPECT_EQ(db.stored_blocks, 0u) << "a constant volume compresses to means";
            }
            for (bool persp : {false, true})
                for (const char* dir : {"nearest", "bilinear"})
                    for (const char* pos : {"nearest", "trilinear", "bilinear-major-axis"}) {
                        Scene s = fli_scene("unused", persp, dir, pos);
                        std::string what = std::string(layout_name(layout)) + " " + dir + " " + pos + (persp ? " perspective" : "");
                        int hit = expect_density_times_path(render_fli(s, db), s, vol, 0.5, what);
                        EXPECT_GT(hit, 100);
                    }
        }
}

// volume.domain voxel-cells: the chords and the rays run through the box of whole cells, so a
// constant volume gives the density times the path through that box (half a voxel larger on
// each side); the same rays through the centres' database give the shorter path. A scene asking
// for the other domain than its database's is refused.
TEST(Fli, VoxelCellsCoverTheCellsBox) {
    Volume vol = constant_volume({20, 16, 12}, {1.0, 1.5, 2.0}, 50.0f);
    XrayMapping xray{0.01, 0.0};
    FliParams p;
    p.block = 4, p.overlap = 2, p.res_theta = 7, p.res_phi = 6, p.cells_domain = true;
    FliDatabase db = build_fli(vol, xray, p, nullptr, nullptr);
    for (bool persp : {false, true})
        for (const char* pos : {"nearest", "trilinear", "bilinear-major-axis"}) {
            Scene s = fli_scene("unused", persp, "bilinear", pos);
            s.volume.cells_domain = true;
            int cells = expect_density_times_path(render_fli(s, db), s, vol, 0.5, std::string("cells ") + pos, true);
            EXPECT_GT(cells, 100);
        }
    fs::path path = fs::temp_directory_path() / ("slicecast-fli-cells-" + std::to_string(getpid()) + ".fli");
    write_fli(db, path.string());
    FliDatabase back = read_fli(path.string());
    EXPECT_TRUE(back.params.cells_domain);
    EXPECT_NO_THROW(check_fli_matches(back, vol, xray, true, "db"));
    EXPECT_THROW(check_fli_matches(back, vol, xray, false, "db"), UserError);
    fs::remove(path);
}

static fs::path temp_file(const std::string& name) {
    return fs::temp_directory_path() / ("slicecast-fli-" + std::to_string(getpid()) + "-" + name);
}

TEST(Fli, FileRoundTripAndBothLayoutsRenderAlike) {
    Volume vol = make_phantom("shepp-logan", {24, 24, 24}, 256);
    XrayMapping xray{0.01, 0.0};
    FliParams p;
    p.res_theta = 9, p.res_phi = 8;
    FliDatabase df = build_fli(vol, xray, p, nullptr, nullptr);
    p.layout = FliLayout::PositionFirst;
    FliDatabase pf = build_fli(vol, xray, p, nullptr, nullptr);
    fs::path path = temp_file("rt.fli");
    write_fli(pf, path.string());
    FliDatabase back = read_fli(path.string());
    EXPECT_EQ(back.values, pf.values);
    EXPECT_EQ(back.means, pf.means);
    EXPECT_EQ(back.slot, pf.slot);
    EXPECT_NO_THROW(check_fli_matches(back, vol, xray, false, "db"));
    // A mapping with a knee (xray.model water-bone) is stored with the database and checked.
    XrayMapping bent = xray;
    bent.knee = 0.5, bent.mu_scale_above = 0.03;
    FliDatabase kneed = build_fli(vol, bent, p, nullptr, nullptr);
    write_fli(kneed, path.string());
    FliDatabase kneed_back = read_fli(path.string());
    EXPECT_EQ(kneed_back.xray, bent);
    EXPECT_NE(kneed.values, pf.values);
    EXPECT_NO_THROW(check_fli_matches(kneed_back, vol, bent, false, "db"));
    EXPECT_THROW(check_fli_matches(kneed_back, vol, xray, false, "db"), UserError);
    EXPECT_THROW(check_fli_matches(back, vol, bent, false, "db"), UserError);
    write_fli(pf, path.string());
    Scene s = fli_scene(path.string(), true, "bilinear", "trilinear");
    Image a = render_fli(s, df), b = render_fli(s, back);
    EXPECT_EQ(diff_images(a, b).max_abs, 0.0) << "the layout changes where entries sit, not their values";
    fs::remove(path);
}

// Bad databases: not one, another version, truncated, corrupt, another volume or mapping.
TEST(Fli, BadDatabasesAreRefused) {
    Volume vol = make_phantom("shepp-logan", {16, 16, 16}, 256);
    XrayMapping xray{0.01, 0.0};
    FliParams p;
    p.res_theta = 4, p.res_phi = 4;
    fs::path path = temp_file("bad.fli");
    write_fli(build_fli(vol, xray, p, nullptr, nullptr), path.string());
    std::string good;
    {
        std::ifstream f(path, std::ios::binary);
        good.assign(std::istreambuf_iterator<char>(f), {});
    }
    auto expect_refused = [&](const std::string& bytes, const std::string& what) {
        {
            std::ofstream(path, std::ios::binary) << bytes;
        }
        try {
            read_fli(path.string());
            ADD_FAILURE() << what << ": accepted";
        } catch (const UserError& e) {
            EXPECT_NE(std::string(e.what()).find(path.string()), std::string::npos) << e.what();
        }
    };
    expect_refused("not a database at all", "garbage");
    expect_refused(good.substr(0, good.size() / 2), "truncated");
    std::string v2 = good;
    v2[8] = 2;
    expect_refused(v2, "version 2");
    std::string flipped = good;
    flipped[flipped.size() - 100] ^= 0x40;
    expect_refused(flipped, "corrupt");
    {
        std::ofstream(path, std::ios::binary) << good;
    }
    FliDatabase db = read_fli(path.string());
    Volume other = vol;
    float_voxels(other)[100] += 1;
    EXPECT_THROW(check_fli_matches(db, other, xray, false, "db"), UserError);
    EXPECT_THROW(check_fli_matches(db, vol, {0.02, 0.0}, false, "db"), UserError);
    EXPECT_THROW(check_fli_matches(db, vol, xray, true, "db"), UserError);  // built for the centres, asked for the cells
    fs::remove(path);
}

TEST(Fli, ParametersThatMakeNoSenseAreRefused) {
    glm::ivec3 dims(16);
    auto refused = [&](FliParams p) {
        try {
            check_fli_params(p, dims);
        } catch (const UserError&) {
            return true;
        }
        return false;
    };
    FliParams p;
    EXPECT_FALSE(refused(p));
    p.overlap = 4;  // o >= c
    EXPECT_TRUE(refused(p));
    p = {}, p.res_theta = 0;
    EXPECT_TRUE(refused(p));
    p = {}, p.res_phi = 0;
    EXPECT_TRUE(refused(p));
    p = {}, p.block = 17;  // larger than the volume
    EXPECT_TRUE(refused(p));
    p = {}, p.threshold = -1;
    EXPECT_TRUE(refused(p));
}

// The thesis's size formulas (sections 4.2.1, 4.2.2): 512 x 512 x 209, c = 4, o = 2, 90 x 90
// directions: 257 x 257 x 105 blocks, 56,174,674,500 chords, 214,289 MB of floats.
TEST(Fli, EstimatesMatchTheThesis) {
    FliParams p;
    p.res_theta = 90, p.res_phi = 90;
    FliGrid g = fli_grid(p, {512, 512, 209});
    EXPECT_EQ(g.blocks, glm::ivec3(257, 257, 105));
    FliEstimate e = fli_estimate(p, {512, 512, 209}, 0.25);
    EXPECT_EQ(e.chords, 56174674500ull);
    EXPECT_EQ(e.bytes / 1000000, 224698ull);  // 224,698 MB = 214,289 MiB, the thesis's "MB"
    EXPECT_EQ(e.bytes >> 20, 214289ull);
}

// X-ray images of the Shepp-Logan phantom from the database against the exact line integrals,
// orthographic, bilinear in direction and trilinear in position. Measured (32^3 phantom, c = 4,
// o = 2, step 1.5 voxels): relative L1 error 7.53% with 5 x 4 directions, 7.00% with 9 x 8,
// 6.97% with 17 x 16; the direct ray caster at step 0.5 has 5.07% on the same image. The floor is
// the blocks' averaging across c voxels, not the directions. Asserted: each resolution beats the
// one before, and 17 x 16 stays under 1.25 x its measurement.
TEST(Fli, SheppLoganErrorFallsWithAngularResolution) {
    Volume vol = make_phantom("shepp-logan", {32, 32, 32}, 256);
    XrayMapping xray{0.01, 0.0};
    std::vector<double> errors;
    for (int res : {4, 8, 16}) {
        FliParams p;
        p.res_theta = res + 1, p.res_phi = res;
        FliDatabase db = build_fli(vol, xray, p, nullptr, nullptr);
        Scene s = fli_scene("unused", false, "bilinear", "trilinear", 32);
        errors.push_back(xray_relative_l1(render_fli(s, db), s, vol, 0.01));
        std::printf("fli %d x %d directions: relative L1 error %.4g\n", res + 1, res, errors.back());
    }
    EXPECT_LT(errors[1], errors[0]);
    EXPECT_LT(errors[2], errors[1]);
    EXPECT_LT(errors[2], 1.25 * 0.0697);
    Scene direct = fli_scene("unused", false, "bilinear", "trilinear", 32);
    direct.render.method = "raycast-cpu";
    direct.render.step = 0.5;
    std::printf("direct ray caster: relative L1 error %.4g\n", xray_relative_l1(raycast_cpu(direct, vol), direct, vol, 0.01));
}

// Failure signatures of section 5.2.2. Error image: the database's X-ray image minus the direct
// ray caster's (same camera, step 0.5).
static Image fli_error(const Volume& vol, const FliDatabase& db, const Scene& s) {
    Image img = render_fli(s, db);
    Scene direct = s;
    direct.render.method = "raycast-cpu";
    direct.render.step = 0.5;
    Image ref = raycast_cpu(direct, vol);
    for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] -= ref.pixels[i];
    return img;
}

// Blockiness: with nearest-direction lookup, neighbouring pixels whose rays fall into the same
// direction bin read the same chords, and the error jumps where the bin changes. Measure: the
// mean jump of the error image between horizontal neighbours across a bin boundary, over the
// mean jump within a bin (32^3 phantom, blocks of 16 overlapping by 8, whose long chords make
// their direction matter; 9 x 8 directions; 96 x 96, 60 degree field of view). Measured: 1.87
// with nearest directions, 1.31 with bilinear. Asserted: nearest over 1.5, bilinear below it.
TEST(Fli, NearestDirectionsShowAsBlocks) {
    Volume vol = make_phantom("shepp-logan", {32, 32, 32}, 256);
    XrayMapping xray{0.01, 0.0};
    FliParams p;
    p.block = 16, p.overlap = 8, p.res_theta = 9, p.res_phi = 8;  // long chords: their direction matters
    FliDatabase db = build_fli(vol, xray, p, nullptr, nullptr);
    double ratio[2];
    for (int k = 0; k < 2; ++k) {
        Scene s = fli_scene("unused", true, k == 0 ? "nearest" : "bilinear", "trilinear", 96);
        s.camera.fov_deg = 60;
        s.camera.distance_mm = 350;
        Image e = fli_error(vol, db, s);
        CameraFrame f = make_frame(s.camera, vol, 96, 96);
        auto bin = [&](int u, int v) {
            glm::dvec3 d = pixel_ray(f, u, v).dir;
            double theta = std::acos(d.z), phi = std::atan2(d.y, d.x);
            if (phi < 0) phi += M_PI, theta = M_PI - theta;
            return std::make_pair(int(std::floor(theta / M_PI * (p.res_theta - 1) + 0.5)), int(std::floor(phi / M_PI * p.res_phi + 0.5)) % p.res_phi);
        };
        double across = 0, within = 0;
        int n_across = 0, n_within = 0;
        for (int v = 0; v < 96; ++v)
            for (int u = 0; u + 1 < 96; ++u) {
                if (e.at(u, v, 0) == 0 && e.at(u + 1, v, 0) == 0) continue;  // outside the volume
                double jump = std::abs(e.at(u + 1, v, 0) - e.at(u, v, 0));
                if (bin(u, v) != bin(u + 1, v)) across += jump, ++n_across;
                else within += jump, ++n_within;
            }
        ratio[k] = (across / n_across) / (within / n_within);
        std::printf("%s directions: error jump across bins / within bins = %.2f (%d, %d pairs)\n", k == 0 ? "nearest" : "bilinear",
                    ratio[k], n_across, n_within);
    }
    EXPECT_GT(ratio[0], 1.5);
    EXPECT_LT(ratio[1], ratio[0]);
}

// Seams: without overlap a ray along the border between two blocks is read from chords half a
// block away, so the error concentrates on block borders; overlapping blocks by c/2 puts a chord
// there. View along the y axis, nearest position: the mean |error| of the pixel columns that lie
// between block centres of the overlap-free grid, against its columns on block centres, and
// against the same columns with overlap 2 (48^3 phantom, c = 4, 5 x 4 directions). Measured:
// without overlap 0.184 on the seam columns against 0.091 on the centre columns; with overlap 2
// the seam columns err 0.060. Asserted: seams over 1.5 x centres without overlap, and over 1.5 x
// the same columns with overlap.
TEST(Fli, NoOverlapShowsSeamsAtBlockBorders) {
    Volume vol = make_phantom("shepp-logan", {48, 48, 48}, 256);
    XrayMapping xray{0.01, 0.0};
    double border[2] = {0, 0}, centre[2] = {0, 0};
    for (int k = 0; k < 2; ++k) {
        FliParams p;
        p.block = 4, p.overlap = k == 0 ? 0 : 2, p.res_theta = 5, p.res_phi = 4;
        FliDatabase db = build_fli(vol, xray, p, nullptr, nullptr);
        Scene s = fli_scene("unused", false, "nearest", "nearest", 94);
        s.camera.azimuth_deg = 0, s.camera.elevation_deg = 0, s.camera.height_mm = 256 * 94.0 / 92.0;
        Image e = fli_error(vol, db, s);
        CameraFrame f = make_frame(s.camera, vol, 94, 94);
        int nb = 0, nc = 0;
        for (int v = 0; v < 94; ++v)
            for (int u = 0; u < 94; ++u) {
                double x = world_to_index(vol, pixel_ray(f, u, v).origin).x;  // voxel coordinate across the view
                if (x < 2 || x > 45) continue;
                double frac = x / 4 - std::floor(x / 4);  // on the overlap-free grid: 0 centre, 0.5 border
                if (std::abs(frac - 0.5) < 0.15) border[k] += std::abs(e.at(u, v, 0)), ++nb;
                if (frac < 0.15 || frac > 0.85) centre[k] += std::abs(e.at(u, v, 0)), ++nc;
            }
        border[k] /= nb, centre[k] /= nc;
        std::printf("overlap %d: mean |error| on the seam columns %.4g, on the centre columns %.4g\n", p.overlap, border[k], centre[k]);
    }
    EXPECT_GT(border[0], 1.5 * centre[0]) << "the seams must show without overlap";
    EXPECT_GT(border[0], 1.5 * border[1]) << "overlap must remove them";
}

// Both direction grids: grid coordinates invert the grid directions; a direction and its
// opposite land on the same coordinates; the octahedral grid's cells vary far less in size than
// theta-phi's, which crowd the poles (measured at 33 x 33 and 33 x 32: largest over smallest 4.7
// octahedral, 20.4 theta-phi; asserted under 6 and over 10).
TEST(Fli, DirectionGridsRoundTrip) {
    for (FliDirections kind : {FliDirections::ThetaPhi, FliDirections::Octahedral}) {
        FliParams p;
        p.directions = kind, p.res_theta = 17, p.res_phi = kind == FliDirections::Octahedral ? 17 : 16;
        for (int i = 0; i < p.res_theta; ++i)
            for (int j = 0; j < p.res_phi; ++j) {
                glm::dvec3 d = fli_direction(p, i, j);
                EXPECT_NEAR(glm::length(d), 1.0, 1e-12);
                glm::dvec2 g = fli_grid_coordinates(p, d);
                bool pole = kind == FliDirections::ThetaPhi && (i == 0 || i == p.res_theta - 1);  // every phi is the pole
                bool equator_twin = kind == FliDirections::Octahedral && std::abs(d.z) < 1e-12;  // d and -d both stored
                if (!pole && !equator_twin) {
                    EXPECT_NEAR(g.x, i, 1e-9) << i << "," << j;
                    EXPECT_NEAR(g.y, j, 1e-9) << i << "," << j;
                }
                glm::dvec2 o = fli_grid_coordinates(p, -d);
                if (!pole && !equator_twin) {
                    EXPECT_NEAR(glm::length(o - g), 0.0, 1e-9);
                }
            }
    }
    // Area of a cell: its two flat triangles between the four corner directions; ratio of the
    // largest to the smallest cell.
    for (FliDirections kind : {FliDirections::ThetaPhi, FliDirections::Octahedral}) {
        FliParams p;
        p.directions = kind, p.res_theta = 33, p.res_phi = kind == FliDirections::Octahedral ? 33 : 32;
        double lo = 1e9, hi = 0;
        for (int i = 0; i + 1 < p.res_theta; ++i)
            for (int j = 0; j + 1 < p.res_phi; ++j) {
                glm::dvec3 d00 = fli_direction(p, i, j), d10 = fli_direction(p, i + 1, j), d01 = fli_direction(p, i, j + 1),
                           d11 = fli_direction(p, i + 1, j + 1);
                double a = 0.5 * (glm::length(glm::cross(d10 - d00, d11 - d00)) + glm::length(glm::cross(d11 - d00, d01 - d00)));
                lo = std::min(lo, a), hi = std::max(hi, a);
            }
        std::printf("%s: cell area ratio largest/smallest %.1f\n", kind == FliDirections::Octahedral ? "octahedral" : "theta-phi", hi / lo);
        if (kind == FliDirections::Octahedral) EXPECT_LT(hi / lo, 6.0);
        else EXPECT_GT(hi / lo, 10.0);
    }
}

TEST(Fli, OctahedralConstantVolume) {
    Volume c = constant_volume({16, 16, 16}, glm::dvec3(2.0), 30.0f);
    FliParams p;
    p.directions = FliDirections::Octahedral, p.res_theta = 6, p.res_phi = 6;
    FliDatabase db = build_fli(c, {0.01, 0.0}, p, nullptr, nullptr);
    Scene s = fli_scene("unused", true, "bilinear", "trilinear");
    EXPECT_GT(expect_density_times_path(render_fli(s, db), s, c, 0.3, "octahedral"), 100);
}

// Quantised entries: each within half a code step of the float entry (step = block range over
// 2^bits - 1, plus float rounding of lo + code * step); the file keeps them exactly.
TEST(Fli, QuantisedEntriesStayWithinHalfAStep) {
    Volume vol = make_phantom("shepp-logan", {24, 24, 24}, 256);
    XrayMapping xray{0.01, 0.0};
    FliParams p;
    p.res_theta = 7, p.res_phi = 6;
    FliDatabase full = build_fli(vol, xray, p, nullptr, nullptr);
    for (int bits : {8, 16}) {
        p.quantize = bits;
        FliDatabase q = build_fli(vol, xray, p, nullptr, nullptr);
        size_t nd = fli_direction_count(p);
        double worst_ratio = 0;
        for (size_t b = 0; b < full.grid.block_count(); ++b) {
            float lo = 1e30f, hi = -1e30f;
            for (size_t d = 0; d < nd; ++d) lo = std::min(lo, fli_value(full, b, d)), hi = std::max(hi, fli_value(full, b, d));
            double half_step = (double(hi) - lo) / (2 * (std::ldexp(1.0, bits) - 1)) + 4e-7 * std::abs(hi);
            for (size_t d = 0; d < nd; ++d) {
                double err = std::abs(double(fli_value(q, b, d)) - fli_value(full, b, d));
                ASSERT_LE(err, half_step) << bits << " bits, block " << b;
                if (half_step > 0) worst_ratio = std::max(worst_ratio, err / half_step);
            }
        }
        EXPECT_GT(worst_ratio, 0.5) << "the codes must use their step, not be exact by accident";
        // Per block a mean and a slot; per stored block lo, step and one code per direction.
        EXPECT_EQ(fli_bytes(q), q.grid.block_count() * 8 + q.stored_blocks * (8 + nd * size_t(bits / 8)));
        fs::path path = temp_file("q.fli");
        write_fli(q, path.string());
        FliDatabase back = read_fli(path.string());
        EXPECT_EQ(back.codes, q.codes);
        EXPECT_EQ(back.code_lo, q.code_lo);
        EXPECT_EQ(back.code_step, q.code_step);
        fs::remove(path);
    }
}
