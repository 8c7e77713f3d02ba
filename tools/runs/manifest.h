#pragma once
// Sequence manifests (docs/SEQUENCES.md): the name each run writes, and the merge of the
// manifests that sharded runs (--shard i/n, or the ranks of a job array) wrote into one.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sc {

// manifest.json for a whole sequence; manifest-shard-I-of-N.json for shard I of N, so shards
// may share a folder.
std::string manifest_name(int shard, int shards);

struct MergeResult {
    nlohmann::json manifest;            // frames in pose order, files relative to the output's folder; "missing" lists the poses below
    std::vector<std::string> missing;   // names of the poses no input holds (their index where unnamed)
};

// Merges manifests of one sequence (same scene, method, mode and pose count; each frame at most
// once, or equal where two hold it) into one whose files are relative to `out_path`'s folder.
// Any disagreement throws UserError naming the file and the field or frame.
MergeResult merge_manifests(const std::vector<std::string>& inputs, const std::string& out_path);

}  // namespace sc
