// Raw voxels described by a JSON sidecar (see loaders.h for its keys).
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include <nlohmann/json.hpp>
#include <filesystem>

namespace sc {

Volume load_raw(const std::string& path) {
    namespace fs = std::filesystem;
    fs::path sidecar = path + ".json";
    if (!fs::exists(sidecar)) sidecar = fs::path(path).replace_extension(".json");
    if (!fs::exists(sidecar)) fail(path, "no JSON sidecar (" + path + ".json or " + sidecar.string() + ")");
    const std::string where = sidecar.string();
    nlohmann::json j = parse_json(read_file(where, where), where);
    if (!j.is_object()) fail(where, "must be a JSON object");
    static const char* known[] = {"sizes", "type", "spacing", "endian", "encoding", "byte_skip"};
    for (auto& [key, _] : j.items())
        if (std::find(std::begin(known), std::end(known), key) == std::end(known)) fail(where, key + ": unknown key");
    auto ints = [&](const char* key, bool required, glm::dvec3 fallback) {
        if (!j.contains(key)) {
            if (required) fail(where, std::string(key) + ": missing");
            return fallback;
        }
        const auto& a = j[key];
        if (!a.is_array() || a.size() != 3 || !a[0].is_number() || !a[1].is_number() || !a[2].is_number())
            fail(where, std::string(key) + ": must be an array of 3 numbers");
        return glm::dvec3(a[0].get<double>(), a[1].get<double>(), a[2].get<double>());
    };
    auto str = [&](const char* key, const char* fallback) -> std::string {
        if (!j.contains(key)) return fallback;
        if (!j[key].is_string()) fail(where, std::string(key) + ": must be a string");
        return j[key].get<std::string>();
    };
    glm::dvec3 sizes = ints("sizes", true, {}), spacing = ints("spacing", false, glm::dvec3(1.0));
    for (int a = 0; a < 3; ++a) {
        if (sizes[a] != std::floor(sizes[a]) || sizes[a] < 1 || sizes[a] > 1e9) fail(where, "sizes: each must be a positive integer");
        if (!(spacing[a] > 0)) fail(where, "spacing: each must be positive");
    }
    glm::ivec3 dims(sizes);
    std::string type = str("type", "");
    if (type.empty()) fail(where, "type: missing");
    if (!voxel_type_size(type)) fail(where, "type: unsupported voxel type '" + type + "'");
    size_t count = checked_voxel_count(dims, where, voxel_type_size(type));
    std::string endian = str("endian", "little"), encoding = str("encoding", "raw");
    if (endian != "little" && endian != "big") fail(where, "endian: must be 'little' or 'big'");
    if (encoding != "raw" && encoding != "gzip") fail(where, "encoding: must be 'raw' or 'gzip'");
    size_t skip = 0;
    if (j.contains("byte_skip")) {
        if (!j["byte_skip"].is_number_unsigned()) fail(where, "byte_skip: must be a non-negative integer");
        skip = j["byte_skip"].get<size_t>();
    }
    size_t bytes = count * voxel_type_size(type);
    std::string payload = read_file(path, path);
    if (encoding == "gzip") payload = gunzip(payload, bytes + skip, path);
    if (payload.size() < skip + bytes)
        fail(path, "data truncated: " + std::to_string(payload.size() > skip ? payload.size() - skip : 0) + " of " +
                       std::to_string(bytes) + " bytes");
    Volume v;
    v.dims = dims;
    v.spacing = spacing;
    v.voxel_type = type;
    v.source = path;
    v.voxels = decode_samples(payload.data() + skip, count, type, endian == "big", path);
    return v;
}

}  // namespace sc
