// slicecast render and slicecast bench.
#include "cpu/error.h"
#include "cpu/loaders.h"
#include "renderer/render.h"
#include "tools/commands.h"
#include "tools/machine_load.h"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <filesystem>

namespace sc {

SceneArgs parse_scene_args(const std::string& command, const std::vector<std::string>& args) {
    SceneArgs a;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& x = args[i];
        auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) throw UserError(x + ": needs a value");
            return args[++i];
        };
        auto integer = [&](int lo) {
            const std::string& v = value();
            char* end = nullptr;
            long n = std::strtol(v.c_str(), &end, 10);
            if (end == v.c_str() || *end || n < lo || n > 1000000) throw UserError(x + ": '" + v + "' is not a valid number");
            return int(n);
        };
        if (x == "-o" || x == "--output") a.output = value();
        else if (x == "--set") a.overrides.push_back(value());
        else if (x == "--device") a.device = integer(0);
        else if (x == "--frames" && command == "bench") a.frames = integer(1);
        else if (x == "--no-preview") a.preview = false;
        else if (!x.empty() && x[0] == '-') throw UserError(x + ": unknown option");
        else if (a.scene.empty()) a.scene = x;
        else throw UserError("unexpected argument '" + x + "'");
    }
    if (a.scene.empty()) throw UserError("missing SCENE.json");
    return a;
}

static std::string preview_path(const std::string& exr) {
    return std::filesystem::path(exr).replace_extension(".png").string();
}

int cmd_render(const std::vector<std::string>& args) {
    SceneArgs a = parse_scene_args("render", args);
    Scene scene = load_scene(a.scene, a.overrides);
    if (!a.output.empty()) scene.output.file = a.output;
    check_writable(scene.output.file);
    Volume vol = load_scene_volume(scene.volume);
    for (auto& w : vol.warnings) std::fprintf(stderr, "warning: %s: %s\n", vol.source.c_str(), w.c_str());
    Renderer r;
    init_renderer(r, scene, vol, a.device);
    FrameStats stats;
    Image img = render_frame(r, scene, vol, &stats);
    std::string device = device_name(r);
    destroy_renderer(r);
    write_exr(img, scene.output.file, frame_attributes(scene, device, stats.milliseconds));
    if (a.preview) write_png_preview(img, preview_path(scene.output.file));
    std::printf("%s: %dx%d %s %s on %s, %.1f ms, %.1f M samples\n", scene.output.file.c_str(), img.width, img.height,
                scene.render.method.c_str(), mode_name(scene.render.mode), device.c_str(), stats.milliseconds,
                stats.samples / 1e6);
    return 0;
}

int cmd_bench(const std::vector<std::string>& args) {
    SceneArgs a = parse_scene_args("bench", args);
    Scene scene = load_scene(a.scene, a.overrides);
    Volume vol = load_scene_volume(scene.volume);
    // First frame: pipeline creation, uploads, lazy shader compilation, and the frame itself.
    auto t0 = std::chrono::steady_clock::now();
    Renderer r;
    init_renderer(r, scene, vol, a.device);
    FrameStats stats;
    render_frame(r, scene, vol, &stats);
    double first_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    for (int i = 0; i < 2; ++i) render_frame(r, scene, vol, &stats);  // warm-up

    // Measure; a run during which other processes kept more than a quarter of a core busy is
    // disturbed (docs/BENCHMARKS.md): it is reported, kept in the log, and measured again, 3 times at most.
    std::vector<double> ms;
    double others = 0;
    for (int attempt = 1; attempt <= 3; ++attempt) {
        ms.clear();
        LoadSample before = sample_machine_load();
        for (int i = 0; i < a.frames; ++i) {
            render_frame(r, scene, vol, &stats);
            ms.push_back(stats.milliseconds);
        }
        others = other_process_cores(before, sample_machine_load());
        if (others <= kDisturbedCores) break;
        std::vector<double> sorted = ms;
        std::sort(sorted.begin(), sorted.end());
        std::printf("rejected run %d: median %.1f ms with %.2f cores of other load\n", attempt, sorted[sorted.size() / 2], others);
    }
    std::string device = device_name(r);
    destroy_renderer(r);

    std::vector<double> sorted = ms;
    std::sort(sorted.begin(), sorted.end());
    double median = sorted.size() % 2 ? sorted[sorted.size() / 2]
                                      : 0.5 * (sorted[sorted.size() / 2 - 1] + sorted[sorted.size() / 2]);
    std::printf("scene         %s\n", a.scene.c_str());
    std::printf("method        %s (%s, %s, %s-classification, step %g)\n", scene.render.method.c_str(),
                mode_name(scene.render.mode), filter_name(scene.render.filter),
                scene.render.pre_classification ? "pre" : "post", scene.render.step);
    std::printf("device        %s\n", device.c_str());
    std::printf("volume        %dx%dx%d, image %dx%d\n", vol.dims.x, vol.dims.y, vol.dims.z, scene.output.width, scene.output.height);
    std::printf("first frame   %.1f ms (set-up included)\n", first_ms);
    std::printf("per frame     median %.1f ms, min %.1f, max %.1f over %d frames after 2 warm-up\n", median,
                sorted.front(), sorted.back(), a.frames);
    std::printf("samples       %.2f M per frame, %.1f M samples/s at the median\n", stats.samples / 1e6,
                stats.samples / 1e3 / median);
    std::printf("memory        %.1f MiB held by the method\n", stats.memory_bytes / 1048576.0);
    std::printf("other load    %.2f cores used by other processes during the measured frames%s\n", others,
                others > kDisturbedCores ? "  (DISTURBED after 3 tries: do not quote)" : "");
    return 0;
}

}  // namespace sc
