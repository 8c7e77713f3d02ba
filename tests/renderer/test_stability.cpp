// Stability: what breaks methods, and the signature each break leaves (issue 5). Validation on.
#include "cpu/reference/bounds.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/metrics.h"
#include "cpu/phantom.h"
#include "cpu/reference/raycast.h"
#include "renderer/conformance.h"
#include "renderer/render.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;

class Stability : public ::testing::Test {
  protected:
    static Context ctx;
    static void SetUpTestSuite() { create_context(ctx, -1, true); }
    static void TearDownTestSuite() { destroy_context(ctx); }
    void TearDown() override { EXPECT_EQ(ctx.validation_errors, 0); }
    static Scene scene(nlohmann::json extra) {
        nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {48, 48, 48}}}},
                            {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"distance_mm", 700}}},
                            {"render", {{"method", "raycast-cpu"}, {"step", 0.5}, {"early_termination", false}}},
                            {"output", {{"width", 48}, {"height", 48}}}};
        j.merge_patch(extra);
        return parse_scene(j, "stability");
    }
    static Image cpu(const Scene& s, const Volume& v) { return raycast_cpu(s, v); }
};
Context Stability::ctx;

// Grazing views up to 89 degrees of elevation: the view is nearly parallel to +z, the up
// direction; the GPU paths must still agree with the reference within the conformance bound.
TEST_F(Stability, GrazingElevations) {
    for (double el : {60.0, 80.0, 89.0})
        for (const char* method : {"raycast-gpu", "slices-va3d"}) {
            nlohmann::json j = {{"camera", {{"elevation_deg", el}, {"projection", "orthographic"}}}, {"render", {{"method", method}}},
                                {"output", {{"file", "x.exr"}}}};
            ConformanceCase c{std::string(method) + " elevation " + std::to_string(el), scene(j)};
            ConformanceResult r = run_conformance_case(ctx, c);
            EXPECT_TRUE(r.passed) << c.name << ": " << r.failing_pixels << " pixels beyond the bound, " << r.flagged_fraction << " excluded";
        }
}

// Field of view 10 to 120 degrees at one distance (300 mm): shells sample where the ray caster
// does at every angle, planar slices do not. Because slicecast corrects each planar fragment's
// opacity and length for the angle at which its ray crosses the plane, what remains is a
// different set of sample points along each ray, not a bias that grows with the angle: measured
// x-ray RMSE of L against raycast-cpu, planar 1.4e-3, 1.4e-3, 9.3e-4, 4.7e-4, 2.9e-4 at 10, 30,
// 60, 90, 120 degrees (the phantom covers fewer pixels as the view widens), shells 1.8e-7 to
// 5.7e-7. Asserted: shells under 1e-5 everywhere, planar over 100 x shells everywhere.
TEST_F(Stability, FieldOfViewPlanarAgainstShells) {
    for (double fov : {10.0, 30.0, 60.0, 90.0, 120.0}) {
        nlohmann::json j = {{"camera", {{"fov_deg", fov}, {"distance_mm", 300}}}, {"render", {{"mode", "xray"}}}};
        Scene ref = scene(j);
        Volume vol = load_scene_volume(ref.volume);
        Image c = cpu(ref, vol);
        Scene sh = ref, pl = ref;
        sh.render.method = "shells", pl.render.method = "slices-va3d";
        double e_shells = diff_images(render_on(ctx, sh, vol), c).rmse, e_planar = diff_images(render_on(ctx, pl, vol), c).rmse;
        std::printf("fov %5.1f: planar %.3g, shells %.3g\n", fov, e_planar, e_shells);
        EXPECT_LT(e_shells, 1e-5);
        EXPECT_GT(e_planar, 100 * e_shells);
    }
}

