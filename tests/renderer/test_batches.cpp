// render.batch: poses of one scene rendered several per dispatch and read-back
// (renderer/raycast_gpu.cpp) give the images they give one by one, bit for bit.
#include "cpu/formats/loaders.h"
#include "renderer/render.h"
#include <gtest/gtest.h>

using namespace sc;
using nlohmann::json;

namespace {

// Seven poses: one full batch of five and a partial one of two.
std::vector<Scene> poses(const json& j, const std::string& key) {
    std::vector<Scene> out;
    for (int i = 0; i < 7; ++i) out.push_back(parse_scene(j, "batch", {"camera." + key + "=" + std::to_string(17 + 51 * i)}));
    return out;
}

void expect_batches_equal_single_frames(const json& j, const std::string& key) {
    std::vector<Scene> one = poses(j, key), five = poses(j, key);
    for (Scene& s : five) s.render.batch = 5;
    const Volume vol = load_scene_volume(one[0].volume);
    Renderer single, batched;
    init_renderer(single, one[0], vol, -1);
    init_renderer(batched, five[0], vol, -1);
    ASSERT_EQ(batch_size(batched), 5);
    std::vector<FrameStats> stats;
    const std::vector<Image> got = render_frames(batched, five, vol, &stats);
    ASSERT_EQ(got.size(), 7u);
    ASSERT_EQ(stats.size(), 7u);
    for (size_t i = 0; i < 7; ++i) {
        FrameStats fs;
        const Image want = render_frame(single, one[i], vol, &fs);
        EXPECT_EQ(got[i].pixels, want.pixels) << j.dump() << " pose " << i;
        EXPECT_EQ(stats[i].samples, fs.samples) << "pose " << i;
        EXPECT_EQ(stats[i].skipped, fs.skipped) << "pose " << i;
    }
    // Distinct poses, distinct images: the batch did not render one camera seven times.
    EXPECT_NE(got[0].pixels, got[1].pixels);
    EXPECT_NE(got[5].pixels, got[6].pixels);
    EXPECT_EQ(single.ctx.validation_errors, 0);
    EXPECT_EQ(batched.ctx.validation_errors, 0);
    destroy_renderer(single);
    destroy_renderer(batched);
}

const json kPhantom = {{"volume", {{"phantom", "shepp-logan"}, {"size", {40, 40, 40}}}},
                       {"render", {{"method", "raycast-gpu"}, {"step", 0.5}}},
                       {"output", {{"width", 36}, {"height", 28}}}};

}  // namespace

// Composite with jitter (the hash of the pixel index within its frame) and empty-space skipping,
// orbit camera; X-ray, orthographic; siddon from a C-arm, whose poses are primary angles.
TEST(Batches, FramesEqualTheirSingleRenders) {
    json composite = kPhantom;
    composite["render"]["jitter"] = true;
    composite["render"]["seed"] = 3;
    expect_batches_equal_single_frames(composite, "azimuth_deg");
    json xray = kPhantom;
    xray["render"]["mode"] = "xray";
    xray["camera"] = {{"projection", "orthographic"}, {"elevation_deg", 20}};
    expect_batches_equal_single_frames(xray, "azimuth_deg");
    json carm = kPhantom;
    carm["render"] = {{"method", "raycast-gpu"}, {"mode", "xray"}, {"integration", "siddon"}};
    carm["camera"] = {{"projection", "detector"}, {"source_to_detector_mm", 900}, {"source_to_isocenter_mm", 600},
                      {"detector", {{"pixels", {36, 28}}, {"spacing_mm", {16, 16}}}}, {"secondary_deg", 10}};
    expect_batches_equal_single_frames(carm, "primary_deg");
}
