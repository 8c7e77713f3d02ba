#include "renderer/register.h"
#include "renderer/raycast_gpu.h"
#include "renderer/similarity_gpu.h"
#include "cpu/camera.h"
#include "cpu/error.h"
#include <nlopt.h>
#include <chrono>
#include <exception>

namespace sc {

const char* measure_name(SimilarityMeasure m) { return m == SimilarityMeasure::Ncc ? "ncc" : "gradient-correlation"; }

namespace {

double seconds_since(std::chrono::steady_clock::time_point t) {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

double mean_valid(const Target& t) {
    double sum = 0;
    for (size_t i = 0; i < t.valid.size(); ++i)
        if (t.valid[i]) sum += t.line_integral[i];
    return t.valid_count ? sum / double(t.valid_count) : 0;
}

// One level's DRR renderer and similarity, and the search's state, for NLopt's callback.
struct Level {
    Context& ctx;
    Scene scene;
    const Volume& vol;
    RaycastGpu gpu;
    SimilarityGpu sim;
    SimilarityMeasure measure;
    glm::dmat4 start;
    glm::dvec3 centre;  // the volume's centre in the world, under `start`
    int evaluations = 0;
    std::exception_ptr error;  // a throw cannot cross NLopt's C frames: kept, and the search stopped
    nlopt_opt opt = nullptr;

    Level(Context& c, const Scene& s, const Volume& v, const Target& target, SimilarityMeasure m) : ctx(c), scene(s), vol(v), measure(m) {
        scene.render.batch = 1;
        init_raycast_gpu(ctx, gpu, scene, vol);
        init_similarity_gpu(ctx, sim, target, gpu.output);
        set_similarity_shift(sim, mean_valid(target));
    }
    ~Level() {
        destroy_similarity_gpu(ctx, sim);
        destroy_raycast_gpu(ctx, gpu);
        if (opt) nlopt_destroy(opt);
    }
    Level(const Level&) = delete;

    double value_at(const glm::dmat4& pose) {
        set_volume_transform(scene, pose);
        render_raycast_gpu_on_device(ctx, gpu, std::span<const Scene>(&scene, 1), vol, sim.commands);
        double mean = 0;
        const SimilarityValues v = read_similarity(sim, &mean);
        set_similarity_shift(sim, mean);  // the next DRR is much like this one
        ++evaluations;
        return measure == SimilarityMeasure::Ncc ? v.ncc : v.gradient;
    }
};

double objective(unsigned n, const double* x, double*, void* data) {
    Level& l = *static_cast<Level*>(data);
    try {
        PoseParams p;
        for (unsigned i = 0; i < n; ++i) p[i] = x[i];
        return l.value_at(moved_pose(p, l.start, l.centre));
    } catch (...) {
        l.error = std::current_exception();
        nlopt_force_stop(l.opt);
        return -1;
    }
}

const char* stop_reason(nlopt_result r) {
    switch (r) {
    case NLOPT_XTOL_REACHED: return "step under the tolerance";
    case NLOPT_FTOL_REACHED: return "similarity change under the tolerance";
    case NLOPT_MAXEVAL_REACHED: return "evaluation limit";
    case NLOPT_ROUNDOFF_LIMITED: return "roundoff limited";
    case NLOPT_SUCCESS: return "converged";
    default: return nlopt_result_to_string(r);
    }
}

void check_scene(const Scene& scene, const Target& target) {
    if (scene.render.method != "raycast-gpu")
        throw UserError(scene.path + ": render.method: registration renders its DRRs with raycast-gpu, where they stay on the device (got " +
                        scene.render.method + ")");
    if (scene.render.mode != Mode::Xray) throw UserError(scene.path + ": render.mode: registration matches X-ray images (mode xray)");
    if (target.width != scene.output.width || target.height != scene.output.height)
        throw UserError("target: " + std::to_string(target.width) + " x " + std::to_string(target.height) + " pixels, the detector of " +
                        scene.path + " has " + std::to_string(scene.output.width) + " x " + std::to_string(scene.output.height));
}

// Every level's scene and target, refused before any search where one cannot be compared.
void level_inputs(const Scene& scene, const Target& target, const RegisterOptions& options, std::vector<Scene>& scenes,
                  std::vector<Target>& targets) {
    check_scene(scene, target);
    if (options.levels.empty()) throw UserError("registration: no levels");
    for (const RegistrationLevel& lv : options.levels) {
        if (!(lv.step > 0)) throw UserError("registration: a level's step must be greater than 0");
        scenes.push_back(binned_scene(scene, lv));
        targets.push_back(lv.factor == 1 ? target : binned_target(target, lv.factor));
        if (targets.back().valid_count < 9)
            throw UserError("target: binned " + std::to_string(lv.factor) + " x " + std::to_string(lv.factor) + " it keeps " +
                            std::to_string(targets.back().valid_count) + " valid pixels (too few to compare)");
    }
}

}  // namespace

void check_registration(const Scene& scene, const Target& target, const RegisterOptions& options) {
    std::vector<Scene> scenes;
    std::vector<Target> targets;
    level_inputs(scene, target, options, scenes, targets);
}

namespace {

struct Found {
    glm::dmat4 pose;
    double value = -2;
    nlopt_result stop = NLOPT_SUCCESS;
};

// One BOBYQA search of a level from `start`, its first trust radius `radius` (mm and degrees).
Found search(Level& level, const glm::dmat4& start, double radius, double tolerance, int max_evaluations) {
    level.start = start;
    level.centre = glm::dvec3(start * glm::dvec4(volume_centre(level.vol, level.scene.volume), 1.0));
    if (level.opt) nlopt_destroy(level.opt);
    level.opt = nlopt_create(NLOPT_LN_BOBYQA, 6);
    double lo[6], hi[6], x[6] = {0, 0, 0, 0, 0, 0};
    for (int i = 0; i < 6; ++i) lo[i] = -8 * radius, hi[i] = 8 * radius;
    nlopt_set_lower_bounds(level.opt, lo);
    nlopt_set_upper_bounds(level.opt, hi);
    nlopt_set_max_objective(level.opt, objective, &level);
    nlopt_set_initial_step1(level.opt, radius);
    nlopt_set_xtol_abs1(level.opt, tolerance);
    nlopt_set_maxeval(level.opt, max_evaluations);
    Found f;
    f.stop = nlopt_optimize(level.opt, x, &f.value);
    if (level.error) std::rethrow_exception(level.error);
    if (f.stop < 0) throw UserError(std::string("registration: NLopt BOBYQA failed: ") + nlopt_result_to_string(f.stop));
    PoseParams p;
    for (int i = 0; i < 6; ++i) p[size_t(i)] = x[i];
    f.pose = moved_pose(p, start, level.centre);
    return f;
}

// Where the source lies in the world (the scene's camera, before any volume.transform).
glm::dvec3 source_in_world(const Scene& scene, const Volume& vol) {
    Camera cam = scene.camera;
    cam.volume_transform = glm::dmat4(1.0);
    const CameraFrame f = make_frame(cam, vol, scene.output.width, scene.output.height);
    // make_frame leaves a patient-frame camera in the centred frame, c = D^T (p - centre).
    return cam.patient_frame ? vol.direction * f.eye + vol.centre : f.eye;
}

// Which of the first level's results goes on: the first search's (index 0) unless a restart at
// least halves its dissimilarity 1 - s, then the best of those. A false maximum is far worse
// than the true one (lung1: 1 - NCC 0.0097 against 0.0005 at binning 4), while along a direction
// the images barely tell apart (a smooth phantom tilted out of plane) restarts find poses hardly
// better, and moving there would only wander.
size_t clearly_best(const std::vector<double>& values) {
    size_t pick = 0;
    double bar = 1 - 0.5 * (1 - values[0]);
    for (size_t i = 1; i < values.size(); ++i)
        if (values[i] > bar) bar = values[i], pick = i;
    return pick;
}

// Two unit axes across the line from the source to `centre`: the out-of-plane rotations.
std::array<glm::dvec3, 2> across_view(glm::dvec3 source, glm::dvec3 centre) {
    const glm::dvec3 d = glm::normalize(centre - source);
    const glm::dvec3 ref = std::abs(d.z) < 0.9 ? glm::dvec3(0, 0, 1) : glm::dvec3(1, 0, 0);
    const glm::dvec3 a = glm::normalize(glm::cross(d, ref));
    return {a, glm::cross(d, a)};
}

}  // namespace

RegistrationResult register_volume(Context& ctx, const Scene& scene, const Volume& vol, const Target& target, const glm::dmat4& init,
                                   const RegisterOptions& options) {
    const auto begin = std::chrono::steady_clock::now();
    std::vector<Scene> scenes;
    std::vector<Target> targets;
    level_inputs(scene, target, options, scenes, targets);
    const glm::dvec3 source = source_in_world(scene, vol);
    RegistrationResult result;
    glm::dmat4 pose = init;
    std::vector<Found> candidates;  // the first level's restarts, judged at the next level
    for (size_t k = 0; k < scenes.size(); ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const RegistrationLevel& lv = options.levels[k];
        Level level(ctx, scenes[k], vol, targets[k], options.measure);
        const double radius = options.radius_mm * lv.factor / 4.0, tolerance = options.tolerance_mm * lv.factor / 4.0;
        if (!candidates.empty()) {
            // The restarts' results judged again at this level's finer resolution.
            std::vector<double> values;
            for (const Found& c : candidates) values.push_back(level.value_at(c.pose));
            pose = candidates[clearly_best(values)].pose;
            candidates.clear();
        }
        Found best = search(level, pose, radius, tolerance, options.max_evaluations);
        // The first level searches again from the pose it found tilted out of the image plane
        // both ways about both axes across the view: a single view sees such a tilt only through
        // the small changes it makes in the projection, and the similarity keeps false maxima
        // there (docs/REGISTRATION.md, "Where it fails").
        if (k == 0 && options.restart_tilt_deg > 0) {
            const glm::dmat4 found = best.pose;
            const glm::dvec3 c(found * glm::dvec4(volume_centre(vol, scene.volume), 1.0));
            candidates.push_back(best);  // first: the pose the restarts must clearly beat
            for (const glm::dvec3& axis : across_view(source, c))
                for (double sign : {-1.0, 1.0}) {
                    const glm::dvec3 r = sign * options.restart_tilt_deg * axis;
                    candidates.push_back(search(level, moved_pose({r.x, r.y, r.z, 0, 0, 0}, found, c), radius, tolerance, options.max_evaluations));
                }
            if (scenes.size() == 1) {  // no finer level: judged here
                std::vector<double> values;
                for (const Found& f : candidates) values.push_back(f.value);
                best = candidates[clearly_best(values)];
                candidates.clear();
            }
        }
        pose = best.pose;
        LevelReport rep;
        rep.level = lv, rep.width = scenes[k].output.width, rep.height = scenes[k].output.height;
        rep.evaluations = level.evaluations, rep.similarity = best.value, rep.seconds = seconds_since(t0), rep.stop = stop_reason(best.stop);
        result.evaluations += level.evaluations;
        result.similarity = best.value;
        result.levels.push_back(rep);
    }
    result.transform = pose;
    result.seconds = seconds_since(begin);
    return result;
}

nlohmann::json registration_json(const RegistrationResult& r, const RegisterOptions& options) {
    nlohmann::json rows = nlohmann::json::array();
    for (int i = 0; i < 4; ++i) rows.push_back({r.transform[0][i], r.transform[1][i], r.transform[2][i], r.transform[3][i]});
    nlohmann::json levels = nlohmann::json::array();
    for (const LevelReport& l : r.levels)
        levels.push_back({{"binning", l.level.factor}, {"step", l.level.step}, {"width", l.width}, {"height", l.height},
                          {"evaluations", l.evaluations}, {"similarity", l.similarity}, {"seconds", l.seconds}, {"stop", l.stop}});
    return {{"transform", rows},
            {"similarity", {{"measure", measure_name(options.measure)}, {"value", r.similarity}}},
            {"iterations", r.evaluations},
            {"drrs", r.evaluations},
            {"seconds", r.seconds},
            {"optimizer", "NLopt BOBYQA"},
            {"levels", levels}};
}

}  // namespace sc
