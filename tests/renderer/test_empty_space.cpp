// Empty-space skipping (cpu/empty_space.h) changes no sample that contributes: with it on, both
// ray casters' images are bit-identical to theirs with it off (a skipped sample adds exactly
// zero: zero opacity and associated colour in composite, zero mu in X-ray), every sample is
// either taken or skipped (pre-integration takes a few twice), and on CT cut by the box a large
// share is skipped.
#include "cpu/empty_space.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/reference/raycast.h"
#include "renderer/conformance.h"
#include "renderer/render.h"
#include <gtest/gtest.h>
#include <cstring>
#include <filesystem>

using namespace sc;

static const std::string kData = std::string(SLICECAST_SOURCE_DIR) + "/../shared/data";

namespace {

struct Frame {
    Image img;
    FrameStats stats;
};

Frame render(const Scene& s, const Volume& vol) {
    Renderer r;
    init_renderer(r, s, vol, -1);
    Frame f;
    f.img = render_frame(r, s, vol, &f.stats);
    destroy_renderer(r);
    return f;
}

// Renders `j` with and without skipping on both ray casters, raycast-gpu with its lookups per ray
// and in rounds per subgroup (render.skip_lookups; the rounds where the device has subgroup
// ballots); returns the smallest fraction skipped of the three.
double check_identical(nlohmann::json j, const std::string& what) {
    double least = 1;
    for (const char* variant : {"raycast-cpu", "ray", "subgroup"}) {
        const bool cpu = std::string(variant) == "raycast-cpu";
        const std::string method = cpu ? "raycast-cpu" : "raycast-gpu " + std::string(variant);
        j["render"]["method"] = cpu ? "raycast-cpu" : "raycast-gpu";
        j["render"].erase("skip_lookups");
        if (!cpu) j["render"]["skip_lookups"] = variant;
        j["render"]["skip_empty"] = true;
        j["render"]["skip_min_empty"] = 0;  // the skipping loop on the GPU whatever the share of empty bricks
        Scene on = parse_scene(j, what);
        j["render"]["skip_empty"] = false;
        Scene off = parse_scene(j, what);
        Volume vol = load_scene_volume(on.volume);
        Frame a, b;
        try {
            a = render(on, vol), b = render(off, vol);
        } catch (const UserError& e) {
            // Only the rounds may be refused, and only for want of subgroup ballots.
            EXPECT_EQ(std::string(variant), "subgroup") << e.what();
            EXPECT_NE(std::string(e.what()).find("subgroup ballots"), std::string::npos) << e.what();
            std::printf("%s %s: not tested: %s\n", what.c_str(), method.c_str(), e.what());
            continue;
        }
        EXPECT_EQ(std::memcmp(a.img.pixels.data(), b.img.pixels.data(), a.img.pixels.size() * sizeof(float)), 0) << what << " " << method;
        EXPECT_EQ(b.stats.skipped, 0u) << what << " " << method;
        // Early termination may end a ray before samples it would otherwise skip or take, so the
        // sum is only exact without it; every case here turns it off.
        if (on.render.integration != Integration::Sampled) {
            // The exact integrals count cells crossed and, raycast-gpu's trilinear-exact, the
            // faces its jumps pass (raycast-cpu does not skip them): no samples to balance.
            if (!cpu) {
                EXPECT_GT(a.stats.skipped, 0u) << what;
            }
        } else if (on.render.pre_integrated) {
            // Pre-integration fetches the sample before an empty cube's exit again (the front of
            // the segment out of it), at most once per brick a ray crosses, and at most
            // nx + ny + nz bricks lie on a ray.
            const glm::ivec3 bricks = (vol.dims + on.render.skip_brick - 1) / on.render.skip_brick;
            const uint64_t refetches = uint64_t(on.output.width) * on.output.height * uint64_t(bricks.x + bricks.y + bricks.z);
            EXPECT_GE(a.stats.samples + a.stats.skipped, b.stats.samples) << what << " " << method;
            EXPECT_LE(a.stats.samples + a.stats.skipped, b.stats.samples + refetches) << what << " " << method;
        } else {
            EXPECT_EQ(a.stats.samples + a.stats.skipped, b.stats.samples) << what << " " << method;
        }
        const double fraction = double(a.stats.skipped) / double(std::max<uint64_t>(1, b.stats.samples));
        least = std::min(least, fraction);
        std::printf("%s %s: %.1f%% of %.2f M samples skipped\n", what.c_str(), method.c_str(), 100 * fraction, b.stats.samples / 1e6);
    }
    return least;
}

}  // namespace

