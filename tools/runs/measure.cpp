#include "tools/runs/measure.h"
#include "cpu/formats/loaders.h"
#include "tools/runs/machine_load.h"
#include <algorithm>
#include <chrono>
#include <cstdio>

namespace sc {

double median_of(std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.size() % 2 ? v[v.size() / 2] : 0.5 * (v[v.size() / 2 - 1] + v[v.size() / 2]);
}

std::vector<Scene> turned_views(const Scene& s, int n) {
    std::vector<Scene> out;
    for (int i = 0; i < n; ++i) {
        Scene v = s;
        v.camera.azimuth_deg += 360.0 * i / n;
        v.camera.primary_deg += 360.0 * i / n;
        out.push_back(v);
    }
    return out;
}

// One measured unit: a frame, or (bench --views) every view, timed around render_frames.
static double render_unit(Variant* v) {
    if (v->views.empty()) {
        v->last = render_frame(v->r, v->scene, v->vol, &v->stats);
        return v->stats.milliseconds;
    }
    auto t0 = std::chrono::steady_clock::now();
    std::vector<FrameStats> fs;
    std::vector<Image> images = render_frames(v->r, v->views, v->vol, &fs);
    double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    v->stats = fs.back();
    v->stats.samples = v->stats.skipped = 0;
    for (const FrameStats& f : fs) v->stats.samples += f.samples, v->stats.skipped += f.skipped;
    v->last = std::move(images.back());
    return ms;
}

MeasureResult measure(std::vector<Variant*>& variants, int frames, int device) {
    // First frame: volume upload, pipeline creation, lazy shader compilation, and the frame itself.
    for (Variant* v : variants) {
        if (voxel_count(v->vol) == 0) v->vol = load_scene_volume(v->scene.volume);
        auto t0 = std::chrono::steady_clock::now();
        init_renderer(v->r, v->scene, v->vol, device);
        render_unit(v);
        v->first_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        for (int i = 0; i < 2; ++i) render_unit(v);  // warm-up
    }
    MeasureResult out;
    for (int attempt = 1; attempt <= 3; ++attempt) {
        for (Variant* v : variants) v->ms.clear();
        LoadSample before = sample_machine_load();
        for (int i = 0; i < frames; ++i)
            for (Variant* v : variants) {
                v->ms.push_back(render_unit(v));
            }
        out.other_cores = other_process_cores(before, sample_machine_load());
        if (out.other_cores <= kDisturbedCores) break;
        std::string line = "rejected run " + std::to_string(attempt) + ":";
        char buf[256];
        for (Variant* v : variants) {
            std::snprintf(buf, sizeof buf, " %s %.1f ms;", v->label.c_str(), median_of(v->ms));
            line += buf;
        }
        std::snprintf(buf, sizeof buf, " %.2f cores of other load", out.other_cores);
        out.rejected.push_back(line + buf);
        std::printf("%s\n", out.rejected.back().c_str());
    }
    return out;
}

void release(std::vector<Variant*>& variants) {
    for (Variant* v : variants) destroy_renderer(v->r);
}

}  // namespace sc
