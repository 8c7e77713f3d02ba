#pragma once
// The conformance suite: raycast-gpu against the CPU reference for every mode, classification
// and filter it supports, each pixel within the bound of cpu/reference/bounds.h.
#include "cpu/image.h"
#include "cpu/reference/bounds.h"
#include "cpu/scene.h"
#include "renderer/context.h"
#include <span>
#include <string>
#include <vector>

namespace sc {

struct ConformanceCase {
    std::string name;
    Scene scene;
    std::string data_file;  // a shared volume the case needs; the case is skipped where it is absent
    int parts = 1;          // > 1: rendered sort-last in that many slabs (renderer/render.h, render_sort_last)
};

struct ConformanceResult {
    std::string name;
    double max_abs = 0, rmse = 0;
    double worst_ratio = 0;        // max over unflagged pixels of |gpu - cpu| / bound
    double median_bound = 0;       // the bound of a typical pixel, for the report
    double flagged_fraction = 0;   // pixels excluded: a discrete decision within rounding
    double bias = 0;               // mean signed error (gpu - cpu) over the unflagged pixels and channels
    double bias_bound = 0;         // the largest |bias| unbiased rounding allows (kBiasConfidence)
    int failing_pixels = 0;
    int validation_errors = 0;
    bool passed = false;
    bool skipped = false;  // its shared volume is absent
};

// Pixels left out of the comparison may be at most this fraction of the image: beyond it the
// case compares too little to count. Iso-surfaces of Marschner-Lobb at 41^3 flag 3% on lavapipe
// (samples within the 8-bit-weight error of the isovalue where the surface only touches the ray).
constexpr double kMaxFlaggedFraction = 0.05;

// The signed-bias check. Per pixel the bound is a worst case, reached only when every rounding
// and filter-weight error has the same sign; an implementation that is right errs either way,
// so over a case its errors d_i (|d_i| <= b_i) average towards zero. Treating them as independent
// and of zero mean, Hoeffding's inequality gives P(|sum d_i| >= t) <= 2 exp(-t^2 / (2 sum b_i^2)):
// a mean beyond t/N with t = sqrt(2 ln(2/p) sum b_i^2) has probability below p = kBiasConfidence
// by chance, and is a systematic error (a shifted sample, a wrong scale) that the per-pixel bound
// is too loose to see.
constexpr double kBiasConfidence = 1e-6;

// `data_dir`: the shared data folder (../shared/data from the project root), for the CT cases.
std::vector<ConformanceCase> conformance_cases(int image_size, const std::string& data_dir);
// Fills r's error figures and `passed` (every unflagged pixel within its bound, the signed bias
// within bias_bound, few enough flagged pixels) from a GPU image, the reference and the bound.
void compare_with_bound(const Image& gpu, const Image& ref, const ConformanceBound& bound, ConformanceResult& r);
// `gpu_scene`, when given, is what the GPU renders instead of c.scene (tests use it to show that
// a wrong image fails).
ConformanceResult run_conformance_case(Context& ctx, const ConformanceCase& c, const std::string& failure_dir = "",
                                       const Scene* gpu_scene = nullptr);
// Several GPU renderings of one case (tests alter the scene to show that a check fails, or run
// shader variants), each against the case's reference and bound, which are made once.
std::vector<ConformanceResult> run_conformance_variants(Context& ctx, const ConformanceCase& c, std::span<const Scene> gpu_scenes);

}  // namespace sc
