// Convergence: refining the step (or, for the two-layer object-aligned stack, the slice count)
// must not make a method's image worse against a converged reference. On a phantom, which is
// empty at the box faces, and on a CT cut by the box (lidc2). Validation layers on.
//
// The reference is raycast-cpu at one eighth of the finest step (docs/BENCHMARKS.md). Each method
// is rendered at steps 2, 1, 0.5, 0.25 and its RMSE e_i against the reference must satisfy
//     e_{i+1} <= 1.1 e_i + floor,
// a 10% noise margin (the discretisation error of a Riemann sum need not fall monotonically at
// every halving, but it does not grow by more than that in any case measured here) plus the
// device's arithmetic floor, which no step removes: twice the RMSE between raycast-gpu and
// raycast-cpu at the finest step (the transfer-function table and the sampler's weights, the same
// textures every GPU path reads; 0 for raycast-cpu itself).
// slices-oa2d-trilinear refines its slice count as halving a step does, so that each set of
// planes contains the last: m (L - 1) + 1 slices of an L-layer stack, m = 1, 2, 4, 8. Counts whose
// planes leave the layers (2L, 4L) are not refinements of L: see MipOnTheLayers below.
// Not here: slices-oa2d (one slice per voxel layer, nothing to refine), fli (its refinement is
// the database's, sweeps/fli-directions.json) and analytic (exact).
// The phantom's iso-surface is at 1.501, not 1.5: see IsoValueOnASample below.
#include "cpu/formats/loaders.h"
#include "cpu/reference/raycast.h"
#include "renderer/render.h"
#include <gtest/gtest.h>
#include <filesystem>

using namespace sc;
using nlohmann::json;

namespace {

struct Case {
    const char* volume;  // "shepp-logan" or a shared CT
    const char* mode;
};

void PrintTo(const Case& c, std::ostream* os) { *os << c.volume << " " << c.mode; }

const std::string kData = std::string(SLICECAST_SOURCE_DIR) + "/../shared/data";

json base_scene(const Case& c) {
    json j;
    if (std::string(c.volume) == "shepp-logan") {
        j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {64, 64, 64}}}}, {"render", {{"isovalue", 1.501}}}};
    } else {
        j = {{"volume", {{"file", kData + "/ct-chest-lidc2/lidc2.nhdr"}}},
             {"transfer_function",
              {{"points", {{0, 0, 0, 0, 0}, {60, 0, 0, 0, 0}, {95, 0.8, 0.5, 0.4, 0.05}, {150, 1, 0.95, 0.9, 0.6}, {255, 1, 1, 1, 0.9}}}}},
             {"xray", {{"mu_scale", 2e-4}, {"mu_offset", 0}}},
             {"render", {{"isovalue", 120}}}};
    }
    j["camera"] = {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"fov_deg", 30}};
    j["render"]["mode"] = c.mode;
    j["render"]["early_termination"] = false;
    j["output"] = {{"width", 48}, {"height", 48}};
    return j;
}

Scene with(json j, const std::string& method, double step, long long slices = 0) {
    j["render"]["method"] = method;
    j["render"]["step"] = step;
    if (slices) j["render"]["slices"] = slices;
    return parse_scene(j, "convergence");
}

class Convergence : public ::testing::TestWithParam<Case> {
  protected:
    static Context ctx;
    static void SetUpTestSuite() { create_context(ctx, -1, true); }
    static void TearDownTestSuite() { destroy_context(ctx); }
};
Context Convergence::ctx;

TEST_P(Convergence, ErrorDoesNotGrowAsTheStepShrinks) {
    const Case& c = GetParam();
    json j = base_scene(c);
    if (std::string(c.volume) != "shepp-logan" && !std::filesystem::exists(j["volume"]["file"].get<std::string>()))
        GTEST_SKIP() << j["volume"]["file"].get<std::string>() << " is absent (../shared/data): CT convergence not tested";
    const double steps[] = {2, 1, 0.5, 0.25};
    Scene ref_scene = with(j, "raycast-cpu", steps[3] / 8);
    Volume vol = load_scene_volume(ref_scene.volume);
    Image ref = raycast_cpu(ref_scene, vol);
    double floor = 2 * diff_images(render_on(ctx, with(j, "raycast-gpu", steps[3]), vol), raycast_cpu(with(j, "raycast-cpu", steps[3]), vol)).rmse;
    int layers = vol.dims[choose_stack(make_frame(ref_scene.camera, vol, 48, 48).forward).axis];
    for (const char* method : {"raycast-cpu", "raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells", "slices-oa2d-trilinear"}) {
        std::vector<double> errors;
        for (int i = 0; i < 4; ++i) {
            bool stack = std::string(method) == "slices-oa2d-trilinear";
            Scene s = with(j, method, steps[i], stack ? (long long)(layers - 1) * (1LL << i) + 1 : 0);
            Image img = std::string(method) == "raycast-cpu" ? raycast_cpu(s, vol) : render_on(ctx, s, vol);
            errors.push_back(diff_images(img, ref).rmse);
        }
        double f = std::string(method) == "raycast-cpu" ? 0.0 : floor;
        std::printf("%s %s %s: RMSE %.3g %.3g %.3g %.3g (floor %.3g)\n", c.volume, c.mode, method, errors[0], errors[1], errors[2],
                    errors[3], f);
        for (int i = 0; i + 1 < 4; ++i)
            EXPECT_LE(errors[i + 1], 1.1 * errors[i] + f)
                << c.volume << " " << c.mode << " " << method << ": error grows from step " << steps[i] << " to " << steps[i + 1];
    }
    EXPECT_EQ(ctx.validation_errors, 0);
}

