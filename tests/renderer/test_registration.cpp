// 2D/3D registration on the device (renderer/register.h): the similarity the device reduces
// against cpu/similarity's double reference, within a bound from float arithmetic, and the search
// recovering known poses.
#include "cpu/formats/loaders.h"
#include "cpu/error.h"
#include "cpu/similarity.h"
#include "renderer/raycast_gpu.h"
#include "renderer/register.h"
#include "renderer/similarity_gpu.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;
using nlohmann::json;

namespace {

class Registration : public ::testing::Test {
  protected:
    static Context ctx;
    static void SetUpTestSuite() { create_context(ctx, -1, true); }
    static void TearDownTestSuite() { destroy_context(ctx); }
    void TearDown() override { EXPECT_EQ(ctx.validation_errors, 0); }
};
Context Registration::ctx;

// A Shepp-Logan DRR from a C-arm with a detector of 48 x 40 pixels.
json drr_scene(int columns = 48, int rows = 40) {
    return {{"volume", {{"phantom", "shepp-logan"}, {"size", {48, 48, 48}}}},
            {"xray", {{"mu_scale", 0.02}}},
            {"camera", {{"projection", "detector"}, {"source_to_isocenter_mm", 800}, {"source_to_detector_mm", 1000},
                        {"detector", {{"pixels", {columns, rows}}, {"spacing_mm", {8, 8}}}}, {"primary_deg", 20}}},
            {"render", {{"method", "raycast-gpu"}, {"mode", "xray"}, {"step", 1}}}};
}

glm::dmat4 turned(double deg, glm::dvec3 axis, glm::dvec3 t) {
    PoseParams p{};
    const glm::dvec3 r = deg * glm::normalize(axis);
    p = {r.x, r.y, r.z, t.x, t.y, t.z};
    return moved_pose(p, glm::dmat4(1.0), glm::dvec3(0.0));
}

Target target_of(const Image& img) {
    std::vector<float> L;
    for (int i = 0; i < img.width * img.height; ++i) L.push_back(img.pixels[size_t(i) * img.channels.size()]);
    return target_from_line_integrals(img.width, img.height, std::move(L), "drr");
}

// First-order bound on |device - reference| for one correlation (cpu/similarity.h,
// CorrelationSums) from float arithmetic, eps = 2^-24. The device's a_i carry an error da_i of
// their own (the shift's subtraction, or the Sobel sum); each product rounds once; a workgroup's
// tree sum of 64 terms errs by at most log2(64) eps times the sum of their magnitudes; the
// target's centred b_i are rounded to float once (eps |b_i|), on the device's and the host's side
// alike. Then, with caa = AA - A^2/n and cbb likewise: dNCC = dnum / den - NCC (dcaa / caa + dcbb /
// cbb) / 2, num = AB - A B / n.
double correlation_bound(const std::vector<double>& a, const std::vector<double>& da, const std::vector<double>& b) {
    const double eps = std::ldexp(1.0, -24), tree = 6 * eps;
    double n = 0, A = 0, AA = 0, B = 0, BB = 0, AB = 0, eA = 0, eAA = 0, eAB = 0, eB = 0, eBB = 0;
    for (size_t i = 0; i < a.size(); ++i) {
        n += 1, A += a[i], AA += a[i] * a[i], B += b[i], BB += b[i] * b[i], AB += a[i] * b[i];
        eA += da[i] + tree * std::abs(a[i]);
        eAA += 2 * std::abs(a[i]) * da[i] + (eps + tree) * a[i] * a[i];
        eAB += std::abs(b[i]) * da[i] + (2 * eps + tree) * std::abs(a[i] * b[i]);
        eB += eps * std::abs(b[i]), eBB += 2 * eps * b[i] * b[i];
    }
    const double num = AB - A * B / n, caa = AA - A * A / n, cbb = BB - B * B / n, den = std::sqrt(caa * cbb), ncc = num / den;
    const double dnum = eAB + (std::abs(B) * eA + std::abs(A) * eB) / n, dcaa = eAA + 2 * std::abs(A) * eA / n,
                 dcbb = eBB + 2 * std::abs(B) * eB / n;
    return dnum / den + std::abs(ncc) * 0.5 * (dcaa / caa + dcbb / cbb);
}

}  // namespace

