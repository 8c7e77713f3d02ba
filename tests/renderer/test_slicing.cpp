// Texture slicing where it departs from the ray caster's sample points: planar slices under
// perspective, object-aligned stacks, and the stack switch. Validation layers on.
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/formats/loaders.h"
#include "cpu/geometry.h"
#include "cpu/reference/raycast.h"
#include "cpu/slicing/mesh.h"
#include "renderer/render.h"
#include <gtest/gtest.h>
#include <algorithm>
#include <cmath>
#include <filesystem>

using namespace sc;

class SlicingPaths : public ::testing::Test {
  protected:
    static Context ctx;
    static void SetUpTestSuite() { create_context(ctx, -1, true); }
    static void TearDownTestSuite() { destroy_context(ctx); }
    void TearDown() override { EXPECT_EQ(ctx.validation_errors, 0) << "validation errors"; }

    static Scene scene(const std::string& method, nlohmann::json extra = nlohmann::json::object()) {
        nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {64, 64, 64}}}},
                            {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"distance_mm", 700}}},
                            {"render", {{"method", method}, {"step", 0.5}, {"early_termination", false}}},
                            {"output", {{"width", 64}, {"height", 64}}}};
        j.merge_patch(extra);
        return parse_scene(j, "test");
    }
    static double rmse(const Image& a, const Image& b) { return diff_images(a, b).rmse; }
};
Context SlicingPaths::ctx;

// Planar view-aligned slices under perspective sample on planes, not on the ray caster's spheres
// (docs/CONVENTIONS.md). Shells sample where the ray caster does. Measured on lavapipe (x-ray,
// RMSE of L against raycast-cpu): planar 6.7e-4 at 30 degrees (camera 700 mm away) and 3.3e-4 at
// 90 degrees (400 mm); shells 3.9e-7 and 1.6e-7. Asserted: planar over 100 x shells, shells under 1e-5.
TEST_F(SlicingPaths, PlanarSlicesUnderPerspectiveDepartFromTheRayCaster) {
    for (double fov : {30.0, 90.0}) {
        nlohmann::json x = {{"render", {{"mode", "xray"}}}, {"camera", {{"fov_deg", fov}, {"distance_mm", fov > 60 ? 400 : 700}}}};
        Scene ref = scene("raycast-cpu", x);
        Volume vol = load_scene_volume(ref.volume);
        Image cpu = raycast_cpu(ref, vol);
        double planar = rmse(render_on(ctx, scene("slices-va3d", x), vol), cpu);
        double shells = rmse(render_on(ctx, scene("shells", x), vol), cpu);
        std::printf("fov %g: x-ray RMSE against the ray caster: planar slices %.3g, shells %.3g\n", fov, planar, shells);
        EXPECT_GT(planar, 100 * shells) << "the planar slices' departure must show";
        EXPECT_LT(shells, 1e-5) << "shells sample where the ray caster does";
    }
}

// Object-aligned stacks sample on voxel layers, bilinearly, not on the view-aligned planes: an
// error against the reference that is measured, not hidden (orthographic, so that slices-va3d,
// which samples where the reference does, shows the floor). Measured on lavapipe (composite,
// RMSE over RGBA, 64^3 phantom, 64x64): slices-oa2d 9.19e-2, slices-oa2d-trilinear with one slice
// per layer the same 9.19e-2 (its slices then lie on the layers), with 253 slices 6.08e-2, and
// slices-va3d 1.73e-4. Large because the phantom preset's narrow opacity peaks turn small shifts
// of the samples into large changes. Asserted: each below 1.25 x its measurement.
TEST_F(SlicingPaths, ObjectAlignedErrorAgainstTheReference) {
    nlohmann::json ortho = {{"camera", {{"projection", "orthographic"}}}};
    Scene ref = scene("raycast-cpu", ortho);
    Volume vol = load_scene_volume(ref.volume);
    Image cpu = raycast_cpu(ref, vol);
    nlohmann::json four = ortho;
    four["render"] = {{"slices", 253}};
    double oa2d = rmse(render_on(ctx, scene("slices-oa2d", ortho), vol), cpu);
    double tri = rmse(render_on(ctx, scene("slices-oa2d-trilinear", ortho), vol), cpu);
    double tri4 = rmse(render_on(ctx, scene("slices-oa2d-trilinear", four), vol), cpu);
    double va3d = rmse(render_on(ctx, scene("slices-va3d", ortho), vol), cpu);
    std::printf("RMSE against the reference: oa2d %.3g, oa2d-trilinear %.3g, oa2d-trilinear x4 %.3g, va3d %.3g\n", oa2d, tri,
                tri4, va3d);
    EXPECT_LT(oa2d, 1.25 * 9.19e-2);
    EXPECT_LT(tri, 1.25 * 9.19e-2);
    EXPECT_LT(tri4, 1.25 * 6.08e-2);
    EXPECT_LT(va3d, 1.25 * 1.73e-4);
    EXPECT_LT(tri4, tri) << "more slices must come closer";
    EXPECT_LT(va3d, oa2d) << "view-aligned slices sample where the reference does";
}

