// slicecast bench: the protocol of docs/BENCHMARKS.md. With --vary, several variants of the
// scene are measured interleaved (A B A B ...) in one run, and compared as ratios.
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "renderer/render.h"
#include "tools/cli/args.h"
#include "tools/cli/commands.h"
#include "tools/runs/machine_load.h"
#include "tools/runs/measure.h"
#include "tools/runs/sweep.h"
#include <algorithm>
#include <chrono>
#include <cstdio>
#include <memory>

namespace sc {
namespace {

// Every combination of the --vary values, as lists of extra --set assignments.
std::vector<std::vector<std::string>> combinations(const std::vector<std::string>& vary) {
    std::vector<std::vector<std::string>> out = {{}};
    for (const std::string& v : vary) {
        size_t eq = v.find('=');
        if (eq == std::string::npos || eq == 0 || eq + 1 == v.size()) throw UserError("--vary " + v + ": expected key=v1,v2,...");
        std::vector<std::vector<std::string>> next;
        for (const auto& prefix : out) {
            size_t start = eq + 1;
            while (start <= v.size()) {
                size_t comma = v.find(',', start);
                std::string value = v.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
                if (value.empty()) throw UserError("--vary " + v + ": empty value");
                auto c = prefix;
                c.push_back(v.substr(0, eq) + "=" + value);
                next.push_back(c);
                if (comma == std::string::npos) break;
                start = comma + 1;
            }
        }
        out = next;
    }
    return out;
}

}  // namespace

int cmd_bench(const std::vector<std::string>& args) {
    // bench --sweep SWEEP.json -o results.json [--device N]
    for (size_t i = 0; i < args.size(); ++i)
        if (args[i] == "--sweep") {
            std::string sweep, out;
            int device = -1;
            for (size_t j = 0; j < args.size(); ++j) {
                if (args[j] == "--sweep" && j + 1 < args.size()) sweep = args[++j];
                else if (args[j] == "-o" && j + 1 < args.size()) out = args[++j];
                else if (args[j] == "--device" && j + 1 < args.size()) device = int(parse_integer("--device", args[++j], 0, 1 << 20));
                else throw UserError(args[j] + ": not an option of bench --sweep");
            }
            return run_sweep(sweep, out, device);
        }
    SceneArgs a = parse_scene_args("bench", args);
    std::vector<std::unique_ptr<Variant>> variants;
    for (const auto& extra : combinations(a.vary)) {
        auto v = std::make_unique<Variant>();
        std::vector<std::string> overrides = a.overrides;
        overrides.insert(overrides.end(), extra.begin(), extra.end());
        v->scene = load_scene(a.scene, overrides);
        for (const std::string& e : extra) v->label += (v->label.empty() ? "" : " ") + e;
        if (v->label.empty()) v->label = v->scene.render.method;
        if (a.views > 0) v->views = turned_views(v->scene, a.views);
        variants.push_back(std::move(v));
    }
    std::vector<Variant*> list;
    for (auto& v : variants) list.push_back(v.get());
    double others = measure(list, a.frames, a.device).other_cores;
    const Scene& s0 = variants[0]->scene;
    std::printf("scene       %s (%s, %s, %s-classification, step %g)\n", a.scene.c_str(), mode_name(s0.render.mode),
                filter_name(s0.render.filter), s0.render.pre_integrated ? "pre-integrated" : s0.render.pre_classification ? "pre" : "post",
                s0.render.step);
    std::printf("device      %s\n", device_name(variants[0]->r).c_str());
    std::printf("volume      %dx%dx%d, image %dx%d; %d %s each after 2 warm-up%s\n", variants[0]->vol.dims.x,
                variants[0]->vol.dims.y, variants[0]->vol.dims.z, s0.output.width, s0.output.height, a.frames,
                a.views > 0 ? ("units of " + std::to_string(a.views) + " views").c_str() : "frames", variants.size() > 1 ? ", interleaved" : "");
    std::printf("%-44s %9s %9s %9s %9s %9s %10s %9s %8s %9s %7s\n", "variant", "first ms", "median", "min", "max", "slices",
                "M work/f", "M skip/f", "M/s", "MiB", "ratio");
    double base = median_of(variants[0]->ms);
    for (auto& v : variants) {
        double med = median_of(v->ms);
        auto [lo, hi] = std::minmax_element(v->ms.begin(), v->ms.end());
        // Work: samples actually taken (ray casting) or fragment-shader invocations (slicing);
        // skip: samples in the box that empty-space skipping left out.
        std::printf("%-44s %9.1f %9.1f %9.1f %9.1f %9zu %10.2f %9.2f %8.1f %9.1f %7.3f\n", v->label.c_str(), v->first_ms, med, *lo, *hi,
                    v->stats.slices, v->stats.samples / 1e6, v->stats.skipped / 1e6, v->stats.samples / 1e3 / med,
                    v->stats.memory_bytes / 1048576.0, med / base);
        if (a.views > 0)
            std::printf("%-44s %.2f views/s median (%.2f to %.2f), %d per dispatch\n", "", 1000.0 * a.views / med, 1000.0 * a.views / *hi,
                        1000.0 * a.views / *lo, batch_size(v->r));
    }
    for (auto& v : variants)
        if (v->r.preint_bytes)
            std::printf("pre-int     %s: the %d x %d table holds %.1f MiB, built in %.0f ms at set-up\n", v->label.c_str(),
                        v->scene.render.preint_table_size, v->scene.render.preint_table_size, v->r.preint_bytes / 1048576.0, v->r.preint_build_ms);
    for (auto& v : variants)
        if (uint64_t stacks = v->r.method.rfind("slices-oa2d", 0) == 0 ? slicing_stack_memory(v->r.slicing) : 0)
            std::printf("stacks      %s: the three object-aligned copies of the volume hold %.1f MiB\n", v->label.c_str(), stacks / 1048576.0);
    for (auto& v : variants)
        if (std::string b = describe_bricks(v->r); !b.empty()) std::printf("bricks      %s: %s\n", v->label.c_str(), b.c_str());
    std::printf("other load  %.2f cores used by other processes during the measured frames%s\n", others,
                others > kDisturbedCores ? "  (DISTURBED after 3 tries: do not quote)" : "");
    release(list);
    return 0;
}

}  // namespace sc