// Step from 0.1 to 4 voxels, composite, Marschner-Lobb 41^3: opacity correction holds the
// image's overall opacity steady while the step still resolves the transfer function's peak
// (measured mean alpha 0.2754 at 0.05 and 0.1, 0.2751 at 0.5, 0.2714 at 1; asserted within 2%
// up to 1 voxel), and undersampling then loses opacity (0.2614 at 2, 0.2435 at 4). Undersampled
// error on the Shepp-Logan phantom (48^3, 96 x 96, step 4) comes in wood-grain rings, coherent
// across neighbouring pixels; jittered starts turn it into noise. Measured: correlation of the
// alpha error between horizontal neighbours 0.152 regular, 0.057 jittered. Asserted: jittered
// under half of regular.
TEST_F(Stability, StepOpacityCorrectionAndWoodGrain) {
    nlohmann::json j = {{"volume", {{"phantom", "marschner-lobb"}, {"size", {41, 41, 41}}}}, {"output", {{"width", 64}, {"height", 64}}}};
    Scene fine = scene(j);
    fine.render.step = 0.05;
    Volume vol = load_scene_volume(fine.volume);
    Image ref = cpu(fine, vol);
    auto mean_alpha = [](const Image& img) {
        double a = 0;
        for (int v = 0; v < img.height; ++v)
            for (int u = 0; u < img.width; ++u) a += img.at(u, v, 3);
        return a / (img.width * img.height);
    };
    double a_ref = mean_alpha(ref);
    for (double step : {0.1, 0.5, 1.0, 2.0, 4.0}) {
        Scene s = fine;
        s.render.step = step;
        double a = mean_alpha(cpu(s, vol));
        std::printf("step %.1f: mean alpha %.4f (reference %.4f)\n", step, a, a_ref);
        if (step <= 1.0) {
            EXPECT_NEAR(a, a_ref, 0.02 * a_ref) << "step " << step;
        }
    }
    // Correlation of the alpha error between horizontal neighbours, inside the object.
    auto neighbour_correlation = [&](const Image& img) {
        double sum = 0, sum2 = 0, cross = 0;
        int n = 0;
        for (int v = 0; v < img.height; ++v)
            for (int u = 0; u + 1 < img.width; ++u) {
                if (ref.at(u, v, 3) < 0.01 || ref.at(u + 1, v, 3) < 0.01) continue;
                double e0 = img.at(u, v, 3) - ref.at(u, v, 3), e1 = img.at(u + 1, v, 3) - ref.at(u + 1, v, 3);
                sum += e0, sum2 += e0 * e0, cross += e0 * e1, ++n;
            }
        double mean = sum / n, var = sum2 / n - mean * mean;
        return (cross / n - mean * mean) / var;
    };
    // Wood grain shows best where sample planes cut smooth surfaces: the Shepp-Logan skull.
    Scene sl = scene({{"output", {{"width", 96}, {"height", 96}}}});
    Volume svol = load_scene_volume(sl.volume);
    sl.render.step = 0.05;
    ref = cpu(sl, svol);
    Scene coarse = sl;
    coarse.render.step = 4;
    Scene jittered = coarse;
    jittered.render.jitter = true;
    double regular = neighbour_correlation(cpu(coarse, svol)), noisy = neighbour_correlation(cpu(jittered, svol));
    std::printf("step 4: neighbour correlation of the error, regular %.3f, jittered %.3f\n", regular, noisy);
    EXPECT_GT(regular, 0.0);
    EXPECT_LT(noisy, 0.5 * regular);
}

// A sharp transfer-function peak (thesis section 3.2.7): a thin shell of opacity at value 0.5
// between voxels of 0.3 and 0.7. Post-classification finds it wherever the interpolated value
// crosses 0.5; pre-classification interpolates the classified voxels, which are all clear, and
// misses it. Measured (composite, step 0.1, RMSE over RGBA against post at step 0.05): post
// 1.87e-2, pre 0.163. Asserted: pre over 5 x post.
TEST_F(Stability, SharpPeakPreAgainstPost) {
    nlohmann::json tf = {{"points", {{0.0, 0, 0, 0, 0}, {0.49, 1, 1, 1, 0}, {0.5, 1, 0.8, 0.5, 0.9}, {0.51, 1, 1, 1, 0}, {1.0, 0, 0, 0, 0}}}};
    nlohmann::json j = {{"volume", {{"phantom", "marschner-lobb"}, {"size", {41, 41, 41}}}}, {"transfer_function", tf},
                        {"output", {{"width", 64}, {"height", 64}}}};
    Scene ref = scene(j);
    ref.render.step = 0.05;
    Volume vol = load_scene_volume(ref.volume);
    Image r = cpu(ref, vol);
    Scene post = ref, pre = ref;
    post.render.step = pre.render.step = 0.1;
    pre.render.pre_classification = true;
    double e_post = diff_images(cpu(post, vol), r).rmse, e_pre = diff_images(cpu(pre, vol), r).rmse;
    std::printf("sharp peak: RMSE post %.4g, pre %.4g\n", e_post, e_pre);
    EXPECT_GT(e_pre, 5 * e_post);
}

