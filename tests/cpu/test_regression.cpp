// Regression: small raycast-cpu images against EXR references in tests/regression/. On failure
// the actual and difference images are written beside the test output (build/tests/regression-failures).
// Regenerate after an intended change: SLICECAST_REGENERATE=1 build/tests/slicecast_tests --gtest_filter='Modes/Regression.*'
// (tools/regenerate-references does that).
#include "cpu/formats/loaders.h"
#include "cpu/reference/raycast.h"
#include <gtest/gtest.h>
#include <cstdlib>
#include <filesystem>

using namespace sc;
namespace fs = std::filesystem;

class Regression : public ::testing::TestWithParam<const char*> {};

TEST_P(Regression, MatchesReference) {
    std::string mode = GetParam();
    nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {48, 48, 48}}}},
                        {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"distance_mm", 700}}},
                        {"render", {{"method", "raycast-cpu"}, {"mode", mode}, {"isovalue", 1.5}}},
                        {"output", {{"width", 32}, {"height", 32}}}};
    Scene s = parse_scene(j, "regression");
    Image img = raycast_cpu(s, load_scene_volume(s.volume));
    fs::path ref = fs::path(SLICECAST_SOURCE_DIR) / "tests" / "regression" / (mode + ".exr");
    if (std::getenv("SLICECAST_REGENERATE")) {
        write_exr(img, ref.string());
        GTEST_SKIP() << "regenerated " << ref;
    }
    ASSERT_TRUE(fs::exists(ref)) << ref << " missing: run tools/regenerate-references";
    Image expected = read_exr(ref.string());
    DiffResult d = diff_images(img, expected);
    // The reference is deterministic double arithmetic stored as float (2^-24 relative); 1e-5
    // allows libm's pow/exp to differ by an ulp or so between machines, nothing more.
    EXPECT_LT(d.max_abs, 1e-5) << mode << ": worst pixel (" << d.worst_x << ", " << d.worst_y << ")";
    if (d.max_abs >= 1e-5) {
        fs::create_directories("regression-failures");
        write_exr(img, "regression-failures/" + mode + ".actual.exr");
        write_exr(difference_image(img, expected), "regression-failures/" + mode + ".diff.exr");
    }
}

INSTANTIATE_TEST_SUITE_P(Modes, Regression, ::testing::Values("composite", "xray", "mip", "iso"));
