// The roofline's fetch-only diagnostic (render.diagnostic, docs/BENCHMARKS.md) measures what it
// says: exactly the samples of the rendering it stands for, each fetched (the sum of the values
// is non-zero where a ray crosses the phantom), and nothing of the rendering. And the variants
// measured against each other there render what the default does: each passes conformance.
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "renderer/conformance.h"
#include "renderer/raycast_gpu.h"
#include "renderer/render.h"
#include "renderer/resources.h"
#include <gtest/gtest.h>
#include <cmath>
#include <filesystem>

using namespace sc;

static const std::string kData = std::string(SLICECAST_SOURCE_DIR) + "/../shared/data";

// render.volume_fetch and render.table_lookup "buffer", both "sampler", volume_fetch "image" (the
// default reads storage images on a CPU device only, glsl/volume_image.glsl), a workgroup other
// than 8x8 and both render.skip_lookups, on every raycast-gpu conformance case (the CT ones where
// ../shared/data is present): within the same per-pixel bound of the reference. The buffer fetch
// filters with float weights, finer than the sampler's subTexelPrecisionBits the bound allows
// for, so the bound holds for it a fortiori; the samplers' bound is the one device_precision gives
// where no storage image is read.
TEST(Roofline, VariantsPassConformance) {
    Context ctx;
    create_context(ctx, -1, true);
    int cases = 0;
    for (const ConformanceCase& c : conformance_cases(40, kData)) {
        if (c.scene.render.method != "raycast-gpu") continue;
        if (!c.data_file.empty() && !std::filesystem::exists(c.data_file)) continue;
        std::vector<Scene> variants;
        std::vector<std::string> names;
        for (const char* variant : {"volume_fetch", "table_lookup", "samplers", "images", "workgroup", "lookups_ray", "lookups_subgroup"}) {
            // The buffer holds the volume whole, for the sampled sum (cpu/scene.cpp and
            // cpu/sort_last.cpp refuse the rest).
            const RenderSettings& rs = c.scene.render;
            if (std::string(variant) == "volume_fetch" && (rs.brick_voxels > 0 || rs.integration != Integration::Sampled || c.parts > 1))
                continue;
            // The occupancy lookups per ray and in rounds per subgroup (render.skip_lookups), the
            // rounds where the device has subgroup ballots.
            if (std::string(variant) == "lookups_subgroup" && !ctx.subgroup_ballot) continue;
            Scene v = c.scene;
            if (std::string(variant) == "volume_fetch") v.render.volume_buffer = true;
            if (std::string(variant) == "table_lookup") v.render.table_buffer = true;
            if (std::string(variant) == "samplers") v.render.volume_sampler = v.render.table_sampler = true;
            if (std::string(variant) == "images") v.render.volume_image = true, v.render.volume_buffer = v.render.volume_sampler = false;
            if (std::string(variant) == "workgroup") v.render.workgroup = {16, 4};
            if (std::string(variant) == "lookups_ray") v.render.skip_lookups_ray = true;
            if (std::string(variant) == "lookups_subgroup") v.render.skip_lookups_subgroup = true;
            variants.push_back(v), names.push_back(variant);
        }
        const std::vector<ConformanceResult> results = run_conformance_variants(ctx, c, variants);
        for (size_t k = 0; k < results.size(); ++k) {
            const ConformanceResult& r = results[k];
            EXPECT_EQ(r.validation_errors, 0) << c.name << " " << names[k];
            EXPECT_TRUE(r.passed) << c.name << " " << names[k] << ": " << r.failing_pixels << " pixels beyond the bound, bias " << r.bias
                                  << " of " << r.bias_bound << ", flagged " << r.flagged_fraction;
        }
        ++cases;
    }
    EXPECT_GE(cases, 14) << "the phantom cases of raycast-gpu";
    destroy_context(ctx);
}

TEST(Roofline, FetchOnlyTakesTheRenderingsSamples) {
    for (const char* mode : {"composite", "xray", "mip"}) {
        nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {32, 32, 32}}}},
                            {"render", {{"method", "raycast-gpu"}, {"mode", mode}, {"early_termination", false}, {"skip_empty", false}}},
                            {"output", {{"width", 32}, {"height", 24}}}};
        Scene s = parse_scene(j, "roofline");
        j["render"]["diagnostic"] = "fetch-only";
        Scene f = parse_scene(j, "roofline");
        Volume vol = load_scene_volume(s.volume);
        FrameStats a, b;
        Renderer r;
        init_renderer(r, s, vol, -1);
        render_frame(r, s, vol, &a);
        destroy_renderer(r);
        init_renderer(r, f, vol, -1);
        Image img = render_frame(r, f, vol, &b);
        destroy_renderer(r);
        EXPECT_EQ(a.samples, b.samples) << mode;
        EXPECT_GT(b.samples, 0u) << mode;
        double sum = 0;
        for (size_t p = 0; p < size_t(img.width) * img.height; ++p) sum += img.pixels[p * img.channels.size()];
        EXPECT_GT(sum, 0.0) << mode << ": the fetched values are kept";
    }
}

