#pragma once
// The tiles of an image whose pixels' rays may meet the volume's box. raycast-gpu dispatches a
// workgroup for each such tile and for no other (renderer/raycast_gpu.cpp): on lavapipe a
// workgroup whose rays all miss the box still runs its whole shader once under an empty lane
// mask (docs/BENCHMARKS.md, "Lane by lane").
#include <glm/glm.hpp>
#include <vector>

namespace sc {

// A camera as the ray casters' shaders make its rays (glsl/ray.glsl, camera_ray): pixel (u, v) has
// the image coordinates x = (2 (u + 1/2) / W - 1) W / H, y = 1 - 2 (v + 1/2) / H; under perspective
// its ray leaves `eye` along forward + lens (x right + y up), orthographic it runs along forward
// through eye + lens (x right + y up).
struct RayCamera {
    bool perspective = false;
    glm::dvec3 eye{0}, forward{0, 1, 0}, right{1, 0, 0}, up{0, 0, 1};
    double lens = 1;
    int width = 1, height = 1;
};

// The tiles (column, row; tile.x by tile.y pixels, rows from the top) with a pixel whose ray may
// meet the box |p_i| <= half_i: every tile that comes within a pixel of the box's image, the convex
// hull of its corners' images, so that the shader's float rounding loses no ray. Every tile where
// a corner lies at or behind a perspective eye, or where the camera's axes are singular.
std::vector<glm::ivec2> tiles_meeting_box(const RayCamera& cam, glm::dvec3 half, glm::ivec2 tile);

}  // namespace sc
