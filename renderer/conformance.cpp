#include "renderer/conformance.h"
#include "cpu/reference/bounds.h"
#include "cpu/camera.h"
#include "cpu/formats/loaders.h"
#include "cpu/reference/raycast.h"
#include "renderer/render.h"
#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>

namespace sc {

namespace {
using nlohmann::json;

json shepp_logan() {
    return {{"volume", {{"phantom", "shepp-logan"}, {"size", {64, 64, 64}}}},
            {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}, {"distance_mm", 700}}},
            {"render", {{"step", 0.5}, {"early_termination", false}, {"isovalue", 1.5}}}};
}

json marschner_lobb() {
    return {{"volume", {{"phantom", "marschner-lobb"}, {"size", {41, 41, 41}}}},
            {"camera", {{"azimuth_deg", 35}, {"elevation_deg", 25}, {"distance_mm", 650}}},
            {"render", {{"step", 0.5}, {"early_termination", false}, {"isovalue", 0.5}}}};
}

// Shared CT volumes whose tissue is cut by the box: the body fills the z faces of both, so the
// first and last samples of most rays read tissue, where the phantoms are empty. Iso-surfaces are
// bone: on lung1 under perspective a soft-tissue isovalue (-400 to 400 HU) leaves 6-10% of the
// pixels within rounding of a crossing (noisy tissue near the isovalue, 940 mm from the eye),
// more than a case may exclude (kMaxFlaggedFraction); 700 HU leaves 3.2%.
struct CtVolume {
    const char* name;
    const char* file;  // under the shared data folder
    json transfer_function, xray;
    double isovalue;
    double gradient_threshold;  // render.shading: above the noise in air (value per mm)
};
// render.shading's threshold on the phantoms: above their flat insides, whose float gradient is rounding.
constexpr double kPhantomGradientThreshold = 1e-3;
const CtVolume kCtVolumes[] = {
    {"lung1", "ct-lung1-hu/lung1_image.nrrd", {{"preset", "ct-soft-tissue"}}, {{"mu_scale", 1.9e-5}, {"mu_offset", 0.019}}, 700, 20},
    // lidc2 is rescaled to 8 bits (air 0, soft tissue about 90..110, bone above 150).
    {"lidc2", "ct-chest-lidc2/lidc2.nhdr",
     {{"points", {{0, 0, 0, 0, 0}, {60, 0, 0, 0, 0}, {95, 0.8, 0.5, 0.4, 0.05}, {150, 1, 0.95, 0.9, 0.6}, {255, 1, 1, 1, 0.9}}}},
     {{"mu_scale", 2e-4}, {"mu_offset", 0}}, 120, 2},
};

// An absolute path: a relative one would be read relative to the case's name.
std::string data_path(const std::string& data_dir, const char* file) {
    return (std::filesystem::absolute(data_dir) / file).lexically_normal().string();
}

json ct(const CtVolume& v, const std::string& data_dir) {
    return {{"volume", {{"file", data_path(data_dir, v.file)}}},
            {"transfer_function", v.transfer_function},
            {"xray", v.xray},
            {"camera", {{"azimuth_deg", 30}, {"elevation_deg", 20}}},
            {"render", {{"step", 0.5}, {"early_termination", false}, {"isovalue", v.isovalue}}}};
}

// Adds one case: the method, its name after the method, the scene (output set here).
using AddCase = std::function<ConformanceCase&(const std::string& method, const std::string& name, json j)>;