TEST(EmptySpace, PhantomImagesAreBitIdentical) {
    for (const char* mode : {"composite", "xray"})
        for (const char* cls : {"post", "pre"})
            for (const char* projection : {"perspective", "orthographic"}) {
                nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {48, 48, 48}}}},
                                    {"camera", {{"projection", projection}, {"azimuth_deg", 30}, {"elevation_deg", 20}}},
                                    {"xray", {{"mu_scale", 0.01}, {"mu_offset", 0}}},
                                    {"render", {{"mode", mode}, {"classification", cls}, {"early_termination", false}, {"skip_brick", 4}}},
                                    {"output", {{"width", 48}, {"height", 40}}}};
                std::string what = std::string("shepp-logan ") + mode + "/" + cls + " " + projection;
                EXPECT_GT(check_identical(j, what), 0.05) << what << ": the phantom's air should be skipped";
            }
}

TEST(EmptySpace, CtImagesAreBitIdentical) {
    std::string file = kData + "/ct-chest-lidc2/lidc2.nhdr";
    if (!std::filesystem::exists(file)) GTEST_SKIP() << file << " is absent (../shared/data): not tested";
    // Bone only (opacity 0 below 150 of 255), and X-ray with mu 0 in air (lidc2's air is 0).
    nlohmann::json j = {{"volume", {{"file", file}}},
                        {"transfer_function", {{"points", {{0, 0, 0, 0, 0}, {150, 1, 0.95, 0.9, 0}, {200, 1, 1, 1, 0.8}, {255, 1, 1, 1, 0.9}}}}},
                        {"xray", {{"mu_scale", 2e-4}, {"mu_offset", 0}}},
                        {"camera", {{"projection", "orthographic"}, {"azimuth_deg", 20}, {"elevation_deg", 10}}},
                        {"render", {{"early_termination", false}}},
                        {"output", {{"width", 64}, {"height", 64}}}};
    for (const char* cls : {"post", "pre"}) {
        j["render"]["classification"] = cls;
        j["render"]["mode"] = "composite";
        EXPECT_GT(check_identical(j, std::string("lidc2 bone composite/") + cls), 0.5) << "most of lidc2 is not bone";
        j["render"]["mode"] = "xray";
        check_identical(j, std::string("lidc2 xray/") + cls);
    }
    // The exact trilinear X-ray integral, in both domains: raycast-gpu jumps over the empty cubes
    // (siddon does not skip).
    j["render"]["classification"] = "post";
    for (const char* domain : {"voxel-centres", "voxel-cells"}) {
        nlohmann::json k = j;
        k["render"]["mode"] = "xray";
        k["render"]["integration"] = "trilinear-exact";
        k["volume"]["domain"] = domain;
        check_identical(k, std::string("lidc2 xray/trilinear-exact ") + domain);
    }
    // Pre-integration (whose skipping fetches a segment's front sample again where a ray leaves
    // an empty cube), and a narrow peak, transparent below and above it.
    j["render"]["mode"] = "composite";
    j["render"]["classification"] = "pre-integrated";
    // Post-classified, 91% of these samples are skipped; pre-integrated, a ray also takes the
    // sample that closes the segment into an empty cube and the one that opens the segment out
    // of it, and with lookups in rounds it samples on until the round (82% skipped). Until 24
    // December the per-ray loops skipped 50% here: under orthographic projection sample indices
    // are negative where the box lies behind a ray's origin, and a negative index had stood
    // for "not in an empty cube".
    EXPECT_GT(check_identical(j, "lidc2 bone composite/pre-integrated"), 0.75);
    j["transfer_function"] = {{"points", {{0, 0, 0, 0, 0}, {100, 1, 0.9, 0.8, 0}, {120, 1, 0.9, 0.8, 0.6}, {140, 1, 0.9, 0.8, 0}, {255, 1, 1, 1, 0}}}};
    for (const char* cls : {"post", "pre-integrated"}) {
        j["render"]["classification"] = cls;
        check_identical(j, std::string("lidc2 narrow peak composite/") + cls);
    }
}

