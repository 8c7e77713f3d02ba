// slicecast: the command-line entry point. Parses arguments and calls the libraries.
#include "cpu/error.h"
#include "renderer/context.h"
#include "tools/cli/commands.h"
#include <cstdio>
#include <cstring>
#include <string>
#include <vector>

static const char* kUsage =
    "usage: slicecast <command> ...\n"
    "  render SCENE.json [-o OUT.exr] [--set key.path=value ...] [--device N] [--no-preview]\n"
    "  render SCENE.json (--orbit N [--orbit-axis z] [--from-deg A --to-deg B] | --poses FILE)\n"
    "         [--out-dir DIR] [--png] [--shard i/n] [--set ...]  frame sequences with a manifest\n"
    "         (render: --compression none|zip|zips|piz|rle, the EXR compression, default zip)\n"
    "  render SCENE.json --sort-last K [-o OUT.exr]  one frame in K sort-last parts (raycast-gpu);\n"
    "         mpirun -n K slicecast render SCENE.json: the same parts, one per rank, composited over MPI\n"
    "  manifest merge MANIFEST.json... -o OUT.json [--partial]  one manifest from a sequence's shards\n"
    "  register SCENE.json --target IMAGE --init INIT.json -o RESULT.json [--levels 4,2,1] [--steps 4,2,2]\n"
    "         [--measure ncc|gc] [--max-evaluations N] [--radius-mm R] [--restart-tilt-deg D] [--set ...] [--device N]\n"
    "         the volume's rigid pose (volume.transform) that matches an X-ray image (docs/REGISTRATION.md)\n"
    "  info FILE                      dimensions, spacing, voxel type, value range, memory\n"
    "  info SCENE.json [--set ...]    what the scene resolves to, as JSON (for the peers)\n"
    "  diff A.exr B.exr [--max-abs X] [--rmse X] [--over X]\n"
    "  devices                        list Vulkan devices\n"
    "  bench SCENE.json [--frames N] [--views N] [--set ...] [--vary key=v1,v2,...] [--device N]\n"
    "  bench --sweep SWEEP.json -o results.json [--device N]\n"
    "  conformance [--device N] [--size N] [--data DIR] [--only TEXT]  the GPU paths against raycast-cpu, every mode\n"
    "  fli build SCENE_OR_VOLUME -o DB [--block c] [--overlap o] [--theta N] [--phi N] [--threshold t]\n"
    "            [--layout direction-first|position-first] [--directions theta-phi|octahedral]\n"
    "            [--filter trilinear|tricubic] [--quantize 8|16] [--memory-budget MB]\n"
    "            [--mu-scale x] [--mu-offset y] [--domain voxel-centres|voxel-cells]\n";

static int run(const std::string& command, const std::vector<std::string>& args) {
    if (command == "render") return sc::cmd_render(args);
    if (command == "info") return sc::cmd_info(args);
    if (command == "diff") return sc::cmd_diff(args);
    if (command == "devices") return sc::cmd_devices(args);
    if (command == "bench") return sc::cmd_bench(args);
    if (command == "conformance") return sc::cmd_conformance(args);
    if (command == "fli") return sc::cmd_fli(args);
    if (command == "manifest") return sc::cmd_manifest(args);
    if (command == "register") return sc::cmd_register(args);
    std::fprintf(stderr, "slicecast: unknown command '%s'\n%s", command.c_str(), kUsage);
    return 2;
}

int main(int argc, char** argv) {
    if (argc < 2 || !std::strcmp(argv[1], "-h") || !std::strcmp(argv[1], "--help")) {
        std::fputs(kUsage, argc < 2 ? stderr : stdout);
        return argc < 2 ? 2 : 0;
    }
    std::string command = argv[1];
    std::vector<std::string> args(argv + 2, argv + argc);
    int rc = 2;
    try {
        rc = run(command, args);
    } catch (const sc::UserError& e) {
        std::fprintf(stderr, "slicecast %s: error: %s\n", command.c_str(), e.what());
        return 1;
    } catch (const std::bad_alloc&) {
        std::fprintf(stderr, "slicecast %s: error: out of memory\n", command.c_str());
        return 1;
    } catch (const std::exception& e) {
        // Anything else is a fault of slicecast, not of the input: one line, exit 2.
        std::fprintf(stderr, "slicecast %s: internal error: %s\n", command.c_str(), e.what());
        return 2;
    } catch (...) {
        std::fprintf(stderr, "slicecast %s: internal error\n", command.c_str());
        return 2;
    }
    // With SLICECAST_VALIDATION=1, a run the validation layer found errors in has failed.
    if (int n = sc::process_validation_errors()) {
        std::fprintf(stderr, "slicecast %s: error: the Vulkan validation layer reported %d error%s\n", command.c_str(), n, n > 1 ? "s" : "");
        return rc ? rc : 1;
    }
    return rc;
}