// Tiled stacks (render.brick_voxels; cpu/brick_atlas.h, StackTiles): each layer lies whole in a
// tile and the shader clamps to it, so a fetch reads the same texels as from the whole stack, and
// only the coordinate's rounding differs: at most 3 roundings of half an ulp of the tile grid's
// extent A, delta = 3 2^(ceil(log2 A) - 23) texels per axis, which may move each of the two
// bilinear weights by delta plus one quantum 2^-b of the sampler's subtexel bits. A sample's mu
// then moves by at most |mu_scale| 2 R (2^-b + delta), R the volume's value range, and L by that
// times the ray's length of samples (at most the box diagonal plus one slice's sqrt(3) spacing),
// plus the blender's float sums (2^-24 of L per slice). X-ray, so the sum is that plain. Measured on
// lavapipe (64^3, bricks of 7: 10 layers to an array layer, 4 x 3 tiles): largest difference
// 2.15e-6 for both methods against a bound of 7.3e-2 (loose: R is the whole volume's range); the
// composite RMSE against the reference 0.0919, as the whole stacks' (asserted below the same
// 1.25 x 9.19e-2 as ObjectAlignedErrorAgainstTheReference). Each tile read one layer off moved L
// by 0.50, which the bound catches (the composite RMSE only to 0.0964, which it would not).
TEST_F(SlicingPaths, TiledStacksMatchTheWholeStacks) {
    nlohmann::json ortho = {{"camera", {{"projection", "orthographic"}}}};
    Scene ref = scene("raycast-cpu", ortho);
    Volume vol = load_scene_volume(ref.volume);
    Image cpu = raycast_cpu(ref, vol);
    double lo = INFINITY, hi = -INFINITY;
    for (size_t i = 0; i < voxel_count(vol); ++i) lo = std::min(lo, voxel_value(vol, i)), hi = std::max(hi, voxel_value(vol, i));
    const double diagonal = glm::length(glm::dvec3(vol.dims) * vol.spacing);
    const double spacing = std::max({vol.spacing.x, vol.spacing.y, vol.spacing.z});
    const double quantum = std::ldexp(1.0, -int(ctx.properties.limits.subTexelPrecisionBits));
    for (const char* method : {"slices-oa2d", "slices-oa2d-trilinear"}) {
        nlohmann::json x = ortho, tiled = ortho;
        x["render"] = {{"mode", "xray"}};
        tiled["render"] = {{"mode", "xray"}, {"brick_voxels", 7}};
        Renderer r;
        Scene ts = scene(method, tiled);
        init_renderer(r, ts, vol, -1);
        Image t = render_frame(r, ts, vol);
        const StackTiles tiles = r.slicing.tiles[2];
        EXPECT_TRUE(tiles.tiled()) << method;
        int extent = 0;
        for (const StackTiles& st : r.slicing.tiles) extent = std::max({extent, st.grid.x * 64, st.grid.y * 64});
        destroy_renderer(r);
        Image w = render_on(ctx, scene(method, x), vol);
        const double delta = 3 * std::ldexp(1.0, int(std::ceil(std::log2(double(extent)))) - 23);
        double worst = 0, worst_bound = 0, largest_l = 0;
        for (size_t p = 0; p < w.pixels.size(); p += w.channels.size()) largest_l = std::max(largest_l, double(w.pixels[p]));
        const double bound = std::abs(ts.xray.mu_scale) * 2 * (hi - lo) * (quantum + delta) * (diagonal + std::sqrt(3.0) * spacing) +
                             double(std::max({vol.dims.x, vol.dims.y, vol.dims.z})) * std::ldexp(1.0, -24) * largest_l;
        for (size_t p = 0; p < w.pixels.size(); p += w.channels.size()) worst = std::max(worst, double(std::abs(t.pixels[p] - w.pixels[p])));
        worst_bound = bound;
        std::printf("%s tiled (%d per array layer, %d x %d): largest |dL| %.3g, bound %.3g\n", method, tiles.per_layer, tiles.grid.x,
                    tiles.grid.y, worst, worst_bound);
        EXPECT_LE(worst, bound) << method;
        EXPECT_GT(largest_l, 10 * bound) << "the bound must be small against L itself to mean anything";
        nlohmann::json c = ortho;
        c["render"] = {{"brick_voxels", 7}};
        const double tiled_rmse = rmse(render_on(ctx, scene(method, c), vol), cpu);
        std::printf("%s tiled composite: RMSE against the reference %.3g\n", method, tiled_rmse);
        EXPECT_LT(tiled_rmse, 1.25 * 9.19e-2) << method;
    }
}