// Marschner-Lobb with the three filters (Marschner & Lobb 1994: the test of reconstruction
// filters) against the same signal sampled at 161^3 and rendered with tricubic at a quarter of
// the step. X-ray (the integral of the reconstructed field), RMSE of L: nearest 1.02e-2,
// trilinear 9.1e-3, tricubic 7.2e-3; asserted in that order. (In MIP and composite, trilinear
// comes out worst, 4.8e-2 and 0.103 against nearest's 3.0e-2 and 7.8e-2 and tricubic's 3.6e-2 and
// 7.5e-2: linear interpolation flattens the signal's narrow maxima, which MIP and the narrow
// transfer-function peak pick out; recorded, not asserted.)
TEST_F(Stability, MarschnerLobbFilters) {
    nlohmann::json j = {{"volume", {{"phantom", "marschner-lobb"}, {"size", {41, 41, 41}}}},
                        {"render", {{"mode", "xray"}}}, {"output", {{"width", 64}, {"height", 64}}}};
    Scene truth = scene(j);
    truth.volume.size = glm::ivec3(161);
    truth.render.filter = Filter::Tricubic;
    truth.render.step = 0.5;  // of the 161^3 spacing: 0.125 of the 41^3 one
    Image t = cpu(truth, load_scene_volume(truth.volume));
    Scene s = scene(j);
    Volume vol = load_scene_volume(s.volume);
    double e[3];
    Filter filters[3] = {Filter::Nearest, Filter::Trilinear, Filter::Tricubic};
    for (int i = 0; i < 3; ++i) {
        s.render.filter = filters[i];
        e[i] = diff_images(cpu(s, vol), t).rmse;
        std::printf("marschner-lobb %s: RMSE %.4g\n", filter_name(filters[i]), e[i]);
    }
    EXPECT_GT(e[0], e[1]);
    EXPECT_GT(e[1], e[2]);
}

// A volume one voxel thick (its box has no depth: rays meet it in at most a point) renders on
// every GPU path without error or NaN; a very anisotropic one (spacing 1 x 1 x 10 mm) stays within
// the conformance bound of the reference.
TEST_F(Stability, ThinAndAnisotropicVolumes) {
    Volume thin = float_volume({32, 32, 1}, {2, 2, 2});
    std::span<float> data = float_voxels(thin);
    for (size_t i = 0; i < data.size(); ++i) data[i] = float((i % 7) * 0.1);
    // A volume one voxel thick is a plane: a ray meets it at one point, so no method may add more
    // than one sample to L, mu_max times the longest length of ray a sample stands for (delta,
    // or an object-aligned layer spacing seen at an angle: at most sqrt(3) times the spacing).
    Scene s = scene({{"render", {{"mode", "xray"}}}});
    double mu_max = s.xray.mu_scale * 0.6 + s.xray.mu_offset, one_sample = mu_max * std::sqrt(3.0) * 2.0;
    for (const char* method : {"raycast-gpu", "slices-va3d", "shells", "slices-oa2d"}) {
        Scene m = s;
        m.render.method = method;
        Image img = render_on(ctx, m, thin);
        for (int y = 0; y < img.height; ++y)
            for (int x = 0; x < img.width; ++x) {
                float l = img.at(x, y, 0);
                ASSERT_TRUE(std::isfinite(l)) << method;
                ASSERT_GE(l, 0.0f) << method;
                ASSERT_LE(l, one_sample) << method << ": more than one sample of a plane at pixel " << x << ", " << y;
            }
    }
    Scene g = s;
    g.render.method = "raycast-gpu";
    Image cpu_thin = cpu(s, thin), gpu_thin = render_on(ctx, g, thin);
    ConformanceBound tb = conformance_bound(s, thin, device_precision(ctx, s, thin));
    int thin_beyond = 0;
    for (size_t i = 0; i < gpu_thin.pixels.size(); ++i)
        thin_beyond += !tb.flags[i / 2] && std::abs(gpu_thin.pixels[i] - cpu_thin.pixels[i]) > tb.bound.pixels[i];
    EXPECT_EQ(thin_beyond, 0) << "raycast-gpu on the thin volume, against the reference";
    Volume aniso = make_phantom("shepp-logan", {48, 48, 12}, 256);
    aniso.spacing = {1, 1, 10};
    for (const char* method : {"raycast-gpu", "shells"}) {
        Scene m = scene({{"render", {{"method", method}}}});
        // The scene names a phantom, not this volume: compare with the conformance bound directly.
        Image gpu = render_on(ctx, m, aniso), ref = cpu(m, aniso);
        ConformanceBound b = conformance_bound(m, aniso, device_precision(ctx, m, aniso));
        int beyond = 0;
        for (size_t i = 0; i < gpu.pixels.size(); ++i)
            beyond += !b.flags[i / 4] && std::abs(gpu.pixels[i] - ref.pixels[i]) > b.bound.pixels[i];
        EXPECT_EQ(beyond, 0) << method << " anisotropic";
    }
}

