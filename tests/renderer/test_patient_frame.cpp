// volume.frame "patient" (docs/FORMATS.md, "The patient frame"): a volume stored rotated renders,
// by every method, what the same voxels stored axis-aligned render under the same camera in the
// same world. The rotated copy holds the aligned voxels reordered through a signed permutation
// of the axes (a rotation by quarter turns, and one with a reflection), so both describe exactly
// the same field in the patient frame, and the comparison needs no resampling.
#include "cpu/camera.h"
#include "cpu/formats/loaders.h"
#include "cpu/geometry.h"
#include "cpu/phantom.h"
#include "cpu/reference/bounds.h"
#include "cpu/reference/raycast.h"
#include "renderer/conformance.h"
#include "renderer/render.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;

namespace {

// Axis a of the stored copy runs along world axis perm[a], in the direction sign[a].
struct SignedPermutation {
    glm::ivec3 perm;
    glm::ivec3 sign;
};

// The aligned volume's voxels stored along the permuted axes, with its patient frame.
Volume permuted(const Volume& aligned, const SignedPermutation& p) {
    glm::ivec3 dims;
    glm::dvec3 spacing;
    glm::dmat3 direction(0.0);
    for (int a = 0; a < 3; ++a) {
        dims[a] = aligned.dims[p.perm[a]];
        spacing[a] = aligned.spacing[p.perm[a]];
        direction[a][p.perm[a]] = p.sign[a];
    }
    Volume v = float_volume(dims, spacing);
    std::span<float> out = float_voxels(v);
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) {
                const glm::ivec3 idx(i, j, k);
                glm::ivec3 src;
                for (int a = 0; a < 3; ++a) src[p.perm[a]] = p.sign[a] > 0 ? idx[a] : dims[a] - 1 - idx[a];
                out[voxel_index(v, i, j, k)] = float(voxel(aligned, src.x, src.y, src.z));
            }
    v.direction = direction;
    v.centre = aligned.centre;
    return v;
}

// One frame through the renderer the CLI uses; `r` keeps its Vulkan context from one method to
// the next (init_renderer frees the last method's objects), as `bench --vary` does.
Image render(Renderer& r, const Scene& s, const Volume& vol) {
    init_renderer(r, s, vol, -1);
    return render_frame(r, s, vol);
}

Image render(const Scene& s, const Volume& vol) {
    Renderer r;
    Image img = render(r, s, vol);
    destroy_renderer(r);
    return img;
}

double max_difference(const Image& a, const Image& b) {
    double d = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) d = std::max(d, double(std::abs(a.pixels[i] - b.pixels[i])));
    return d;
}

double rmse(const Image& a, const Image& b) {
    double sum = 0;
    for (size_t i = 0; i < a.pixels.size(); ++i) sum += double(a.pixels[i] - b.pixels[i]) * double(a.pixels[i] - b.pixels[i]);
    return std::sqrt(sum / double(std::max<size_t>(1, a.pixels.size())));
}

}  // namespace