void add_bricked_cases(const AddCase& add, const std::string& data_dir) {
    json j;
    ConformanceCase* last = nullptr;
    // Bricked volumes (render.brick_voxels, cpu/brick_atlas.h): bricks of 7 cells, which divide no
    // side, so every ray crosses brick faces and the last brick on each axis is cut short; the
    // empty bricks share one slot. Every mode on the phantoms, and on CT: lit (its neighbours of
    // contributing bricks kept), pre-integrated (every brick kept) and the exact X-ray integral
    // (voxels read by index).
    for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells"}) {
        const bool va3d = std::string(method).rfind("slices-va3d", 0) == 0;
        for (const char* mode : {"composite", "xray", "mip", "iso"})
            for (const char* cls : {"post", "pre"}) {
                const bool iso = std::string(mode) == "iso";
                j = iso ? marschner_lobb() : shepp_logan();
                j["render"]["mode"] = mode;
                j["render"]["classification"] = cls;
                j["render"]["brick_voxels"] = 7;
                if (va3d) j["camera"]["projection"] = "orthographic";
                last = &add(method, std::string(mode) + "/" + cls + " bricked (" + (iso ? "marschner-lobb" : "shepp-logan") + ")", j);
            }
        for (int v = 0; v < 2; ++v) {
            j = ct(kCtVolumes[v], data_dir);
            j["render"]["brick_voxels"] = 16;
            j["render"]["shading"] = {{"gradient_threshold", kCtVolumes[v].gradient_threshold}};
            if (va3d) j["camera"]["projection"] = "orthographic";
            last = &add(method, std::string("composite/post shaded bricked (") + kCtVolumes[v].name + ")", j);
            last->data_file = data_path(data_dir, kCtVolumes[v].file);
        }
    }
    for (const char* integration : {"sampled", "siddon", "trilinear-exact"}) {
        j = ct(kCtVolumes[1], data_dir);
        j["render"]["mode"] = "xray";
        j["render"]["integration"] = integration;
        j["render"]["brick_voxels"] = 16;
        last = &add("raycast-gpu", std::string("xray/post ") + integration + " bricked (lidc2)", j);
        last->data_file = data_path(data_dir, kCtVolumes[1].file);
    }
    // Bricked because the whole volume (lidc2: 16.6 MiB as 16-bit texels) is over the scene's
    // memory: the brick size chosen (renderer/volume_textures.h, plan_bricks), the air's bricks shared.
    j = ct(kCtVolumes[1], data_dir);
    j["render"]["device_memory_mb"] = 12;
    last = &add("raycast-gpu", "composite/post bricked to fit render.device_memory_mb (lidc2)", j);
    last->data_file = data_path(data_dir, kCtVolumes[1].file);
    j = ct(kCtVolumes[0], data_dir);
    j["render"]["classification"] = "pre-integrated";
    j["render"]["brick_voxels"] = 16;
    last = &add("raycast-gpu", "composite/pre-integrated bricked (lung1)", j);
    last->data_file = data_path(data_dir, kCtVolumes[0].file);
}

void add_sort_last_cases(const AddCase& add, const std::string& data_dir) {
    json j;
    ConformanceCase* last = nullptr;
    // Sort-last in 2 and 3 parts (cpu/sort_last->h): each slab's samples from its own bricks, the
    // parts composited in each ray's order; composite (lit on CT), X-ray and MIP, orthographic and
    // under perspective, where rays cross the slabs both ways. (The parts render without early
    // termination, cpu/sort_last->h, so the cases have none.)
    for (int parts : {2, 3}) {
        for (const char* mode : {"composite", "xray", "mip"})
            for (const char* projection : {"orthographic", "perspective"}) {
                j = shepp_logan();
                j["render"]["mode"] = mode;
                j["camera"]["projection"] = projection;
                if (std::string(projection) == "perspective") {
                    // The eye inside the volume's middle third along x (the split axis): rays
                    // cross the 3 parts' slabs one way left of it and the other way right of it.
                    j["camera"]["azimuth_deg"] = 0;
                    j["camera"]["distance_mm"] = 40;
                    j["camera"]["fov_deg"] = 70;
                }
                last = &add("raycast-gpu", std::string(mode) + "/post sort-last " + std::to_string(parts) + " parts, " + projection + " (shepp-logan)", j);
                last->parts = parts;
            }
        for (int v = 0; v < 2; ++v) {
            j = ct(kCtVolumes[v], data_dir);
            j["render"]["shading"] = {{"gradient_threshold", kCtVolumes[v].gradient_threshold}};
            last = &add("raycast-gpu", std::string("composite/post shaded sort-last ") + std::to_string(parts) + " parts (" + kCtVolumes[v].name + ")", j);
            last->data_file = data_path(data_dir, kCtVolumes[v].file);
            last->parts = parts;
        }
    }
}

}  // namespace

