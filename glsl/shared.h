// The one header shared by C++ and GLSL: bindings, mode numbers and the uniform block of the
// compute ray caster. Only vec4/ivec4/uvec4 members, so std140 and C++ layouts coincide.
#ifndef SLICECAST_SHARED_H
#define SLICECAST_SHARED_H

#ifdef __cplusplus
#include <glm/glm.hpp>
namespace sc::shader {
using vec4 = glm::vec4;
using ivec4 = glm::ivec4;
using uvec4 = glm::uvec4;
#define SC_CONST constexpr int
#else
#define SC_CONST const int
#endif

SC_CONST kBindingParams = 0;
SC_CONST kBindingVolume = 1;      // scalar volume, sampler3D
SC_CONST kBindingClassified = 2;  // pre-classified RGBA volume, sampler3D
SC_CONST kBindingTransfer = 3;    // transfer-function table, sampler1D
SC_CONST kBindingOutput = 4;      // vec4 per pixel
SC_CONST kBindingSamples = 5;     // uint per pixel: samples taken

// Specialisation-constant ids: the mode, the flags below and (slicing) the geometry. The C++ side
// fills its constants by these indices (renderer/pipeline.h: constant i has id i).
SC_CONST kSpecMode = 0;
SC_CONST kSpecFlags = 1;
SC_CONST kSpecGeometry = 2;

SC_CONST kModeComposite = 0;
SC_CONST kModeXray = 1;
SC_CONST kModeMip = 2;
SC_CONST kModeIso = 3;

SC_CONST kFlagPerspective = 1;
SC_CONST kFlagPre = 2;
SC_CONST kFlagEarlyTermination = 4;
SC_CONST kFlagJitter = 8;

SC_CONST kWorkgroupSize = 8;

struct RaycastParams {
    vec4 eye;              // xyz: camera position (mm)
    vec4 forward;          // xyz: view direction
    vec4 right;            // xyz: image x; w: tan(fov/2) (perspective) or half image height mm (orthographic)
    vec4 up;               // xyz: image y
    vec4 box_half;         // xyz: half extent of the reconstruction domain (mm); w: delta (mm)
    vec4 tex_scale;        // texcoord = p * tex_scale + tex_offset
    vec4 tex_offset;
    vec4 tex_voxel;        // xyz: one voxel in texture coordinates (1/n); w: early termination alpha
    vec4 spacing;          // xyz: voxel spacing (mm)
    vec4 transfer;         // x: lo, y: 1/(hi - lo), z: table size, w: isovalue
    vec4 xray;             // x: mu_scale, y: mu_offset
    vec4 iso_colour;       // rgb: the transfer function's colour at the isovalue
    ivec4 image;           // x: width, y: height, z: mode, w: flags
    uvec4 misc;            // x: jitter seed
};

// Texture slicing (renderer/slicing.cpp, glsl/slice.vert, glsl/slice.frag).
SC_CONST kSliceBindingParams = 0;
SC_CONST kSliceBindingVolume = 1;
SC_CONST kSliceBindingClassified = 2;
SC_CONST kSliceBindingTransfer = 3;
SC_CONST kSliceBindingStack = 4;            // 3 sampler2DArray: the object-aligned stacks, x, y, z
SC_CONST kSliceBindingClassifiedStack = 5;  // 3 sampler2DArray: their pre-classified copies
SC_CONST kSliceBindingMax = 6;              // input attachment: the maximum of MIP's first subpass
SC_CONST kSliceBindingRanges = 7;           // vec2 per pixel: the ray caster's first and last sample index (slice_range.comp)

// Which proxy geometry the shaders handle (specialisation constant 2).
SC_CONST kSliceVa3d = 0;        // view-aligned polygons, texture coordinates from the CPU
SC_CONST kSliceVa3dClip = 1;    // view-aligned quads clipped by gl_ClipDistance, coordinates from the vertex shader
SC_CONST kSliceShells = 2;      // spherical shells; the fragment projects onto the sphere
SC_CONST kSliceOa2d = 3;        // object-aligned stack, bilinear in one layer
SC_CONST kSliceOa2dTrilinear = 4;  // object-aligned stack, two layers interpolated

SC_CONST kFlagMipSecondPass = 16;  // MIP: the subpass that writes the colour of the maximum

struct SliceParams {
    vec4 view_proj[4];     // columns of the world-to-clip matrix
    vec4 eye;              // xyz: camera position; w: 1 for perspective
    vec4 forward;          // xyz: view direction
    vec4 right;            // xyz: image x; w: tan(fov/2) (perspective) or half image height mm (orthographic)
    vec4 up;               // xyz: image y; w: how far (mm) the proxy geometry reaches past the box (coverage margin)
    vec4 box_half;         // xyz: half extent (mm); w: delta (mm), the spacing the table is corrected for
    vec4 tex_scale;        // texcoord = p * tex_scale + tex_offset
    vec4 tex_offset;
    vec4 tex_voxel;        // xyz: 1/n
    vec4 spacing;          // xyz: voxel spacing (mm); w: distance between slices along the slice normal (mm)
    vec4 transfer;         // x: lo, y: 1/(hi - lo), z: table size, w: isovalue
    vec4 xray;             // x: mu_scale, y: mu_offset, z: the length of ray the table's opacities are corrected for (mm)
    vec4 iso_colour;       // rgb
    vec4 slice_normal;     // xyz: the normal slices are perpendicular to; w: stack axis (object-aligned)
    vec4 slice_u;          // xyz, slice_v xyz: in-plane axes of the clipped quads; w: offset (va3d-clip) or radius (shells) of instance 0
    vec4 slice_v;          // w: how much each further instance subtracts from that
    ivec4 config;          // x: image width, y: image height, w: layers in the stack (object-aligned)
};

// One vertex of the proxy geometry: position.xyz world (mm); attr by geometry: texture
// coordinate and, in w, the plane's sample index k (va3d), direction from the eye (shells),
// (u, v, layer) in the stack (object-aligned).
struct SliceVertex {
    vec4 position;  // w: shell radius (shells)
    vec4 attr;
};

#ifdef __cplusplus
static_assert(sizeof(RaycastParams) == 14 * 16, "RaycastParams must match the std140 block");
static_assert(sizeof(SliceParams) == 20 * 16, "SliceParams must match the std140 block");
static_assert(sizeof(SliceVertex) == 32, "SliceVertex is two vec4 vertex attributes");
}  // namespace sc::shader
#endif
#undef SC_CONST
#endif
