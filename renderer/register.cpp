#include "renderer/register.h"
#include "renderer/raycast_gpu.h"
#include "renderer/similarity_gpu.h"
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
        init_similarity_gpu(ctx, sim, target, gpu.output, 1);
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
        const SimilarityValues v = read_similarity(sim, 0, &mean);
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

RegistrationResult register_volume(Context& ctx, const Scene& scene, const Volume& vol, const Target& target, const glm::dmat4& init,
                                   const RegisterOptions& options) {
    const auto begin = std::chrono::steady_clock::now();
    std::vector<Scene> scenes;
    std::vector<Target> targets;
    level_inputs(scene, target, options, scenes, targets);
    RegistrationResult result;
    glm::dmat4 pose = init;
    for (size_t k = 0; k < scenes.size(); ++k) {
        const auto t0 = std::chrono::steady_clock::now();
        const RegistrationLevel& lv = options.levels[k];
        Level level(ctx, scenes[k], vol, targets[k], options.measure);
        level.start = pose;
        level.centre = glm::dvec3(pose * glm::dvec4(volume_centre(vol, scene.volume), 1.0));
        const double step = options.radius_mm * lv.factor / 4.0;
        level.opt = nlopt_create(NLOPT_LN_BOBYQA, 6);
        double lo[6], hi[6], x[6] = {0, 0, 0, 0, 0, 0};
        for (int i = 0; i < 6; ++i) lo[i] = -8 * step, hi[i] = 8 * step;
        nlopt_set_lower_bounds(level.opt, lo);
        nlopt_set_upper_bounds(level.opt, hi);
        nlopt_set_max_objective(level.opt, objective, &level);
        nlopt_set_initial_step1(level.opt, step);
        nlopt_set_xtol_abs1(level.opt, options.tolerance_mm * lv.factor / 4.0);
        nlopt_set_maxeval(level.opt, options.max_evaluations);
        double best = 0;
        const nlopt_result r = nlopt_optimize(level.opt, x, &best);
        if (level.error) std::rethrow_exception(level.error);
        if (r < 0) throw UserError(std::string("registration: NLopt BOBYQA failed: ") + nlopt_result_to_string(r));
        PoseParams p;
        for (int i = 0; i < 6; ++i) p[size_t(i)] = x[i];
        pose = moved_pose(p, level.start, level.centre);
        LevelReport rep;
        rep.level = lv, rep.width = scenes[k].output.width, rep.height = scenes[k].output.height;
        rep.evaluations = level.evaluations, rep.similarity = best, rep.seconds = seconds_since(t0), rep.stop = stop_reason(r);
        result.evaluations += level.evaluations;
        result.similarity = best;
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

double similarity_at(Context& ctx, const Scene& scene, const Volume& vol, const Target& target, const glm::dmat4& pose,
                     SimilarityMeasure measure, double step) {
    check_scene(scene, target);
    Level level(ctx, binned_scene(scene, {1, step}), vol, target, measure);
    return level.value_at(pose);
}

}  // namespace sc
