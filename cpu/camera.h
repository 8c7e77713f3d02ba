#pragma once
// The orbit camera of docs/CONVENTIONS.md ("Camera") and the rays of each pixel.
#include "cpu/scene.h"
#include "cpu/volume.h"

namespace sc {

struct CameraFrame {
    bool perspective = true;
    glm::dvec3 eye{0}, forward{0, 1, 0}, right{1, 0, 0}, up{0, 0, 1};
    double tan_half_fov = 0;    // perspective
    double half_height_mm = 0;  // orthographic
    int width = 1, height = 1;
};

// Applies the defaults that depend on the volume (distance, orthographic height).
CameraFrame make_frame(const Camera& cam, const Volume& vol, int width, int height);

struct Ray {
    glm::dvec3 origin, dir;  // unit dir; sample k lies at origin + k*delta*dir
};

// The ray through the centre of pixel (u, v), row 0 at the top. For orthographic views the
// origin lies on the plane through the world origin perpendicular to the view, so sample
// planes are at signed distance k*delta from the world origin.
Ray pixel_ray(const CameraFrame& f, int u, int v);

}  // namespace sc
