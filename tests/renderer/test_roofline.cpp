// The roofline's fetch-only diagnostic (render.diagnostic, docs/BENCHMARKS.md) measures what it
// says: exactly the samples of the rendering it stands for, each fetched (the sum of the values
// is non-zero where a ray crosses the phantom), and nothing of the rendering.
#include "cpu/formats/loaders.h"
#include "renderer/render.h"
#include <gtest/gtest.h>

using namespace sc;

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
