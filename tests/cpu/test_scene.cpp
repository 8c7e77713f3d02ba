// The scene file (README, "Scene"): defaults, --set overrides, and the one-line errors.
#include "cpu/error.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>

using namespace sc;

TEST(Scene, DefaultsOverridesAndErrors) {
    nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}}}};
    Scene s = parse_scene(j, "s.json", {"render.method=raycast-cpu", "camera.azimuth_deg=40", "render.mode=xray"});
    EXPECT_EQ(s.render.method, "raycast-cpu");
    EXPECT_EQ(s.camera.azimuth_deg, 40);
    EXPECT_EQ(s.render.mode, Mode::Xray);
    EXPECT_EQ(s.output.width, 512);
    // null removes a key, so its default applies; {} gives a section its defaults.
    nlohmann::json lit = {{"volume", {{"phantom", "shepp-logan"}}}, {"render", {{"shading", {{"ambient", 0.3}}}}}};
    EXPECT_TRUE(parse_scene(lit, "s.json").render.shading.composite);
    EXPECT_FALSE(parse_scene(lit, "s.json", {"render.shading=null"}).render.shading.composite);
    EXPECT_EQ(parse_scene(lit, "s.json", {"render.shading={}"}).render.shading.ambient, 0.1);
    auto message = [&](std::vector<std::string> o) {
        try {
            parse_scene(j, "s.json", o);
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(message({"render.colour=1"}), "s.json: render.colour: unknown key");
    EXPECT_EQ(message({"render.step=\"fast\""}), "s.json: render.step: must be a number");
    EXPECT_EQ(message({"camera.projection=fisheye"}).rfind("s.json: camera.projection:", 0), 0u);
    EXPECT_EQ(message({"output.height=-1"}).rfind("s.json: output.height:", 0), 0u);
    EXPECT_EQ(message({"transfer_function.points=[[0,1,1,1,2]]"}).rfind("s.json: transfer_function.points[0]:", 0), 0u);
}