// Shading in the object-aligned stacks: the gradient from the stack (in-plane taps bilinear in the
// layer, the stack-axis taps on the neighbouring layers), lit as the ray caster lights. Their
// error against the shaded reference is their sampling's, as unshaded (ObjectAlignedErrorAgainst-
// TheReference); the lighting must bring the stacks closer to the shaded reference than their
// unshaded image is, and view-aligned slices stay at the float floor. Measured on lavapipe (RMSE
// over RGBA, 64^3 phantom, 64x64, orthographic): shaded slices-oa2d 6.64e-2, oa2d-trilinear
// 6.64e-2 (one slice per layer), slices-va3d 1.41e-4; unshaded oa2d against the shaded reference 1.05e-1.
// Asserted: each below 1.25 x its measurement, and shaded oa2d below its unshaded image.
TEST_F(SlicingPaths, ObjectAlignedStacksAreShaded) {
    nlohmann::json lit = {{"camera", {{"projection", "orthographic"}}}, {"render", {{"shading", {{"gradient_threshold", 1e-3}}}}}};
    Scene ref = scene("raycast-cpu", lit);
    Volume vol = load_scene_volume(ref.volume);
    Image cpu = raycast_cpu(ref, vol);
    double oa2d = rmse(render_on(ctx, scene("slices-oa2d", lit), vol), cpu);
    double tri = rmse(render_on(ctx, scene("slices-oa2d-trilinear", lit), vol), cpu);
    double va3d = rmse(render_on(ctx, scene("slices-va3d", lit), vol), cpu);
    double flat = rmse(render_on(ctx, scene("slices-oa2d", {{"camera", {{"projection", "orthographic"}}}}), vol), cpu);
    std::printf("shaded, RMSE against the shaded reference: oa2d %.3g, oa2d-trilinear %.3g, va3d %.3g; unshaded oa2d %.3g\n", oa2d,
                tri, va3d, flat);
    EXPECT_LT(oa2d, 1.25 * 6.64e-2);
    EXPECT_LT(tri, 1.25 * 6.64e-2);
    EXPECT_LT(va3d, 1.25 * 1.41e-4);
    EXPECT_LT(oa2d, flat) << "the stacks must be lit";
}

// Pixels whose ray meets a slice inside the box (a layer of the stack, or a view-aligned plane
// kΔ in front of the eye under perspective), none within `margin` mm of the box's faces (on the
// stacks, its faces across the layers: where the fragment's own test and its neighbour's may round
// apart), and takes a sample of the ray caster's: a chord shorter than a segment (at silhouette
// edges) may meet no slice, and the slices miss it, as the ray caster misses a chord between two
// of its samples, each on chords the other draws.
enum class RayClass { Clean, Short, Ambiguous };
static std::vector<RayClass> rays_meeting_slices(const Scene& s, const Volume& vol, double margin, bool stacks) {
    const CameraFrame f = make_frame(s.camera, vol, s.output.width, s.output.height);
    const int a = choose_stack(f.forward).axis;
    const glm::dvec3 half = domain_half_extent(s, vol);
    const double delta = sample_distance(s, vol), far = glm::length(f.eye) + glm::length(half);
    std::vector<RayClass> clean(size_t(f.width) * size_t(f.height));
    for (int v = 0; v < f.height; ++v)
        for (int u = 0; u < f.width; ++u) {
            const Ray r = pixel_ray(f, u, v);
            int inside = 0;
            bool ambiguous = false;
            auto meet = [&](glm::dvec3 p) {
                double out = -INFINITY;  // the largest excess over a tested face: < 0 inside
                for (int axis = 0; axis < 3; ++axis)
                    if (!stacks || axis != a) out = std::max(out, std::abs(p[axis]) - half[axis]);
                if (std::abs(out) < margin) ambiguous = true;
                else inside += out < 0;
            };
            if (stacks) {
                for (int i = 0; i < vol.dims[a]; ++i) {
                    double t = ((i - (vol.dims[a] - 1) / 2.0) * vol.spacing[a] - r.origin[a]) / r.dir[a];
                    if (!f.perspective || t > 0) meet(r.origin + t * r.dir);
                }
            } else {
                for (int k = 1; k * delta < far; ++k) meet(r.origin + k * delta / glm::dot(r.dir, f.forward) * r.dir);
            }
            const SampleRange k = ray_samples(r, half, delta, 0, f.perspective);
            clean[size_t(v) * size_t(f.width) + size_t(u)] =
                ambiguous ? RayClass::Ambiguous : inside > 0 && k.first <= k.last ? RayClass::Clean : RayClass::Short;
        }
    return clean;
}

