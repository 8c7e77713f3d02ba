#pragma once
// The cameras of docs/CONVENTIONS.md ("Camera", "Projection geometry") and the rays of each pixel.
#include "cpu/scene.h"
#include "cpu/volume.h"

namespace sc {

// Every perspective camera is a pinhole at `eye`: pixel (u, v)'s ray has the direction
// lens_centre + lens (x lens_x + y lens_y), x and y the pixel centre's image coordinates of
// docs/CONVENTIONS.md (x in [-W/H, W/H] to the right, y in [-1, 1] up). The orbit camera keeps
// lens_* = forward, right, up and lens = tan(fov/2); a detector or a matrix gives its own, with lens 1.
struct CameraFrame {
    bool perspective = true;
    glm::dvec3 eye{0}, forward{0, 1, 0}, right{1, 0, 0}, up{0, 0, 1};  // orthonormal; forward the principal ray
    double tan_half_fov = 0;    // orbit perspective (texture slicing draws for this camera only)
    double half_height_mm = 0;  // orthographic
    glm::dvec3 lens_centre{0, 1, 0}, lens_x{1, 0, 0}, lens_y{0, 0, 1};
    double lens = 0;
    int width = 1, height = 1;
};

// Applies the defaults that depend on the volume (distance, orthographic height).
CameraFrame make_frame(const Camera& cam, const Volume& vol, int width, int height);

// The C-arm's source, principal ray and image axes (u right, v down) in the world, for
// camera.projection "detector"; and its 3 x 4 projection matrix P (docs/CONVENTIONS.md).
struct CarmFrame {
    glm::dvec3 source, forward, u, v;
};
CarmFrame carm_frame(const Camera& cam, const Volume& vol);
// P of the detector camera as rows of 4, u and v with the top-left pixel's centre at (1/2, 1/2).
glm::dmat4x3 detector_matrix(const Camera& cam, const Volume& vol);

// A perspective frame's pinhole, inverted: a point p seen from the eye lies on the ray of image
// coordinates (x, y) at depth s, p - eye = s (lens_centre + lens (x lens_x + y lens_y)); s > 0 in
// front. The rows of to_lens map p - eye to (s, s x, s y): what the slicing paths project with.
struct LensCoords {
    double x, y, s;
};
glm::dmat3 to_lens(const CameraFrame& f);  // columns: the rows above (glm is column-major)
LensCoords lens_coords(const CameraFrame& f, glm::dvec3 p);
// The direction (not normalised) of image coordinates (x, y).
inline glm::dvec3 lens_direction(const CameraFrame& f, double x, double y) {
    return f.lens_centre + f.lens * (x * f.lens_x + y * f.lens_y);
}

struct Ray {
    glm::dvec3 origin, dir;  // unit dir; sample k lies at origin + k*delta*dir
};

// The ray through the centre of pixel (u, v), row 0 at the top. For orthographic views the
// origin lies on the plane through the world origin perpendicular to the view, so sample
// planes are at signed distance k*delta from the world origin.
Ray pixel_ray(const CameraFrame& f, int u, int v);

}  // namespace sc