// The device's NCC and gradient correlation of a DRR against a target at another pose, with a
// block of invalid target pixels, equal cpu/similarity's in double within the float bound above;
// for a shift near the DRR's mean and for none at all (the bound grows with the cancellation).
TEST_F(Registration, DeviceSimilarityMatchesTheReference) {
    Scene scene = parse_scene(drr_scene(), "similarity");
    Volume vol = load_scene_volume(scene.volume);
    Scene moved = scene;
    set_volume_transform(moved, turned(6, {1, 2, 0.5}, {5, -3, 2}));
    RaycastGpu gpu;
    init_raycast_gpu(ctx, gpu, scene, vol);
    Target target = target_of(render_raycast_gpu(ctx, gpu, moved, vol));
    for (int y = 5; y < 14; ++y)
        for (int x = 30; x < 41; ++x) target.valid[size_t(y * target.width + x)] = 0, target.line_integral[size_t(y * target.width + x)] = 0;
    target.valid_count = 0;
    for (uint8_t v : target.valid) target.valid_count += v;
    const Image drr = render_raycast_gpu(ctx, gpu, scene, vol);
    std::vector<float> a;
    for (int i = 0; i < drr.width * drr.height; ++i) a.push_back(drr.pixels[size_t(i) * drr.channels.size()]);
    const double want_ncc = normalized_cross_correlation(a, target.line_integral, target.valid);
    const double want_gc = gradient_correlation(a, target.line_integral, target.width, target.height, target.valid);
    ASSERT_GT(want_ncc, 0.5);
    ASSERT_LT(want_ncc, 0.999);  // a pose apart: not trivially 1

    SimilarityGpu sim;
    init_similarity_gpu(ctx, sim, target, gpu.output);
    const double eps = std::ldexp(1.0, -24);
    // The bound's inputs: the target's centred L and Sobel gradients, the DRR's as the device forms them.
    auto centred = [&](const std::vector<float>& v, const std::vector<uint8_t>& mask) {
        double s = 0, n = 0;
        for (size_t i = 0; i < v.size(); ++i)
            if (mask[i]) s += v[i], n += 1;
        std::vector<double> out;
        for (size_t i = 0; i < v.size(); ++i)
            if (mask[i]) out.push_back(v[i] - s / n);
        return out;
    };
    const std::vector<uint8_t> gmask = gradient_mask(target.width, target.height, target.valid);
    const int w = target.width, h = target.height;
    for (double shift : {0.0, 1.0}) {
        set_similarity_shift(sim, shift);
        render_raycast_gpu_on_device(ctx, gpu, std::span<const Scene>(&scene, 1), vol, sim.commands);
        double mean = 0;
        const SimilarityValues got = read_similarity(sim, &mean);
        std::vector<double> sa, da;
        for (size_t i = 0; i < a.size(); ++i)
            if (target.valid[i]) sa.push_back(double(a[i]) - shift), da.push_back(eps * std::abs(double(a[i]) - shift));
        const double ncc_bound = correlation_bound(sa, da, centred(target.line_integral, target.valid));
        // Sobel on the device: two sums of three weighted terms (the weights 1 and 2 exact), then
        // their difference, in float: 3 roundings deep, so |dg| <= 3 eps sum |w L|.
        double gc_bound = 0;
        for (bool vertical : {false, true}) {
            const std::vector<float> ga = sobel(a, w, h, vertical), gb = sobel(target.line_integral, w, h, vertical);
            std::vector<double> g, dg;
            for (int y = 1; y + 1 < h; ++y)
                for (int x = 1; x + 1 < w; ++x) {
                    const size_t i = size_t(y * w + x);
                    if (!gmask[i]) continue;
                    double mag = 0;
                    for (int dy = -1; dy <= 1; ++dy)
                        for (int dx = -1; dx <= 1; ++dx) mag += (2 - std::abs(dx == 0 ? dy : dx)) * std::abs(a[size_t((y + dy) * w + x + dx)]);
                    g.push_back(ga[i]), dg.push_back(3 * eps * mag + eps * std::abs(ga[i]));  // the reference's own float rounding
                }
            gc_bound += 0.5 * correlation_bound(g, dg, centred(gb, gmask));
        }
        EXPECT_NEAR(got.ncc, want_ncc, ncc_bound) << "shift " << shift;
        EXPECT_NEAR(got.gradient, want_gc, gc_bound) << "shift " << shift;
        // The mean: sum a over the mask on the device (each a rounded once, then the tree's 6
        // roundings) over n, plus the shift: within 7 eps sum |a| / n.
        double want_mean = 0, abs_sum = 0;
        for (double x : sa) want_mean += x + shift, abs_sum += std::abs(x);
        want_mean /= double(sa.size());
        EXPECT_NEAR(mean, want_mean, 7 * eps * abs_sum / double(sa.size()));
        std::printf("shift %g: ncc %.9f (reference %.9f, bound %.2e), gc %.9f (reference %.9f, bound %.2e)\n", shift, got.ncc, want_ncc,
                    ncc_bound, got.gradient, want_gc, gc_bound);
    }
    destroy_similarity_gpu(ctx, sim);
    destroy_raycast_gpu(ctx, gpu);
}

