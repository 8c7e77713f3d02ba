#pragma once
// One function per subcommand of slicecast; each parses its arguments, calls into the libraries
// and tools/runs/, and returns the exit code.
#include "tools/runs/sequence.h"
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
int cmd_manifest(const std::vector<std::string>& args);
int cmd_register(const std::vector<std::string>& args);

// Options shared by render and bench: SCENE.json, -o, --set, --device, --frames, --vary,
// --no-preview, and render's sequence options.
struct SceneArgs : SequenceRequest {
    std::string output;
    int frames = 10;
    bool preview = true;
    std::vector<std::string> vary;  // bench: key=v1,v2,... (several: every combination)
    int views = 0;  // bench --views N: each measured unit renders N views (tools/runs/measure.h)
    int sort_last = 0;  // render --sort-last K: one frame in K sort-last parts on one device (cpu/sort_last.h)
};
SceneArgs parse_scene_args(const std::string& command, const std::vector<std::string>& args);

}  // namespace sc
