#pragma once
// Camera poses for frame sequences: an orbit, or a list read from CSV or JSON. Every row is
// checked before any frame is rendered; errors name the file, the row and the field.
#include "cpu/scene.h"
#include <string>
#include <vector>

namespace sc {

struct Pose {
    std::string name;                // output file stem
    std::vector<std::string> sets;   // "camera.key=value" overrides
    nlohmann::json values;           // the pose's keys and values, for the manifest
};

// N frames of a camera orbit about +z: `key` (the orbit's azimuth_deg, a C-arm's primary_deg) from
// `from_deg` toward `to_deg`, the end excluded (so 0..360 does not repeat its first frame).
std::vector<Pose> orbit_poses(int frames, double from_deg, double to_deg, const std::string& key = "azimuth_deg");

// CSV: a header row of keys, then one row per pose. JSON: an array of objects. Keys: every
// camera key of the scene (vectors as numbers separated by spaces in CSV, arrays in JSON) and "name"; a
// pose giving "matrix" replaces the scene's camera (docs/SEQUENCES.md). Each pose
// is checked by parsing `base` (the scene's JSON) with it.
std::vector<Pose> read_poses(const std::string& path, const nlohmann::json& base);
// The same from a JSON array of pose objects (the Python module's list of dicts); `where` names
// it in errors.
std::vector<Pose> poses_from_json(const nlohmann::json& poses, const std::string& where, const nlohmann::json& base);

}  // namespace sc
