#pragma once
// Empty-space skipping (docs/CONVENTIONS.md, "Empty space"): value ranges over bricks of the
// volume, turned into the bricks a scene's samples can take something from. The ray casters jump
// over the others and keep every other sample where it was (t_k = (k + offset) delta).
#include "cpu/camera.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cstdint>
#include <string>
#include <vector>

namespace sc {

// Brick b covers the index coordinates [b*size, (b+1)*size] on each axis. Its range is over the
// voxels [b*size - 1, (b+1)*size + 1]: the ones a nearest or trilinear sample in the brick reads,
// and one more each side, so that a sample rounded across the brick's face (float positions on
// the GPU) still reads only voxels of the range.
struct BrickRanges {
    glm::ivec3 bricks{0};
    int size = 8;
    std::vector<glm::vec2> range;  // (min, max) per brick, x fastest
};
BrickRanges brick_ranges(const Volume& vol, int size);

struct Occupancy {
    glm::ivec3 bricks{0};
    int size = 8;
    // Per brick, x fastest, in bricks and the max norm: for an empty brick (> 0) the distance to
    // the nearest brick that may contribute, for the others (< 0) minus the distance to the
    // nearest empty one. Either way every brick within |d| - 1 of it is like it, so a ray
    // crosses that cube with one lookup: in one jump where it is empty, taking every sample
    // without looking again where it is not.
    std::vector<int32_t> distance;
    size_t empty = 0;
};

// Composite (post or pre): a brick is empty where the transfer function's opacity is zero over
// its range widened by one entry of the table the GPU interpolates (the GPU's value, a convex
// combination of the range's voxels, rounds by far less). X-ray: where mu = max(0, scale v +
// offset) is zero over the range (linear: at both ends). MIP and iso: no brick is empty (a
// maximum or a crossing needs every sample).
Occupancy occupancy(const BrickRanges& ranges, const Scene& scene);

// The brick holding index coordinate c (clamped to the grid).
size_t brick_of(const Occupancy& o, glm::dvec3 c);
// The first sample index past the cube of like bricks around the brick that holds index
// coordinate c (those within |d| - 1 of it), along `ray` whose samples lie at t_k = (k + offset) delta.
long long sample_after_cube(const Occupancy& o, const Volume& vol, const Ray& ray, glm::dvec3 c, double delta, double offset);

// An axis-aligned box in world coordinates (mm).
struct Box {
    glm::dvec3 centre{0}, half{0};
    bool empty() const { return half.x < 0; }
};
// The smallest box, within the domain (domain_half: cpu/field.h, domain_half_extent), that holds
// every brick that may contribute (the bricks' index regions); empty (half < 0) where none may.
Box occupied_box(const Occupancy& o, const Volume& vol, glm::dvec3 domain_half);

// Everything of a scene that occupancy() reads: equal keys, equal occupancy.
std::string occupancy_key(const Scene& scene);

// Whether the scene asks for skipping, its mode has empty bricks to skip and its filter stays
// within the range of the voxels it reads (not tricubic).
bool skips_empty_space(const Scene& scene);

}  // namespace sc
