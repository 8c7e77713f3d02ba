#pragma once
// The conformance suite: raycast-gpu against the CPU reference for every mode, classification
// and filter it supports, each pixel within the bound of cpu/reference/bounds.h.
#include "cpu/scene.h"
#include "renderer/context.h"
#include <string>
#include <vector>

namespace sc {

struct ConformanceCase {
    std::string name;
    Scene scene;
    std::string data_file;  // a shared volume the case needs; the case is skipped where it is absent
};

struct ConformanceResult {
    std::string name;
    double max_abs = 0, rmse = 0;
    double worst_ratio = 0;        // max over unflagged pixels of |gpu - cpu| / bound
    double median_bound = 0;       // the bound of a typical pixel, for the report
    double flagged_fraction = 0;   // pixels excluded: a discrete decision within rounding
    int failing_pixels = 0;
    int validation_errors = 0;
    bool passed = false;
    bool skipped = false;  // its shared volume is absent
};

// Pixels left out of the comparison may be at most this fraction of the image: beyond it the
// case compares too little to count. Iso-surfaces of Marschner-Lobb at 41^3 flag 3% on lavapipe
// (samples within the 8-bit-weight error of the isovalue where the surface only touches the ray).
constexpr double kMaxFlaggedFraction = 0.05;

// `data_dir`: the shared data folder (../shared/data from the project root), for the CT cases.
std::vector<ConformanceCase> conformance_cases(int image_size, const std::string& data_dir);
// `gpu_scene`, when given, is what the GPU renders instead of c.scene (tests use it to show that
// a wrong image fails).
ConformanceResult run_conformance_case(Context& ctx, const ConformanceCase& c, const std::string& failure_dir = "",
                                       const Scene* gpu_scene = nullptr);

}  // namespace sc
