// slicecast info, diff and devices.
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/image.h"
#include "cpu/metrics.h"
#include "cpu/scene.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include "renderer/context.h"
#include "tools/cli/args.h"
#include "tools/cli/commands.h"
#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

namespace sc {

namespace {

nlohmann::json vec(glm::dvec3 v) { return {v.x, v.y, v.z}; }

// What a scene resolves to, as the renderers see it: the transfer function with presets expanded,
// the camera frame in the render frame (the box axis-aligned and centred on the origin, voxel
// (0, 0, 0) at origin_mm), the sample distance in mm. For the peers (tools/peers), which must set
// up the same work without re-deriving slicecast's defaults.
int scene_info(const std::string& path, const std::vector<std::string>& overrides) {
    Scene s = load_scene(path, overrides);
    Volume v = load_scene_volume(s.volume);
    CameraFrame f = make_frame(s.camera, v, s.output.width, s.output.height);
    nlohmann::json tf = nlohmann::json::array();
    for (const TfPoint& p : s.tf.points) tf.push_back({p.value, p.rgba.r, p.rgba.g, p.rgba.b, p.rgba.a});
    nlohmann::json cam = {{"perspective", f.perspective}, {"eye_mm", vec(f.eye)}, {"forward", vec(f.forward)},
                          {"right", vec(f.right)}, {"up", vec(f.up)}};
    if (s.camera.geometry == Geometry::Orbit && f.perspective) cam["fov_deg"] = 2.0 * std::atan(f.tan_half_fov) * 180.0 / M_PI;
    if (!f.perspective) cam["half_height_mm"] = f.half_height_mm;
    nlohmann::json out = {
        {"scene", path},
        {"volume", {{"file", s.volume.file}, {"dims", {v.dims.x, v.dims.y, v.dims.z}}, {"spacing_mm", vec(v.spacing)},
                    {"origin_mm", vec(-half_extent(v))}, {"voxel_type", v.voxel_type},
                    {"domain", s.volume.cells_domain ? "voxel-cells" : "voxel-centres"}}},
        {"transfer_function", {{"points", tf}, {"opacity_unit_mm", s.tf.opacity_unit_mm}}},
        {"camera", cam},
        {"render", {{"method", s.render.method}, {"mode", mode_name(s.render.mode)}, {"step", s.render.step},
                    {"step_mm", sample_distance(s, v)}, {"filter", filter_name(s.render.filter)},
                    {"classification", s.render.pre_integrated ? "pre-integrated" : s.render.pre_classification ? "pre" : "post"},
                    {"early_termination", s.render.early_termination}}},
        {"output", {{"width", s.output.width}, {"height", s.output.height}}}};
    if (s.render.shading.composite || s.render.mode == Mode::Iso) out["render"]["shading"] = shading_json(s.render.shading);
    if (s.render.mode == Mode::Xray) {
        // mu = max(0, mu_scale value + mu_offset), bending at the knee where there is one (cpu/field.h, mu_of).
        out["xray"] = {{"mu_scale", s.xray.mu_scale}, {"mu_offset", s.xray.mu_offset}};
        if (std::isfinite(s.xray.knee)) out["xray"]["knee"] = s.xray.knee, out["xray"]["mu_scale_above"] = s.xray.mu_scale_above;
    }
    std::printf("%s\n", out.dump(1).c_str());
    return 0;
}

}  // namespace

int cmd_info(const std::vector<std::string>& args) {
    std::vector<std::string> files, overrides;
    for (size_t i = 0; i < args.size(); ++i) {
        if (args[i] == "--set" && i + 1 < args.size()) overrides.push_back(args[++i]);
        else if (!args[i].empty() && args[i][0] == '-') throw UserError(args[i] + ": unknown option or missing value");
        else files.push_back(args[i]);
    }
    if (files.size() != 1) throw UserError("usage: slicecast info FILE | SCENE.json [--set key.path=value ...]");
    const std::string& file = files[0];
    if (file.size() > 5 && file.compare(file.size() - 5, 5, ".json") == 0) return scene_info(file, overrides);
    if (!overrides.empty()) throw UserError("--set: only for a scene (SCENE.json)");
    Volume v = load_volume(file);
    ValueRange r = value_range(v);
    size_t n = voxel_count(v);
    std::printf("file        %s\n", file.c_str());
    std::printf("dimensions  %d x %d x %d (%zu voxels)\n", v.dims.x, v.dims.y, v.dims.z, n);
    std::printf("spacing     %g x %g x %g mm\n", v.spacing.x, v.spacing.y, v.spacing.z);
    glm::dvec3 e = 2.0 * half_extent(v);
    std::printf("extent      %g x %g x %g mm (between outermost voxel centres)\n", e.x, e.y, e.z);
    std::printf("voxel type  %s\n", v.voxel_type.c_str());
    std::printf("value range %g .. %g\n", r.min, r.max);
    std::printf("memory      %.1f MiB in the file's type, %.1f MiB as kept (%s)\n", n * voxel_type_size(v.voxel_type) / 1048576.0,
                stored_bytes(v) / 1048576.0, kept_type_name(voxel_type(v)));
    if (v.scale != 1 || v.offset != 0) std::printf("scaling     value = stored * %g + %g\n", v.scale, v.offset);
    // The patient frame (docs/FORMATS.md): LPS, so +x, +y, +z point to the patient's left, posterior, superior.
    const glm::dvec3 o = patient_origin(v);
    std::printf("frame       LPS; voxel (0,0,0) at (%g, %g, %g) mm, centre (%g, %g, %g) mm\n", o.x, o.y, o.z, v.centre.x, v.centre.y,
                v.centre.z);
    std::string towards;
    for (int a = 0; a < 3; ++a) {
        const glm::dvec3 d = v.direction[a] + glm::dvec3(0.0);  // + 0: no "-0" printed
        int m = std::abs(d.x) >= std::abs(d.y) && std::abs(d.x) >= std::abs(d.z) ? 0 : std::abs(d.y) >= std::abs(d.z) ? 1 : 2;
        towards += (d[m] > 0 ? "LPS" : "RAI")[m];
        std::printf("axis %c      (%.6g, %.6g, %.6g)\n", "ijk"[a], d.x, d.y, d.z);
    }
    std::printf("orientation i, j, k towards %c, %c, %c%s\n", towards[0], towards[1], towards[2],
                orthonormal_axes(v) ? "" : " (axes not orthogonal: volume.frame \"patient\" refuses this grid)");
    for (auto& w : frame_warnings(v, false)) std::printf("warning     %s\n", w.c_str());
    return 0;
}

static double parse_tolerance(const std::string& flag, const std::string& text) {
    double v = parse_number(flag, text);
    if (!(v >= 0)) throw UserError(flag + ": '" + text + "' is not a non-negative number");
    return v;
}

int cmd_diff(const std::vector<std::string>& args) {
    std::vector<std::string> files;
    double max_abs = INFINITY, rmse = INFINITY, over = INFINITY;
    for (size_t i = 0; i < args.size(); ++i) {
        if ((args[i] == "--max-abs" || args[i] == "--rmse" || args[i] == "--over") && i + 1 < args.size()) {
            (args[i] == "--max-abs" ? max_abs : args[i] == "--rmse" ? rmse : over) = parse_tolerance(args[i], args[i + 1]);
            ++i;
        } else if (!args[i].empty() && args[i][0] == '-') {
            throw UserError(args[i] + ": unknown option or missing value");
        } else {
            files.push_back(args[i]);
        }
    }
    if (files.size() != 2) throw UserError("usage: slicecast diff A.exr B.exr [--max-abs X] [--rmse X] [--over X]");
    Image a = read_exr(files[0]), b = read_exr(files[1]);
    DiffResult d = diff_images(a, b, over);
    std::printf("rmse     %.6g\nmax abs  %.6g at pixel (%d, %d) channel %s\npsnr     %.2f dB\n", d.rmse, d.max_abs, d.worst_x,
                d.worst_y, a.channels[size_t(d.worst_channel)].c_str(), d.psnr);
    // The sweep's SSIM (cpu/metrics.h), so that a peer's image compared here sits on its charts.
    std::printf("ssim     %.6f\n", ssim(luminance(a), luminance(b), a.width, a.height));
    if (std::isfinite(over)) std::printf("over %g  %zu of %d pixels\n", over, d.over, a.width * a.height);
    bool ok = d.max_abs <= max_abs && d.rmse <= rmse;
    if (!ok) std::printf("FAIL: beyond tolerance (max abs %g, rmse %g)\n", max_abs, rmse);
    return ok ? 0 : 1;
}

int cmd_devices(const std::vector<std::string>&) {
    auto devices = list_devices();
    if (devices.empty()) std::printf("no Vulkan devices\n");
    for (auto& d : devices)
        std::printf("%d  %s (%s), Vulkan %u.%u, driver %s\n", d.index, d.name.c_str(), d.type.c_str(),
                    VK_VERSION_MAJOR(d.api_version), VK_VERSION_MINOR(d.api_version), d.driver.c_str());
    return 0;
}


}  // namespace sc
