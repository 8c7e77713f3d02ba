// slicecast info, diff and devices.
#include "cpu/error.h"
#include "cpu/image.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include "renderer/context.h"
#include "tools/cli/args.h"
#include "tools/cli/commands.h"
#include <cmath>
#include <cstdio>

namespace sc {

int cmd_info(const std::vector<std::string>& args) {
    if (args.size() != 1) throw UserError("usage: slicecast info FILE");
    Volume v = load_volume(args[0]);
    ValueRange r = value_range(v);
    size_t n = voxel_count(v);
    std::printf("file        %s\n", args[0].c_str());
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
