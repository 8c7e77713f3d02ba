#include "tools/runs/manifest.h"
#include "cpu/error.h"
#include "cpu/io.h"
#include <filesystem>
#include <map>

namespace sc {
namespace fs = std::filesystem;
using nlohmann::json;

std::string manifest_name(int shard, int shards) {
    if (shards <= 1) return "manifest.json";
    return "manifest-shard-" + std::to_string(shard) + "-of-" + std::to_string(shards) + ".json";
}

namespace {

// A member every manifest of one sequence shares, checked against the first input's.
void same(const json& first, const json& m, const char* key, const std::string& path, const std::string& first_path) {
    if (!m.contains(key)) throw UserError(path + ": " + key + ": missing");
    if (m[key] != first[key])
        throw UserError(path + ": " + key + ": " + m[key].dump() + " where " + first_path + " has " + first[key].dump() + " (not one sequence)");
}

}  // namespace

MergeResult merge_manifests(const std::vector<std::string>& inputs, const std::string& out_path) {
    if (inputs.empty()) throw UserError("manifest merge: no manifests given");
    const fs::path out_dir = fs::absolute(out_path).parent_path();
    json first;
    std::string first_path;
    std::map<long long, json> frames;          // by pose index
    std::map<long long, std::string> from;     // which input gave it
    json sources = json::array();
    for (const std::string& path : inputs) {
        json m = parse_json(read_file(path, path), path);
        if (!m.is_object()) throw UserError(path + ": not a manifest (a JSON object)");
        if (!m.contains("frames") || !m["frames"].is_array()) throw UserError(path + ": frames: missing or not an array");
        if (!m.contains("poses") || !m["poses"].is_number_unsigned())
            throw UserError(path + ": poses: missing (a manifest written before pose counts were recorded cannot be merged)");
        if (first.is_null()) {
            first = m, first_path = path;
        } else {
            for (const char* key : {"scene", "method", "mode", "poses"}) same(first, m, key, path, first_path);
        }
        const long long poses = m["poses"].get<long long>();
        const fs::path dir = fs::absolute(path).parent_path();
        for (size_t i = 0; i < m["frames"].size(); ++i) {
            json f = m["frames"][i];
            const std::string where = path + ": frames[" + std::to_string(i) + "]";
            if (!f.is_object() || !f.contains("index") || !f["index"].is_number_unsigned() || !f.contains("file") || !f["file"].is_string() ||
                !f.contains("checksum") || !f["checksum"].is_number_unsigned())
                throw UserError(where + ": needs index, file and checksum");
            const long long index = f["index"].get<long long>();
            if (index >= poses) throw UserError(where + ".index: " + std::to_string(index) + " beyond the " + std::to_string(poses) + " poses");
            // The file as seen from the merged manifest's folder.
            f["file"] = fs::relative(dir / f["file"].get<std::string>(), out_dir).generic_string();
            auto it = frames.find(index);
            if (it != frames.end()) {
                if (it->second["checksum"] != f["checksum"])
                    throw UserError(where + ": frame " + f.value("name", std::to_string(index)) + " differs from " + from[index] +
                                    "'s (checksum): two runs rendered it differently");
                continue;  // the same frame twice (a resumed shard, a merged manifest merged again)
            }
            frames[index] = f;
            from[index] = path;
        }
        sources.push_back(fs::relative(fs::absolute(path), out_dir).generic_string());
    }
    MergeResult r;
    r.manifest = {{"scene", first["scene"]}, {"method", first["method"]}, {"mode", first["mode"]}, {"poses", first["poses"]},
                  {"merged_from", sources}, {"frames", json::array()}};
    if (first.contains("device")) r.manifest["device"] = first["device"];
    const long long poses = first["poses"].get<long long>();
    for (long long i = 0; i < poses; ++i) {
        auto it = frames.find(i);
        if (it == frames.end()) r.missing.push_back(std::to_string(i));
        else r.manifest["frames"].push_back(it->second);
    }
    if (!r.missing.empty()) r.manifest["missing"] = r.missing;
    return r;
}

}  // namespace sc
