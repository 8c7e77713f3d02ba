#pragma once
// One function per subcommand of slicecast; each returns the exit code.
#include <string>
#include <vector>

namespace sc {

int cmd_render(const std::vector<std::string>& args);
int cmd_info(const std::vector<std::string>& args);
int cmd_diff(const std::vector<std::string>& args);
int cmd_devices(const std::vector<std::string>& args);
int cmd_bench(const std::vector<std::string>& args);
int cmd_conformance(const std::vector<std::string>& args);
int cmd_fli(const std::vector<std::string>& args);
int cmd_sweep(const std::string& sweep, const std::string& out, int device);

// Options shared by render and bench: SCENE.json, -o, --set, --device, --frames, --vary, --no-preview.
struct SceneArgs {
    std::string scene, output;
    std::vector<std::string> overrides;
    int device = -1;
    int frames = 10;
    bool preview = true;
    std::vector<std::string> vary;  // bench: key=v1,v2,... (several: every combination)
    // render: frame sequences
    int orbit = 0;
    std::string orbit_axis = "z";
    double from_deg = 0, to_deg = 360;
    std::string poses, out_dir;
    bool png = false;
    // EXR compression of the frames written; empty: zip for one frame, rle for a sequence, whose
    // writing must stay out of the frame time on a device that renders on the CPU (docs/SEQUENCES.md).
    std::string compression;
    int shard = 0, shards = 1;
    bool dry_run = false;  // render every frame, write nothing: the sequence's rendering alone, timed
};
int run_sequence(const SceneArgs& a);
SceneArgs parse_scene_args(const std::string& command, const std::vector<std::string>& args);

}  // namespace sc
