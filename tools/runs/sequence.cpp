#include "tools/runs/sequence.h"
#include "cpu/checksum.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include "cpu/poses.h"
#include "renderer/render.h"
#include "tools/runs/machine_load.h"
#include "tools/runs/manifest.h"
#include "tools/runs/ranks.h"
#include "tools/runs/measure.h"
#include <zlib.h>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <future>
#include <map>
#include <memory>
#include <pthread.h>
#include <sched.h>
#include <stdexcept>

namespace sc {
namespace {
namespace fs = std::filesystem;
using nlohmann::json;

std::atomic<bool> g_stop{false};
extern "C" void on_stop_signal(int) { g_stop = true; }

// CRC-32 of the pixels, so that a frame is recognised whatever its header says (render time).
uint32_t pixel_checksum(const Image& img) {
    return crc32_of(img.pixels.data(), img.pixels.size() * sizeof(float));
}

// The writer yields the cores to the renderer (SCHED_IDLE: it runs only when a core is idle). On a
// device that renders off the CPU nothing changes; on lavapipe, whose threads render on every core,
// the writing fills the gaps of the frame (submission, read-back) rather than slowing the rendering
// (docs/SEQUENCES.md measures both priorities).
void lower_priority() {
    sched_param none{};
    pthread_setschedparam(pthread_self(), SCHED_IDLE, &none);
}

void write_manifest(const json& m, const std::string& path) { write_file_atomically(path, m.dump(1) + "\n", "manifest"); }

// --out-dir, or the scene's output file without its extension.
std::string folder_of(const std::string& out_dir, const std::string& output_file) {
    return out_dir.empty() ? fs::path(output_file).replace_extension("").string() : out_dir;
}

}  // namespace

int run_sequence(const SequenceRequest& a) {
    if (a.orbit > 0 && !a.poses.empty()) throw UserError("--orbit and --poses: give one");
    if (a.orbit_axis != "z")
        throw UserError("--orbit-axis: only z; the camera keeps +z up (docs/CONVENTIONS.md), so it cannot orbit another axis");
    json base = parse_json(read_file(a.scene, a.scene), a.scene);
    Scene scene = load_scene(a.scene, a.overrides);
    if (a.orbit > 0 && scene.camera.geometry == Geometry::Matrix)
        throw UserError("--orbit: a matrix camera has no orbit (give --poses with a matrix per row)");
    // A C-arm orbits by its primary angle, about z as the orbit camera does.
    const std::string orbit_key = scene.camera.geometry == Geometry::Detector ? "primary_deg" : "azimuth_deg";
    std::vector<Pose> poses = a.orbit > 0 ? orbit_poses(a.orbit, a.from_deg, a.to_deg, orbit_key) : read_poses(a.poses, base);
    // Every pose is checked with the scene's overrides before any frame is rendered.
    for (Pose& p : poses) {
        std::vector<std::string> sets = a.overrides;
        sets.insert(sets.end(), p.sets.begin(), p.sets.end());
        parse_scene(base, a.poses.empty() ? a.scene : a.poses + ": " + p.name, sets);
        p.sets = sets;
    }
    const std::string dir = folder_of(a.out_dir, scene.output.file);
    // A shard writes its own manifest, so shards may share a folder (tools/runs/manifest.h).
    std::string manifest_path = (fs::path(dir) / manifest_name(a.shard, a.shards)).string();
    if (!a.dry_run) check_writable(manifest_path);

    // A frame already in the manifest whose file holds the same pixels is kept; a shard also
    // keeps what a merged manifest.json in its folder lists.
    std::map<std::string, json> done;
    std::vector<std::string> earlier = {manifest_path};
    if (a.shards > 1) earlier.push_back((fs::path(dir) / manifest_name(0, 1)).string());
    for (const std::string& path : earlier) {
        if (a.dry_run || !fs::exists(path)) continue;
        json old = try_parse_json(read_file(path, path));
        // A manifest damaged by hand is read for what it still says; the rest is rendered again.
        if (old.is_object() && old.contains("frames") && old["frames"].is_array())
            for (const json& f : old["frames"])
                if (f.is_object() && f.value("name", json()).is_string() && f.value("checksum", json()).is_number_unsigned() &&
                    f.value("file", json()) == json(f["name"].get<std::string>() + ".exr"))
                    done[f["name"].get<std::string>()] = f;
    }
    auto t0 = std::chrono::steady_clock::now();
    Volume vol = load_scene_volume(scene.volume);
    Renderer r;
    init_renderer(r, scene, vol, a.device);
    double setup_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    json manifest = {{"scene", a.scene}, {"method", scene.render.method}, {"mode", mode_name(scene.render.mode)},
                     {"device", device_name(r)}, {"setup_ms", setup_ms}, {"shard", std::to_string(a.shard) + "/" + std::to_string(a.shards)},
                     {"poses", poses.size()}, {"frames", json::array()}};
    g_stop = false;
    std::signal(SIGINT, on_stop_signal);
    std::signal(SIGTERM, on_stop_signal);
    size_t rendered = 0, skipped = 0, total = 0;
    std::vector<double> frame_ms, render_ms;
    auto start = std::chrono::steady_clock::now();
    LoadSample load_before = sample_machine_load();
    auto last_manifest = start;
    int status = 0;
    for (size_t i = 0; i < poses.size(); ++i) {
        if (int(i % size_t(a.shards)) != a.shard) continue;
        ++total;
    }
    // Frame i is written (EXR, PNG, checksum) on a second thread while frame i + 1 renders, so on a
    // device that renders off the CPU the writing costs no frame time. One write at most is in
    // flight; a frame enters the manifest only once its file is in place.
    std::future<void> writing;
    json writing_entry;
    auto finish_write = [&] {
        if (!writing.valid()) return;
        writing.get();  // rethrows the writer's error (a full disk)
        manifest["frames"].push_back(writing_entry);
    };
    auto last_frame = start;
    // One frame rendered: hand it to the writer, list it, report progress.
    auto emit = [&](size_t index, const Scene& s, std::shared_ptr<Image> img, const FrameStats& stats) {
        const Pose& p = poses[index];
        std::string file = (fs::path(dir) / (p.name + ".exr")).string();
        ImageAttributes attrs = frame_attributes(s, device_name(r), stats.milliseconds);
        attrs.compression = a.compression.empty() ? "rle" : a.compression;
        finish_write();
        auto now = std::chrono::steady_clock::now();
        double ms = std::chrono::duration<double, std::milli>(now - last_frame).count();
        last_frame = now;
        writing_entry = {{"name", p.name}, {"index", index}, {"file", p.name + ".exr"}, {"pose", p.values}, {"method", s.render.method},
                         {"mode", mode_name(s.render.mode)}, {"render_ms", stats.milliseconds}, {"frame_ms", ms}};
        if (!a.dry_run)
            writing = std::async(std::launch::async, [img, file, attrs, png = a.png, &writing_entry] {
                lower_priority();
                writing_entry["checksum"] = pixel_checksum(*img);
                write_exr(*img, file, attrs);
                if (png) write_png_preview(*img, fs::path(file).replace_extension(".png").string());
            });
        // The manifest is rewritten at most once a second (and at every stop): rewriting a
        // long one after every frame costs more than the frame's own writing. A frame on disk
        // that a crash kept out of the manifest is simply rendered again on resume.
        if (!a.dry_run && now - last_manifest > std::chrono::seconds(1)) {
            write_manifest(manifest, manifest_path);
            last_manifest = std::chrono::steady_clock::now();
        }
        // A frame's interval is its rendering plus any wait for the previous frame's write; the
        // first has no write before it, so the steady state starts with the second.
        if (rendered > 0) frame_ms.push_back(ms);
        render_ms.push_back(stats.milliseconds);
        ++rendered;
        double elapsed = std::chrono::duration<double>(now - start).count();
        double fps = rendered / elapsed;
        std::fprintf(stderr, "\r%zu/%zu frames (%zu kept), %.2f frames/s, %.0f s left ", rendered + skipped, total, skipped, fps,
                     double(total - rendered - skipped) / fps);
    };
    try {
        // Poses still to render are gathered into batches of up to batch_size(r) (render.batch,
        // raycast-gpu) that share a projection; each batch is one dispatch and one read-back.
        std::vector<size_t> pending;
        std::vector<Scene> scenes;  // pending's scenes, each pose parsed once
        auto flush = [&] {
            if (pending.empty()) return;
            if (scenes[0].camera.perspective != scene.camera.perspective) {  // slicing pipelines depend on the projection
                init_renderer(r, scenes[0], vol, a.device);  // the device is kept
                scene = scenes[0];
            }
            std::vector<FrameStats> stats;
            std::vector<Image> images = render_frames(r, scenes, vol, &stats);
            const size_t listed = frame_ms.size();
            for (size_t k = 0; k < images.size(); ++k)
                emit(pending[k], scenes[k], std::make_shared<Image>(std::move(images[k])), stats[k]);
            // The first frame of a batch waited for the whole batch, the others only for writes:
            // each is given an even share of the batch's interval.
            if (frame_ms.size() > listed + 1) {
                double sum = 0;
                for (size_t k = listed; k < frame_ms.size(); ++k) sum += frame_ms[k];
                for (size_t k = listed; k < frame_ms.size(); ++k) frame_ms[k] = sum / double(frame_ms.size() - listed);
            }
            pending.clear();
            scenes.clear();
        };
        for (size_t i = 0; i < poses.size() && !g_stop; ++i) {
            if (int(i % size_t(a.shards)) != a.shard) continue;
            const Pose& p = poses[i];
            std::string file = (fs::path(dir) / (p.name + ".exr")).string();
            auto it = done.find(p.name);
            if (it != done.end() && fs::exists(file) && it->second["checksum"].get<uint32_t>() == pixel_checksum(read_exr(file))) {
                flush();  // the manifest keeps pose order
                finish_write();
                json kept = it->second;
                kept["index"] = i;  // also where an older manifest did not record it
                manifest["frames"].push_back(kept);
                ++skipped;
                last_frame = std::chrono::steady_clock::now();
                continue;
            }
            Scene posed = parse_scene(base, a.scene, p.sets);
            if (!pending.empty() && posed.camera.perspective != scenes[0].camera.perspective) flush();
            pending.push_back(i);
            scenes.push_back(std::move(posed));
            if (pending.size() >= size_t(batch_size(r))) flush();
        }
        if (!g_stop) flush();
        finish_write();
    } catch (const UserError&) {
        if (rendered) std::fprintf(stderr, "\n");  // end the progress line before the error
        try {
            finish_write();  // a frame whose write succeeded is kept and listed
        } catch (const UserError&) {
        }
        if (!a.dry_run) write_manifest(manifest, manifest_path);  // the frames written so far stay listed
        destroy_renderer(r);
        std::signal(SIGINT, SIG_DFL), std::signal(SIGTERM, SIG_DFL);
        throw;
    }
    std::signal(SIGINT, SIG_DFL), std::signal(SIGTERM, SIG_DFL);
    if (!a.dry_run) write_manifest(manifest, manifest_path);
    destroy_renderer(r);
    if (a.rendered) *a.rendered = rendered;
    std::fprintf(stderr, "\n");
    if (g_stop) {
        std::fprintf(stderr, "slicecast render: interrupted after %zu of %zu frames; the manifest lists them; run again to resume\n",
                     rendered + skipped, total);
        status = 130;
    }
    double overhead = 0, others = other_process_cores(load_before, sample_machine_load());
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    if (!frame_ms.empty()) overhead = (median_of(frame_ms) - median_of(render_ms)) / median_of(frame_ms);
    std::printf("%.2f frames/s over %.1f s; %.2f cores used by other processes meanwhile%s\n", rendered / seconds, seconds, others,
                others > kDisturbedCores ? " (DISTURBED: do not quote)" : "");
    std::printf("%s: %zu frames rendered, %zu kept from an earlier run; set-up %.1f ms, per frame median %.1f ms (render %.1f ms, "
                "overhead %.1f%%)\n",
                a.dry_run ? "dry run, nothing written" : manifest_path.c_str(), rendered, skipped, setup_ms, frame_ms.empty() ? 0.0 : median_of(frame_ms),
                render_ms.empty() ? 0.0 : median_of(render_ms), 100 * overhead);
    return status;
}

std::string sequence_folder(const SequenceRequest& a) {
    if (!a.out_dir.empty()) return a.out_dir;  // no need to read the scene
    return folder_of("", load_scene(a.scene, a.overrides).output.file);
}

int run_sequence_on_ranks(SequenceRequest a) {
    Ranks ranks = start_ranks();
    if (ranks.size > 1) {
        if (a.shards > 1) {  // every rank sees it; rank 0 says it
            const bool first = ranks.rank == 0;
            stop_ranks(ranks);
            if (!first) return 1;
            throw UserError("--shard: under mpirun each rank is a shard; give one or the other");
        }
        a.shard = ranks.rank, a.shards = ranks.size;
    }
    const auto start = std::chrono::steady_clock::now();
    size_t rendered = 0;
    a.rendered = &rendered;
    int status = 0;
    std::string error;
    bool unexpected = false;  // not a UserError: main reports it as such (exit 2), after the collectives
    try {
        status = run_sequence(a);
    } catch (const UserError& e) {
        error = e.what(), status = 1;
    } catch (const std::exception& e) {
        error = e.what(), status = 1, unexpected = true;  // every rank must still reach the collectives below
    }
    // Every rank is past its last frame and its manifest is written once these return.
    const bool failed = max_over_ranks(ranks, status == 1) != 0, interrupted = max_over_ranks(ranks, status == 130) != 0;
    const int lowest_failing = ranks.size - max_over_ranks(ranks, status == 1 ? ranks.size - ranks.rank : 0);
    const long long frames = sum_over_ranks(ranks, (long long)rendered);
    if (ranks.size > 1 && ranks.rank == 0 && !a.dry_run) {
        // The one manifest: the ranks' merged, theirs removed once it holds every pose.
        try {
            const std::string dir = sequence_folder(a);
            std::vector<std::string> shards;
            for (int k = 0; k < ranks.size; ++k) {
                const std::string p = (fs::path(dir) / manifest_name(k, ranks.size)).string();
                if (fs::exists(p)) shards.push_back(p);
            }
            if (!shards.empty()) {
                const std::string out = (fs::path(dir) / manifest_name(0, 1)).string();
                MergeResult m = merge_manifests(shards, out);
                write_manifest(m.manifest, out);
                if (m.missing.empty())
                    for (const std::string& p : shards) fs::remove(p);
                const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
                std::printf("%s: %d ranks, %lld frames rendered in %.1f s, %.2f frames/s%s\n", out.c_str(), ranks.size, frames, s,
                            double(frames) / s, m.missing.empty() ? "" : " (partial: the missing poses are listed)");
            }
        } catch (const UserError& e) {
            if (error.empty()) error = e.what(), status = 1;
        }
    }
    // No rank exits before the manifest is written: mpirun ends the job at the first rank that
    // exits non-zero (130 when interrupted), which would kill rank 0 in the middle of it.
    wait_for_ranks(ranks);
    stop_ranks(ranks);
    if (!error.empty() && (ranks.rank == lowest_failing || !failed)) {
        if (unexpected) throw std::runtime_error(error);
        throw UserError(error);
    }
    if (failed || !error.empty()) return 1;
    return interrupted ? 130 : 0;
}

}  // namespace sc