// Pre-integration on planar slices (glsl/slice.frag, planar_segment): the object-aligned stacks'
// segments run from layer to layer, spacing / cos long, view-aligned planes' under perspective
// from plane to plane, delta / cos long, with end pieces to the box faces. With a classification that
// is the same at every value (one colour c, opacity a per mm) every segment is constant, so the
// image is exactly c (1 - (1 - a)^chord) with the chord of each pixel's ray through the box, as the
// pre-integrated CPU ray caster gives it whatever its samples: the stacks must match it up to their
// float arithmetic on every pixel whose ray meets a slice in the box (rays_meeting_slices, with a
// margin of 1e-3 mm, far above the positions' float rounding). Bound: the opacity carried to a
// segment's length goes through log and exp (Vulkan 1.3 section 51.2: log absolutely within 2^-21
// on [0.5, 2], where 1 - a of one segment lies; exp within 3 + 2|x| ulp), so the optical depth
// along a ray errs by at most 2^-21 per segment times its length in steps (the chord over delta,
// plus the two end pieces), and each layer's exp and the blender's float over (2 roundings) add
// 2^-24 (5 + 2) per layer; c at most 1. The pixels left out may miss their chord (at most one
// segment, at the silhouette): there the difference is at most the reference's value. The
// post-classified stacks, whose samples stand for spacing / cos each and know no faces, must fail
// the bound. Also slices-oa2d-trilinear with 127 slices over the 64 layers (segments half as
// long), and slices-va3d and slices-va3d-clip under perspective. Measured on lavapipe (64^3
// phantom, 64 x 64): the stacks' largest difference 2.1e-6 orthographic and 3.8e-6 perspective
// (4.6e-6 with 127 slices) against a bound of 1.3e-4, 6 and 13 of the 4096 pixels left out; the
// perspective planes 8.5e-6 (va3d) and 1.4e-5 (va3d-clip) against 2.0e-4, 25 left out; the
// post-classified stacks 0.082 and 0.111, the post-classified planes 0.036.
TEST_F(SlicingPaths, PlanarPreIntegrationIsExactOnAConstantClassification) {
    nlohmann::json flat = {{"transfer_function", {{"points", {{-10, 0.8, 0.6, 0.4, 0.02}, {10, 0.8, 0.6, 0.4, 0.02}}}}},
                           {"render", {{"classification", "pre-integrated"}}}};
    for (const char* projection : {"orthographic", "perspective"}) {
        nlohmann::json x = flat;
        x["camera"] = {{"projection", projection}};
        Scene ref = scene("raycast-cpu", x);
        Volume vol = load_scene_volume(ref.volume);
        Image cpu = raycast_cpu(ref, vol);
        const bool perspective = std::string(projection) == "perspective";
        const double delta = sample_distance(ref, vol);
        const double chord = 2 * glm::length(domain_half_extent(ref, vol));
        const int most_layers = std::max({vol.dims.x, vol.dims.y, vol.dims.z});
        const size_t n = cpu.channels.size();
        const CameraFrame f = make_frame(ref.camera, vol, ref.output.width, ref.output.height);
        const glm::dvec3 half = domain_half_extent(ref, vol);
        for (const char* method : {"slices-oa2d", "slices-oa2d-trilinear", "slices-oa2d-trilinear/127", "slices-va3d", "slices-va3d-clip"}) {
            const bool stacks = std::string(method).rfind("slices-oa2d", 0) == 0;
            if (!stacks && !perspective) continue;  // orthographic planes take the ray caster's samples: the conformance suite's
            double worst = 0, worst_post = 0;
            size_t left_out = 0;
            // The trilinear stack with 127 slices over 64 layers: slices half a layer apart.
            const bool halves = std::string(method).find("/127") != std::string::npos;
            nlohmann::json mx = x;
            if (halves) mx["render"]["slices"] = 127;
            const Scene ms = scene(halves ? "slices-oa2d-trilinear" : method, mx);
            const std::vector<RayClass> clean = rays_meeting_slices(ms, vol, 1e-3, stacks);
            const double segment = std::max(longest_segment(ms, vol, f, chord), delta);
            const double slices = (halves ? 127 : stacks ? most_layers : chord / delta + 1) + 2.0;  // and the two end pieces
            const double bound = std::ldexp(1.0, -21) * (chord / delta + 2) + std::ldexp(1.0, -24) * 7 * slices;
            Image pre = render_on(ctx, ms, vol);
            nlohmann::json post_scene = mx;
            post_scene["render"]["classification"] = "post";
            Image post = render_on(ctx, scene(halves ? "slices-oa2d-trilinear" : method, post_scene), vol);
            for (size_t i = 0; i < cpu.pixels.size(); ++i) {
                const double d = std::abs(pre.pixels[i] - cpu.pixels[i]);
                const Interval chord_here = ray_path(pixel_ray(f, int(i / n) % f.width, int(i / n) / f.width), half, f.perspective);
                if (clean[i / n] == RayClass::Clean) {
                    worst = std::max(worst, d);
                    worst_post = std::max(worst_post, double(std::abs(post.pixels[i] - cpu.pixels[i])));
                } else if (!chord_here.empty()) {
                    // A chord that meets no slice, or no sample of the ray caster's, is shorter
                    // than a segment, and the one of the two that misses it errs by at most
                    // 1 - (1 - a)^segment; so may a pixel whose slices lie on a face, up to rounding.
                    left_out += i % n == 0;
                    if (clean[i / n] == RayClass::Short && i % n == 0) {
                        EXPECT_LE(chord_here.t1 - chord_here.t0, segment + 1e-3) << method << " " << projection << " pixel " << i / n
                                                                                    << ": only chords at the silhouette may be missed";
                    }
                    EXPECT_LE(d, 1 - std::pow(1 - 0.02, segment) + bound) << method << " " << projection << " pixel " << i / n;
                }
            }
            std::printf("%s, %s, constant classification: largest difference from the exact image %.3g (post-classified %.3g), "
                        "bound %.3g; %zu pixels left out\n", method, projection, worst, worst_post, bound, left_out);
            EXPECT_LE(worst, bound) << method << " " << projection;
            EXPECT_GT(worst_post, 10 * bound) << "the bound must tell the segments from the samples";
        }
    }
}