// The signature of sampling maxima off the layers. Along a ray, the trilinear field's largest
// values lie mostly on cell faces (a multilinear interpolant takes its extremes within a cell on
// the cell's boundary), and the stack's layer planes are faces; the phantom preset's narrow peaks
// turn a slightly low maximum into a transparent colour. So 2L slices of an L-layer stack, most
// of them between layers, give a worse post-classified MIP than L slices on the layers, while
// 2L - 1 slices (the layers and the midpoints) give a better one. Measured (Shepp-Logan 64^3,
// 48 x 48, orthographic): RMSE 6.7e-3 at 64 slices, 1.15e-2 at 128, 5.5e-3 at 127. Asserted: 2L
// is worse than L by over 30%, 2L - 1 is not worse than L.
TEST_F(Convergence, MipOnTheLayers) {
    json j = base_scene({"shepp-logan", "mip"});
    j["camera"]["projection"] = "orthographic";
    Scene ref_scene = with(j, "raycast-cpu", 0.25 / 8);
    Volume vol = load_scene_volume(ref_scene.volume);
    Image ref = raycast_cpu(ref_scene, vol);
    auto error = [&](long long slices) { return diff_images(render_on(ctx, with(j, "slices-oa2d-trilinear", 0.5, slices), vol), ref).rmse; };
    double on = error(64), off = error(128), nested = error(127);
    std::printf("slices-oa2d-trilinear mip: RMSE %.3g at 64 slices, %.3g at 128, %.3g at 127\n", on, off, nested);
    EXPECT_GT(off, 1.3 * on);
    EXPECT_LE(nested, on);
    EXPECT_EQ(ctx.validation_errors, 0);
}

// The signature of a sample that equals the isovalue. A slicing fragment computes its own sample
// and, for the crossing test, its predecessor's, which the previous slice computed itself: the
// same value through different arithmetic (interpolated attributes against a position stepped
// back along the ray). Where a sample lies on the isovalue to within rounding, the two may fall
// on different sides of it, and the crossing is found by neither slice. Shepp-Logan's voxels (0
// and 2 at the skull) and slice positions at dyadic fractions of a layer (m (L - 1) + 1 slices)
// make trilinear samples of exactly 1.5, so at isovalue 1.5 pixels lose the skull at every slice
// count, and the error stops falling: RMSE 5.7e-2, 2.6e-2, 1.2e-2, 2.5e-2, 2.3e-2, 2.9e-2 at 1 to
// 32 slices per layer (perspective, 48 x 48), with 7, 1, 0, 2, 2, 3 pixels where raycast-cpu
// finds the surface and the slices do not. At 1.501 the same series falls to 6.1e-5 with none.
// (The ray caster computes each sample once, so its decisions are consistent.) Asserted: at 16
// slices per layer, isovalue 1.5 loses pixels and 1.501 loses none.
TEST_F(Convergence, IsoValueOnASample) {
    for (double iso : {1.5, 1.501}) {
        json j = base_scene({"shepp-logan", "iso"});
        j["render"]["isovalue"] = iso;
        Scene ref_scene = with(j, "raycast-cpu", 0.25 / 8);
        Volume vol = load_scene_volume(ref_scene.volume);
        Image ref = raycast_cpu(ref_scene, vol);
        Image img = render_on(ctx, with(j, "slices-oa2d-trilinear", 0.5, 16 * 63 + 1), vol);
        int lost = 0;
        for (int y = 0; y < ref.height; ++y)
            for (int x = 0; x < ref.width; ++x) lost += ref.at(x, y, 3) > 0 && img.at(x, y, 3) == 0;
        std::printf("isovalue %g: %d pixels lose the surface\n", iso, lost);
        if (iso == 1.5) EXPECT_GT(lost, 0);
        else EXPECT_EQ(lost, 0);
    }
    EXPECT_EQ(ctx.validation_errors, 0);
}

INSTANTIATE_TEST_SUITE_P(Modes, Convergence,
                         ::testing::Values(Case{"shepp-logan", "composite"}, Case{"shepp-logan", "xray"}, Case{"shepp-logan", "mip"},
                                           Case{"shepp-logan", "iso"}, Case{"lidc2", "composite"}, Case{"lidc2", "xray"},
                                           Case{"lidc2", "mip"}, Case{"lidc2", "iso"}),
                         [](const ::testing::TestParamInfo<Case>& i) {
                             std::string n = std::string(i.param.volume) + "_" + i.param.mode;
                             for (char& ch : n) if (ch == '-') ch = '_';
                             return n;
                         });

}  // namespace