// render.volume_fetch "image" reads storage images where the device has them for the volume's
// texel format and the volume is one texture (lavapipe has both R16_UNORM, with
// shaderStorageImageExtendedFormats, and R32_SFLOAT), and "auto" (the default) does so on a CPU
// device only. A brick atlas, "sampler" and "buffer" read through the sampler or the buffer, and
// pre-classified composite reads no scalar volume.
TEST(Roofline, StorageImagesWhereTheDeviceHasThem) {
    Context ctx;
    create_context(ctx, -1, true);
    bool pairs = false;  // the last volume's storage image held 8-bit pairs of x-neighbours (R8G8)
    auto images = [&](const nlohmann::json& render, const char* type) {
        nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {24, 24, 24}}}}, {"render", render},
                            {"output", {{"width", 16}, {"height", 16}}}};
        j["render"]["method"] = "raycast-gpu";
        Scene s = parse_scene(j, "storage images");
        Volume vol = load_scene_volume(s.volume);
        if (std::string(type) == "uint16") {  // the phantom kept as 16-bit integers, as a CT is
            std::vector<uint16_t> v(voxel_count(vol));
            for (size_t i = 0; i < v.size(); ++i) v[i] = uint16_t(std::lround(voxel_value(vol, i) * 1000.0));
            vol.voxels = Voxels<uint16_t>(std::move(v));
            vol.scale = 1e-3;
        }
        if (std::string(type) == "uint8") {  // and as 8-bit integers, as lidc2 is
            std::vector<uint8_t> v(voxel_count(vol));
            for (size_t i = 0; i < v.size(); ++i) v[i] = uint8_t(std::lround(voxel_value(vol, i) * 200.0));
            vol.voxels = Voxels<uint8_t>(std::move(v));
            vol.scale = 1.0 / 200.0;
        }
        RaycastGpu gpu;
        init_raycast_gpu(ctx, gpu, s, vol);
        render_raycast_gpu(ctx, gpu, s, vol);
        const bool r = gpu.tex.images;
        pairs = gpu.tex.scalar.pairs;
        destroy_raycast_gpu(ctx, gpu);
        return r;
    };
    const bool r16 = ctx.image_extended_formats && supports_storage_image(ctx, VK_FORMAT_R16_UNORM);
    const bool rg8 = ctx.image_extended_formats && supports_storage_image(ctx, VK_FORMAT_R8G8_UNORM);
    const bool cpu = ctx.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    const nlohmann::json image = {{"volume_fetch", "image"}};
    EXPECT_TRUE(images(image, "float32")) << "R32_SFLOAT storage images are required of every device";
    EXPECT_EQ(images(image, "uint16"), r16);
    EXPECT_EQ(images({{"volume_fetch", "image"}, {"mode", "xray"}, {"integration", "siddon"}}, "uint16"), r16);
    EXPECT_EQ(images(nlohmann::json::object(), "float32"), cpu);
    EXPECT_EQ(images({{"mode", "xray"}, {"integration", "siddon"}}, "uint16"), cpu && r16);
    EXPECT_EQ(images(image, "uint8"), r16);
    EXPECT_EQ(pairs, r16 && rg8) << "an 8-bit volume's storage image holds pairs where the device has R8G8 storage images";
    EXPECT_FALSE(images({{"volume_fetch", "sampler"}}, "uint8"));
    EXPECT_FALSE(pairs);
    EXPECT_FALSE(images({{"volume_fetch", "sampler"}}, "float32"));
    EXPECT_FALSE(images({{"volume_fetch", "buffer"}}, "float32"));
    EXPECT_FALSE(images({{"volume_fetch", "image"}, {"brick_voxels", 8}}, "float32"));
    EXPECT_FALSE(images({{"volume_fetch", "image"}, {"classification", "pre"}}, "float32"));
    EXPECT_EQ(ctx.validation_errors.load(), 0);
    destroy_context(ctx);
}

// render.skip_lookups: which pipelines look up the occupancy in rounds per subgroup (the
// SC_SKIP_ROUNDS variants): "auto" on a CPU device with subgroup ballots, "subgroup" wherever the
// device has them (refused in one line where not), "ray" never; validation on.
TEST(Roofline, LookupRoundsWhereTheDeviceHasBallots) {
    Context ctx;
    create_context(ctx, -1, true);
    auto rounds = [&](const nlohmann::json& render) {
        nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {24, 24, 24}}}}, {"render", render},
                            {"output", {{"width", 16}, {"height", 16}}}};
        j["render"]["method"] = "raycast-gpu";
        Scene s = parse_scene(j, "lookup rounds");
        Volume vol = load_scene_volume(s.volume);
        RaycastGpu gpu;
        init_raycast_gpu(ctx, gpu, s, vol);
        render_raycast_gpu(ctx, gpu, s, vol);
        const bool r = gpu.rounds;
        destroy_raycast_gpu(ctx, gpu);
        return r;
    };
    const bool cpu = ctx.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU;
    EXPECT_EQ(rounds(nlohmann::json::object()), cpu && ctx.subgroup_ballot);
    EXPECT_EQ(rounds({{"mode", "xray"}}), cpu && ctx.subgroup_ballot);
    EXPECT_FALSE(rounds({{"skip_lookups", "ray"}}));
    if (ctx.subgroup_ballot) {
        EXPECT_TRUE(rounds({{"skip_lookups", "subgroup"}}));
    } else {
        EXPECT_THROW(rounds({{"skip_lookups", "subgroup"}}), UserError);
    }
    EXPECT_EQ(ctx.validation_errors.load(), 0);
    destroy_context(ctx);
}