std::vector<ConformanceCase> conformance_cases(int n, const std::string& data_dir) {
    std::vector<ConformanceCase> cases;
    auto add = [&](const std::string& method, const std::string& name, json j) -> ConformanceCase& {
        j["output"] = {{"width", n}, {"height", n}, {"file", "out/conformance.exr"}};
        j["render"]["method"] = method;
        std::string full = method + " " + name;
        cases.push_back({full, parse_scene(j, "conformance:" + full)});
        return cases.back();
    };
    // Every mode and classification, for each path that samples where the ray caster does:
    // view-aligned slices under orthographic projection, shells under perspective.
    for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells"})
        for (const char* mode : {"composite", "xray", "mip", "iso"})
            for (const char* cls : {"post", "pre"}) {
                bool iso = std::string(mode) == "iso";
                json j = iso ? marschner_lobb() : shepp_logan();
                j["render"]["mode"] = mode;
                j["render"]["classification"] = cls;
                if (std::string(method).rfind("slices-va3d", 0) == 0) j["camera"]["projection"] = "orthographic";
                add(method, std::string(mode) + "/" + cls + (iso ? " (marschner-lobb)" : " (shepp-logan)"), j);
            }
    json j = shepp_logan();
    j["render"]["early_termination"] = true;
    add("raycast-gpu", "composite/post early-termination", j);
    j = shepp_logan();
    j["camera"]["projection"] = "orthographic";
    j["render"]["mode"] = "xray";
    add("raycast-gpu", "xray/post orthographic", j);
    j = marschner_lobb();
    j["render"]["mode"] = "composite";
    j["render"]["filter"] = "nearest";
    add("raycast-gpu", "composite/post nearest (marschner-lobb)", j);
    j["camera"]["projection"] = "orthographic";
    add("slices-va3d", "composite/post nearest (marschner-lobb)", j);
    j = shepp_logan();
    j["camera"]["distance_mm"] = 40;  // inside the box: rays start at the eye
    j["camera"]["fov_deg"] = 70;
    for (const char* method : {"raycast-gpu", "shells"})
        for (const char* mode : {"composite", "xray"}) {
            j["render"]["mode"] = mode;
            add(method, std::string(mode) + "/post camera inside the volume", j);
        }
    j = shepp_logan();
    j["render"]["jitter"] = true;
    j["render"]["seed"] = 7;
    add("raycast-gpu", "composite/post jittered", j);
    // A C-arm view (camera.projection "detector", principal point off the centre, non-square
    // pixels) and a projection matrix with skew, which no orbit camera gives: the ray caster's
    // lens vectors (cpu/camera.h) in float against the reference's in double.
    const json carm = {{"projection", "detector"}, {"source_to_detector_mm", 1000}, {"source_to_isocenter_mm", 700},
                       {"detector", {{"pixels", {n, n}}, {"spacing_mm", {700.0 / n, 640.0 / n}}, {"offset_mm", {40, -25}}}},
                       {"primary_deg", 35}, {"secondary_deg", 20}};
    // Shells too: spheres round any pinhole sample its rays where the ray caster does.
    for (const char* method : {"raycast-gpu", "shells"})
        for (const char* mode : {"composite", "xray"}) {
            j = shepp_logan();
            j["camera"] = carm;
            j["render"]["mode"] = mode;
            add(method, std::string(mode) + "/post detector", j);
        }
    {
        Camera cam = parse_scene({{"volume", {{"phantom", "shepp-logan"}}}, {"camera", carm}}, "conformance").camera;
        cam.primary_deg = -50, cam.secondary_deg = -10;
        glm::dmat4x3 P = detector_matrix(cam, Volume{});
        for (int k = 0; k < 4; ++k) P[k][0] += 0.1 * P[k][1];  // u' = u + 0.1 v: a skewed pixel grid
        json rows = json::array();
        for (int r = 0; r < 3; ++r) rows.push_back({P[0][r], P[1][r], P[2][r], P[3][r]});
        j = shepp_logan();
        j["camera"] = {{"projection", "matrix"}, {"matrix", rows}};
        j["render"]["mode"] = "xray";
        add("raycast-gpu", "xray/post matrix with skew", j);
        add("shells", "xray/post matrix with skew", j);
    }
    // Views along an axis and exactly through a corner of the box, where slice polygons degenerate.
    // Step 0.4: 31.5 / 0.4 is no integer, so the box faces are not sample planes (with step 0.5
    // they would be, and every ray's first and last sample would hang on rounding).
    j = shepp_logan();
    j["camera"]["projection"] = "orthographic";
    j["render"]["step"] = 0.4;
    for (const char* method : {"slices-va3d", "slices-va3d-clip"}) {
        j["camera"]["azimuth_deg"] = 0, j["camera"]["elevation_deg"] = 0;
        add(method, "composite/post along the y axis", j);
        j["camera"]["azimuth_deg"] = 45, j["camera"]["elevation_deg"] = std::atan(1 / std::sqrt(2.0)) * 180 / M_PI;
        add(method, "composite/post through a corner", j);
    }
    // Real CT, cut by the box: every path that samples where the ray caster does, every mode and
    // classification. Skipped where the shared data is absent.
    for (const CtVolume& v : kCtVolumes)
        for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells"})
            for (const char* mode : {"composite", "xray", "mip", "iso"})
                for (const char* cls : {"post", "pre"}) {
                    j = ct(v, data_dir);
                    j["render"]["mode"] = mode;
                    j["render"]["classification"] = cls;
                    if (std::string(method).rfind("slices-va3d", 0) == 0) j["camera"]["projection"] = "orthographic";
                    add(method, std::string(mode) + "/" + cls + " (" + v.name + ")", j);
                    cases.back().data_file = data_path(data_dir, v.file);
                }
    for (const CtVolume& v : kCtVolumes) {
        j = ct(v, data_dir);
        j["camera"] = carm;
        j["render"]["mode"] = "xray";
        for (const char* method : {"raycast-gpu", "shells"}) {
            add(method, "xray/post detector (" + std::string(v.name) + ")", j);
            cases.back().data_file = data_path(data_dir, v.file);
        }
    }
    // volume.domain voxel-cells on CT cut by the box (the phantoms vanish at the faces, where the
    // half voxel past the centres would not show): every path that samples where the ray caster does.
    for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells"})
        for (const char* mode : {"composite", "xray"}) {
            j = ct(kCtVolumes[1], data_dir);
            j["volume"]["domain"] = "voxel-cells";
            j["render"]["mode"] = mode;
            if (std::string(method).rfind("slices-va3d", 0) == 0) j["camera"]["projection"] = "orthographic";
            add(method, std::string(mode) + "/post voxel-cells (lidc2)", j);
            cases.back().data_file = data_path(data_dir, kCtVolumes[1].file);
        }
    // xray.model water-bone on the CT in Hounsfield units: the sampled sum through mu's knee at 0 HU.
    for (const char* cls : {"post", "pre"}) {
        j = ct(kCtVolumes[0], data_dir);
        j["xray"] = {{"model", "water-bone"}, {"energy_kev", 40}, {"ct_energy_kev", 70}};
        j["render"]["mode"] = "xray";
        j["render"]["classification"] = cls;
        add("raycast-gpu", std::string("xray/") + cls + " water-bone (lung1)", j);
        cases.back().data_file = data_path(data_dir, kCtVolumes[0].file);
    }
    // Pre-integrated classification (cpu/preintegration.h): the same table on both sides, the
    // composite with and without early termination, X-ray through mu's clamp and knee; the
    // phantom and CT cut by the box, empty bricks skipped (the default).
    // The slicing paths that take the ray caster's samples too: each fragment its segment.
    for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells"})
        for (const char* mode : {"composite", "xray"}) {
            const bool va3d = std::string(method).rfind("slices-va3d", 0) == 0;
            j = shepp_logan();
            j["render"]["mode"] = mode;
            j["render"]["classification"] = "pre-integrated";
            if (va3d) j["camera"]["projection"] = "orthographic";
            add(method, std::string(mode) + "/pre-integrated (shepp-logan)", j);
            for (const CtVolume& v : kCtVolumes) {
                j = ct(v, data_dir);
                j["render"]["mode"] = mode;
                j["render"]["classification"] = "pre-integrated";
                if (va3d) j["camera"]["projection"] = "orthographic";
                if (std::string(mode) == "xray" && std::string(v.name) == "lung1") j["xray"] = {{"model", "water-bone"}};  // HU
                add(method, std::string(mode) + "/pre-integrated (" + v.name + ")", j);
                cases.back().data_file = data_path(data_dir, v.file);
            }
        }
    // Gradient shading of composite samples (render.shading, cpu/field.h): post and pre on the
    // phantoms (Marschner-Lobb smooth, where the bound on the gradient is tight; Shepp-Logan's
    // steps) and on CT cut by the box, for every path that takes the ray caster's samples, and
    // on raycast-gpu the gradient opacity with a threshold.
    for (const char* method : {"raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells"}) {
        const bool va3d = std::string(method).rfind("slices-va3d", 0) == 0;
        for (const char* cls : {"post", "pre"})
            for (bool smooth : {false, true}) {
                j = smooth ? marschner_lobb() : shepp_logan();
                j["render"]["mode"] = "composite";
                j["render"]["classification"] = cls;
                j["render"]["shading"] = {{"gradient_threshold", kPhantomGradientThreshold}};
                if (va3d) j["camera"]["projection"] = "orthographic";
                add(method, std::string("composite/") + cls + " shaded (" + (smooth ? "marschner-lobb" : "shepp-logan") + ")", j);
            }
        for (const CtVolume& v : kCtVolumes) {
            j = ct(v, data_dir);
            const bool hu = std::string(v.name) == "lung1";
            j["render"]["classification"] = hu ? "pre" : "post";
            j["render"]["shading"] = {{"gradient_threshold", v.gradient_threshold}};
            if (va3d) j["camera"]["projection"] = "orthographic";
            add(method, std::string("composite/") + (hu ? "pre" : "post") + " shaded (" + v.name + ")", j);
            cases.back().data_file = data_path(data_dir, v.file);
        }
    }
    // The shader filtering the volume itself (render.volume_fetch buffer): float weights instead
    // of the sampler's 8 bits, so the bound on the gradient, and on the lighting, is tighter.
    for (int v = -2; v < 2; ++v) {
        j = v == -2 ? shepp_logan() : v == -1 ? marschner_lobb() : ct(kCtVolumes[v], data_dir);
        j["render"]["mode"] = "composite";
        j["render"]["volume_fetch"] = "buffer";
        j["render"]["shading"] = {{"gradient_threshold", v < 0 ? kPhantomGradientThreshold : kCtVolumes[v].gradient_threshold}};
        add("raycast-gpu", std::string("composite/post shaded, shader filter (") + (v == -2 ? "shepp-logan" : v == -1 ? "marschner-lobb" : kCtVolumes[v].name) + ")", j);
        if (v >= 0) cases.back().data_file = data_path(data_dir, kCtVolumes[v].file);
    }
    j = ct(kCtVolumes[1], data_dir);
    j["render"]["shading"] = {{"gradient_threshold", kCtVolumes[1].gradient_threshold}, {"gradient_opacity", {2, 20}}, {"specular", 0.4}, {"shininess", 16}};
    j["render"]["volume_fetch"] = "buffer";
    add("raycast-gpu", "composite/post shaded, gradient opacity, shader filter (lidc2)", j);
    cases.back().data_file = data_path(data_dir, kCtVolumes[1].file);
    // Pre-integrated and lit: each segment lit at its back sample, each end piece at its sample.
    for (const char* method : {"raycast-gpu", "slices-va3d", "shells"})
        for (int v = -1; v < 2; ++v) {
            j = v < 0 ? shepp_logan() : ct(kCtVolumes[v], data_dir);
            j["render"]["classification"] = "pre-integrated";
            j["render"]["shading"] = {{"gradient_threshold", v < 0 ? kPhantomGradientThreshold : kCtVolumes[v].gradient_threshold}};
            if (std::string(method) == "slices-va3d") j["camera"]["projection"] = "orthographic";
            add(method, std::string("composite/pre-integrated shaded (") + (v < 0 ? "shepp-logan" : kCtVolumes[v].name) + ")", j);
            if (v >= 0) cases.back().data_file = data_path(data_dir, kCtVolumes[v].file);
        }
    j = ct(kCtVolumes[1], data_dir);
    j["render"]["classification"] = "pre-integrated";
    j["render"]["early_termination"] = true;
    add("raycast-gpu", "composite/pre-integrated early-termination (lidc2)", j);
    cases.back().data_file = data_path(data_dir, kCtVolumes[1].file);
    add_bricked_cases(add, data_dir);
    add_sort_last_cases(add, data_dir);
    // volume.transform (world from volume, rigid): the volume turned about two axes and moved;
    // every path takes the camera in the volume's frame (cpu/camera.cpp, to_volume).
    const json moved = {{0.8660254037844387, -0.4924038765061040, 0.0868240888334652, 20},
                        {0.5, 0.8528685319524432, -0.1503837331804353, -15},
                        {0, 0.1736481776669303, 0.9848077530122080, 10},
                        {0, 0, 0, 1}};  // Rz(30 deg) Rx(10 deg), then (20, -15, 10) mm
    for (const char* method : {"raycast-gpu", "slices-va3d", "shells"}) {
        j = ct(kCtVolumes[1], data_dir);
        j["volume"]["transform"] = moved;
        if (std::string(method) == "slices-va3d") j["camera"]["projection"] = "orthographic";
        ConformanceCase& c = add(method, "composite/post transformed volume (lidc2)", j);
        c.data_file = data_path(data_dir, kCtVolumes[1].file);
    }
    return cases;
}