// Where pre-integration pays on the stacks: their samples are fixed at the layers, which the
// phantom preset's narrow opacity peaks fall between; the segments integrate the transfer function
// between the layers instead. Against the converged reference (raycast-cpu pre-integrated at step
// 0.125), orthographic, 64^3 phantom, 64 x 64, RMSE over RGBA. And X-ray on lung1 (128 x 128,
// against the exact integral of the trilinear field), which the box cuts through tissue: the post-
// classified stacks' samples stand for spacing / cos each and know no faces, the segments end at
// the faces. Measured on lavapipe: composite post 8.15e-2, pre-integrated 5.24e-2 (both stacks'
// methods); lit (head light) 5.81e-2 and 4.08e-2; lung1 X-ray slices-oa2d 1.67e-3 and 1.37e-4,
// slices-oa2d-trilinear 1.67e-3 and 1.35e-4. (On the phantom, which vanishes at the faces, X-ray
// gains nothing: 3.02e-3 either way.) What is left is the stacks' own field, bilinear in a layer
// and linear between layers along the ray, not the classification's sampling. Asserted: each below
// 1.25 x its measurement, and pre-integrated below post-classified.
TEST_F(SlicingPaths, ObjectAlignedPreIntegrationPays) {
    nlohmann::json ortho = {{"camera", {{"projection", "orthographic"}}}};
    struct Case {
        const char* name;
        nlohmann::json extra;
        double post_measured, pre_measured;
    };
    auto compare = [&](const Case& c, const nlohmann::json& base, const Image& converged, const Volume& vol) {
        for (const char* method : {"slices-oa2d", "slices-oa2d-trilinear"}) {
            nlohmann::json post = base, pre = base;
            post["render"] = c.extra;
            pre["render"] = c.extra;
            pre["render"]["classification"] = "pre-integrated";
            const double e_post = rmse(render_on(ctx, scene(method, post), vol), converged);
            const double e_pre = rmse(render_on(ctx, scene(method, pre), vol), converged);
            std::printf("%s %s: RMSE against the converged image, post-classified %.3g, pre-integrated %.3g\n", method, c.name,
                        e_post, e_pre);
            EXPECT_LT(e_post, 1.25 * c.post_measured) << method << " " << c.name;
            EXPECT_LT(e_pre, 1.25 * c.pre_measured) << method << " " << c.name;
            EXPECT_LT(e_pre, e_post) << method << " " << c.name;
        }
    };
    nlohmann::json fine = ortho;
    fine["render"] = {{"classification", "pre-integrated"}, {"step", 0.125}};
    Volume phantom = load_scene_volume(scene("raycast-cpu").volume);
    const nlohmann::json lit = {{"shading", {{"gradient_threshold", 1e-3}}}};
    for (const Case& c : {Case{"composite", nlohmann::json::object(), 8.15e-2, 5.24e-2}, Case{"lit", lit, 5.81e-2, 4.08e-2}}) {
        nlohmann::json r = fine;
        r["render"].merge_patch(c.extra);
        compare(c, ortho, raycast_cpu(scene("raycast-cpu", r), phantom), phantom);
    }
    const std::string lung1 = std::string(SLICECAST_SOURCE_DIR) + "/../shared/data/ct-lung1-hu/lung1_image.nrrd";
    if (!std::filesystem::exists(lung1)) GTEST_SKIP() << lung1 << " is absent (../shared/data): X-ray on CT not tested";
    nlohmann::json ct = ortho;
    ct["volume"] = {{"file", lung1}, {"phantom", nullptr}, {"size", nullptr}};
    ct["xray"] = {{"model", "water"}};
    ct["output"] = {{"width", 128}, {"height", 128}};
    ct["camera"]["distance_mm"] = nullptr;
    nlohmann::json exact = ct;
    exact["render"] = {{"mode", "xray"}, {"integration", "trilinear-exact"}, {"step", nullptr}};
    Scene es = scene("raycast-cpu", exact);
    Volume vol = load_scene_volume(es.volume);
    compare(Case{"lung1 xray", {{"mode", "xray"}}, 1.67e-3, 1.37e-4}, ct, raycast_cpu(es, vol), vol);
}

