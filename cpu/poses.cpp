#include "cpu/poses.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include <cstdio>
#include <set>
#include <sstream>

namespace sc {
namespace {

const std::set<std::string> kCameraKeys = {"projection", "fov_deg", "height_mm", "azimuth_deg", "elevation_deg", "distance_mm", "target_mm",
                                           "source_to_detector_mm", "source_to_isocenter_mm", "detector", "primary_deg", "secondary_deg",
                                           "pose", "matrix"};
// CSV cells of these keys are numbers separated by spaces (a vector, P's 12 or a pose's 16, row-major).
const std::set<std::string> kVectorKeys = {"target_mm", "matrix", "pose"};

std::string frame_name(size_t i) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "frame_%04zu", i);
    return buf;
}

// A pose's values turned into overrides, then checked by parsing the scene with them. A pose that
// gives `matrix` is the whole camera (docs/SEQUENCES.md): the scene's camera is replaced.
Pose make_pose(const nlohmann::json& values, size_t index, const std::string& where, const nlohmann::json& base_json, const Scene& base) {
    Pose p;
    p.values = values;
    p.name = frame_name(index);
    // The matrix keeps the scene's image size (which a detector's pixels may have set).
    if (values.contains("matrix"))
        p.sets = {"camera={}", "camera.projection=\"matrix\"", "output.width=" + std::to_string(base.output.width),
                  "output.height=" + std::to_string(base.output.height)};
    for (auto& [k, v] : values.items()) {
        if (k == "name") {
            if (!v.is_string() || v.get<std::string>().empty() || v.get<std::string>().find('/') != std::string::npos)
                fail(where, "name: must be a file name without '/'");
            p.name = v.get<std::string>();
            continue;
        }
        if (!kCameraKeys.count(k)) fail(where, k + ": unknown key (camera keys and name)");
        p.sets.push_back("camera." + k + "=" + v.dump());
    }
    // The scene's own parser checks types and ranges, naming `where` and the key.
    const Scene posed = parse_scene(base_json, where, p.sets);
    // One image size for the whole sequence (the renderer's images are made once).
    if (posed.output.width != base.output.width || posed.output.height != base.output.height)
        fail(where, "camera.detector.pixels: " + std::to_string(posed.output.width) + " x " + std::to_string(posed.output.height) +
                        ", the scene's image is " + std::to_string(base.output.width) + " x " + std::to_string(base.output.height) +
                        " (every pose keeps the image size)");
    return p;
}

std::vector<std::string> split_csv(const std::string& line) {
    std::vector<std::string> out;
    std::string cell;
    std::istringstream in(line);
    while (std::getline(in, cell, ',')) {
        size_t a = cell.find_first_not_of(" \t\r"), b = cell.find_last_not_of(" \t\r");
        out.push_back(a == std::string::npos ? "" : cell.substr(a, b - a + 1));
    }
    if (!line.empty() && line.back() == ',') out.push_back("");
    return out;
}

// At least one pose, and no two with one name (their files would overwrite each other).
void check_pose_list(const std::vector<Pose>& poses, const std::string& where) {
    if (poses.empty()) fail(where, "no poses");
    std::set<std::string> names;
    for (const Pose& p : poses)
        if (!names.insert(p.name).second) fail(where, "name: '" + p.name + "' appears twice");
}

}  // namespace

std::vector<Pose> orbit_poses(int frames, double from_deg, double to_deg, const std::string& key) {
    if (frames < 1) fail("--orbit", "needs at least 1 frame");
    std::vector<Pose> out;
    for (int i = 0; i < frames; ++i) {
        double az = from_deg + (to_deg - from_deg) * i / frames;
        out.push_back({frame_name(size_t(i)), {"camera." + key + "=" + nlohmann::json(az).dump()}, {{key, az}}});
    }
    return out;
}

std::vector<Pose> read_poses(const std::string& path, const nlohmann::json& base) {
    std::string text = read_file(path, path);
    std::vector<Pose> out;
    bool json_file = path.size() > 5 && path.compare(path.size() - 5, 5, ".json") == 0;
    if (json_file) {
        nlohmann::json j = try_parse_json(text);
        if (j.is_discarded()) fail(path, "must be a JSON array of pose objects");
        return poses_from_json(j, path, base);
    } else {
        std::istringstream in(text);
        std::string line;
        if (!std::getline(in, line)) fail(path, "empty: expected a header row of keys");
        std::vector<std::string> keys = split_csv(line);
        const Scene base_scene = parse_scene(base, path);  // once: every row is checked against it
        for (const std::string& k : keys)
            if (k != "name" && !kCameraKeys.count(k)) fail(path + ": row 1", k + ": unknown key (camera keys and name)");
        size_t row = 1;
        while (std::getline(in, line)) {
            ++row;
            if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
            std::vector<std::string> cells = split_csv(line);
            std::string where = path + ": row " + std::to_string(row);
            if (cells.size() != keys.size())
                fail(where, std::to_string(cells.size()) + " fields, the header has " + std::to_string(keys.size()) +
                                (cells.size() < keys.size() ? " (missing " + keys[cells.size()] + ")" : ""));
            nlohmann::json values = nlohmann::json::object();
            for (size_t c = 0; c < keys.size(); ++c) {
                const std::string& k = keys[c];
                if (cells[c].empty()) fail(where, k + ": missing value");
                if (k == "name" || k == "projection") {
                    values[k] = cells[c];
                } else if (kVectorKeys.count(k)) {
                    // The count is the scene parser's to check, which names the key.
                    std::istringstream in_cell(cells[c]);
                    std::string word;
                    nlohmann::json list = nlohmann::json::array();
                    while (in_cell >> word) {
                        char* end = nullptr;
                        double v = std::strtod(word.c_str(), &end);
                        if (end == word.c_str() || *end) fail(where, k + ": '" + word + "' is not a number (numbers separated by spaces)");
                        list.push_back(v);
                    }
                    values[k] = list;
                } else if (k == "detector") {
                    fail(where, "detector: give it in the scene or in a JSON pose file (a CSV cell holds numbers)");
                } else {
                    char* end = nullptr;
                    double v = std::strtod(cells[c].c_str(), &end);
                    if (end == cells[c].c_str() || *end) fail(where, k + ": '" + cells[c] + "' is not a number");
                    values[k] = v;
                }
            }
            out.push_back(make_pose(values, out.size(), where, base, base_scene));
        }
    }
    check_pose_list(out, path);
    return out;
}

std::vector<Pose> poses_from_json(const nlohmann::json& j, const std::string& where, const nlohmann::json& base) {
    if (!j.is_array()) fail(where, "must be a JSON array of pose objects");
    const Scene base_scene = parse_scene(base, where);  // once: every pose is checked against it
    std::vector<Pose> out;
    for (size_t i = 0; i < j.size(); ++i) {
        std::string at = where + ": pose " + std::to_string(i);
        if (!j[i].is_object()) fail(at, "must be an object");
        out.push_back(make_pose(j[i], i, at, base, base_scene));
    }
    check_pose_list(out, where);
    return out;
}

}  // namespace sc
