#include "cpu/camera.h"
#include <cmath>
#include <numbers>

namespace sc {

CameraFrame make_frame(const Camera& cam, const Volume& vol, int width, int height) {
    CameraFrame f;
    f.perspective = cam.perspective;
    f.width = width;
    f.height = height;
    double diameter = 2.0 * glm::length(half_extent(vol));
    double distance = cam.distance_mm > 0 ? cam.distance_mm : 2.0 * diameter;
    double az = cam.azimuth_deg * std::numbers::pi / 180, el = cam.elevation_deg * std::numbers::pi / 180;
    // Azimuth 0, elevation 0: on -y looking toward +y; azimuth turns toward +x first.
    glm::dvec3 offset(std::sin(az) * std::cos(el), -std::cos(az) * std::cos(el), std::sin(el));
    f.eye = cam.target_mm + distance * offset;
    f.forward = -offset;
    f.right = glm::normalize(glm::cross(f.forward, glm::dvec3(0, 0, 1)));
    f.up = glm::cross(f.right, f.forward);
    f.tan_half_fov = std::tan(cam.fov_deg * std::numbers::pi / 360);
    f.half_height_mm = 0.5 * (cam.height_mm > 0 ? cam.height_mm : diameter);
    return f;
}

Ray pixel_ray(const CameraFrame& f, int u, int v) {
    double aspect = double(f.width) / f.height;
    double x = (2.0 * (u + 0.5) / f.width - 1.0) * aspect, y = 1.0 - 2.0 * (v + 0.5) / f.height;
    if (f.perspective) {
        glm::dvec3 d = f.forward + f.tan_half_fov * (x * f.right + y * f.up);
        return {f.eye, glm::normalize(d)};
    }
    glm::dvec3 p = f.eye + f.half_height_mm * (x * f.right + y * f.up);
    return {p - glm::dot(p, f.forward) * f.forward, f.forward};
}

}  // namespace sc
