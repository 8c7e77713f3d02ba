#pragma once
// Proxy geometry of texture slicing (thesis chapter 3): view-aligned slice polygons (the plane-box
// intersection of section 3.3.8.5), object-aligned slice rectangles (section 3.2.1) and spherical
// shells (section 3.2.6). Plain geometry, no Vulkan; defined beside the method that uses it
// (view_aligned.cpp, object_aligned.cpp, shells.cpp).
#include "cpu/camera.h"
#include <vector>

namespace sc {

// The intersection of the plane dot(n, p) = d with the box |p_a| <= half_a: 3 to 6 vertices
// ordered counter-clockwise around their centroid seen from +n; empty when the plane misses the
// box or only touches an edge or a corner.
std::vector<glm::dvec3> slice_polygon(glm::dvec3 n, double d, glm::dvec3 half);

// Area of a planar convex polygon (n its unit normal).
double polygon_area(const std::vector<glm::dvec3>& poly, glm::dvec3 n);

// The offsets d = base + k*delta of every plane dot(n, p) = d that meets the box, ordered from
// the largest (farthest along n) to the smallest: back to front for a viewer looking along n.
// Orthographic sample planes have base 0; planar slices under perspective have base dot(n, eye)
// and k >= 1 (in front of the eye), asked for with `in_front_of_base`.
std::vector<double> slice_offsets(glm::dvec3 n, glm::dvec3 half, double delta, double base = 0, bool in_front_of_base = false);

// Object-aligned stacks: the axis whose direction is most parallel to `view_dir`
// (ties go to the lower axis), and whether its layers are drawn from high index to low.
struct StackChoice {
    int axis;
    bool descending;  // true when the viewer looks along +axis, so the far layers have high indices
};
StackChoice choose_stack(glm::dvec3 view_dir);

// Spherical shells around `eye`: radii k*delta of every sphere that meets the box, from the
// largest to the smallest (back to front), k >= 1.
std::vector<double> shell_radii(glm::dvec3 eye, glm::dvec3 half, double delta);

// A rectangle of the image plane in the units of pixel_ray: x in [-aspect, aspect], y in [-1, 1].
struct ScreenRect {
    double x0, x1, y0, y1;
};
// The part of the screen the box can cover, one pixel wider on each side: the projected box
// corners' bounds when the eye is outside the box, else the whole screen.
ScreenRect box_screen_rect(const CameraFrame& f, glm::dvec3 half);

// A grid of unnormalised directions (columns x rows) over `rect`. The mesh stores them
// normalised and the fragment normalises the interpolated one, so every sample lies on the
// sphere and on the pixel's ray, not on the flat facet; the grid only decides coverage.
std::vector<glm::dvec3> shell_directions(const CameraFrame& f, int columns, int rows, ScreenRect rect);

}  // namespace sc