// Every brick empty: an empty image at once, not an error; a one-brick volume renders.
TEST(EmptySpace, AllEmptyAndOneBrick) {
    nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {16, 16, 16}}}},
                        {"transfer_function", {{"points", {{0, 1, 1, 1, 0}, {1, 1, 1, 1, 0}}}}},
                        {"render", {{"method", "raycast-gpu"}, {"early_termination", false}}},
                        {"output", {{"width", 16}, {"height", 16}}}};
    Scene s = parse_scene(j, "all empty");
    Volume vol = load_scene_volume(s.volume);
    Frame f = render(s, vol);
    EXPECT_EQ(f.stats.samples, 0u);
    EXPECT_GT(f.stats.skipped, 0u);
    for (float x : f.img.pixels) ASSERT_EQ(x, 0.0f);
    j["transfer_function"] = {{"preset", "phantom"}};
    j["volume"]["size"] = {5, 5, 5};
    EXPECT_EQ(check_identical(j, "5^3 phantom, one brick"), 0.0) << "the one brick holds the phantom";
}

// The view-aligned (polygons and clipped quads) and object-aligned slices cover only the region
// that may contribute, from fewer
// fragments. The images are not bit-identical to those without: the smaller polygons interpolate
// their texture coordinates from other vertices, and a change of an ulp can move a filter weight
// by one of its 256 steps (max difference here 1e-4 composite, 3e-6 X-ray). Where the slices take
// the ray caster's samples (view-aligned, orthographic) both images must lie within the
// conformance bound of the reference; the other geometries are held by Modes/Convergence, which
// renders with skipping on.
TEST(EmptySpace, SlicesCoverOnlyTheOccupiedRegion) {
    Context ctx;
    create_context(ctx, -1, true);
    for (const char* method : {"slices-va3d", "slices-va3d-clip", "slices-oa2d", "slices-oa2d-trilinear"})
        for (const char* mode : {"composite", "xray"})
            for (const char* projection : {"perspective", "orthographic"}) {
                // Only the skull (2.0) and the values interpolated towards it contribute.
                nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {40, 40, 40}}}},
                                    {"transfer_function", {{"points", {{0, 0, 0, 0, 0}, {1.5, 0, 0, 0, 0}, {2, 1, 0.9, 0.8, 0.5}}}}},
                                    {"xray", {{"mu_scale", 0.01}, {"mu_offset", -0.015}}},
                                    {"camera", {{"projection", projection}, {"azimuth_deg", 30}, {"elevation_deg", 20}}},
                                    {"render", {{"method", method}, {"mode", mode}, {"step", 0.4}}},
                                    {"output", {{"width", 48}, {"height", 40}}}};
                std::string what = std::string(method) + " " + mode + " " + projection;
                j["render"]["skip_empty"] = true;
                Scene on = parse_scene(j, what);
                j["render"]["skip_empty"] = false;
                Scene off = parse_scene(j, what);
                Volume vol = load_scene_volume(on.volume);
                Frame a = render(on, vol), b = render(off, vol);
                EXPECT_LE(a.stats.slices, b.stats.slices) << what;
                if (b.stats.fragments) {
                    EXPECT_LT(a.stats.fragments, b.stats.fragments) << what;
                }
                double differs = 0;
                for (size_t i = 0; i < a.img.pixels.size(); ++i) differs = std::max(differs, double(std::abs(a.img.pixels[i] - b.img.pixels[i])));
                std::printf("%s: %zu of %zu slices, %llu of %llu fragments, max difference %.3g\n", what.c_str(), a.stats.slices,
                            b.stats.slices, (unsigned long long)a.stats.fragments, (unsigned long long)b.stats.fragments, differs);
                bool view_aligned = std::string(method) == "slices-va3d" || std::string(method) == "slices-va3d-clip";
                if (!view_aligned || std::string(projection) != "orthographic") continue;
                Image ref = raycast_cpu(off, vol);
                ConformanceBound bound = conformance_bound(off, vol, device_precision(ctx, off, vol));
                for (const Frame* f : {&a, &b}) {
                    ConformanceResult r;
                    compare_with_bound(f->img, ref, bound, r);
                    EXPECT_TRUE(r.passed) << what << (f == &a ? " clipped" : " full") << ": " << r.failing_pixels
                                          << " pixels beyond the bound, bias " << r.bias << " of " << r.bias_bound;
                }
            }
    destroy_context(ctx);
}