// Thesis section 3.2.2, figure 3.10: turning the view from 0 to 90 degrees, the object-aligned
// image jumps where the stack switches (45 degrees), while view-aligned slices change smoothly.
// Measure: how much the X-ray error image (method minus reference) changes from one degree to
// the next; the rotation itself cancels, the change of sampling pattern stays. (X-ray: in
// composite mode the phantom preset's narrow peaks make every degree's error large.) Measured on
// lavapipe: slices-oa2d changes most between 44 and 45 degrees, 4.19e-3 against a median of
// 1.41e-3 (2.97 times); slices-va3d changes by at most 5.4e-7 (float rounding: it takes the
// reference's samples). Asserted: for slices-oa2d the largest change lies at the switch and is
// over twice the median; for slices-va3d every change stays under 1e-5. (Against the changes one
// degree either side of 45 rather than the median, the switch does not stand out: docs/SLICING.md.)
TEST_F(SlicingPaths, StackSwitchShowsAsAJump) {
    nlohmann::json base = {{"camera", {{"projection", "orthographic"}, {"elevation_deg", 0}}},
                           {"render", {{"mode", "xray"}}}, {"output", {{"width", 48}, {"height", 48}}}};
    Volume vol = load_scene_volume(scene("raycast-cpu", base).volume);
    std::vector<Image> refs;
    Scene ref = scene("raycast-cpu", base);
    for (int az = 0; az <= 90; ++az) {
        ref.camera.azimuth_deg = az;
        refs.push_back(raycast_cpu(ref, vol));
    }
    for (const char* method : {"slices-oa2d", "slices-va3d"}) {
        SlicingGpu gpu;
        Scene s = scene(method, base);
        init_slicing(ctx, gpu, s, vol);
        std::vector<Image> errors;
        for (int az = 0; az <= 90; ++az) {
            s.camera.azimuth_deg = az;
            Image img = render_slicing(ctx, gpu, s, vol);
            for (size_t i = 0; i < img.pixels.size(); ++i) img.pixels[i] -= refs[size_t(az)].pixels[i];
            errors.push_back(img);
        }
        destroy_slicing(ctx, gpu);
        std::vector<double> steps;
        for (size_t i = 0; i + 1 < errors.size(); ++i) steps.push_back(rmse(errors[i], errors[i + 1]));
        size_t worst = size_t(std::max_element(steps.begin(), steps.end()) - steps.begin());
        std::vector<double> sorted = steps;
        std::sort(sorted.begin(), sorted.end());
        double median = sorted[sorted.size() / 2];
        std::printf("%s: largest change of the error image %.3g between %zu and %zu degrees, median %.3g\n", method,
                    steps[worst], worst, worst + 1, median);
        if (std::string(method) == "slices-oa2d") {
            EXPECT_TRUE(worst == 44 || worst == 45) << "the jump must be at the stack switch";
            EXPECT_GT(steps[worst], 2 * median);
        } else {
            EXPECT_LT(steps[worst], 1e-5);
        }
    }
}