// Views with a direction component exactly zero (axis-aligned, elevation 0): the GPU ray caster
// must take the samples the reference takes. Once it divided by a stand-in for zero, and rays
// beside the box then stepped through spans of 1e30 mm: images right (the border voxels are
// empty), frames 100 to 1000 times slower. The two count samples by the same convention
// (docs/CONVENTIONS.md); float against double rounding can move a ray's first and last sample
// only, so the counts may differ by at most 2 per ray.
TEST_F(Stability, AxisAlignedViewsTakeTheReferencesSamples) {
    for (double az : {0.0, 15.0, 90.0})
        for (const char* projection : {"orthographic", "perspective"}) {
            Scene s = scene({{"camera", {{"azimuth_deg", az}, {"elevation_deg", 0}, {"projection", projection}}},
                             {"render", {{"mode", "xray"}}}});
            Volume vol = load_scene_volume(s.volume);
            RaycastStats cs;
            raycast_cpu(s, vol, &cs);
            RaycastGpu gpu;
            init_raycast_gpu(ctx, gpu, s, vol);
            GpuFrameStats gs;
            render_raycast_gpu(ctx, gpu, s, vol, &gs);
            destroy_raycast_gpu(ctx, gpu);
            double rays = double(s.output.width) * s.output.height;
            // The samples in the box, taken or skipped as empty space (the two skip differently).
            double gpu_samples = double(gs.samples + gs.skipped), cpu_samples = double(cs.samples + cs.skipped);
            EXPECT_LE(std::abs(gpu_samples - cpu_samples), 2 * rays)
                << projection << " azimuth " << az << ": GPU " << gpu_samples << " samples, reference " << cpu_samples;
        }
}

// Frame after frame on one set-up: on lavapipe the compute pipelines are built again every 200
// frames (renderer/raycast_gpu.cpp, kLavapipePipelineFrames), and the frames after a rebuild are
// the frames before it, bit for bit; on other devices nothing is rebuilt.
TEST_F(Stability, ManyFramesOnOneSetUpStayTheSame) {
    Scene s = scene({{"render", {{"method", "raycast-gpu"}, {"mode", "xray"}}}, {"output", {{"width", 8}, {"height", 8}}}});
    Volume vol = load_scene_volume(s.volume);
    RaycastGpu gpu;
    init_raycast_gpu(ctx, gpu, s, vol);
    Image first = render_raycast_gpu(ctx, gpu, s, vol), last;
    for (int i = 0; i < 450; ++i) last = render_raycast_gpu(ctx, gpu, s, vol);
    const bool cpu_device = ctx.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    EXPECT_EQ(gpu.pipeline_builds, cpu_device ? 2 : 0);
    destroy_raycast_gpu(ctx, gpu);
    EXPECT_EQ(first.pixels, last.pixels);
}
