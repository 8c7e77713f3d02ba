// slicecast manifest merge: one manifest from the shards of a sequence (docs/SEQUENCES.md).
#include "cpu/error.h"
#include "cpu/io.h"
#include "tools/cli/commands.h"
#include "tools/runs/manifest.h"
#include <algorithm>
#include <cstdio>
#include <filesystem>

namespace sc {

int cmd_manifest(const std::vector<std::string>& args) {
    const std::string usage = "usage: slicecast manifest merge MANIFEST.json... -o OUT.json [--partial]";
    if (args.empty() || args[0] != "merge") throw UserError(usage);
    std::vector<std::string> inputs;
    std::string out;
    bool partial = false;
    for (size_t i = 1; i < args.size(); ++i) {
        if (args[i] == "-o" && i + 1 < args.size()) out = args[++i];
        else if (args[i] == "--partial") partial = true;
        else if (!args[i].empty() && args[i][0] == '-') throw UserError(args[i] + ": unknown option or missing value");
        else inputs.push_back(args[i]);
    }
    if (inputs.empty() || out.empty()) throw UserError(usage);
    MergeResult r = merge_manifests(inputs, out);
    // What the output replaces must be a manifest of the same sequence (an earlier merge), never
    // another file.
    namespace fs = std::filesystem;
    if (fs::exists(out) && std::none_of(inputs.begin(), inputs.end(), [&](const std::string& p) { return fs::equivalent(p, out); })) {
        const nlohmann::json old = try_parse_json(read_file(out, out));
        if (!old.is_object() || old.value("scene", nlohmann::json()) != r.manifest["scene"] || old.value("poses", nlohmann::json()) != r.manifest["poses"])
            throw UserError(out + ": exists and is not a manifest of this sequence; not overwritten");
    }
    const size_t poses = r.manifest["poses"].get<size_t>();
    if (!r.missing.empty()) {
        std::string list;
        for (size_t i = 0; i < r.missing.size() && i < 8; ++i) list += (i ? ", " : "") + r.missing[i];
        if (r.missing.size() > 8) list += ", ...";
        if (!partial)
            throw UserError("manifest merge: " + std::to_string(r.missing.size()) + " of " + std::to_string(poses) +
                            " poses have no frame (pose index " + list + "); give every shard's manifest, or --partial to write what there is");
    }
    const fs::path folder = fs::absolute(out).parent_path();
    std::error_code ec;
    fs::create_directories(folder, ec);
    if (ec) throw UserError(out + ": cannot create folder " + folder.string() + ": " + ec.message());
    write_file_atomically(out, r.manifest.dump(1) + "\n", "manifest");
    std::printf("%s: %zu of %zu frames from %zu manifests%s\n", out.c_str(), r.manifest["frames"].size(), poses, inputs.size(),
                r.missing.empty() ? "" : " (partial: the missing poses are listed)");
    return 0;
}

}  // namespace sc