// A noise-free target rendered at a known pose: NCC is 1 there (the same renderer, step and
// floats) and the start lies well inside the capture range, so the search must end at it, up to
// its final trust region: the last level's 0.025 mm and degrees per parameter move the error
// points (within 111 mm of the centre) by at most 0.025 sqrt(3) (1 + 111 pi / 180) = 0.13 mm.
// Allowed: a tenth of a voxel (0.54 mm; the phantom's voxels are 5.4 mm), for either measure,
// from a start 8.7 mm off (measured: 0.020 and 0.016 mm). This also guards the restarts' bar
// (renderer/register.cpp, clearly_best): taking the best restart by similarity alone ended 15.7 mm
// off here, along the tilt the smooth phantom's images barely show.
TEST_F(Registration, RecoversAKnownPose) {
    json j = drr_scene(64, 48);
    Scene scene = parse_scene(j, "register");
    Volume vol = load_scene_volume(scene.volume);
    const glm::dmat4 truth = turned(4, {0.3, 1, 0.2}, {6, -4, 3});
    Scene moved = scene;
    set_volume_transform(moved, truth);
    RaycastGpu gpu;
    init_raycast_gpu(ctx, gpu, moved, vol);
    const Target target = target_of(render_raycast_gpu(ctx, gpu, moved, vol));
    destroy_raycast_gpu(ctx, gpu);
    const std::vector<glm::dvec3> points = error_points(vol, scene.volume);
    const double start_error = mean_target_error(glm::dmat4(1.0), truth, points);
    ASSERT_GT(start_error, 5.0);
    const double voxel = 2 * half_extent(vol).x / (vol.dims.x - 1);
    for (SimilarityMeasure m : {SimilarityMeasure::Ncc, SimilarityMeasure::Gradient}) {
        RegisterOptions o;
        o.levels = {{4, 1.0}, {2, 1.0}, {1, 1.0}};
        o.measure = m;
        const RegistrationResult r = register_volume(ctx, scene, vol, target, glm::dmat4(1.0), o);
        const double error = mean_target_error(r.transform, truth, points);
        EXPECT_LT(error, 0.1 * voxel) << measure_name(m) << ": from " << start_error << " mm";
        EXPECT_EQ(r.levels.size(), 3u);
        EXPECT_GT(r.similarity, 0.999);
        int total = 0;
        for (const LevelReport& l : r.levels) total += l.evaluations;
        EXPECT_EQ(total, r.evaluations);
        std::printf("%s: mTRE %.3f mm from %.2f mm, %d DRRs, %.2f s\n", measure_name(m), error, start_error, r.evaluations, r.seconds);
    }
}

// One line for each: a target of another size, a method or mode that cannot register, a level
// that does not divide the detector.
TEST_F(Registration, RefusesWhatCannotRegister) {
    Scene scene = parse_scene(drr_scene(), "register");
    Volume vol = load_scene_volume(scene.volume);
    Target small;
    small.width = 47, small.height = 40;
    small.line_integral.assign(47 * 40, 1.0f), small.valid.assign(47 * 40, 1), small.valid_count = 47 * 40;
    auto refused = [&](const Scene& s, const Target& t, const RegisterOptions& o, const std::string& words) {
        try {
            register_volume(ctx, s, vol, t, glm::dmat4(1.0), o);
            ADD_FAILURE() << "not refused: " << words;
        } catch (const UserError& e) {
            EXPECT_NE(std::string(e.what()).find(words), std::string::npos) << e.what();
        }
    };
    refused(scene, small, {}, "47 x 40 pixels, the detector of register has 48 x 40");
    Target fine;
    fine.width = 48, fine.height = 40;
    fine.line_integral.assign(48 * 40, 1.0f), fine.valid.assign(48 * 40, 1), fine.valid_count = 48 * 40;
    Scene cpu = scene;
    cpu.render.method = "raycast-cpu";
    refused(cpu, fine, {}, "render.method: registration renders its DRRs with raycast-gpu");
    Scene composite = scene;
    composite.render.mode = Mode::Composite;
    refused(composite, fine, {}, "render.mode");
    RegisterOptions odd;
    odd.levels = {{3, 1.0}, {1, 1.0}};
    refused(scene, fine, odd, "binning 3 x 3 does not divide the 48 x 40 image");
    // Valid only in a thin band: binned 8 x 8 no block is whole.
    Target band = fine;
    for (size_t i = 0; i < band.valid.size(); ++i) band.valid[i] = (i / 48) % 8 == 3;
    band.valid_count = 5 * 48;
    RegisterOptions coarse;
    coarse.levels = {{8, 1.0}};
    refused(scene, band, coarse, "binned 8 x 8 it keeps 0 valid pixels");
}
