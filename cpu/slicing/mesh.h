#pragma once
// The vertices each texture-slicing method draws for one frame, back to front (thesis sections
// 3.2 and 3.3). Built on the CPU every frame; the renderer only uploads and draws them. The plane,
// stack and shell geometry they are made of is in cpu/slicing/geometry.h.
#include "cpu/empty_space.h"
#include "cpu/scene.h"
#include "cpu/slicing/geometry.h"
#include "cpu/volume.h"
#include "glsl/shared.h"

namespace sc {

enum class SliceGeometry { Va3d, Va3dClip, Shells, Oa2d, Oa2dTrilinear };

// The vertex layout the slicing shaders read, defined once in glsl/shared.h.
using SliceVertex = shader::SliceVertex;

// One draw of part of the index list as one instance (shells: the grid cells of one radius).
struct DrawRange {
    uint32_t first_index, index_count, instance;
};

struct SliceMesh {
    std::vector<SliceVertex> vertices;  // a triangle list; for shells one grid reused per shell
    std::vector<uint32_t> indices;      // shells: for each radius, the grid cells that can meet the box
    std::vector<DrawRange> draws;       // shells: one per radius, far to near
    uint32_t instances = 1;             // shells and va3d-clip: one instance per slice
    size_t slices = 0;
    double spacing_mm = 0;              // distance between neighbouring slices along their normal
    glm::dvec3 normal{0};               // the slices' normal (va3d, object-aligned)
    int stack_axis = -1;                // object-aligned: the stack drawn
    double first_offset = 0;            // va3d-clip: offset of instance 0; shells: radius of instance 0
    double reach_mm = 0;                // how far the geometry reaches past the box (coverage_margin)
    Box region;                         // va3d-clip: the box its quads are clipped to (the volume's, or its occupied part)
};

// The most slices (or shells) one frame draws: beyond it the vertex data and the blending of a
// software rasteriser take minutes per frame, and no sampling rate needs more.
constexpr size_t kMaxSlices = 65536;

// Size of a shell's grid cells in pixels. A fragment projects onto the sphere, so the grid
// decides coverage only, not where samples lie; small cells only add rasteriser overhead.
constexpr double kShellCellPixels = 16;

// How far (mm) proxy geometry is drawn past the box faces: one pixel at the box's far side
// (perspective) or one pixel (orthographic), times sqrt(3) for object-aligned planes, which
// face the view at no less than 1/sqrt(3). Every pixel whose sample lies in the box is then
// covered wherever the rasteriser snaps an edge, and the fragment decides with the ray
// caster's closed-box test instead (glsl/slice_sample.glsl, takes_sample).
double coverage_margin(const CameraFrame& f, glm::dvec3 half_extent, bool object_aligned);

SliceGeometry slice_geometry(const std::string& method);
// render.slices (object-aligned trilinear) 0: one slice per voxel layer. `region`, when given, is
// the part of the box whose samples may contribute (cpu/empty_space.h, occupied_box): the
// view-aligned and object-aligned slices cover only it, with the same sample planes and layers.
SliceMesh build_slice_mesh(SliceGeometry g, const Scene& scene, const Volume& vol, const CameraFrame& f, const Box* region = nullptr);

// Texture coordinate of a world point: (index + 0.5)/n.
glm::dvec3 texcoord_of(const Volume& vol, glm::dvec3 p);

// One entry per method, each in its own file, called by build_slice_mesh with the mesh's
// spacing_mm (the sample distance delta) and reach_mm (the coverage margin) set.
void build_view_aligned(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta, const Box& region);  // view_aligned.cpp
void build_clipped_quads(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta, const Box& region);  // view_aligned.cpp
void build_object_aligned(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, bool trilinear, const Box& region);  // object_aligned.cpp
void build_shells(SliceMesh& m, const Scene& s, const Volume& vol, const CameraFrame& f, double delta);  // shells.cpp

// Object-aligned stacks: the distance between neighbouring slices along their normal (the voxel
// spacing, or for slices-oa2d-trilinear with render.slices the layers' extent over its slices).
double stack_spacing(const Scene& s, const Volume& vol, int axis, bool trilinear);

// Planar slicing's longest segment: the longest distance between its neighbouring slices (the
// stack's layers, spacing apart along their axis; view-aligned planes, delta apart along the view)
// along any pixel's ray, spacing / |cos|, |cos| the smallest between a pixel's ray and the slices'
// normal: at a corner pixel, since over a planar image |cos| of the rays' directions is
// quasi-concave where they all cross the slices one way; `cap` where they do not.
// Pre-integrated planar slicing grows the region that may contribute by it, so that the fragment
// one segment past it takes the segment out of it.
double longest_segment(const Scene& s, const Volume& vol, const CameraFrame& f, double cap);

// What the builders share: the slice-count limit (a UserError naming the scene) and one vertex.
void check_slice_count(size_t n, const Scene& s);
SliceVertex slice_vertex(glm::dvec3 p, double w, glm::dvec3 attr, double attr_w = 0);

}  // namespace sc
