#pragma once
// Texture slicing on graphics pipelines with hardware blending into an RGBA32F target
// (thesis chapter 3): slices-va3d, slices-va3d-clip, shells, slices-oa2d, slices-oa2d-trilinear.
// init once per scene and volume; render any number of frames (the proxy geometry is rebuilt on
// the CPU every frame); destroy.
#include "cpu/empty_space.h"
#include "cpu/image.h"
#include "cpu/scene.h"
#include "cpu/slicing/mesh.h"
#include "cpu/volume.h"
#include "renderer/frame_params.h"
#include "renderer/volume_textures.h"

namespace sc {

struct SlicingGpu {
    SliceGeometry geometry = SliceGeometry::Va3d;
    int mode = 0, flags = 0;
    int width = 0, height = 0;
    double table_delta = 0;  // the length of ray the transfer table's opacities are corrected for
    VolumeTextures tex;
    Texture stacks[3], classified_stacks[3];  // object-aligned: one copy of the volume per axis, built on first use
    bool stack_built[3] = {false, false, false};
    StackTiles tiles[3];                      // how each stack's layers lie in its array texture
    Texture colour, max_value;                // attachments; max_value for MIP only
    VkRenderPass render_pass = VK_NULL_HANDLE;
    VkFramebuffer framebuffer = VK_NULL_HANDLE;
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE, mip_colour_pipeline = VK_NULL_HANDLE;
    VkPipeline range_pipeline = VK_NULL_HANDLE;  // where the slices sample the ray caster's points
    Buffer ranges;                               // vec2 per pixel, glsl/slice_range.comp
    Texture preint;                              // pre-integrated composite: the 2D table, sampled (one texel otherwise)
    PreintLayout preint_layout;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    Buffer params, vertices, indices, readback;
    VkQueryPool statistics = VK_NULL_HANDLE;  // fragment-shader invocations, where the device counts them
    // Empty space (view- and object-aligned slices): the bricks' ranges, and the region that may
    // contribute under the transfer function or mapping it was built for.
    BrickRanges bricks;
    std::string region_key;
    Box region;
};

struct SliceFrameStats {
    double milliseconds = 0;
    size_t slices = 0;
    uint64_t fragments = 0;  // fragment-shader invocations (0 where the device cannot count them)
};

void init_slicing(Context& ctx, SlicingGpu& gpu, const Scene& scene, const Volume& vol);
Image render_slicing(Context& ctx, SlicingGpu& gpu, const Scene& scene, const Volume& vol, SliceFrameStats* stats = nullptr);
void destroy_slicing(Context& ctx, SlicingGpu& gpu);
uint64_t slicing_memory(const SlicingGpu& gpu);
// Bytes of the object-aligned stacks built so far (zero for the other methods).
uint64_t slicing_stack_memory(const SlicingGpu& gpu);

}  // namespace sc
