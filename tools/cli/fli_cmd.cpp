// slicecast fli build: precomputes the fragmented-line database of a scene's or file's volume.
#include "cpu/error.h"
#include "cpu/fli/build.h"
#include "cpu/fli/file.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include "tools/cli/args.h"
#include "tools/cli/commands.h"
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstring>
#include <cmath>
#include <thread>
#include <unistd.h>

namespace sc {
namespace {

std::atomic<bool> g_interrupted{false};
extern "C" void on_interrupt(int) { g_interrupted = true; }

struct BuildArgs {
    std::string input, output;
    FliParams params;
    double mu_scale = XrayMapping{}.mu_scale, mu_offset = 0;
    bool mu_given = false;
    size_t budget = memory_budget_bytes();
    bool domain_given = false;
};

BuildArgs parse_build_args(const std::vector<std::string>& args) {
    BuildArgs b;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& x = args[i];
        auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) throw UserError(x + ": needs a value");
            return args[++i];
        };
        auto number = [&]() { return parse_number(x, value()); };
        auto integer = [&]() {
            double d = number();
            if (d != std::floor(d) || std::abs(d) > 1e9) throw UserError(x + ": must be an integer");
            return int(d);
        };
        if (x == "-o") b.output = value();
        else if (x == "--block") b.params.block = integer();
        else if (x == "--overlap") b.params.overlap = integer();
        else if (x == "--theta") b.params.res_theta = integer();
        else if (x == "--phi") b.params.res_phi = integer();
        else if (x == "--threshold") b.params.threshold = number();
        else if (x == "--quantize") b.params.quantize = integer();
        else if (x == "--mu-scale") b.mu_scale = number(), b.mu_given = true;
        else if (x == "--mu-offset") b.mu_offset = number(), b.mu_given = true;
        else if (x == "--memory-budget") b.budget = size_t(std::max(0.0, number())) << 20;
        else if (x == "--layout") {
            std::string v = value();
            if (v != "direction-first" && v != "position-first") throw UserError("--layout: direction-first or position-first, not '" + v + "'");
            b.params.layout = v == "position-first" ? FliLayout::PositionFirst : FliLayout::DirectionFirst;
        } else if (x == "--directions") {
            std::string v = value();
            if (v != "theta-phi" && v != "octahedral") throw UserError("--directions: theta-phi or octahedral, not '" + v + "'");
            b.params.directions = v == "octahedral" ? FliDirections::Octahedral : FliDirections::ThetaPhi;
        } else if (x == "--domain") {
            std::string v = value();
            if (v != "voxel-centres" && v != "voxel-cells") throw UserError("--domain: voxel-centres or voxel-cells, not '" + v + "'");
            b.params.cells_domain = v == "voxel-cells", b.domain_given = true;
        } else if (x == "--filter") {
            std::string v = value();
            if (v != "trilinear" && v != "tricubic") throw UserError("--filter: trilinear or tricubic, not '" + v + "'");
            b.params.filter = v == "tricubic" ? Filter::Tricubic : Filter::Trilinear;
        } else if (!x.empty() && x[0] == '-') throw UserError(x + ": unknown option");
        else if (b.input.empty()) b.input = x;
        else throw UserError("unexpected argument '" + x + "'");
    }
    if (b.input.empty()) throw UserError("usage: slicecast fli build SCENE_OR_VOLUME -o DB [options]");
    if (b.output.empty()) throw UserError("-o: the database file is required");
    return b;
}

void print_progress(size_t done, size_t total, double elapsed_s) {
    double f = total ? double(done) / double(total) : 1.0;
    int bar = int(f * 30);
    double left = f > 0 ? elapsed_s * (1 - f) / f : 0;
    std::fprintf(stderr, "\r[%.*s%*s] %5.1f%%  %zu/%zu blocks  %.0f s left ", bar, "##############################", 30 - bar, "",
                 100 * f, done, total, left);
    std::fflush(stderr);
}

}  // namespace