void compare_with_bound(const Image& g, const Image& ref, const ConformanceBound& b, ConformanceResult& r) {
    size_t nc = ref.channels.size(), pixels = size_t(ref.width) * ref.height, flagged = 0;
    double sq = 0, signed_sum = 0, bound_sq = 0;
    size_t compared = 0;
    std::vector<float> bounds;
    for (size_t p = 0; p < pixels; ++p) {
        flagged += b.flags[p];
        bool bad = false;
        for (size_t ch = 0; ch < nc; ++ch) {
            double d = std::abs(double(g.pixels[p * nc + ch]) - ref.pixels[p * nc + ch]), bound = b.bound.pixels[p * nc + ch];
            r.max_abs = std::max(r.max_abs, d);
            sq += d * d;
            bounds.push_back(float(bound));
            if (b.flags[p]) continue;
            signed_sum += double(g.pixels[p * nc + ch]) - ref.pixels[p * nc + ch];
            bound_sq += bound * bound;
            ++compared;
            r.worst_ratio = std::max(r.worst_ratio, bound > 0 ? d / bound : (d > 0 ? INFINITY : 0));
            bad |= !(d <= bound);
        }
        r.failing_pixels += bad;
    }
    std::nth_element(bounds.begin(), bounds.begin() + bounds.size() / 2, bounds.end());
    r.median_bound = bounds[bounds.size() / 2];
    r.rmse = std::sqrt(sq / double(pixels * nc));
    r.flagged_fraction = double(flagged) / double(pixels);
    if (compared) {
        r.bias = signed_sum / double(compared);
        r.bias_bound = std::sqrt(2 * std::log(2 / kBiasConfidence) * bound_sq) / double(compared);
    }
    r.passed = std::abs(r.bias) <= r.bias_bound && r.failing_pixels == 0 && r.flagged_fraction <= kMaxFlaggedFraction;
}

