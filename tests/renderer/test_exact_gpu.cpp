// render.integration on raycast-gpu (glsl/exact.glsl) against the CPU reference's exact integrals
// (cpu/reference/exact.cpp): the same cells and formulas, float against double.
#include "cpu/camera.h"
#include "cpu/field.h"
#include "cpu/formats/loaders.h"
#include "cpu/reference/raycast.h"
#include "renderer/render.h"
#include "renderer/volume_textures.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <filesystem>

using namespace sc;

namespace {

class ExactGpu : public ::testing::Test {
  protected:
    static Context ctx;
    static void SetUpTestSuite() { create_context(ctx, -1, true); }
    static void TearDownTestSuite() { destroy_context(ctx); }
    void TearDown() override { EXPECT_EQ(ctx.validation_errors, 0); }
};
Context ExactGpu::ctx;

void expect_gpu_matches_cpu(Context& ctx, nlohmann::json j, const std::string& name) {
    for (const char* integration : {"siddon", "trilinear-exact"})
        for (const char* projection : {"orthographic", "perspective"})
            for (const char* classification : {"post", "pre"}) {
                nlohmann::json k = j;
                k["render"] = {{"method", "raycast-cpu"}, {"mode", "xray"}, {"integration", integration}, {"classification", classification}};
                k["camera"]["projection"] = projection;
                Scene cpu_scene = parse_scene(k, name);
                k["render"]["method"] = "raycast-gpu";
                Scene gpu_scene = parse_scene(k, name);
                Volume vol = load_scene_volume(cpu_scene.volume);
                Image want = raycast_cpu(cpu_scene, vol);
                Image got = render_on(ctx, gpu_scene, vol);
                // The bound, from float arithmetic (eps = 2^-24) against double: each cell's mu h to
                // 16 eps of itself (the corner fetches, the cubic's coefficients through three
                // stages of interpolation, about eight roundings deep, and the closed form, four more),
                // the float sum over N cells N eps L, and each face's t off by eps T
                // (T the largest ray parameter), which moves eps T of length between neighbouring
                // cells: at most eps T TV, TV <= N mu_max the variation of mu along the ray.
                const double eps = std::ldexp(1.0, -24);
                double mu_max = 0;
                for (size_t n = 0; n < voxel_count(vol); ++n) mu_max = std::max(mu_max, mu_of(cpu_scene.xray, voxel_value(vol, n)));
                const CameraFrame f = make_frame(cpu_scene.camera, vol, want.width, want.height);
                const double T = glm::length(f.eye) + glm::length(half_extent(vol));
                const double N = 3.0 * std::max({vol.dims.x, vol.dims.y, vol.dims.z}) + 3;
                // Pre-classified, each voxel's mu is stored as a half float where the device filters
                // those (renderer/volume_textures.cpp): rounded to 2^-11 of itself, so L to 2^-11 L.
                const bool half = std::string(classification) == "pre" && classified_format(ctx, Mode::Xray).half;
                const double stored = half ? std::ldexp(1.0, -11) : 0.0;
                double worst = 0;
                for (size_t p = 0; p < want.pixels.size(); p += 2) {
                    double L = want.pixels[p], e = std::abs(double(got.pixels[p]) - L);
                    double bound = eps * (16 * L + N * L + T * N * mu_max) + eps * L + stored * L;  // + the float the CPU's L is stored in
                    ASSERT_LE(e, bound) << name << " " << integration << " " << projection << " pixel " << p / 2 << ": L " << L;
                    worst = std::max(worst, e);
                }
                std::printf("%s %s %s %s: largest |L_gpu - L_cpu| %.3g\n", name.c_str(), integration, projection, classification, worst);
            }
}

}  // namespace

// volume.domain voxel-cells on CT, whose tissue the box cuts (the phantoms vanish at the faces,
// so they would not tell the half voxel past the centres).
TEST_F(ExactGpu, VoxelCellsMatchTheReference) {
    const std::string path = SLICECAST_SOURCE_DIR "/../shared/data/ct-chest-lidc2/lidc2.nhdr";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
    expect_gpu_matches_cpu(ctx, {{"volume", {{"file", path}, {"domain", "voxel-cells"}}},
                                 {"xray", {{"mu_scale", 1e-4}, {"mu_offset", -2e-3}}},
                                 {"camera", {{"azimuth_deg", 0}, {"elevation_deg", 0}}},
                                 {"output", {{"width", 40}, {"height", 32}}}},
                           "lidc2 voxel-cells");
}

TEST_F(ExactGpu, PhantomMatchesTheReference) {
    expect_gpu_matches_cpu(ctx, {{"volume", {{"phantom", "shepp-logan"}, {"size", {32, 32, 32}}}},
                                 {"camera", {{"azimuth_deg", 31}, {"elevation_deg", 17}}},
                                 {"output", {{"width", 40}, {"height", 32}}}},
                           "shepp-logan");
}

// Real CT cut by the box (lidc2, uint8 values), mu = 1e-4 value - 2e-3 clamped at 0 below value
// 20 (air and its noise), so trilinear-exact meets cells where mu changes sign.
TEST_F(ExactGpu, CtMatchesTheReference) {
    const std::string path = SLICECAST_SOURCE_DIR "/../shared/data/ct-chest-lidc2/lidc2.nhdr";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
    expect_gpu_matches_cpu(ctx, {{"volume", {{"file", path}}},
                                 {"xray", {{"mu_scale", 1e-4}, {"mu_offset", -2e-3}}},
                                 {"camera", {{"azimuth_deg", 60}, {"elevation_deg", 10}}},
                                 {"output", {{"width", 48}, {"height", 40}}}},
                           "lidc2");
}

// xray.model water-bone on real CT in HU (lung1): mu bends at 0 HU, so trilinear-exact meets
// cells across the knee as well as across mu = 0 (air at -1000 HU).
TEST_F(ExactGpu, WaterBoneModelOnCtMatchesTheReference) {
    const std::string path = SLICECAST_SOURCE_DIR "/../shared/data/ct-lung1-hu/lung1_image.nrrd";
    if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " is absent";
    expect_gpu_matches_cpu(ctx, {{"volume", {{"file", path}}},
                                 {"xray", {{"model", "water-bone"}, {"energy_kev", 40}, {"ct_energy_kev", 70}}},
                                 {"camera", {{"azimuth_deg", 20}, {"elevation_deg", 15}}},
                                 {"output", {{"width", 40}, {"height", 32}}}},
                           "lung1 water-bone");
}
