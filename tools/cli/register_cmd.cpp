// slicecast register: the volume's rigid pose from an X-ray image (renderer/register.h).
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include "renderer/register.h"
#include "tools/cli/args.h"
#include "tools/cli/commands.h"
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace sc {

namespace {

// "4,2,1" -> {"4", "2", "1"}
std::vector<std::string> comma_items(const std::string& option, const std::string& text) {
    std::vector<std::string> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) out.push_back(item);
    if (out.empty()) throw UserError(option + ": needs a comma-separated list");
    return out;
}

}  // namespace

int cmd_register(const std::vector<std::string>& args) {
    std::string scene_path, target_path, init_path, output;
    std::vector<std::string> overrides;
    std::vector<int> factors;
    std::vector<double> steps;
    int device = -1;
    RegisterOptions options;
    for (size_t i = 0; i < args.size(); ++i) {
        const std::string& x = args[i];
        auto value = [&]() -> const std::string& {
            if (i + 1 >= args.size()) throw UserError(x + ": needs a value");
            return args[++i];
        };
        if (x == "--target") target_path = value();
        else if (x == "--init") init_path = value();
        else if (x == "-o" || x == "--output") output = value();
        else if (x == "--set") overrides.push_back(value());
        else if (x == "--device") device = int(parse_integer(x, value(), 0, 1000));
        else if (x == "--levels") {
            for (const std::string& f : comma_items(x, value())) factors.push_back(int(parse_integer(x, f, 1, 64)));
        } else if (x == "--steps") {
            for (const std::string& st : comma_items(x, value())) steps.push_back(parse_number(x, st));
        }
        else if (x == "--max-evaluations") options.max_evaluations = int(parse_integer(x, value(), 1, 1000000));
        else if (x == "--radius-mm") options.radius_mm = parse_number(x, value());
        else if (x == "--restart-tilt-deg") {
            options.restart_tilt_deg = parse_number(x, value());
            if (options.restart_tilt_deg < 0 || options.restart_tilt_deg > 90) throw UserError("--restart-tilt-deg: must lie in 0..90");
        }
        else if (x == "--measure") {
            const std::string& m = value();
            if (m == "ncc") options.measure = SimilarityMeasure::Ncc;
            else if (m == "gc" || m == "gradient-correlation") options.measure = SimilarityMeasure::Gradient;
            else throw UserError("--measure: '" + m + "' is not ncc or gc (gradient correlation)");
        } else if (!x.empty() && x[0] == '-') throw UserError(x + ": unknown option");
        else if (scene_path.empty()) scene_path = x;
        else throw UserError("unexpected argument '" + x + "'");
    }
    if (scene_path.empty() || target_path.empty() || init_path.empty() || output.empty())
        throw UserError("usage: slicecast register SCENE.json --target IMAGE --init INIT.json -o RESULT.json");
    if (!(options.radius_mm > 0)) throw UserError("--radius-mm: must be greater than 0");
    if (!factors.empty() || !steps.empty()) {
        if (factors.empty()) factors.assign(steps.size(), 1);
        // The default levels' rule (docs/REGISTRATION.md): a step of f voxels at binning f, at least 2.
        if (steps.empty())
            for (int f : factors) steps.push_back(std::max(2.0, double(f)));
        if (factors.size() != steps.size())
            throw UserError("--steps: " + std::to_string(steps.size()) + " steps for " + std::to_string(factors.size()) + " levels");
        options.levels.clear();
        for (size_t k = 0; k < factors.size(); ++k) {
            if (!(steps[k] > 0)) throw UserError("--steps: each must be greater than 0");
            options.levels.push_back({factors[k], steps[k]});
        }
    }
    namespace fs = std::filesystem;
    for (const std::string& input : {scene_path, target_path, init_path}) {
        std::error_code ec;
        if (fs::exists(output, ec) && fs::equivalent(output, input, ec))
            throw UserError(output + ": is also an input (" + input + "); not overwritten");
    }
    // Every input checked before the volume is loaded and the search starts.
    Scene scene = load_scene(scene_path, overrides);
    const Target target = read_target(target_path);
    const glm::dmat4 init = read_rigid_transform(init_path);
    check_registration(scene, target, options);
    check_writable(output);
    Volume vol = load_scene_volume(scene.volume);
    Context ctx;
    create_context(ctx, device);
    RegistrationResult r;
    try {
        r = register_volume(ctx, scene, vol, target, init, options);
    } catch (...) {
        destroy_context(ctx);
        throw;
    }
    destroy_context(ctx);
    const nlohmann::json j = registration_json(r, options);
    write_file_atomically(output, j.dump(2) + "\n", "the registration's result");
    std::printf("registered in %.2f s: %s %.6f after %d DRRs\n", r.seconds, measure_name(options.measure), r.similarity, r.evaluations);
    return 0;
}

}  // namespace sc
