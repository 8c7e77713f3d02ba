#include "tools/runs/sweep.h"
#include "cpu/error.h"
#include "cpu/fli/build.h"
#include "cpu/fli/file.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include "cpu/metrics.h"
#include "tools/runs/measure.h"
#include <chrono>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

namespace sc {
namespace {
using nlohmann::json;

// "key=value" assignments from a JSON object of key -> value.
std::vector<std::string> assignments(const json& set) {
    std::vector<std::string> out;
    for (auto& [k, v] : set.items()) out.push_back(k + "=" + v.dump());
    return out;
}

// Every combination of a JSON object of key -> [values]: a list of assignment lists with the
// chosen values as JSON.
std::vector<std::pair<std::vector<std::string>, json>> grid(const json& vary, const std::string& where) {
    std::vector<std::pair<std::vector<std::string>, json>> out = {{{}, json::object()}};
    for (auto& [k, values] : vary.items()) {
        if (!values.is_array() || values.empty()) throw UserError(where + ": vary." + k + ": must be a non-empty array");
        std::vector<std::pair<std::vector<std::string>, json>> next;
        for (auto& prefix : out)
            for (auto& v : values) {
                auto c = prefix;
                c.first.push_back(k + "=" + v.dump());
                c.second[k] = v;
                next.push_back(c);
            }
        out = next;
    }
    return out;
}

std::string fnv1a(const std::string& s) {
    uint64_t h = 1469598103934665603ull;
    for (unsigned char c : s) h = (h ^ c) * 1099511628211ull;
    char buf[17];
    std::snprintf(buf, sizeof buf, "%016llx", (unsigned long long)h);
    return buf;
}

struct Point {
    std::string scene_name, method;
    std::string scene_path;
    std::vector<std::string> overrides;  // scene set, scene vary, method set, method vary
    std::vector<std::string> reference_overrides;
    json params;                         // the varied values, for the charts
    std::string reference_kind;          // "analytic" or "raycast-cpu"
    json build = json::object();         // fli: the database's build parameters ("build.*" keys)
};

// Builds (or finds in the cache) the fragmented-line database a point names with its build.*
// keys: block, overlap or overlap_fraction, res (theta = phi) or theta and phi, directions,
// layout, threshold, quantize. Returns its path; sets the build time and size.
std::string fli_database(const Point& p, const std::string& cache, double* build_s, uint64_t* bytes) {
    const json& b = p.build;
    FliParams fp;
    fp.block = b.value("block", fp.block);
    fp.overlap = b.contains("overlap_fraction") ? int(std::floor(fp.block * double(b["overlap_fraction"]))) : b.value("overlap", fp.overlap);
    fp.res_theta = b.value("res", b.value("theta", fp.res_theta));
    fp.res_phi = b.value("res", b.value("phi", fp.res_phi));
    fp.threshold = b.value("threshold", 0.0);
    fp.quantize = b.value("quantize", 0);
    fp.directions = b.value("directions", "theta-phi") == "octahedral" ? FliDirections::Octahedral : FliDirections::ThetaPhi;
    fp.layout = b.value("layout", "direction-first") == "position-first" ? FliLayout::PositionFirst : FliLayout::DirectionFirst;
    Scene s = load_scene(p.scene_path, p.reference_overrides);
    fp.cells_domain = s.volume.cells_domain;
    std::ifstream f(p.scene_path);
    std::stringstream text;
    text << f.rdbuf();
    std::string key = text.str() + b.dump();
    for (const std::string& x : p.reference_overrides) key += "\n" + x;
    std::string path = cache + "/fli-" + fnv1a(key) + ".fli", info = path + ".json";
    if (std::filesystem::exists(path) && std::filesystem::exists(info)) {
        json j = try_parse_json(read_file(info, info));
        if (j.is_object() && j.value("build_s", json()).is_number() && j.value("bytes", json()).is_number_unsigned()) {
            *build_s = j["build_s"], *bytes = j["bytes"];
            return path;
        }  // a damaged cache record: the database is built again
    }
    Volume vol = load_scene_volume(s.volume);
    check_fli_params(fp, vol.dims);
    if (2 * fli_estimate(fp, vol.dims, 0.25).bytes > memory_budget_bytes()) throw UserError("fli: over the memory budget");
    auto t0 = std::chrono::steady_clock::now();
    FliDatabase db = build_fli(vol, s.xray, fp, nullptr, nullptr);
    *build_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    *bytes = fli_bytes(db);
    write_fli(db, path);
    write_file_atomically(info, json{{"build_s", *build_s}, {"bytes", *bytes}}.dump() + "\n", "database's cache record");
    return path;
}

// A point's scene assignments for reading its settings before its database exists: a fli point
// names a placeholder database (the scene's other keys are what count then).
std::vector<std::string> probe_overrides(const Point& p) {
    std::vector<std::string> o = p.overrides;
    if (p.method == "fli") o.push_back("render.fli.database=\"unbuilt\"");
    return o;
}

// The converged reference of a point: the exact image (analytic) or the CPU reference in double
// precision at one eighth of the finest step the scene's points try, same filter, no early
// termination, no jitter. Cached under out/cache by a hash of the scene file and assignments;
// `path` gets the cached file, which the peers' points are compared with (tools/peers/vtk).
Image reference_image(const Point& p, double finest_step, const std::string& cache_dir, std::string& path) {
    std::vector<std::string> o = p.reference_overrides;
    if (p.reference_kind == "analytic") {
        o.push_back("render={\"method\":\"analytic\",\"mode\":\"xray\"}");
    } else {
        Scene probe = load_scene(p.scene_path, probe_overrides(p));
        json r = {{"method", "raycast-cpu"}, {"mode", mode_name(probe.render.mode)}, {"step", finest_step / 8},
                  {"filter", filter_name(probe.render.filter)}, {"classification", probe.render.pre_classification ? "pre" : "post"},  // pre-integrated: the post-classified limit both converge to
                  {"isovalue", probe.render.isovalue}, {"early_termination", false}, {"skip_empty", false}};
        if (probe.render.shading.composite || probe.render.mode == Mode::Iso) r["shading"] = shading_json(probe.render.shading);
        o.push_back("render=" + r.dump());
    }
    std::ifstream f(p.scene_path);
    std::stringstream text;
    text << f.rdbuf();
    std::string key = text.str();
    for (const std::string& x : o) key += "\n" + x;
    path = cache_dir + "/ref-" + fnv1a(key) + ".exr";
    if (std::filesystem::exists(path)) return read_exr(path);
    Scene s = load_scene(p.scene_path, o);
    Renderer r;
    Volume vol = p.reference_kind == "analytic" ? Volume{} : load_scene_volume(s.volume);
    init_renderer(r, s, vol, -1);
    Image img = render_frame(r, s, vol);
    destroy_renderer(r);
    write_exr(img, path);
    return img;
}

}  // namespace

// A string member a sweep file must have, or a UserError naming the file and the field.
static std::string required_string(const json& j, const char* key, const std::string& where) {
    if (!j.is_object() || !j.contains(key) || !j[key].is_string()) fail(where, std::string(key) + ": needs a string");
    return j[key];
}

int run_sweep(const std::string& sweep_path, const std::string& out_path, int device) {
    if (out_path.empty()) throw UserError("--sweep: -o results.json is required");
    check_writable(out_path);  // before any work
    json sweep = parse_json(read_file(sweep_path, sweep_path), sweep_path);
    if (!sweep.is_object() || !sweep.contains("scenes") || !sweep.contains("methods"))
        fail(sweep_path, "needs \"scenes\" and \"methods\"");
    for (auto& [k, _] : sweep.items())
        if (k != "scenes" && k != "methods" && k != "frames" && k != "name") fail(sweep_path, k + ": unknown key");
    int frames = sweep.value("frames", 5);
    std::filesystem::path base = std::filesystem::path(sweep_path).parent_path();
    std::vector<Point> points;
    std::map<std::string, double> finest;  // per scene name: the smallest step any of its points tries
    for (const json& sc : sweep["scenes"]) {
        std::string name = required_string(sc, "name", sweep_path + ": scenes"), file = (base / required_string(sc, "scene", sweep_path + ": " + name)).string();
        json sset = sc.value("set", json::object()), svary = sc.value("vary", json::object());
        std::string ref = sc.value("reference", "raycast-cpu");
        for (const json& m : sweep["methods"]) {
            std::string method = required_string(m, "method", sweep_path + ": methods");
            json only = m.value("scenes", json::array());
            if (!only.empty() && std::find(only.begin(), only.end(), name) == only.end()) continue;
            for (auto& [sa, sv] : grid(svary, sweep_path + ": " + name))
                for (auto& [ma, mv] : grid(m.value("vary", json::object()), sweep_path + ": " + method)) {
                    Point p{name, method, file, assignments(sset), assignments(sset), json::object(), ref};
                    p.overrides.insert(p.overrides.end(), sa.begin(), sa.end());
                    p.reference_overrides.insert(p.reference_overrides.end(), sa.begin(), sa.end());
                    p.overrides.push_back("render.method=\"" + method + "\"");
                    for (auto& x : assignments(m.value("set", json::object()))) p.overrides.push_back(x);
                    for (const std::string& x : ma)
                        if (x.rfind("build.", 0) != 0) p.overrides.push_back(x);
                    // The method's fixed settings are part of what the point is: two entries of one
                    // method that differ only there (a filter) must not look alike in the charts.
                    p.params = m.value("set", json::object());
                    p.params.update(sv);
                    p.params.update(mv);
                    for (auto& [k, v] : mv.items())
                        if (k.rfind("build.", 0) == 0) p.build[k.substr(6)] = v;
                    points.push_back(p);
                }
        }
    }
    for (const Point& p : points) {
        Scene s;
        try {
            s = load_scene(p.scene_path, probe_overrides(p));
        } catch (const UserError&) {
            continue;  // reported when the point runs
        }
        auto it = finest.find(p.scene_name);
        finest[p.scene_name] = it == finest.end() ? s.render.step : std::min(it->second, s.render.step);
    }
    std::string cache = "out/cache";
    std::filesystem::create_directories(cache);
    json results = {{"sweep", sweep_path}, {"frames", frames}, {"points", json::array()}, {"skipped", json::array()}};
    auto start = std::chrono::steady_clock::now();
    for (size_t i = 0; i < points.size(); ++i) {
        const Point& p = points[i];
        double elapsed = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
        std::printf("[%zu/%zu, %.0f s, about %.0f s left] %s / %s %s\n", i + 1, points.size(), elapsed,
                    i ? elapsed / double(i) * double(points.size() - i) : 0.0, p.scene_name.c_str(), p.method.c_str(), p.params.dump().c_str());
        std::fflush(stdout);
        Variant v;
        v.label = p.method;
        std::vector<Variant*> list = {&v};
        try {
            double build_s = 0;
            uint64_t db_bytes = 0;
            std::vector<std::string> overrides = p.overrides;
            if (p.method == "fli") {
                std::string db = fli_database(p, cache, &build_s, &db_bytes);
                overrides.push_back("render.fli.database=" + json(std::filesystem::absolute(db).string()).dump());
            }
            v.scene = load_scene(p.scene_path, overrides);
            MeasureResult m = measure(list, frames, device);
            std::string ref_path;
            Image ref = reference_image(p, finest[p.scene_name], cache, ref_path);
            ErrorMetrics e = compare_images(v.last, ref);
            auto [lo, hi] = std::minmax_element(v.ms.begin(), v.ms.end());
            double med = median_of(v.ms);
            results["points"].push_back({{"scene", p.scene_name}, {"method", p.method}, {"params", p.params},
                                         {"mode", mode_name(v.scene.render.mode)}, {"device", device_name(v.r)},
                                         {"first_ms", v.first_ms}, {"median_ms", med}, {"min_ms", *lo}, {"max_ms", *hi},
                                         {"other_cores", m.other_cores}, {"rejected_runs", m.rejected},
                                         {"disturbed", m.other_cores > 0.25}, {"work", v.stats.samples},
                                         {"work_per_s", double(v.stats.samples) / (med / 1e3)}, {"memory_bytes", v.stats.memory_bytes},
                                         {"reference", p.reference_kind}, {"rmse", e.rmse}, {"max_abs", e.max_abs},
                                         {"psnr", e.psnr}, {"ssim", e.ssim}, {"scene_file", p.scene_path},
                                         {"overrides", overrides}, {"reference_file", ref_path}});
            if (p.method == "fli") results["points"].back()["fli"] = {{"build_s", build_s}, {"bytes", db_bytes}, {"build", p.build}};
        } catch (const UserError& e) {
            std::printf("  skipped: %s\n", e.what());
            results["skipped"].push_back({{"scene", p.scene_name}, {"method", p.method}, {"params", p.params}, {"why", e.what()}});
        }
        release(list);
    }
    write_file_atomically(out_path, results.dump(1) + "\n", "results");
    std::printf("%s: %zu points, %zu skipped\n", out_path.c_str(), results["points"].size(), results["skipped"].size());
    return 0;
}

}  // namespace sc
