#include "cpu/scene.h"
#include "cpu/attenuation.h"
#include <cstdio>
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include "cpu/io.h"
#include <cmath>
#include <set>

namespace sc {
namespace {
using nlohmann::json;

// Reads the members of one JSON object, every key checked against the ones it knows.
struct Section {
    const json& j;
    std::string name;  // "render"
    const std::string& file;

    std::string where(const std::string& key) const { return file + ": " + (name.empty() ? "" : name + ".") + key; }
    void only(std::set<std::string> keys) const {
        for (auto& [key, _] : j.items())
            if (!keys.count(key)) throw UserError(where(key) + ": unknown key");
    }
    bool has(const std::string& key) const { return j.contains(key); }
    double number(const std::string& key, double fallback) const {
        if (!has(key)) return fallback;
        if (!j[key].is_number()) throw UserError(where(key) + ": must be a number");
        double v = j[key].get<double>();
        if (!std::isfinite(v)) throw UserError(where(key) + ": must be finite");
        return v;
    }
    double positive(const std::string& key, double fallback) const {
        double v = number(key, fallback);
        if (!(v > 0)) throw UserError(where(key) + ": must be greater than 0");
        return v;
    }
    long long integer(const std::string& key, long long fallback, long long lo, long long hi) const {
        if (!has(key)) return fallback;
        if (!j[key].is_number_integer()) throw UserError(where(key) + ": must be an integer");
        long long v = j[key].get<long long>();
        if (v < lo || v > hi)
            throw UserError(where(key) + ": must be between " + std::to_string(lo) + " and " + std::to_string(hi));
        return v;
    }
    bool boolean(const std::string& key, bool fallback) const {
        if (!has(key)) return fallback;
        if (!j[key].is_boolean()) throw UserError(where(key) + ": must be true or false");
        return j[key].get<bool>();
    }
    std::string string(const std::string& key, const std::string& fallback) const {
        if (!has(key)) return fallback;
        if (!j[key].is_string()) throw UserError(where(key) + ": must be a string");
        return j[key].get<std::string>();
    }
    std::string choice(const std::string& key, const std::string& fallback, std::vector<std::string> options) const {
        std::string v = string(key, fallback);
        for (auto& o : options) if (o == v) return v;
        std::string list;
        for (auto& o : options) list += (list.empty() ? "" : ", ") + o;
        throw UserError(where(key) + ": '" + v + "' is not one of " + list);
    }
    Section sub(const std::string& key) const {
        static const json empty = json::object();
        if (!has(key)) return {empty, key, file};
        if (!j[key].is_object()) throw UserError(where(key) + ": must be an object");
        return {j[key], name.empty() ? key : name + "." + key, file};
    }
    // n finite numbers, flat or as rows of equal length (a 3 x 4 matrix as 12 numbers or 3 rows of
    // 4, as numpy's tolist() gives), row-major.
    std::vector<double> numbers(const std::string& key, size_t n, const std::string& shape) const {
        const std::string what = where(key) + ": must be " + shape;
        const json& a = j[key];
        if (!a.is_array()) throw UserError(what);
        std::vector<double> out;
        for (const json& e : a) {
            if (e.is_array()) {
                if (e.size() * a.size() != n) throw UserError(what);
                for (const json& x : e) {
                    if (!x.is_number()) throw UserError(what);
                    out.push_back(x.get<double>());
                }
            } else {
                if (!e.is_number()) throw UserError(what);
                out.push_back(e.get<double>());
            }
        }
        if (out.size() != n) throw UserError(what + " (got " + std::to_string(out.size()) + ")");
        for (double x : out)
            if (!std::isfinite(x)) throw UserError(where(key) + ": must be finite");
        return out;
    }
    glm::dvec3 vec3(const std::string& key, glm::dvec3 fallback) const {
        if (!has(key)) return fallback;
        const json& a = j[key];
        if (!a.is_array() || a.size() != 3) throw UserError(where(key) + ": must be an array of 3 numbers");
        glm::dvec3 v;
        for (int i = 0; i < 3; ++i) {
            if (!a[i].is_number()) throw UserError(where(key) + ": must be an array of 3 numbers");
            v[i] = a[i].get<double>();
        }
        return v;
    }
};

void apply_override(json& j, const std::string& assignment, const std::string& file) {
    size_t eq = assignment.find('=');
    if (eq == std::string::npos || eq == 0) throw UserError("--set " + assignment + ": expected key.path=value");
    std::string path = assignment.substr(0, eq), text = assignment.substr(eq + 1);
    // A bare word is a string; what opens as an object, array or string must parse as one (a
    // number beyond double range inside an object would otherwise turn the object into a string).
    const size_t first = text.find_first_not_of(" \t");
    const bool structured = first != std::string::npos && std::string("{[\"").find(text[first]) != std::string::npos;
    json value = structured ? parse_json(text, "--set " + path) : try_parse_json(text);
    if (value.is_discarded()) value = text;
    json* node = &j;
    size_t start = 0;
    while (true) {
        size_t dot = path.find('.', start);
        std::string key = path.substr(start, dot == std::string::npos ? std::string::npos : dot - start);
        if (key.empty()) throw UserError("--set " + assignment + ": empty key in '" + path + "'");
        if (!node->is_object()) throw UserError(file + ": " + path + ": cannot set inside a non-object");
        if (dot == std::string::npos) {
            // null removes the key, so its default applies (--vary render.shading=null,{}).
            if (value.is_null()) node->erase(key);
            else (*node)[key] = value;
            return;
        }
        node = &(*node)[key];
        if (node->is_null()) *node = json::object();
        start = dot + 1;
    }
}

TransferFunction parse_tf(const Section& t) {
    t.only({"points", "preset", "opacity_unit_mm"});
    if (t.has("points") == t.has("preset")) throw UserError(t.where("points") + ": give either points or preset");
    TransferFunction tf;
    if (t.has("preset")) {
        try {
            tf = tf_preset(t.string("preset", ""));
        } catch (const UserError& e) {
            throw UserError(t.file + ": " + e.what());
        }
    }
    else {
        const json& pts = t.j["points"];
        if (!pts.is_array() || pts.empty()) throw UserError(t.where("points") + ": must be a non-empty array");
        for (size_t i = 0; i < pts.size(); ++i) {
            std::string w = t.where("points[" + std::to_string(i) + "]");
            const json& p = pts[i];
            if (!p.is_array() || p.size() != 5) throw UserError(w + ": must be [value, r, g, b, a]");
            double v[5];
            for (int c = 0; c < 5; ++c) {
                if (!p[c].is_number()) throw UserError(w + ": must be [value, r, g, b, a] numbers");
                v[c] = p[c].get<double>();
                if (!std::isfinite(v[c])) throw UserError(w + ": must be finite");
                if (c > 0 && (v[c] < 0 || v[c] > 1)) throw UserError(w + ": r, g, b, a must lie in [0, 1]");
            }
            if (i > 0 && v[0] <= tf.points.back().value) throw UserError(w + ": values must increase");
            tf.points.push_back({v[0], {v[1], v[2], v[3], v[4]}});
        }
    }
    tf.opacity_unit_mm = t.positive("opacity_unit_mm", tf.opacity_unit_mm);
    return tf;
}

}  // namespace

namespace {

// A relative path in a scene is relative to the scene file.
std::string relative_to_scene(const std::string& scene_path, const std::string& file) {
    if (file.empty() || file[0] == '/') return file;
    size_t slash = scene_path.find_last_of('/');
    return slash == std::string::npos ? file : scene_path.substr(0, slash + 1) + file;
}

// A 4 x 4 rigid transform, row-major (16 numbers or 4 rows of 4): R orthonormal with determinant
// +1, last row (0, 0, 0, 1); 1e-6 admits matrices printed to 7 digits.
glm::dmat4 rigid_transform(const Section& c, const std::string& key) {
    std::vector<double> m = c.numbers(key, 16, "a 4 x 4 rigid transform (16 numbers or 4 rows of 4)");
    glm::dmat4 t;
    for (int r = 0; r < 4; ++r)
        for (int k = 0; k < 4; ++k) t[k][r] = m[size_t(4 * r + k)];  // glm is column-major
    const glm::dmat3 R(t);
    double off = 0;
    const glm::dmat3 e = glm::transpose(R) * R - glm::dmat3(1.0);
    for (int a = 0; a < 3; ++a)
        for (int b = 0; b < 3; ++b) off = std::max(off, std::abs(e[a][b]));
    if (off > 1e-6 || std::abs(glm::determinant(R) - 1) > 1e-6 || m[12] != 0 || m[13] != 0 || m[14] != 0 || m[15] != 1)
        throw UserError(c.where(key) + ": must be rigid (a rotation with determinant +1 and a translation; last row 0 0 0 1)");
    return t;
}

}  // namespace

glm::dmat4 parse_rigid_transform(const nlohmann::json& obj, const std::string& key, const std::string& file) {
    return rigid_transform(Section{obj, "", file}, key);
}

namespace {

VolumeSpec parse_volume(const Section& v, const std::string& scene_path) {
    v.only({"file", "phantom", "size", "extent_mm", "frame", "series", "domain", "transform"});
    if (v.has("file") == v.has("phantom")) throw UserError(v.where("file") + ": give either file or phantom");
    if (v.has("file") && (v.has("size") || v.has("extent_mm")))
        throw UserError(v.where("size") + ": size and extent_mm belong to phantoms");
    VolumeSpec spec;
    spec.file = v.string("file", "");
    if (!v.has("file")) spec.phantom = v.choice("phantom", "shepp-logan", {"shepp-logan", "marschner-lobb"});
    glm::dvec3 size = v.vec3("size", glm::dvec3(128));
    for (int a = 0; a < 3; ++a)
        if (size[a] != std::floor(size[a]) || size[a] < 2 || size[a] > 4096)
            throw UserError(v.where("size") + ": each must be an integer from 2 to 4096");
    spec.size = glm::ivec3(size);
    spec.extent_mm = v.positive("extent_mm", 256.0);
    spec.patient_frame = v.choice("frame", "centred", {"centred", "patient"}) == "patient";
    spec.series = v.string("series", "");
    spec.cells_domain = v.choice("domain", "voxel-centres", {"voxel-centres", "voxel-cells"}) == "voxel-cells";
    if (v.has("transform")) spec.transform = rigid_transform(v, "transform");
    if (v.has("series") && !v.has("file")) throw UserError(v.where("series") + ": belongs to a DICOM file (a folder)");
    spec.file = relative_to_scene(scene_path, spec.file);
    return spec;
}

// camera.projection "detector": source, isocentre, flat detector and pose (docs/CONVENTIONS.md,
// "Projection geometry").
void parse_detector(const Section& c, Camera& cam) {
    c.only({"projection", "source_to_detector_mm", "source_to_isocenter_mm", "detector", "target_mm", "primary_deg", "secondary_deg", "pose"});
    for (const char* k : {"source_to_detector_mm", "source_to_isocenter_mm", "detector"})
        if (!c.has(k)) throw UserError(c.where(k) + ": missing (projection detector)");
    cam.source_to_detector_mm = c.positive("source_to_detector_mm", 0);
    cam.source_to_isocenter_mm = c.positive("source_to_isocenter_mm", 0);
    Section d = c.sub("detector");
    d.only({"pixels", "spacing_mm", "offset_mm"});
    if (!d.has("pixels") || !d.has("spacing_mm")) throw UserError(d.where(d.has("pixels") ? "spacing_mm" : "pixels") + ": missing");
    std::vector<double> px = d.numbers("pixels", 2, "[columns, rows]");
    for (double n : px)
        if (n != std::floor(n) || n < 1 || n > 16384) throw UserError(d.where("pixels") + ": each must be an integer from 1 to 16384");
    cam.detector.pixels = {int(px[0]), int(px[1])};
    std::vector<double> sp = d.numbers("spacing_mm", 2, "[along u, along v] in mm");
    if (!(sp[0] > 0 && sp[1] > 0)) throw UserError(d.where("spacing_mm") + ": each must be greater than 0");
    cam.detector.spacing_mm = {sp[0], sp[1]};
    if (d.has("offset_mm")) {
        std::vector<double> off = d.numbers("offset_mm", 2, "[along u, along v] in mm");
        cam.detector.offset_mm = {off[0], off[1]};
    }
    cam.target_mm = c.vec3("target_mm", glm::dvec3(0));
    cam.has_target = c.has("target_mm");
    cam.primary_deg = c.number("primary_deg", 0);
    cam.secondary_deg = c.number("secondary_deg", 0);
    if (c.has("pose")) {
        for (const char* k : {"primary_deg", "secondary_deg", "target_mm"})
            if (c.has(k)) throw UserError(c.where(k) + ": the pose gives the C-arm's angles and isocentre; give one or the other");
        cam.pose = rigid_transform(c, "pose");
        cam.has_pose = true;
    }
}

// camera.projection "matrix": P, 3 x 4, row-major. Its left block must be invertible: the source
// is P's null space, -M^-1 p.
void parse_matrix(const Section& c, Camera& cam) {
    c.only({"projection", "matrix"});
    if (!c.has("matrix")) throw UserError(c.where("matrix") + ": missing (projection matrix)");
    std::vector<double> m = c.numbers("matrix", 12, "a 3 x 4 projection matrix (12 numbers or 3 rows of 4)");
    double scale = 1;
    for (int r = 0; r < 3; ++r) {
        for (int k = 0; k < 3; ++k) cam.matrix_m[k][r] = m[size_t(4 * r + k)];
        cam.matrix_p[r] = m[size_t(4 * r + 3)];
        scale *= glm::length(glm::dvec3(m[size_t(4 * r)], m[size_t(4 * r + 1)], m[size_t(4 * r + 2)]));
    }
    // |det M| against the product of its row lengths (Hadamard's bound): 1 for orthogonal rows, 0
    // for dependent ones; below 1e-12 the source and the rays are lost to rounding.
    if (!(std::abs(glm::determinant(cam.matrix_m)) > 1e-12 * scale))
        throw UserError(c.where("matrix") + ": its left 3 x 3 block is singular (P has no single source point)");
}

Camera parse_camera(const Section& c) {
    Camera cam;
    const std::string projection = c.choice("projection", "perspective", {"perspective", "orthographic", "detector", "matrix"});
    if (projection == "detector" || projection == "matrix") {
        cam.geometry = projection == "detector" ? Geometry::Detector : Geometry::Matrix;
        if (projection == "detector") parse_detector(c, cam);
        else parse_matrix(c, cam);
        return cam;
    }
    c.only({"projection", "fov_deg", "height_mm", "azimuth_deg", "elevation_deg", "distance_mm", "target_mm"});
    cam.perspective = projection == "perspective";
    cam.fov_deg = c.number("fov_deg", cam.fov_deg);
    if (!(cam.fov_deg > 0 && cam.fov_deg < 180)) throw UserError(c.where("fov_deg") + ": must lie in (0, 180)");
    cam.height_mm = c.has("height_mm") ? c.positive("height_mm", 0) : 0;
    cam.azimuth_deg = c.number("azimuth_deg", 0);
    cam.elevation_deg = c.number("elevation_deg", 0);
    // At +-90 degrees the view is parallel to +z, the up direction: the image has no orientation.
    if (!(std::abs(cam.elevation_deg) < 90)) throw UserError(c.where("elevation_deg") + ": must lie in (-90, 90)");
    cam.distance_mm = c.has("distance_mm") ? c.positive("distance_mm", 0) : 0;
    cam.target_mm = c.vec3("target_mm", glm::dvec3(0));
    cam.has_target = c.has("target_mm");
    return cam;
}

// render.shading: the model and its coefficients; which modes and methods shade is checked by the caller.
Shading parse_shading(const Section& sh) {
    sh.only({"model", "ambient", "diffuse", "specular", "shininess", "gradient_threshold", "gradient_opacity"});
    Shading out;
    sh.choice("model", "blinn-phong", {"blinn-phong"});
    auto coefficient = [&](const char* key, double fallback) {
        double v = sh.number(key, fallback);
        if (!(v >= 0 && v <= 1)) throw UserError(sh.where(key) + ": must lie in [0, 1]");
        return v;
    };
    out.ambient = coefficient("ambient", out.ambient);
    out.diffuse = coefficient("diffuse", out.diffuse);
    out.specular = coefficient("specular", out.specular);
    out.shininess = sh.number("shininess", out.shininess);
    // At least 1, so that the specular term's slope in n.l stays bounded (the conformance bound).
    if (!(out.shininess >= 1 && out.shininess <= 1024)) throw UserError(sh.where("shininess") + ": must lie in [1, 1024]");
    out.gradient_threshold = sh.number("gradient_threshold", 0);
    if (out.gradient_threshold < 0) throw UserError(sh.where("gradient_threshold") + ": must be at least 0");
    if (sh.has("gradient_opacity")) {
        std::vector<double> g = sh.numbers("gradient_opacity", 2, "[lo, hi], gradient lengths in value per mm");
        if (!(g[0] >= 0 && g[1] > g[0])) throw UserError(sh.where("gradient_opacity") + ": needs 0 <= lo < hi");
        out.opacity_lo = g[0], out.opacity_hi = g[1];
    }
    return out;
}

RenderSettings parse_render(const Section& r) {
    r.only({"method", "mode", "step", "filter", "classification", "isovalue", "early_termination", "jitter", "seed", "slices", "fli", "skip_empty",
            "skip_brick", "skip_min_empty", "skip_lookups", "diagnostic", "table_lookup", "volume_fetch", "workgroup", "integration", "batch", "shading", "brick_voxels", "device_memory_mb",
            "preintegration_table"});
    RenderSettings out;
    out.method = r.choice("method", out.method, {"raycast-cpu", "raycast-gpu", "slices-va3d", "slices-va3d-clip", "shells",
                                                 "slices-oa2d", "slices-oa2d-trilinear", "fli", "analytic"});
    std::string mode = r.choice("mode", "composite", {"composite", "xray", "mip", "iso"});
    out.mode = mode == "composite" ? Mode::Composite : mode == "xray" ? Mode::Xray : mode == "mip" ? Mode::Mip : Mode::Iso;
    out.step = r.positive("step", out.step);
    if (out.step < 1e-3 || out.step > 1e3) throw UserError(r.where("step") + ": must lie in [0.001, 1000] voxels");
    std::string filter = r.choice("filter", "trilinear", {"nearest", "trilinear", "tricubic"});
    out.filter = filter == "nearest" ? Filter::Nearest : filter == "trilinear" ? Filter::Trilinear : Filter::Tricubic;
    const std::string classification = r.choice("classification", "post", {"post", "pre", "pre-integrated"});
    out.pre_classification = classification == "pre";
    out.pre_integrated = classification == "pre-integrated";
    if (out.pre_integrated && out.mode != Mode::Composite && out.mode != Mode::Xray)
        throw UserError(r.where("classification") + ": pre-integrated: modes composite and xray (a maximum or an iso crossing "
                        "of a linear segment lies at a sample already)");
    if (out.pre_integrated && (out.method == "fli" || out.method == "analytic"))
        throw UserError(r.where("classification") + ": pre-integrated: the ray casters and the slicing methods only (" + out.method +
                        " takes no samples to make segments of)");
    // 4096^2 float RGBA entries are 256 MiB on the host and as much on the device.
    out.preint_table_size = int(r.integer("preintegration_table", out.preint_table_size, 2, 4096));
    if (r.has("preintegration_table") && !(out.pre_integrated && out.mode == Mode::Composite))
        throw UserError(r.where("preintegration_table") + ": sizes the composite pre-integration table (classification pre-integrated, "
                        "mode composite; xray integrates its segments exactly)");
    out.isovalue = r.number("isovalue", out.isovalue);
    out.early_termination = r.boolean("early_termination", out.early_termination);
    out.jitter = r.boolean("jitter", out.jitter);
    out.seed = uint32_t(r.integer("seed", 0, 0, 0xffffffffLL));
    out.slices = r.integer("slices", 0, 2, 65536);
    out.skip_empty = r.boolean("skip_empty", out.skip_empty);
    out.fetch_only = r.choice("diagnostic", "none", {"none", "fetch-only"}) == "fetch-only";
    if (out.fetch_only && out.method != "raycast-gpu") throw UserError(r.where("diagnostic") + ": fetch-only is a raycast-gpu diagnostic");
    const std::string table = r.choice("table_lookup", "auto", {"auto", "image", "sampler", "buffer"});
    out.table_buffer = table == "buffer", out.table_sampler = table == "sampler";
    if (out.table_buffer && out.method != "raycast-gpu") throw UserError(r.where("table_lookup") + ": buffer is a raycast-gpu variant");
    const std::string lookups = r.choice("skip_lookups", "auto", {"auto", "ray", "subgroup"});
    out.skip_lookups_ray = lookups == "ray", out.skip_lookups_subgroup = lookups == "subgroup";
    if (lookups != "auto" && out.method != "raycast-gpu") throw UserError(r.where("skip_lookups") + ": " + lookups + " is a raycast-gpu variant");
    const std::string fetch = r.choice("volume_fetch", "auto", {"auto", "image", "sampler", "buffer"});
    out.volume_buffer = fetch == "buffer", out.volume_sampler = fetch == "sampler", out.volume_image = fetch == "image";
    if (out.volume_buffer && out.method != "raycast-gpu") throw UserError(r.where("volume_fetch") + ": buffer is a raycast-gpu variant");
    if (r.has("workgroup")) {
        const std::string w = r.j["workgroup"].is_string() ? r.j["workgroup"].get<std::string>() : "";
        int x = 0, y = 0;
        char tail = 0;
        if (std::sscanf(w.c_str(), "%dx%d%c", &x, &y, &tail) != 2 || x < 1 || y < 1 || x * y > 1024)
            throw UserError(r.where("workgroup") + ": must be \"WxH\", W * H at most 1024 (e.g. \"8x8\")");
        out.workgroup = {x, y};
    }
    out.skip_brick = int(r.integer("skip_brick", out.skip_brick, 1, 4096));
    out.brick_voxels = int(r.integer("brick_voxels", 0, 1, 4095));
    if (out.brick_voxels > 0 && (out.method == "raycast-cpu" || out.method == "fli" || out.method == "analytic"))
        throw UserError(r.where("brick_voxels") + ": bricks are a device texture layout (raycast-gpu and the slicing methods)");
    out.device_memory_mb = r.has("device_memory_mb") ? r.positive("device_memory_mb", 0) : 0;
    if (out.brick_voxels > 0 && out.volume_buffer)
        throw UserError(r.where("brick_voxels") + ": volume_fetch buffer reads the volume whole, not in bricks");
    out.batch = int(r.integer("batch", out.batch, 1, 1024));
    out.skip_min_empty = r.number("skip_min_empty", out.skip_min_empty);
    if (!(out.skip_min_empty >= 0 && out.skip_min_empty <= 1)) throw UserError(r.where("skip_min_empty") + ": must lie in [0, 1]");
    std::string integration = r.choice("integration", "sampled", {"sampled", "siddon", "trilinear-exact"});
    out.integration = integration == "siddon" ? Integration::Siddon : integration == "trilinear-exact" ? Integration::TrilinearExact
                                                                                                       : Integration::Sampled;
    if (out.integration != Integration::Sampled) {
        // The exact integrals define their own field (nearest or trilinear), so render.filter
        // and render.step do not apply; only the ray casters compute them.
        if (out.mode != Mode::Xray) throw UserError(r.where("integration") + ": " + integration + " integrates mu: mode xray only");
        if (out.method != "raycast-cpu" && out.method != "raycast-gpu")
            throw UserError(r.where("integration") + ": " + integration + ": raycast-cpu and raycast-gpu only so far (the other methods take the sampled sum)");
        if (r.has("filter")) throw UserError(r.where("filter") + ": " + integration + " fixes the field it integrates (siddon nearest, trilinear-exact trilinear)");
        if (out.pre_integrated) throw UserError(r.where("classification") + ": pre-integrated belongs to the sampled sum, not to " + integration);
        // glsl/exact.glsl reads voxels from the 3D texture, which the buffer variant leaves out.
        if (out.volume_buffer) throw UserError(r.where("volume_fetch") + ": buffer is a variant of the sampled sum, not of " + integration);
    }
    if (r.has("shading")) {
        out.shading = parse_shading(r.sub("shading"));
        const std::string where = r.where("shading");
        if (out.mode != Mode::Composite && out.mode != Mode::Iso)
            throw UserError(where + ": mode " + mode_name(out.mode) + " is not shaded (composite and iso only)");
        if (out.method == "fli" || out.method == "analytic") throw UserError(where + ": " + out.method + " renders X-ray images only");
        out.shading.composite = out.mode == Mode::Composite;
    }
    if (r.has("slices") && out.method != "slices-oa2d-trilinear")
        throw UserError(r.where("slices") + ": only slices-oa2d-trilinear takes a slice count (the others follow render.step)");
    if (r.has("fli") != (out.method == "fli")) throw UserError(r.where("fli") + ": belongs with render.method fli, and fli needs it");
    if (out.method == "fli") {
        Section f = r.sub("fli");
        f.only({"database", "direction_filter", "position_filter"});
        out.fli.database = f.string("database", "");
        if (out.fli.database.empty()) throw UserError(f.where("database") + ": missing");
        out.fli.direction = f.choice("direction_filter", "bilinear", {"nearest", "bilinear"}) == "nearest" ? FliDirectionFilter::Nearest
                                                                                                          : FliDirectionFilter::Bilinear;
        std::string pos = f.choice("position_filter", "trilinear", {"nearest", "trilinear", "bilinear-major-axis"});
        out.fli.position = pos == "nearest" ? FliPositionFilter::Nearest : pos == "trilinear" ? FliPositionFilter::Trilinear
                                                                                             : FliPositionFilter::BilinearMajorAxis;
        if (out.mode != Mode::Xray) throw UserError(r.where("mode") + ": fli renders X-ray images only (mode xray)");
    }
    return out;
}

Output parse_output(const Section& o) {
    o.only({"width", "height", "file"});
    Output out;
    out.width = int(o.integer("width", out.width, 1, 16384));
    out.height = int(o.integer("height", out.height, 1, 16384));
    if (size_t(out.width) * size_t(out.height) > size_t(64) << 20)
        throw UserError(o.where("width") + ": width x height exceeds 64 Mpixel");
    out.file = o.string("file", out.file);
    if (out.file.empty()) throw UserError(o.where("file") + ": must not be empty");
    return out;
}

}  // namespace

Scene parse_scene(const json& input, const std::string& path, const std::vector<std::string>& overrides) {
    json j = input;
    if (!j.is_object()) throw UserError(path + ": the scene must be a JSON object");
    for (auto& o : overrides) apply_override(j, o, path);
    Section root{j, "", path};
    root.only({"volume", "transfer_function", "xray", "camera", "render", "output"});
    Scene s;
    s.path = path;
    s.volume = parse_volume(root.sub("volume"), path);
    s.render = parse_render(root.sub("render"));
    s.render.fli.database = relative_to_scene(path, s.render.fli.database);
    if (root.has("transfer_function")) {
        s.tf = parse_tf(root.sub("transfer_function"));
    } else if (s.volume.file.empty()) {
        s.tf = tf_preset(s.volume.phantom == "marschner-lobb" ? "marschner-lobb" : "phantom");
    } else if (s.render.mode != Mode::Xray) {
        throw UserError(root.where("transfer_function") + ": required for a volume file (e.g. {\"preset\": \"ct-bone\"})");
    } else {
        s.tf.points = {{0.0, glm::dvec4(0.0)}};  // X-ray images do not classify
    }
    Section x = root.sub("xray");
    x.only({"mu_scale", "mu_offset", "model", "energy_kev", "ct_energy_kev"});
    const std::string model = x.choice("model", "linear", {"linear", "water", "water-bone"});
    if (model == "linear") {
        for (const char* k : {"energy_kev", "ct_energy_kev"})
            if (x.has(k)) throw UserError(x.where(k) + ": belongs to xray.model water or water-bone");
        s.xray.mu_scale = x.number("mu_scale", s.xray.mu_scale);
        s.xray.mu_offset = x.number("mu_offset", s.xray.mu_offset);
    } else {
        // The models read the volume's values as Hounsfield units (docs/CONVENTIONS.md, "X-ray models").
        for (const char* k : {"mu_scale", "mu_offset"})
            if (x.has(k)) throw UserError(x.where(k) + ": xray.model " + model + " sets mu from Hounsfield units; give one or the other");
        if (model == "water" && x.has("ct_energy_kev")) throw UserError(x.where("ct_energy_kev") + ": belongs to xray.model water-bone");
        const double kev = x.number("energy_kev", 60), ct_kev = x.number("ct_energy_kev", 70);
        water_mass_attenuation(ct_kev, x.where("ct_energy_kev"));  // each energy checked under its own name
        s.xray = xray_model(model, kev, ct_kev, x.where("energy_kev"));
    }
    s.camera = parse_camera(root.sub("camera"));
    s.camera.patient_frame = s.volume.patient_frame;
    s.camera.volume_transform = s.volume.transform;
    if (s.volume.transform != glm::dmat4(1.0) && s.render.method == "fli")
        throw UserError(root.sub("volume").where("transform") + ": fli databases keep no orientation");
    if (s.volume.patient_frame && s.render.method == "fli")
        throw UserError(root.sub("volume").where("frame") + ": patient: fli databases keep no orientation (use the centred frame)");
    s.output = parse_output(root.sub("output"));
    if (s.camera.geometry == Geometry::Detector) {
        // The detector's pixels are the image; output.width and height may repeat them.
        Section o = root.sub("output");
        const glm::ivec2 px = s.camera.detector.pixels;
        if (size_t(px.x) * size_t(px.y) > size_t(64) << 20)
            throw UserError(root.sub("camera").sub("detector").where("pixels") + ": columns x rows exceeds 64 Mpixel");
        if ((o.has("width") && s.output.width != px.x) || (o.has("height") && s.output.height != px.y))
            throw UserError(o.where(o.has("width") && s.output.width != px.x ? "width" : "height") + ": differs from camera.detector.pixels");
        s.output.width = px.x;
        s.output.height = px.y;
    }
    // A detector or a matrix is a pinhole: the shells (spheres round it) sample each ray where the
    // ray caster does; the planar stacks are built for the orbit camera's planes only so far.
    if (s.camera.geometry != Geometry::Orbit && s.render.method != "raycast-cpu" && s.render.method != "raycast-gpu" &&
        s.render.method != "fli" && s.render.method != "analytic" && s.render.method != "shells")
        throw UserError(root.sub("camera").where("projection") + ": " + (s.camera.geometry == Geometry::Detector ? "detector" : "matrix") +
                        ": the ray casters, shells, fli and analytic only so far (the planar slice stacks are built for the orbit camera)");
    return s;
}

Scene load_scene(const std::string& path, const std::vector<std::string>& overrides) {
    std::string text = read_file(path, path);
    return parse_scene(parse_json(text, path), path, overrides);
}

json shading_json(const Shading& sh) {
    json j = {{"model", "blinn-phong"}, {"ambient", sh.ambient}, {"diffuse", sh.diffuse}, {"specular", sh.specular},
              {"shininess", sh.shininess}, {"gradient_threshold", sh.gradient_threshold}};
    if (sh.opacity_hi > 0) j["gradient_opacity"] = {sh.opacity_lo, sh.opacity_hi};
    return j;
}

const char* mode_name(Mode m) {
    switch (m) {
        case Mode::Composite: return "composite";
        case Mode::Xray: return "xray";
        case Mode::Mip: return "mip";
        case Mode::Iso: return "iso";
    }
    return "?";
}

const char* filter_name(Filter f) {
    switch (f) {
        case Filter::Nearest: return "nearest";
        case Filter::Trilinear: return "trilinear";
        case Filter::Tricubic: return "tricubic";
    }
    return "?";
}

}  // namespace sc
