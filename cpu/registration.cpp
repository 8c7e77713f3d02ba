#include "cpu/registration.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/io.h"
#include <glm/gtc/matrix_transform.hpp>
#include <cmath>
#include <numbers>

namespace sc {

glm::dmat4 moved_pose(const PoseParams& p, const glm::dmat4& start, glm::dvec3 centre) {
    const glm::dvec3 r(p[0], p[1], p[2]), t(p[3], p[4], p[5]);
    const double angle = glm::length(r) * std::numbers::pi / 180;
    // glm::rotate: the right-handed rotation by `angle` about the axis.
    const glm::dmat3 R = angle > 0 ? glm::dmat3(glm::rotate(glm::dmat4(1.0), angle, glm::normalize(r))) : glm::dmat3(1.0);
    glm::dmat4 m(R);
    m[3] = glm::dvec4(centre + t - R * centre, 1.0);
    return m * start;
}

glm::dvec3 volume_centre(const Volume& vol, const VolumeSpec& spec) { return spec.patient_frame ? vol.centre : glm::dvec3(0.0); }

std::vector<glm::dvec3> error_points(const Volume& vol, const VolumeSpec& spec) {
    const glm::dvec3 c = volume_centre(vol, spec), h = half_extent(vol);
    const glm::dmat3 axes = spec.patient_frame ? vol.direction : glm::dmat3(1.0);
    std::vector<glm::dvec3> out;
    for (int k = -1; k <= 1; ++k)
        for (int j = -1; j <= 1; ++j)
            for (int i = -1; i <= 1; ++i) out.push_back(c + axes * (0.5 * glm::dvec3(i, j, k) * h));
    return out;
}

double mean_target_error(const glm::dmat4& a, const glm::dmat4& b, std::span<const glm::dvec3> points) {
    double sum = 0;
    for (const glm::dvec3& p : points) sum += glm::length(glm::dvec3(a * glm::dvec4(p, 1.0)) - glm::dvec3(b * glm::dvec4(p, 1.0)));
    return points.empty() ? 0 : sum / double(points.size());
}

Scene binned_scene(const Scene& scene, const RegistrationLevel& level) {
    const int f = level.factor;
    if (f < 1) throw UserError("registration: a level's binning factor must be 1 or more");
    if (scene.output.width % f != 0 || scene.output.height % f != 0)
        throw UserError(scene.path + ": output: a level binning " + std::to_string(f) + " x " + std::to_string(f) + " does not divide the " +
                        std::to_string(scene.output.width) + " x " + std::to_string(scene.output.height) + " image");
    Scene s = scene;
    s.output.width /= f, s.output.height /= f;
    s.render.step = level.step;
    if (s.camera.geometry == Geometry::Detector) {
        s.camera.detector.pixels /= f;
        s.camera.detector.spacing_mm *= double(f);
    } else if (s.camera.geometry == Geometry::Matrix) {
        // Rows u and v of P over f: (u w, v w, w) -> (u w / f, v w / f, w). glm is column-major.
        for (int c = 0; c < 3; ++c) s.camera.matrix_m[c][0] /= f, s.camera.matrix_m[c][1] /= f;
        s.camera.matrix_p.x /= f, s.camera.matrix_p.y /= f;
    }
    return s;
}

Target binned_target(const Target& target, int factor) {
    const int f = factor;
    Target t;
    t.width = target.width / f, t.height = target.height / f;
    t.line_integral.assign(size_t(t.width) * size_t(t.height), 0.0f);
    t.valid.assign(t.line_integral.size(), 0);
    for (int y = 0; y < t.height; ++y)
        for (int x = 0; x < t.width; ++x) {
            double sum = 0;
            bool all = true;
            for (int dy = 0; dy < f; ++dy)
                for (int dx = 0; dx < f; ++dx) {
                    const size_t i = size_t(y * f + dy) * size_t(target.width) + size_t(x * f + dx);
                    all = all && target.valid[i];
                    sum += target.line_integral[i];
                }
            const size_t o = size_t(y) * size_t(t.width) + size_t(x);
            if (all) t.line_integral[o] = float(sum / double(f * f)), t.valid[o] = 1, ++t.valid_count;
        }
    return t;
}

glm::dmat4 read_rigid_transform(const std::string& path) {
    const nlohmann::json j = parse_json(read_file(path, path), path);
    if (j.is_object()) {
        if (!j.contains("transform")) throw UserError(path + ": transform: missing (a 4 x 4 rigid transform, or the file the matrix itself)");
        return parse_rigid_transform(j, "transform", path);
    }
    return parse_rigid_transform(nlohmann::json{{"transform", j}}, "transform", path);
}

}  // namespace sc
