#include "renderer/render.h"
#include <algorithm>
#include "cpu/field.h"
#include "cpu/fli/file.h"
#include "cpu/fli/render.h"
#include "cpu/reference/analytic.h"
#include "cpu/reference/raycast.h"
#include <chrono>
#include <cstdio>

namespace sc {

bool is_slicing_method(const std::string& m) { return m.rfind("slices-", 0) == 0 || m == "shells"; }

// Frees what an earlier init_renderer set up for its method; the context stays.
static void release_method(Renderer& r) {
    if (r.has_context && r.method == "raycast-gpu") destroy_raycast_gpu(r.ctx, r.gpu);
    else if (r.has_context && is_slicing_method(r.method)) destroy_slicing(r.ctx, r.slicing);
    r.gpu = {};
    r.slicing = {};
    r.fli = {};
    r.cpu_bricks = {};
    r.cpu_preint = {};
    r.preint_build_ms = 0, r.preint_bytes = 0;
    r.method.clear();
}

void init_renderer(Renderer& r, const Scene& scene, const Volume& vol, int device_index) {
    release_method(r);
    r.method = scene.render.method;
    if (r.method == "raycast-cpu") {
        // The bricks' ranges once per volume, as raycast-gpu keeps them, not once per frame.
        if (skips_empty_space(scene)) r.cpu_bricks = brick_ranges(vol, scene.render.skip_brick);
        if (scene.render.pre_integrated && scene.render.mode == Mode::Composite) {
            r.cpu_preint = preint_table(scene, vol);
            r.preint_build_ms = r.cpu_preint.build_ms, r.preint_bytes = r.cpu_preint.entries.size() * sizeof(glm::vec4);
        }
        return;
    }
    if (r.method == "analytic") return;
    if (r.method == "fli") {
        r.fli = read_fli(scene.render.fli.database);
        check_fli_matches(r.fli, vol, scene.xray, scene.volume.cells_domain, scene.render.fli.database);
        return;
    }
    if (!r.has_context) {
        create_context(r.ctx, device_index);
        r.has_context = true;
    }
    if (r.method == "raycast-gpu") {
        r.gpu.slab = r.slab;
        init_raycast_gpu(r.ctx, r.gpu, scene, vol);
        r.preint_build_ms = r.gpu.preint.build_ms, r.preint_bytes = r.gpu.preint.bytes();
    } else {
        init_slicing(r.ctx, r.slicing, scene, vol);
        r.preint_build_ms = r.slicing.preint_layout.build_ms, r.preint_bytes = r.slicing.preint_layout.bytes();
    }
}

Image render_sort_last(Context& ctx, const Scene& whole, const Volume& vol, int parts, FrameStats* stats) {
    const Scene scene = part_scene(whole);
    std::vector<Image> images;
    FrameStats total;
    int axis = 0;
    for (int k = 0; k < parts; ++k) {
        RaycastGpu gpu;
        gpu.slab = slab_of(scene, vol, k, parts);
        axis = gpu.slab.axis;
        init_raycast_gpu(ctx, gpu, scene, vol);
        GpuFrameStats fs;
        images.push_back(render_raycast_gpu(ctx, gpu, scene, vol, &fs));
        total.samples += fs.samples, total.skipped += fs.skipped, total.milliseconds += fs.milliseconds;
        total.memory_bytes = std::max(total.memory_bytes, raycast_gpu_memory(gpu));
        destroy_raycast_gpu(ctx, gpu);
    }
    if (stats) *stats = total;
    return composite_parts(images, ascending_pixels(scene, vol, axis), scene, vol);
}

const BrickAtlas& volume_atlas(const Renderer& r) {
    static const BrickAtlas none;
    if (r.method == "raycast-gpu") return r.gpu.tex.atlas;
    if (is_slicing_method(r.method)) return r.slicing.tex.atlas;
    return none;
}

std::string describe_bricks(const Renderer& r) {
    const BrickAtlas& a = volume_atlas(r);
    if (!a.bricked()) return "";
    const VolumeTextures& t = r.method == "raycast-gpu" ? r.gpu.tex : r.slicing.tex;
    char line[256];
    std::snprintf(line, sizeof line, "%zu bricks of %d cells (%d x %d x %d texels): %zu in the atlas, %zu read through the empty stand-in; "
                  "the 3D textures hold %.1f MiB", a.resident + a.shared, a.size, a.stored.x, a.stored.y, a.stored.z, a.resident, a.shared,
                  double(t.volume.bytes + t.classified.bytes) / 1048576.0);
    return line;
}

int batch_size(const Renderer& r) { return r.method == "raycast-gpu" ? r.gpu.batch : 1; }

std::vector<Image> render_frames(Renderer& r, std::span<const Scene> scenes, const Volume& vol, std::vector<FrameStats>* stats) {
    std::vector<Image> images;
    if (stats) stats->clear();
    const size_t batch = size_t(batch_size(r));
    for (size_t first = 0; first < scenes.size(); first += batch) {
        const size_t n = std::min(batch, scenes.size() - first);
        if (r.method != "raycast-gpu" || n == 1) {
            FrameStats fs;
            images.push_back(render_frame(r, scenes[first], vol, &fs));
            if (stats) stats->push_back(fs);
            continue;
        }
        std::vector<GpuFrameStats> g;
        for (Image& img : render_raycast_gpu_batch(r.ctx, r.gpu, scenes.subspan(first, n), vol, &g)) images.push_back(std::move(img));
        if (stats)
            for (const GpuFrameStats& f : g) stats->push_back({f.samples, f.milliseconds, raycast_gpu_memory(r.gpu), 0, 0, f.skipped});
    }
    return images;
}

Image render_frame(Renderer& r, const Scene& scene, const Volume& vol, FrameStats* stats) {
    if (r.method == "raycast-gpu") {
        GpuFrameStats g;
        Image img = render_raycast_gpu(r.ctx, r.gpu, scene, vol, &g);
        if (stats) *stats = {g.samples, g.milliseconds, raycast_gpu_memory(r.gpu), 0, 0, g.skipped};
        return img;
    }
    if (is_slicing_method(r.method)) {
        SliceFrameStats g;
        Image img = render_slicing(r.ctx, r.slicing, scene, vol, &g);
        if (stats) *stats = {g.fragments, g.milliseconds, slicing_memory(r.slicing), g.slices, g.fragments};
        return img;
    }
    auto start = std::chrono::steady_clock::now();
    if (r.method == "analytic") {
        Image img = shepp_logan_xray_image(scene);
        double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        if (stats) *stats = {0, ms, 0, 0, 0};
        return img;
    }
    if (r.method == "fli") {
        FliRenderStats fs;
        Image img = render_fli(scene, r.fli, &fs);
        double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
        if (stats) *stats = {fs.lookups, ms, fli_bytes(r.fli), 0, 0};
        return img;
    }
    RaycastStats rs;
    Image img = raycast_cpu(scene, vol, &rs, r.cpu_bricks.range.empty() ? nullptr : &r.cpu_bricks,
                            r.cpu_preint.entries.empty() ? nullptr : &r.cpu_preint);
    auto end = std::chrono::steady_clock::now();
    // The stored voxels and, pre-classified, the classified table (cpu/field.h).
    const bool xray = scene.render.mode == Mode::Xray;
    uint64_t memory = stored_bytes(vol) + (scene.render.pre_classification ? classified_entries(vol) * (xray ? 4 : 16) : 0) + r.preint_bytes;
    if (stats) *stats = {rs.samples, std::chrono::duration<double, std::milli>(end - start).count(), memory, 0, 0, rs.skipped};
    return img;
}

// A refusal from init or from the frame (too many slices, say) must not leave the path's objects
// on the device: the destroy functions take partly built state (null handles are no-ops).
Image render_on(Context& ctx, const Scene& scene, const Volume& vol) {
    if (scene.render.method == "raycast-gpu") {
        RaycastGpu gpu;
        try {
            init_raycast_gpu(ctx, gpu, scene, vol);
            Image img = render_raycast_gpu(ctx, gpu, scene, vol);
            destroy_raycast_gpu(ctx, gpu);
            return img;
        } catch (...) {
            destroy_raycast_gpu(ctx, gpu);
            throw;
        }
    }
    SlicingGpu gpu;
    try {
        init_slicing(ctx, gpu, scene, vol);
        Image img = render_slicing(ctx, gpu, scene, vol);
        destroy_slicing(ctx, gpu);
        return img;
    } catch (...) {
        destroy_slicing(ctx, gpu);
        throw;
    }
}

void destroy_renderer(Renderer& r) {
    release_method(r);
    if (r.has_context) {
        destroy_context(r.ctx);
        r.has_context = false;
    }
}

std::string device_name(const Renderer& r) {
    if (r.has_context) return r.ctx.properties.deviceName;
    if (r.method == "fli") return "CPU (fragmented-line database)";
    return r.method == "analytic" ? "CPU (exact line integrals)" : "CPU reference";
}

ImageAttributes frame_attributes(const Scene& s, const std::string& device, double milliseconds) {
    ImageAttributes a;
    a.strings["slicecast:method"] = s.render.method;
    a.strings["slicecast:mode"] = mode_name(s.render.mode);
    a.strings["slicecast:filter"] = filter_name(s.render.filter);
    a.strings["slicecast:classification"] = s.render.pre_integrated ? "pre-integrated" : s.render.pre_classification ? "pre" : "post";
    a.strings["slicecast:device"] = device;
    a.floats["slicecast:step"] = float(s.render.step);
    a.floats["slicecast:render_ms"] = float(milliseconds);
    return a;
}

}  // namespace sc
