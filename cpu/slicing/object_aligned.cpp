// slices-oa2d and slices-oa2d-trilinear: the stack of voxel layers most parallel to the view.
#include "cpu/slicing/mesh.h"
#include <algorithm>
#include <cmath>

namespace sc {

StackChoice choose_stack(glm::dvec3 view_dir) {
    glm::dvec3 a = glm::abs(view_dir);
    int axis = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
    return {axis, view_dir[axis] > 0};
}

double stack_spacing(const Scene& s, const Volume& vol, int axis, bool trilinear) {
    int layers = vol.dims[axis];
    long long count = trilinear && s.render.slices > 0 ? s.render.slices : layers;
    return count > 1 ? (layers - 1) * vol.spacing[axis] / double(count - 1) : vol.spacing[axis];
}

// Object-aligned rectangles at the layers of the stack most parallel to the view (section 3.2.2),
// or at `count` evenly spaced fractional layers for the two-layer interpolation (section 3.2.3).
// Only the layers within the region (the box, or its part that may contribute), and rectangles
// over the region's extent in the other two axes, grown by the coverage margin.
void build_object_aligned(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, bool trilinear, const Box& region) {
    StackChoice stack = choose_stack(f.forward);
    int a = stack.axis, b = (a + 1) % 3, c = (a + 2) % 3, layers = vol.dims[a];
    long long count = trilinear && s.render.slices > 0 ? s.render.slices : layers;
    check_slice_count(size_t(count), s);
    m.stack_axis = a;
    m.normal = glm::dvec3(0);
    m.normal[a] = 1;
    m.spacing_mm = stack_spacing(s, vol, a, trilinear);
    for (long long j = 0; j < count; ++j) {
        long long i = stack.descending ? count - 1 - j : j;  // far layers first
        double layer = count > 1 ? double(i) * (layers - 1) / double(count - 1) : 0.0;
        double at = (layer - (layers - 1) / 2.0) * vol.spacing[a];
        if (std::abs(at - region.centre[a]) > region.half[a]) continue;
        glm::dvec3 corner[4];
        for (int q = 0; q < 4; ++q) {
            corner[q][a] = at;
            corner[q][b] = region.centre[b] + (q & 1 ? 1 : -1) * (region.half[b] + m.reach_mm);
            corner[q][c] = region.centre[c] + (q & 2 ? 1 : -1) * (region.half[c] + m.reach_mm);
        }
        auto v = [&](int q) {
            glm::dvec3 tc = texcoord_of(vol, corner[q]);
            return slice_vertex(corner[q], layer, {tc[b], tc[c], layer});
        };
        for (int q : {0, 1, 3, 0, 3, 2}) m.vertices.push_back(v(q));
        ++m.slices;
    }
}

}  // namespace sc