// What every GPU image of a case is compared with: its volume, the reference and the bound. The
// reference takes every sample; sort-last parts' atlases round at their own sizes, and the bound
// takes the largest.
struct PreparedCase {
    Volume vol;
    Image ref;
    ConformanceBound bound;
};

static PreparedCase prepare_case(Context& ctx, const ConformanceCase& c) {
    PreparedCase p;
    p.vol = load_scene_volume(c.scene.volume);
    DevicePrecision precision = device_precision(ctx, c.scene, p.vol);
    for (int k = 0; c.parts > 1 && k < c.parts; ++k)
        precision.atlas_extent = std::max(precision.atlas_extent, device_precision(ctx, c.scene, p.vol, slab_of(c.scene, p.vol, k, c.parts)).atlas_extent);
    Scene reference = c.scene;
    reference.render.skip_empty = false;
    p.ref = raycast_cpu(reference, p.vol);
    p.bound = conformance_bound(c.scene, p.vol, precision);
    return p;
}

// The case's own method (raycast-gpu or a slicing path) rendering `gs` against the prepared case.
static ConformanceResult compare_rendering(Context& ctx, const ConformanceCase& c, const PreparedCase& p, const Scene& gs,
                                           const std::string& failure_dir) {
    ConformanceResult r;
    r.name = c.name;
    const int errors_before = ctx.validation_errors;
    Image g = c.parts > 1 ? render_sort_last(ctx, gs, p.vol, c.parts) : render_on(ctx, gs, p.vol);
    r.validation_errors = ctx.validation_errors - errors_before;
    compare_with_bound(g, p.ref, p.bound, r);
    r.passed = r.passed && r.validation_errors == 0;
    if (!r.passed && !failure_dir.empty()) {
        std::string stem = failure_dir + "/";
        for (char ch : c.name) stem += std::isalnum((unsigned char)ch) ? ch : '_';
        write_exr(g, stem + ".gpu.exr");
        write_exr(p.ref, stem + ".cpu.exr");
        write_exr(difference_image(g, p.ref), stem + ".diff.exr");
        write_exr(p.bound.bound, stem + ".bound.exr");
    }
    return r;
}

ConformanceResult run_conformance_case(Context& ctx, const ConformanceCase& c, const std::string& failure_dir,
                                       const Scene* gpu_scene) {
    if (!c.data_file.empty() && !std::filesystem::exists(c.data_file)) {
        ConformanceResult r;
        r.name = c.name;
        r.skipped = true;
        return r;
    }
    return compare_rendering(ctx, c, prepare_case(ctx, c), gpu_scene ? *gpu_scene : c.scene, failure_dir);
}

std::vector<ConformanceResult> run_conformance_variants(Context& ctx, const ConformanceCase& c, std::span<const Scene> gpu_scenes) {
    std::vector<ConformanceResult> results;
    if (!c.data_file.empty() && !std::filesystem::exists(c.data_file)) {
        for (size_t k = 0; k < gpu_scenes.size(); ++k) results.push_back({.name = c.name, .skipped = true});
        return results;
    }
    const PreparedCase p = prepare_case(ctx, c);
    for (const Scene& gs : gpu_scenes) results.push_back(compare_rendering(ctx, c, p, gs, ""));
    return results;
}

}  // namespace sc
