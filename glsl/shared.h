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

#ifdef __cplusplus
static_assert(sizeof(RaycastParams) == 14 * 16, "RaycastParams must match the std140 block");
}  // namespace sc::shader
#endif
#undef SC_CONST
#endif
