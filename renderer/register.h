#pragma once
// 2D/3D registration on the device (issue 17, docs/REGISTRATION.md): the rigid pose of the volume
// (volume.transform, world from volume) that makes its DRR most like an X-ray target. Each level
// of a coarse-to-fine scheme renders DRRs with raycast-gpu into a buffer that
// renderer/similarity_gpu.h reduces where it lies; NLopt's BOBYQA (Powell's derivative-free
// trust-region method on quadratic models) moves the six parameters of cpu/registration.h, and
// the first level restarts from its result tilted out of the image plane (false maxima lie there).
#include "cpu/registration.h"
#include "renderer/context.h"
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace sc {

enum class SimilarityMeasure { Ncc, Gradient };
const char* measure_name(SimilarityMeasure m);

struct RegisterOptions {
    // Coarse to fine; docs/REGISTRATION.md says how the steps were chosen.
    std::vector<RegistrationLevel> levels{{4, 4.0}, {2, 2.0}, {1, 2.0}};
    SimilarityMeasure measure = SimilarityMeasure::Ncc;
    int max_evaluations = 300;  // per level
    // The search's first step at a level of factor f is radius_mm * f / 4 (mm and degrees), its
    // end where a step is under tolerance_mm * f / 4; the bounds lie 8 first steps off the start.
    double radius_mm = 8.0;
    double tolerance_mm = 0.1;
    // The first level searches again from its result tilted by this much (degrees) either way
    // about the two axes across the view, and keeps the best (0: no restarts). 8 degrees: the
    // false maxima measured on lung1 lay 7.0 to 8.6 degrees out of plane (docs/REGISTRATION.md).
    double restart_tilt_deg = 8;
};

struct LevelReport {
    RegistrationLevel level;
    int width = 0, height = 0;
    int evaluations = 0;   // DRRs rendered and compared at this level
    double similarity = 0;  // the best found
    double seconds = 0;
    std::string stop;       // why NLopt stopped
};

struct RegistrationResult {
    glm::dmat4 transform{1.0};  // world from volume
    double similarity = 0;      // at full resolution, the last level's best
    int evaluations = 0;        // DRRs rendered, all levels
    double seconds = 0;         // the search, set-up of each level included (not the volume's loading)
    std::vector<LevelReport> levels;
};

// `scene`: X-ray mode, method raycast-gpu, its volume.transform ignored (the init replaces it).
// Refused with one line: another method or mode, a target whose size is not the detector's, a
// level that does not divide the image or leaves no valid pixel.
void check_registration(const Scene& scene, const Target& target, const RegisterOptions& options);
RegistrationResult register_volume(Context& ctx, const Scene& scene, const Volume& vol, const Target& target, const glm::dmat4& init,
                                   const RegisterOptions& options);

// RESULT.json (docs/REGISTRATION.md): the transform as 4 rows, the final similarity, evaluations
// ("iterations": BOBYQA takes one DRR per evaluation), DRRs, seconds, and each level's figures.
nlohmann::json registration_json(const RegistrationResult& r, const RegisterOptions& options);

}  // namespace sc