TEST(PatientFrame, RotatedVolumeRendersLikeTheAlignedOne) {
    // Non-cubic, anisotropic (spacing 256 / (n - 1) per axis), centred away from the origin.
    Volume aligned = make_phantom("shepp-logan", {36, 28, 22}, 256.0);
    aligned.centre = {40, -25, 310};
    const SignedPermutation rotation{{1, 2, 0}, {1, -1, -1}};  // det +1: a rotation
    const SignedPermutation reflection{{2, 0, 1}, {-1, 1, 1}};  // det -1: a rotation and a reflection
    Context ctx;
    create_context(ctx, -1, true);
    Renderer r;
    for (int turn = 0; turn < 2; ++turn) {
        const Volume stored = permuted(aligned, turn == 0 ? rotation : reflection);
        const std::string which = turn == 0 ? "rotation" : "reflection";
        for (const char* mode : {"composite", "xray"})
            for (const char* projection : {"perspective", "orthographic"}) {
                nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}, {"frame", "patient"}}},
                                    {"camera", {{"projection", projection}, {"azimuth_deg", 30}, {"elevation_deg", 20}}},
                                    {"render", {{"mode", mode}, {"step", 0.4}, {"early_termination", false}}},
                                    {"output", {{"width", 40}, {"height", 32}}}};
                const bool ortho = std::string(projection) == "orthographic";
                for (const char* method : {"raycast-cpu", "raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells", "slices-oa2d",
                                           "slices-oa2d-trilinear"}) {
                    const std::string m = method, what = which + " " + mode + " " + projection + " " + m;
                    if (m == "shells" && ortho) continue;  // shells need a perspective camera
                    j["render"]["method"] = method;
                    const Scene s = parse_scene(j, what);
                    const Image image = render(r, s, stored), same = render(r, s, aligned);
                    const double differs = max_difference(image, same);
                    std::printf("%s: max difference %.3g\n", what.c_str(), differs);
                    if (m == "raycast-cpu") {
                        // The reference in double, stored as float: the two differ only by the double
                        // rounding of the index maps (about 1e-13), far below a float ulp of 1 (1.2e-7);
                        // the box face's sample decisions agree to within it too on a phantom that
                        // vanishes there.
                        EXPECT_LE(differs, 2.4e-7) << what;
                        continue;
                    }
                    const bool ray_samples = m != "slices-oa2d" && m != "slices-oa2d-trilinear" && !(m.rfind("slices-va3d", 0) == 0 && !ortho);
                    if (ray_samples) {
                        // The paths that take the ray caster's samples: within the conformance bound
                        // of the aligned volume's reference, as in the conformance suite.
                        const Image ref = raycast_cpu(s, aligned);
                        ConformanceResult result;
                        compare_with_bound(image, ref, conformance_bound(s, aligned, device_precision(ctx, s, aligned)), result);
                        EXPECT_TRUE(result.passed) << what << ": " << result.failing_pixels << " pixels beyond the bound, bias " << result.bias
                                                   << " of " << result.bias_bound << ", worst err/bound " << result.worst_ratio;
                        continue;
                    }
                    // The object-aligned stacks (voxel layers) and view-aligned planes under
                    // perspective sample elsewhere than the ray caster, and this project has no
                    // per-pixel bound for them (docs/CONFORMANCE.md): the two images must agree far
                    // better than the stored copy rendered without its frame (the centred frame,
                    // where it lies turned) agrees with the aligned one, by at least 20 times in RMSE.
                    // Measured: RMSE 7e-6 to 2.5e-5 (composite) and 1.4e-7 to 3e-7 (X-ray) against 0.10 to 0.17.
                    Scene centred = s;
                    centred.volume.patient_frame = centred.camera.patient_frame = false;
                    const double wrong = rmse(render(r, centred, stored), render(r, centred, aligned));
                    std::printf("%s: RMSE %.3g, without the frame %.3g\n", what.c_str(), rmse(image, same), wrong);
                    EXPECT_LT(20 * rmse(image, same), wrong) << what << ": RMSE " << rmse(image, same) << " against " << wrong;
                }
            }
    }
    destroy_renderer(r);
    destroy_context(ctx);
}

// The default frame ignores the orientation: the stored copy renders axis-aligned, so a rotated
// one differs from the aligned volume's image (the test above would pass with the frame unused).
TEST(PatientFrame, CentredFrameIgnoresTheOrientation) {
    Volume aligned = make_phantom("shepp-logan", {36, 28, 22}, 256.0);
    const Volume stored = permuted(aligned, {{1, 2, 0}, {1, -1, -1}});
    nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}}},
                        {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}}},
                        {"render", {{"method", "raycast-cpu"}, {"mode", "xray"}, {"step", 0.4}}},
                        {"output", {{"width", 40}, {"height", 32}}}};
    Scene s = parse_scene(j, "centred");
    EXPECT_GT(max_difference(render(s, stored), render(s, aligned)), 0.05);
    j["volume"]["frame"] = "patient";
    s = parse_scene(j, "patient");
    EXPECT_LE(max_difference(render(s, stored), render(s, aligned)), 2.4e-7);
}
