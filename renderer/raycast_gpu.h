#pragma once
// The Vulkan compute ray caster (glsl/raycast.comp): init once per scene and volume, render
// any number of frames, destroy.
#include "cpu/empty_space.h"
#include "cpu/image.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include "renderer/frame_params.h"
#include "renderer/volume_textures.h"
#include <span>
#include <vector>

namespace sc {

struct RaycastGpu {
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VkPipeline pipeline_plain = VK_NULL_HANDLE;  // skipping scenes: the same without it, for frames with few empty bricks
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    VolumeTextures tex;
    Slab slab;  // sort-last: the part this renders (set before init; cpu/sort_last.h), the whole volume by default
    Buffer params, output, samples, table;
    Texture occupancy;  // empty-space skipping: each brick's signed distance (R32_SINT, cpu/empty_space.h)
    VkSampler occupancy_sampler = VK_NULL_HANDLE;
    Buffer cameras;  // CameraParams per frame of a batch (glsl/shared.h)
    // The workgroups' tiles (uvec2 column, row) and the indirect dispatch's size: only the tiles
    // whose rays may meet the box are dispatched (cpu/screen_tiles.h); `dispatched` marks them.
    Buffer tiles, dispatch;
    std::vector<uint8_t> dispatched;
    int batch = 1;   // frames the output holds: render.batch, fewer where the image is large
    Buffer volume_buffer;  // render.volume_fetch "buffer": the scalar texels (one word otherwise)
    Texture preint_tex;    // pre-integrated composite through the sampler: the 2D table (one texel otherwise)
    BrickRanges ranges;  // empty-space skipping: the bricks' value ranges (empty when not skipping)
    std::string occupancy_key;  // what the occupancy buffer was built from (occupancy_key)
    size_t empty_bricks = 0;
    int width = 0, height = 0;
    int mode = 0, flags = 0;  // the pipeline's specialisation constants
    bool rounds = false;      // the SC_SKIP_ROUNDS variant: occupancy lookups in rounds per subgroup (render.skip_lookups)
    glm::ivec2 workgroup{8, 8};
    // A dispatch's commands, recorded once per pipeline (the skipping one, the plain one) and
    // submitted again for every frame or batch: the buffers stay, only their contents change (the
    // dispatch's size too: an indirect dispatch, its tiles and frames written per submission).
    VkCommandBuffer frame_commands[2] = {VK_NULL_HANDLE, VK_NULL_HANDLE};
    int pipeline_flags = 0;       // the flags constant the pipelines were built with
    int frames_on_pipelines = 0;  // lavapipe: frames since the pipelines were built (raycast_gpu.cpp)
    int pipeline_builds = 0;      // rebuilds so far, for the tests
    // Pre-integrated composite: `table` holds the 2D table (cpu/preintegration.h) instead of the
    // 1D one, FrameParams' tf_* describe it.
    PreintLayout preint;
};

struct GpuFrameStats {
    uint64_t samples = 0;
    uint64_t skipped = 0;      // samples in the box left out as empty space
    size_t empty_bricks = 0;   // of gpu.ranges, under this frame's transfer function or mapping
    double milliseconds = 0;  // submit to fence, on the host clock
};

void init_raycast_gpu(Context& ctx, RaycastGpu& gpu, const Scene& scene, const Volume& vol);
Image render_raycast_gpu(Context& ctx, RaycastGpu& gpu, const Scene& scene, const Volume& vol, GpuFrameStats* stats = nullptr);
// Up to gpu.batch scenes that differ only in their cameras, in one dispatch and one read-back;
// each image equals the one render_raycast_gpu gives (tests/renderer/test_batches.cpp). `stats`
// gets one entry per frame, the batch's time shared out evenly.
std::vector<Image> render_raycast_gpu_batch(Context& ctx, RaycastGpu& gpu, std::span<const Scene> scenes, const Volume& vol,
                                            std::vector<GpuFrameStats>* stats = nullptr);
// The same frames left on the device (in gpu.output, L in x for X-ray), with `after` (commands
// that read them, such as the registration's similarity, renderer/similarity_gpu.h) run in the
// same submission after a barrier of their own. Returns the milliseconds to the fence.
double render_raycast_gpu_on_device(Context& ctx, RaycastGpu& gpu, std::span<const Scene> scenes, const Volume& vol, VkCommandBuffer after);
void destroy_raycast_gpu(Context& ctx, RaycastGpu& gpu);
// Bytes of device memory the path holds.
uint64_t raycast_gpu_memory(const RaycastGpu& gpu);

}  // namespace sc