int cmd_fli(const std::vector<std::string>& args) {
    if (args.empty() || args[0] != "build") throw UserError("usage: slicecast fli build SCENE_OR_VOLUME -o DB [options]");
    BuildArgs b = parse_build_args({args.begin() + 1, args.end()});
    bool scene_input = b.input.size() > 5 && b.input.compare(b.input.size() - 5, 5, ".json") == 0 &&
                       b.input.find(".raw.json") == std::string::npos;
    Volume vol;
    XrayMapping xray{b.mu_scale, b.mu_offset};
    if (scene_input) {
        Scene s = load_scene(b.input);
        vol = load_scene_volume(s.volume);
        if (!b.mu_given) xray = s.xray;
        if (!b.domain_given) b.params.cells_domain = s.volume.cells_domain;  // the scene's volume.domain
    } else {
        vol = load_volume(b.input);
    }
    check_fli_params(b.params, vol.dims);

    // The thesis's estimates before any work (sections 4.2.1, 4.2.2), and a measured rate for the time.
    const double spacing_voxels = 0.25;
    FliEstimate e = fli_estimate(b.params, vol.dims, spacing_voxels);
    FliGrid g = fli_grid(b.params, vol.dims);
    uint64_t peak = 2 * e.bytes;  // every entry while building, then the stored copy
    std::printf("blocks       %d x %d x %d (c = %d, overlap %d, stride %d)\n", g.blocks.x, g.blocks.y, g.blocks.z, b.params.block,
                b.params.overlap, g.stride);
    std::printf("directions   %d x %d (%s)\n", b.params.res_theta, b.params.res_phi,
                b.params.directions == FliDirections::Octahedral ? "octahedral square over the hemisphere" : "theta x phi over half its domain");
    std::printf("chords       %llu, about %llu filter evaluations (%s, every %.2f voxel)\n", (unsigned long long)e.chords,
                (unsigned long long)e.samples, filter_name(b.params.filter), spacing_voxels);
    std::printf("memory       %.1f MiB uncompressed, %.1f MiB at the peak of the build\n", e.bytes / 1048576.0, peak / 1048576.0);
    if (peak > b.budget)
        throw UserError("fli build: needs " + std::to_string(peak >> 20) + " MiB, over the memory budget of " + std::to_string(b.budget >> 20) +
                        " MiB (--memory-budget); enlarge --block or lower --theta/--phi");
    // From here on SIGINT and SIGTERM end the build cleanly (a background job of a
    // non-interactive shell would otherwise ignore SIGINT, and an early one would be lost).
    g_interrupted = false;
    std::signal(SIGINT, on_interrupt);
    std::signal(SIGTERM, on_interrupt);
    auto t0 = std::chrono::steady_clock::now();
    {
        // Calibrate: a few hundred chords on one core.
        const int n = 400;
        for (int k = 0; k < n; ++k)
            (void)fli_chord_mean(vol, xray, b.params.filter, b.params, g.blocks / 2,
                                 fli_direction(b.params, k % b.params.res_theta, k % b.params.res_phi), spacing_voxels);
        double per_chord = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count() / n;
        unsigned cores = std::max(1u, std::thread::hardware_concurrency());
        std::printf("time         about %.1f s on %u cores (%.2f us per chord measured)\n", per_chord * double(e.chords) / cores,
                    cores, per_chord * 1e6);
        std::fflush(stdout);
    }
    auto start = std::chrono::steady_clock::now();
    bool tty = isatty(fileno(stderr));
    FliDatabase db = build_fli(vol, xray, b.params, [&](size_t done, size_t total) {
        if (tty || done == total) print_progress(done, total, std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count());
    }, &g_interrupted, spacing_voxels);
    std::signal(SIGINT, SIG_DFL);
    std::signal(SIGTERM, SIG_DFL);
    std::fprintf(stderr, "\n");
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    write_fli(db, b.output);
    uint64_t stored = fli_bytes(db);
    std::printf("built        %s in %.1f s: %zu of %zu blocks stored in full, %.1f MiB (%.1f%% of uncompressed)\n", b.output.c_str(),
                seconds, db.stored_blocks, db.grid.block_count(), stored / 1048576.0, 100.0 * double(stored) / double(e.bytes));
    return 0;
}

}  // namespace sc
