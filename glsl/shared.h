// The one header shared by C++ and GLSL: bindings, specialisation-constant ids, mode numbers and
// flags, the uniform blocks and the slicing vertex.
#ifndef SLICECAST_SHARED_H
#define SLICECAST_SHARED_H

#ifdef __cplusplus
#include <glm/glm.hpp>
#include <cstddef>
#include <cstdint>
namespace sc::shader {
using vec3 = glm::vec3;
using vec4 = glm::vec4;
using ivec2 = glm::ivec2;
using ivec3 = glm::ivec3;
using uint = uint32_t;
#define SC_CONST constexpr int
#else
#define SC_CONST const int
#endif

SC_CONST kBindingParams = 0;
SC_CONST kBindingVolume = 1;      // scalar volume, sampler3D
SC_CONST kBindingClassified = 2;  // pre-classified RGBA volume, sampler3D
SC_CONST kBindingTransfer = 3;    // transfer-function table, sampler1D
SC_CONST kBindingOutput = 4;      // vec4 per pixel
SC_CONST kBindingSamples = 5;     // uvec2 per pixel: samples taken, samples skipped as empty space
SC_CONST kBindingOccupancy = 6;   // isampler3D, a texel per brick: its signed distance to bricks unlike it (cpu/empty_space.h, Occupancy)
SC_CONST kBindingTable = 7;       // vec4 per entry: the transfer table as a buffer (render.table_lookup "buffer")
SC_CONST kBindingVolumeBuffer = 8;  // uint words: the scalar texels as a buffer (render.volume_fetch "buffer")
SC_CONST kBindingCameras = 9;       // CameraParams per frame of a batch (render.batch); the output holds the frames in turn
SC_CONST kBindingBricks = 10;       // ivec4 per brick: its atlas origin (cpu/brick_atlas.h; one stand-in entry unbricked)
SC_CONST kBindingPreint = 11;       // sampler2D: pre-integrated composite's table (render.table_lookup "sampler"; one stand-in texel otherwise)
SC_CONST kBindingVolumeImage = 12;  // image3D: the scalar volume as a storage image (SC_VOLUME_IMAGE variants, glsl/volume_image.glsl)
SC_CONST kBindingTableImage = 13;   // image1D rgba32f: the transfer table as a storage image (the same variants)
SC_CONST kBindingTiles = 14;        // uvec2 per workgroup: the tile (column, row) of pixels it renders (cpu/screen_tiles.h)
SC_CONST kBindingPreintImage = 15;  // image2D rgba32f: pre-integrated composite's table as a storage image (the SC_VOLUME_IMAGE variants)

// Specialisation-constant ids: the mode, the flags below and (slicing) the geometry. The C++ side
// fills its constants by these indices (renderer/pipeline.h: constant i has id i).
SC_CONST kSpecMode = 0;
SC_CONST kSpecFlags = 1;
SC_CONST kSpecGeometry = 2;
SC_CONST kSpecWorkgroupX = 3;  // raycast.comp: the workgroup's shape (render.workgroup)
SC_CONST kSpecWorkgroupY = 4;

SC_CONST kModeComposite = 0;
SC_CONST kModeXray = 1;
SC_CONST kModeMip = 2;
SC_CONST kModeIso = 3;

SC_CONST kFlagPerspective = 1;
SC_CONST kFlagPre = 2;
SC_CONST kFlagEarlyTermination = 4;
SC_CONST kFlagJitter = 8;
SC_CONST kFlagSkipEmpty = 64;  // jump over the bricks the occupancy buffer marks empty
SC_CONST kFlagFetchOnly = 128;  // render.diagnostic fetch-only: fetch the volume at every sample, nothing else
SC_CONST kFlagTableBuffer = 256;  // classify() reads the table from a buffer (raycast-gpu)
SC_CONST kFlagVolumeBuffer = 512;  // scalar_at() interpolates the texels of a buffer itself (raycast-gpu)
SC_CONST kFlagVolumeWords16 = 1024;  // with it: the texels are 16-bit UNORM, two to a word (else 32-bit floats)
SC_CONST kFlagNearest = 2048;  // with it: nearest instead of trilinear (the sampler's filter otherwise)
SC_CONST kFlagSiddon = 4096;          // X-ray: render.integration siddon (glsl/exact.glsl)
SC_CONST kFlagTrilinearExact = 8192;  // X-ray: render.integration trilinear-exact
SC_CONST kFlagKnee = 16384;           // X-ray: the mapping bends at frame.mu_knee (xray.model water-bone)
SC_CONST kFlagPreIntegrated = 32768;  // render.classification pre-integrated (cpu/preintegration.h)
SC_CONST kFlagShaded = 65536;         // composite samples are lit (render.shading, glsl/shading.glsl)
SC_CONST kFlagBricked = 131072;       // the 3D textures are brick atlases (glsl/bricks.glsl)
SC_CONST kFlagSlab = 262144;          // sort-last: only the samples in frame.slab (cpu/sort_last.h); MIP writes its raw maximum
SC_CONST kFlagTableImage = 524288;    // SC_VOLUME_IMAGE variants: classify() reads the table from its storage image

SC_CONST kWorkgroupSize = 8;

// What every GPU path needs to sample as the reference does (docs/CONVENTIONS.md): the camera,
// the box, the world-to-texture map, the transfer-function table and the X-ray mapping. Filled
// once for every path (renderer/frame_params.cpp), read through glsl/frame.glsl. Every vec3 is
// followed by a 4-byte scalar, so std140 and C++ put each member at the same offset (asserted below).
struct FrameParams {
    vec3 eye;        float perspective;              // camera position (mm); 1: perspective, 0: orthographic
    vec3 forward;    float delta;                    // view direction (perspective: the lens centre, cpu/camera.h); the sample distance (mm)
    vec3 right;      float lens;                     // image x (perspective: lens_x); the lens (perspective) or half the image height in mm (orthographic)
    vec3 up;         float early_termination_alpha;  // image y (perspective: lens_y); the opacity at which composite rays stop
    vec3 box_half;   float table_length;             // half extent of the box (mm); the ray length (mm) the table's opacities are corrected for
    vec3 tex_scale;  float tf_lo;                    // texcoord = world * tex_scale + tex_offset; the value of the table's first entry
    vec3 tex_offset; float tf_inv_range;             // 1 / (value of the last entry - tf_lo)
    vec3 tex_voxel;  float tf_size;                  // one voxel in texture coordinates (1/n); entries in the table
    vec3 spacing;    float isovalue;                 // voxel spacing (mm)
    vec3 iso_colour; float mu_scale;                 // the table's colour at the isovalue; mu = max(0, mu_scale * value + mu_offset) up to the knee
    ivec2 image;     float mu_offset;  uint seed;    // image width and height; the jitter seed
    ivec3 bricks;    int brick_size;                 // empty-space skipping: bricks per axis, voxels along a brick's edge
    float value_scale; float value_offset;           // value = texel * value_scale + value_offset (renderer/volume_textures.h)
    float mu_knee;   float mu_scale_above;            // X-ray: beyond value mu_knee, mu grows by mu_scale_above per unit (3e38: no knee)
    vec4 shading;           // render.shading: ambient, diffuse, specular, shininess
    vec4 shading_gradient;  // gradient_threshold, gradient_opacity lo and hi (hi 0: off), unused
    vec3 voxels;     int brick_voxels;               // voxels per axis (as floats); bricked: cells along a brick's edge
    ivec3 brick_grid; float brick_inv;               // bricked: bricks per axis; 1 / brick_voxels
    vec3 atlas_inv;  float unused_c;                 // bricked: 1 / the atlas's texels per axis
    vec4 slab;       // sort-last part: lo, hi (index coordinates along the split axis), unused, unused
    vec3 slab_axis;  int unused_d;                   // sort-last: 1 on the split axis, 0 on the others
    ivec3 part_bricks_lo; int unused_e;              // sort-last: the bricks its lookups stay among (glsl/bricks.glsl)
    ivec3 part_bricks_hi; int unused_f;              // (inclusive; the whole grid for lit parts)
};

// One frame's camera in a batch (raycast.comp): FrameParams' eye, forward, right, up and lens,
// which differ between the frames of a batch while everything else is shared.
struct CameraParams {
    vec3 eye;     float lens;
    vec3 forward; float unused0;
    vec3 right;   float unused1;
    vec3 up;      float unused2;
};

// Registration (renderer/similarity_gpu.cpp, glsl/similarity.comp): per workgroup, the sums from
// which the host forms NCC and gradient correlation of a DRR against the target, so the DRR stays
// on the device.
SC_CONST kSimilarityBindingParams = 0;
SC_CONST kSimilarityBindingImage = 1;   // vec4 per pixel: raycast.comp's output (L in x)
SC_CONST kSimilarityBindingTarget = 2;  // vec4 per pixel: centred target L, its centred Sobel x and y, the masks (bit 0 NCC, bit 1 gradients)
SC_CONST kSimilarityBindingSums = 3;    // kSimilaritySums floats per workgroup
SC_CONST kSimilarityWorkgroup = 8;      // 8 x 8 invocations
// The sums, in this order: over the NCC mask a, a^2, a b; over the gradient mask gx, gx^2, gx hx,
// gy, gy^2, gy hy (a = L - shift of the DRR, b the target's centred L; g its Sobel, h the target's).
SC_CONST kSimilaritySums = 9;

struct SimilarityParams {
    ivec2 image;          // width, height
    float shift;          // subtracted from the DRR's L before its sums (a guess at its mean: less cancellation)
    float unused;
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
SC_CONST kSliceBindingPreint = 8;           // sampler2D: the pre-integration table (cpu/preintegration.h), or one stand-in texel
SC_CONST kSliceBindingBricks = 9;           // ivec4 per brick: its atlas origin, as kBindingBricks

// Which proxy geometry the shaders handle (specialisation constant 2).
SC_CONST kSliceVa3d = 0;        // view-aligned polygons, texture coordinates from the CPU
SC_CONST kSliceVa3dClip = 1;    // view-aligned quads clipped by gl_ClipDistance, coordinates from the vertex shader
SC_CONST kSliceShells = 2;      // spherical shells; the fragment projects onto the sphere
SC_CONST kSliceOa2d = 3;        // object-aligned stack, bilinear in one layer
SC_CONST kSliceOa2dTrilinear = 4;  // object-aligned stack, two layers interpolated

SC_CONST kFlagMipSecondPass = 16;  // MIP: the subpass that writes the colour of the maximum
// The geometry samples the ray caster's points (renderer/slicing.cpp decides, docs/CONVENTIONS.md
// "Samples"): fragments decide at the box faces by the ray caster's sample range.
SC_CONST kFlagRayCasterSamples = 32;

// What the slicing shaders need beyond FrameParams (renderer/slicing.cpp, glsl/slice*).
struct SliceParams {
    vec4 view_proj[4];                  // columns of the world-to-clip matrix
    vec3 normal;    int stack_axis;     // the slices' normal; the stack drawn (object-aligned)
    vec3 u;         float first;        // in-plane axes of the clipped quads; offset (va3d-clip) or radius (shells) of instance 0
    vec3 v;         float instance_step;  // how much each further instance subtracts from `first` (mm)
    float reach;                        // how far (mm) the proxy geometry reaches past the box (coverage margin)
    float spacing;                      // distance between neighbouring slices along their normal (mm)
    int layers;                         // layers in the stack (object-aligned)
    int tiles_per_layer;                // tiled stacks (cpu/brick_atlas.h, StackTiles): layers per array layer
    vec3 clip_centre; int tiles_x;      // va3d-clip: the box its quads are clipped to, centre; tiled stacks: tiles across
    vec3 clip_half;   int tiles_y;      // and half extent (mm): the volume's, or its occupied part; tiles down
};

// One vertex of the proxy geometry: position.xyz world (mm); attr by geometry: texture
// coordinate and, in w, the plane's sample index k (va3d), direction from the eye (shells),
// (u, v, layer) in the stack (object-aligned).
struct SliceVertex {
    vec4 position;  // w: shell radius (shells)
    vec4 attr;
};

#ifdef __cplusplus
// The slicing shaders' uniform block: Params { FrameParams frame; SliceParams slice; }.
struct SliceBlock {
    FrameParams frame;
    SliceParams slice;
};
// std140 offsets (GLSL 4.50 section 7.6.2.2, rules 1-3 and 9): a vec3 is aligned to 16 bytes and
// a scalar after it fills the fourth slot; a struct is aligned to 16.
static_assert(offsetof(FrameParams, perspective) == 12 && offsetof(FrameParams, forward) == 16, "vec3 + scalar pairs");
static_assert(offsetof(FrameParams, iso_colour) == 144 && offsetof(FrameParams, image) == 160, "FrameParams std140 offsets");
static_assert(offsetof(FrameParams, seed) == 172 && offsetof(FrameParams, brick_size) == 188, "FrameParams std140 offsets");
static_assert(offsetof(FrameParams, value_scale) == 192, "FrameParams std140 offsets");
static_assert(offsetof(FrameParams, shading) == 208 && offsetof(FrameParams, voxels) == 240, "FrameParams std140 offsets");
static_assert(offsetof(FrameParams, brick_grid) == 256 && sizeof(FrameParams) == 22 * 16, "FrameParams std140 size");
static_assert(offsetof(SliceParams, normal) == 64 && offsetof(SliceParams, reach) == 112, "SliceParams std140 offsets");
static_assert(offsetof(SliceParams, clip_centre) == 128 && offsetof(SliceParams, clip_half) == 144, "SliceParams std140 offsets");
static_assert(offsetof(SimilarityParams, shift) == 8 && sizeof(SimilarityParams) == 16, "SimilarityParams std140 layout");
static_assert(sizeof(SliceParams) == 10 * 16 && offsetof(SliceBlock, slice) == 22 * 16, "SliceBlock std140 layout");
static_assert(sizeof(SliceVertex) == 32, "SliceVertex is two vec4 vertex attributes");
}  // namespace sc::shader
#endif
#undef SC_CONST
#endif