// Sample for sample at the box faces (issue: real CT is cut by the box, the phantoms are not):
// in a volume of constant mu every sample adds exactly mu * delta to L, so L / (mu delta) counts
// the samples of each pixel. Orthographic view-aligned slices and perspective shells must take, on
// every pixel, the count raycast-gpu takes. Tolerance: L sums at most ~150 float terms, so the
// count errs by under 150 * 2^-23 * 150 = 3e-3 of a sample; a sample more or fewer moves it by 1.
// Asserted: the rounded counts are equal everywhere. (Before the fragments decided with the ray
// caster's arithmetic, the rasteriser's edge rule decided and pixels along the box edges differed.)
TEST_F(SlicingPaths, TakeTheRayCastersSamplesAtTheBoxFaces) {
    Volume vol = float_volume({37, 29, 23}, {1.1, 0.9, 1.7});
    std::ranges::fill(float_voxels(vol), 1.0f);
    // The last view is far away through a narrow field: there a near plane at a fraction of delta
    // let the far-plane clip test cut patches out of the shells (depth and w differed by less
    // than their rounding at 2000 mm).
    struct View { const char* method; const char* projection; double az, el, distance, fov; };
    const View views[] = {{"slices-va3d", "orthographic", 30, 20, 120, 30}, {"slices-va3d-clip", "orthographic", 30, 20, 120, 30},
                          {"slices-va3d", "orthographic", 0, 0, 120, 30},   {"slices-va3d", "orthographic", 90, 45, 120, 30},
                          {"shells", "perspective", 30, 20, 120, 30},       {"shells", "perspective", 200, -35, 120, 30},
                          {"shells", "perspective", 30, 20, 2000, 1.8}};
    for (const View& v : views) {
        nlohmann::json x = {{"render", {{"mode", "xray"}, {"step", 0.37}}}, {"xray", {{"mu_scale", 1.0}, {"mu_offset", 0.0}}},
                            {"camera", {{"projection", v.projection}, {"azimuth_deg", v.az}, {"elevation_deg", v.el},
                                        {"distance_mm", v.distance}, {"fov_deg", v.fov}}},
                            {"output", {{"width", 96}, {"height", 96}}}};
        Scene s = scene(v.method, x), ref = scene("raycast-gpu", x);
        double delta = sample_distance(s, vol);
        Image a = render_on(ctx, s, vol), b = render_on(ctx, ref, vol);
        int differ = 0, covered = 0;
        for (int y = 0; y < a.height; ++y)
            for (int u = 0; u < a.width; ++u) {
                long na = std::lround(a.at(u, y, 0) / delta), nb = std::lround(b.at(u, y, 0) / delta);
                differ += na != nb, covered += nb > 0;
            }
        EXPECT_GT(covered, 1000) << v.method << " az " << v.az << ": the box must fill much of the image";
        EXPECT_EQ(differ, 0) << v.method << " az " << v.az << " el " << v.el << ": pixels whose sample count differs from raycast-gpu";
    }
}

// volume.domain voxel-cells in the object-aligned stacks, on a constant volume of mu 1 seen
// orthographically along y (the stack axis): each of the n_y layers stands for a whole spacing,
// so every ray through the box has L = n_y s_y (the cells' extent, 29 x 0.9 mm) in either
// domain; the rectangles and the fragments' test cover the cells' x-z extent in voxel-cells, half
// a voxel more on each side than the centres' box. Pixels of 0.8 mm: per side, the half voxels
// (0.55 mm in x, 0.85 mm in z) hold 0 or 1 pixel centres more. Float sums of 29 terms: 1e-4.
TEST_F(SlicingPaths, ObjectAlignedStacksCoverTheVoxelCells) {
    Volume vol = float_volume({37, 29, 23}, {1.1, 0.9, 1.7});
    std::ranges::fill(float_voxels(vol), 1.0f);
    for (const char* method : {"slices-oa2d", "slices-oa2d-trilinear"}) {
        nlohmann::json x = {{"render", {{"mode", "xray"}}}, {"xray", {{"mu_scale", 1.0}, {"mu_offset", 0.0}}},
                            {"camera", {{"projection", "orthographic"}, {"azimuth_deg", 0}, {"elevation_deg", 0}, {"height_mm", 64}}},
                            {"output", {{"width", 80}, {"height", 80}}}};
        nlohmann::json cells = x;
        cells["volume"] = {{"domain", "voxel-cells"}};
        const Image a = render_on(ctx, scene(method, x), vol), b = render_on(ctx, scene(method, cells), vol);
        int hit_a = 0, hit_b = 0;
        for (int y = 0; y < a.height; ++y)
            for (int u = 0; u < a.width; ++u) {
                const double la = a.at(u, y, 0), lb = b.at(u, y, 0);
                if (la > 0) {
                    EXPECT_NEAR(la, 29 * 0.9, 1e-4) << method << " centres " << u << "," << y;
                    EXPECT_GT(lb, 0) << method << ": a pixel in the centres' box is outside the cells'";
                }
                if (lb > 0) {
                    EXPECT_NEAR(lb, 29 * 0.9, 1e-4) << method << " cells " << u << "," << y;
                }
                hit_a += la > 0, hit_b += lb > 0;
            }
        // The pixel centres inside each box (x right, z up; none lies within 0.05 mm of a face).
        auto inside = [](double hx, double hz) {
            int n = 0;
            for (int y = 0; y < 80; ++y)
                for (int u = 0; u < 80; ++u) n += std::abs((u + 0.5 - 40) * 0.8) <= hx && std::abs((40 - y - 0.5) * 0.8) <= hz;
            return n;
        };
        EXPECT_EQ(hit_a, inside(18 * 1.1, 11 * 1.7)) << method;            // 50 x 46
        EXPECT_EQ(hit_b, inside(18.5 * 1.1, 11.5 * 1.7)) << method;        // 50 x 48
    }
}

