#include "cpu/camera.h"
#include "cpu/error.h"
#include <cmath>
#include <numbers>

namespace sc {

// volume.frame "patient": the camera is given in the file's world; the renderers work in the
// centred frame (docs/CONVENTIONS.md). A point p of the patient frame is c = D^T (p - centre) in
// the centred one (cpu/volume.h: voxels at centre + D (index * spacing - half extent)); directions
// turn by D^T. D orthonormal: the camera's rays meet the voxels where they met them in the file's
// world, and the sample planes keep their place relative to the box (orthographic views put them
// at k * delta from its centre in either frame).
static CameraFrame to_centred(CameraFrame f, const Volume& vol) {
    if (!orthonormal_axes(vol))
        fail(vol.source, "orientation: the axes are not orthogonal (a sheared grid, e.g. a gantry tilt); volume.frame \"patient\" "
                         "needs orthogonal axes (the centred frame renders the grid axis-aligned)");
    const glm::dmat3 to = glm::transpose(vol.direction);
    f.eye = to * (f.eye - vol.centre);
    f.forward = to * f.forward, f.right = to * f.right, f.up = to * f.up;
    return f;
}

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
    // The orbit's centre: target_mm, or the volume's centre in the frame the camera is given in.
    const glm::dvec3 target = cam.has_target ? cam.target_mm : cam.patient_frame ? vol.centre : glm::dvec3(0.0);
    f.eye = target + distance * offset;
    f.forward = -offset;
    f.right = glm::normalize(glm::cross(f.forward, glm::dvec3(0, 0, 1)));
    f.up = glm::cross(f.right, f.forward);
    f.tan_half_fov = std::tan(cam.fov_deg * std::numbers::pi / 360);
    f.half_height_mm = 0.5 * (cam.height_mm > 0 ? cam.height_mm : diameter);
    return cam.patient_frame ? to_centred(f, vol) : f;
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