// The stack switch against its neighbours, where it shows (tools/stack-switch computes the same
// from the command line): with e(a) the X-ray error image (method minus raycast-cpu at step 1/32)
// at azimuth a, J = |e(45.5) - e(44.5)| / mean(|e(44.5) - e(43.5)|, |e(46.5) - e(45.5)|). On the
// lung1 CT, whose x and y layers (0.57 mm) are far finer than a pixel, the error changes little
// within a stack and jumps at the switch. Measured on lavapipe, 64 x 64, perspective, elevation 0:
// slices-oa2d J = 2.00, slices-va3d J = 1.13 (at 128 x 128: 1.59 and 1.06; docs/SLICING.md).
// Asserted: slices-oa2d over 1.4, slices-va3d under 1.25.
TEST_F(SlicingPaths, StackSwitchJumpsOnFineLayers) {
    const std::string lung1 = std::string(SLICECAST_SOURCE_DIR) + "/../shared/data/ct-lung1-hu/lung1_image.nrrd";
    if (!std::filesystem::exists(lung1)) GTEST_SKIP() << lung1 << " is absent (../shared/data): stack switch on CT not tested";
    nlohmann::json x = {{"volume", {{"file", lung1}, {"phantom", nullptr}, {"size", nullptr}}},
                        {"xray", {{"mu_scale", 1.9e-5}, {"mu_offset", 0.019}}},
                        {"camera", {{"elevation_deg", 0}, {"distance_mm", 900}, {"fov_deg", 30}}},
                        {"render", {{"mode", "xray"}}}, {"output", {{"width", 64}, {"height", 64}}}};
    Scene ref = scene("raycast-cpu", x);
    ref.render.step = 0.5 / 16;
    Volume vol = load_scene_volume(ref.volume);
    const double az[] = {43.5, 44.5, 45.5, 46.5};
    std::vector<Image> refs;
    for (double a : az) {
        ref.camera.azimuth_deg = a;
        refs.push_back(raycast_cpu(ref, vol));
    }
    for (const char* method : {"slices-oa2d", "slices-va3d"}) {
        Scene s = scene(method, x);
        std::vector<Image> e;
        for (int i = 0; i < 4; ++i) {
            s.camera.azimuth_deg = az[i];
            Image img = render_on(ctx, s, vol);
            for (size_t k = 0; k < img.pixels.size(); ++k) img.pixels[k] -= refs[size_t(i)].pixels[k];
            e.push_back(img);
        }
        double before = rmse(e[0], e[1]), across = rmse(e[1], e[2]), after = rmse(e[2], e[3]);
        double jump = across / ((before + after) / 2);
        std::printf("lung1 %s: change %.3g, across the switch %.3g, %.3g; J = %.3f\n", method, before, across, after, jump);
        if (std::string(method) == "slices-oa2d") EXPECT_GT(jump, 1.4);
        else EXPECT_LT(jump, 1.25);
    }
}

TEST_F(SlicingPaths, BadInputIsRefused) {
    Volume vol = load_scene_volume(scene("shells").volume);
    EXPECT_THROW(render_on(ctx, scene("shells", {{"camera", {{"projection", "orthographic"}}}}), vol), UserError);
    EXPECT_THROW(render_on(ctx, scene("slices-va3d", {{"render", {{"step", 0.001}}}}), vol), UserError) << "too many slices";
    EXPECT_THROW(scene("slices-oa2d-trilinear", {{"render", {{"slices", 0}}}}), UserError);
    EXPECT_THROW(scene("slices-oa2d-trilinear", {{"render", {{"slices", 1000000}}}}), UserError);
    EXPECT_THROW(scene("slices-va3d", {{"render", {{"slices", 10}}}}), UserError);
    EXPECT_THROW(render_on(ctx, scene("slices-va3d", {{"render", {{"jitter", true}}}}), vol), UserError);
}
