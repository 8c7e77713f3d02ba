#include "renderer/raycast_gpu.h"
#include "renderer/frame_params.h"
#include "renderer/pipeline.h"
#include "cpu/camera.h"
#include "cpu/empty_space.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/screen_tiles.h"
#include "glsl/shared.h"
#include "raycast.comp.h"
#include "raycast_r16_comp.h"
#include "raycast_r32f_comp.h"
#include "raycast_r16_rounds_comp.h"
#include "raycast_r32f_rounds_comp.h"
#include "raycast_rg8_comp.h"
#include "raycast_rg8_rounds_comp.h"
#include "raycast_rounds_comp.h"
#include <algorithm>
#include <chrono>
#include <cstring>

namespace sc {

// Where the volume and the table are storage images (renderer/volume_textures.h,
// reads_storage_images) the pipeline is a storage-image variant of raycast.comp: raycast_r16_comp
// or raycast_rg8_comp (whose SPIR-V needs shaderStorageImageExtendedFormats) or raycast_r32f_comp.
static bool volume_image(const RaycastGpu& gpu) { return gpu.tex.images; }

// render.skip_lookups: the occupancy lookups in rounds per subgroup (raycast.comp's SC_SKIP_ROUNDS
// variants) where asked, and by default on a CPU device: lavapipe runs a branch's body under a
// lane mask whether or not a lane takes it, so a lookup inside the sample loop costs every sample
// (docs/BENCHMARKS.md, "Lane by lane"). A GPU skips a branch that no lane of its warp takes, and a
// round would wait for every ray of a warp of 32 or 64. The variants need subgroup ballots in
// compute shaders (not every Vulkan 1.1 device has them).
static bool lookups_in_rounds(const Context& ctx, const Scene& scene) {
    const RenderSettings& r = scene.render;
    if (r.skip_lookups_subgroup && !ctx.subgroup_ballot)
        throw UserError(scene.path + ": render.skip_lookups: subgroup needs subgroup ballots in compute shaders, which " +
                        ctx.properties.deviceName + " lacks");
    return r.skip_lookups_subgroup || (!r.skip_lookups_ray && ctx.subgroup_ballot && ctx.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU);
}

// The bindings of glsl/raycast.comp, named by glsl/shared.h, and the flags constant of the
// pipelines (frame_pipeline builds them).
static void create_layout(Context& ctx, RaycastGpu& gpu, int flags) {
    const VkShaderStageFlags c = VK_SHADER_STAGE_COMPUTE_BIT;
    create_descriptor_set(ctx,
                          {{shader::kBindingParams, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, c},
                           {shader::kBindingVolume, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, c},
                           {shader::kBindingClassified, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, c},
                           {shader::kBindingTransfer, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, c},
                           {shader::kBindingOutput, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingSamples, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingOccupancy, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, c},
                           {shader::kBindingTable, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingVolumeBuffer, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingCameras, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingBricks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingPreint, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, c},
                           {shader::kBindingVolumeImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, c},
                           {shader::kBindingTableImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, c},
                           {shader::kBindingTiles, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kBindingPreintImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, c}},
                          gpu.set_layout, gpu.pool, gpu.set);
    gpu.pipeline_layout = create_pipeline_layout(ctx, gpu.set_layout);
    gpu.pipeline_flags = flags;
}

// The frame's pipeline, built on first use. A skipping scene has two: the loop with the
// occupancy lookups, and the plain one without them (the same constants less kFlagSkipEmpty) for
// frames where fewer than render.skip_min_empty (default half) of the bricks are empty: on a SIMD
// device a lane that jumps waits for the lanes that sample, so skipping gains little at 60% empty
// bricks (lidc2 X-ray, 12%) and cost 30% at 0.015% (lung1's noisy air), docs/BENCHMARKS.md. The
// images are the same either way. Most renderers only ever take one of the two, and on lavapipe a
// build is most of a small frame's set-up (0.2 to 0.4 s of shader compilation), so neither is
// built before a frame asks for it.
static VkPipeline frame_pipeline(Context& ctx, RaycastGpu& gpu, bool plain) {
    VkPipeline& pipeline = plain ? gpu.pipeline_plain : gpu.pipeline;
    if (pipeline) return pipeline;
    std::vector<int> constants(5);  // id 2 (the slicing geometry) unused here
    constants[shader::kSpecMode] = gpu.mode;
    constants[shader::kSpecFlags] = plain ? gpu.pipeline_flags & ~shader::kFlagSkipEmpty : gpu.pipeline_flags;
    constants[shader::kSpecWorkgroupX] = gpu.workgroup.x, constants[shader::kSpecWorkgroupY] = gpu.workgroup.y;
    // The module: by the volume's storage image (none, R16, R8G8 pairs, R32F), with or without rounds.
#define SC_SHADER(name) ShaderCode{spirv_##name, sizeof(spirv_##name)}
    const ShaderCode modules[4][2] = {{SC_SHADER(raycast_comp), SC_SHADER(raycast_rounds_comp)},
                                      {SC_SHADER(raycast_r16_comp), SC_SHADER(raycast_r16_rounds_comp)},
                                      {SC_SHADER(raycast_rg8_comp), SC_SHADER(raycast_rg8_rounds_comp)},
                                      {SC_SHADER(raycast_r32f_comp), SC_SHADER(raycast_r32f_rounds_comp)}};
#undef SC_SHADER
    const VkFormat f = gpu.tex.scalar.format;
    const int image = !volume_image(gpu) ? 0 : f == VK_FORMAT_R16_UNORM ? 1 : f == VK_FORMAT_R8G8_UNORM ? 2 : 3;
    const ShaderCode code = modules[image][gpu.rounds ? 1 : 0];
    pipeline = create_compute_pipeline(ctx, gpu.pipeline_layout, code, constants);
    return pipeline;
}

static void write_descriptors(Context& ctx, RaycastGpu& gpu) {
    const VkImageLayout ro = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    VkDescriptorBufferInfo ub{gpu.params.buffer, 0, VK_WHOLE_SIZE}, ob{gpu.output.buffer, 0, VK_WHOLE_SIZE},
        sb{gpu.samples.buffer, 0, VK_WHOLE_SIZE}, tb{gpu.table.buffer, 0, VK_WHOLE_SIZE},
        vb{gpu.volume_buffer.buffer, 0, VK_WHOLE_SIZE}, cb{gpu.cameras.buffer, 0, VK_WHOLE_SIZE},
        bb{gpu.tex.brick_origins.buffer, 0, VK_WHOLE_SIZE}, tlb{gpu.tiles.buffer, 0, VK_WHOLE_SIZE};
    VkDescriptorImageInfo vi{gpu.tex.volume_sampler, gpu.tex.volume.view, gpu.tex.volume.layout}, ci{gpu.tex.volume_sampler, gpu.tex.classified.view, ro},
        ti{gpu.tex.table_sampler, gpu.tex.transfer.view, gpu.tex.transfer.layout}, pi{gpu.tex.table_sampler, gpu.preint_tex.view, gpu.preint_tex.layout},
        oi{gpu.occupancy_sampler, gpu.occupancy.view, ro};
    // The storage images only where the pipeline is a storage-image variant (volume_image); the
    // plain module never reads bindings kBindingVolumeImage and kBindingTableImage.
    VkDescriptorImageInfo si{VK_NULL_HANDLE, gpu.tex.volume.view, VK_IMAGE_LAYOUT_GENERAL},
        tsi{VK_NULL_HANDLE, gpu.tex.transfer.view, VK_IMAGE_LAYOUT_GENERAL}, psi{VK_NULL_HANDLE, gpu.preint_tex.view, VK_IMAGE_LAYOUT_GENERAL};
    if (volume_image(gpu))
        write_descriptor_set(ctx, gpu.set, {{shader::kBindingVolumeImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, &si},
                                            {shader::kBindingTableImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, &tsi},
                                            {shader::kBindingPreintImage, VK_DESCRIPTOR_TYPE_STORAGE_IMAGE, 1, &psi}});
    write_descriptor_set(ctx, gpu.set,
                         {{shader::kBindingParams, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, nullptr, &ub},
                          {shader::kBindingVolume, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &vi},
                          {shader::kBindingClassified, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &ci},
                          {shader::kBindingTransfer, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &ti},
                          {shader::kBindingOutput, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &ob},
                          {shader::kBindingSamples, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &sb},
                          {shader::kBindingOccupancy, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &oi},
                          {shader::kBindingTable, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &tb},
                          {shader::kBindingVolumeBuffer, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &vb},
                          {shader::kBindingCameras, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &cb},
                          {shader::kBindingBricks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &bb},
                          {shader::kBindingPreint, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &pi},
                          {shader::kBindingTiles, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &tlb}});
}

// The pre-integration table as glsl/preintegration.glsl's storage image reads it: texel (i, d)
// holds entry (i, (i + d) mod n). Consecutive samples' values are close, so the entries a frame
// reads lie near the diagonal j = i, which this puts in a few rows of the image (d near 0 or n)
// instead of a page of every row: the 2048-entry table's frames 0.91 of row-major's
// (docs/BENCHMARKS.md, "Pre-integration, the table as a storage image").
static std::vector<glm::vec4> preint_sheared(const std::vector<glm::vec4>& entries, int n) {
    std::vector<glm::vec4> sheared(entries.size());
    for (size_t d = 0; d < size_t(n); ++d)
        for (size_t i = 0; i < size_t(n); ++i) sheared[d * n + i] = entries[i * n + (i + d) % n];
    return sheared;
}

static shader::FrameParams make_params(const RaycastGpu& gpu, const Scene& s, const Volume& vol) {
    shader::FrameParams p = frame_params(s, vol, make_frame(s.camera, vol, s.output.width, s.output.height), gpu.tex.scalar);
    p.bricks = gpu.ranges.bricks;
    p.brick_size = gpu.ranges.size;
    describe_preint(p, gpu.preint);
    describe_bricks(p, gpu.tex.atlas);
    if (gpu.slab.axis >= 0) {
        p.slab = glm::vec4(float(gpu.slab.lo), float(gpu.slab.hi), 0.f, 0.f);
        p.slab_axis = glm::vec3(0);
        p.slab_axis[gpu.slab.axis] = 1;
        // Unlit parts hold only their slab's bricks, and their lookups stay among them.
        p.part_bricks_lo = glm::ivec3(0), p.part_bricks_hi = gpu.tex.atlas.bricks - 1;
        if (!s.render.shading.composite)
            p.part_bricks_lo[gpu.slab.axis] = gpu.slab.first_brick, p.part_bricks_hi[gpu.slab.axis] = gpu.slab.end_brick - 1;
    }
    return p;
}

// A frame's camera as raycast.comp reads it: the same floats FrameParams would hold.
static shader::CameraParams camera_params(const shader::FrameParams& p) {
    shader::CameraParams c{};
    c.eye = p.eye, c.lens = p.lens, c.forward = p.forward, c.right = p.right, c.up = p.up;
    return c;
}

// The frame's commands with the skipping pipeline or the plain one, recorded on first use and
// submitted again for every frame. Recording them anew per frame, as this path once did, also
// grew lavapipe's heap (0.29 MB a frame against 0.20 resubmitted, before the pipeline rebuilds
// below; docs/PYTHON.md, "Memory").
static VkCommandBuffer frame_commands(Context& ctx, RaycastGpu& gpu, bool plain) {
    VkCommandBuffer& cmd = gpu.frame_commands[plain ? 1 : 0];
    if (cmd) return cmd;
    const VkPipeline pipeline = frame_pipeline(ctx, gpu, plain);
    cmd = begin_reusable(ctx);
    vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, pipeline);
    vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, gpu.pipeline_layout, 0, 1, &gpu.set, 0, nullptr);
    vkCmdDispatchIndirect(cmd, gpu.dispatch.buffer, 0);  // (tiles, 1, frames), written by submit_frames
    VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    mb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
    VK_CHECK(vkEndCommandBuffer(cmd));
    return cmd;
}

// On lavapipe (Mesa 22.3.6) each dispatch leaves about 0.3 MB with the compute pipeline until
// the pipeline is destroyed: 2000 frames of 8 x 8 grew the process from 220 MB to 775 MB. Built
// again every kLavapipePipelineFrames frames, the same SPIR-V and constants give the same code and
// the memory is reused (2000 frames: 301 MB; every 50 frames, 273 MB). 200 frames hold at most
// about 66 MB; a rebuild takes 31 to 63 ms (docs/PYTHON.md, "Memory", measures both).
constexpr int kLavapipePipelineFrames = 200;

static void free_frame_commands(Context& ctx, RaycastGpu& gpu) {
    for (VkCommandBuffer& cmd : gpu.frame_commands) {
        if (cmd) vkFreeCommandBuffers(ctx.device, ctx.command_pool, 1, &cmd);
        cmd = VK_NULL_HANDLE;
    }
}

static void rebuild_pipelines(Context& ctx, RaycastGpu& gpu) {
    VK_CHECK(vkQueueWaitIdle(ctx.queue));
    free_frame_commands(ctx, gpu);
    vkDestroyPipeline(ctx.device, gpu.pipeline, nullptr);
    if (gpu.pipeline_plain) vkDestroyPipeline(ctx.device, gpu.pipeline_plain, nullptr);
    gpu.pipeline = gpu.pipeline_plain = VK_NULL_HANDLE;  // built again as frames ask (frame_pipeline)
    gpu.frames_on_pipelines = 0;
    ++gpu.pipeline_builds;
}

void init_raycast_gpu(Context& ctx, RaycastGpu& gpu, const Scene& scene, const Volume& vol) {
    if (scene.render.filter == Filter::Tricubic)
        throw UserError(scene.path + ": render.filter: raycast-gpu filters nearest or trilinear (tricubic is raycast-cpu only)");
    gpu.width = scene.output.width;
    gpu.height = scene.output.height;
    gpu.mode = mode_constant(scene.render.mode);
    gpu.flags = flag_constants(scene);
    gpu.workgroup = scene.render.workgroup;
    const VkPhysicalDeviceLimits& lim = ctx.properties.limits;
    if (uint32_t(gpu.workgroup.x) > lim.maxComputeWorkGroupSize[0] || uint32_t(gpu.workgroup.y) > lim.maxComputeWorkGroupSize[1] ||
        uint32_t(gpu.workgroup.x * gpu.workgroup.y) > lim.maxComputeWorkGroupInvocations)
        throw UserError(scene.path + ": render.workgroup: " + std::to_string(gpu.workgroup.x) + "x" + std::to_string(gpu.workgroup.y) +
                        " exceeds the device's compute workgroup limits (" + std::to_string(lim.maxComputeWorkGroupInvocations) +
                        " invocations)");
    create_volume_textures(ctx, gpu.tex, scene, vol, true, gpu.slab, true);
    gpu.rounds = lookups_in_rounds(ctx, scene);
    // render.volume_fetch "buffer": the texture's texels in a storage buffer instead (a one-word
    // stand-in where the shaders read no scalar volume), in the same format (glsl/volume_buffer.glsl).
    const bool words16 = gpu.tex.scalar.texel_bytes == 2;
    if (scene.render.volume_buffer && samples_scalar(scene)) {
        const ScalarFormat& f = gpu.tex.scalar;
        gpu.volume_buffer = create_filled_buffer(ctx, voxel_count(vol), f.texel_bytes, [&](void* dst, size_t first, size_t count) {
            scalar_texels(vol, f, dst, count, [first](size_t i) { return first + i; });
        });
    } else {
        gpu.volume_buffer = create_filled_buffer(ctx, 1, 4, [](void* dst, size_t, size_t) { std::memset(dst, 0, 4); });
    }
    create_layout(ctx, gpu,
                  gpu.flags | (words16 ? shader::kFlagVolumeWords16 : 0) | (gpu.tex.atlas.bricked() ? shader::kFlagBricked : 0) |
                      (gpu.slab.axis >= 0 ? shader::kFlagSlab : 0) |
                      (gpu.tex.images && !scene.render.table_buffer && !scene.render.table_sampler ? shader::kFlagTableImage : 0));
    size_t pixels = size_t(gpu.width) * gpu.height;
    // A batch's images, and their sample counts, in host-visible memory: at most kBatchBytes, so
    // a large image batches fewer frames (512 x 512: 42), and at least one frame.
    constexpr size_t kBatchBytes = size_t(256) << 20;
    const size_t per_frame = pixels * (sizeof(glm::vec4) + sizeof(glm::uvec2));
    gpu.batch = int(std::clamp<size_t>(kBatchBytes / per_frame, 1, size_t(scene.render.batch)));
    const size_t frames = size_t(gpu.batch);
    gpu.params = create_host_buffer(ctx, sizeof(shader::FrameParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    gpu.cameras = create_host_buffer(ctx, frames * sizeof(shader::CameraParams), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    const glm::ivec2 grid = (glm::ivec2(gpu.width, gpu.height) + gpu.workgroup - 1) / gpu.workgroup;
    gpu.tiles = create_host_buffer(ctx, size_t(grid.x) * grid.y * sizeof(glm::uvec2), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    gpu.dispatch = create_host_buffer(ctx, sizeof(VkDispatchIndirectCommand), VK_BUFFER_USAGE_INDIRECT_BUFFER_BIT);
    gpu.output = create_host_buffer(ctx, frames * pixels * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    gpu.samples = create_host_buffer(ctx, frames * pixels * sizeof(glm::uvec2), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    // The value ranges of the bricks, once per volume; the occupancy, per frame from them.
    if (gpu.flags & shader::kFlagSkipEmpty) gpu.ranges = brick_ranges(vol, scene.render.skip_brick);
    // The occupancy as a 3D integer texture read by texelFetch: on lavapipe a storage buffer's
    // load at per-lane indices is a loop over the eight lanes, each with a bounds check, the
    // lookups' largest cost (docs/BENCHMARKS.md, "Lane by lane"). One texel where nothing is skipped.
    const glm::ivec3 bricks = gpu.ranges.range.empty() ? glm::ivec3(1) : gpu.ranges.bricks;
    const std::vector<int32_t> occupied(size_t(bricks.x) * bricks.y * bricks.z, -1);
    gpu.occupancy = create_texture(ctx, VK_IMAGE_TYPE_3D, VK_FORMAT_R32_SINT, {uint32_t(bricks.x), uint32_t(bricks.y), uint32_t(bricks.z)},
                                   occupied.data(), sizeof(int32_t));
    gpu.occupancy_sampler = make_sampler(ctx, VK_FILTER_NEAREST);
    // The table the sampler reads, as a buffer too (render.table_lookup "buffer"). Pre-integrated
    // composite reads its 2D table instead: through a 2D sampler, so the buffer holds one stand-in
    // entry; or from the buffer with float weights; or (kFlagTableImage) as a storage image,
    // sheared (preint_sheared).
    std::vector<glm::vec4> entries = preint_entries(scene, vol, gpu.preint);
    const glm::vec4 none(0.f);
    // A storage image wherever the module is a storage-image variant, which binds it as one
    // (write_descriptors; R32G32B32A32_SFLOAT storage: reads_storage_images).
    const bool storage = volume_image(gpu), sheared = (gpu.pipeline_flags & shader::kFlagTableImage) != 0;
    if (gpu.preint.n > 0 && !scene.render.table_buffer) {
        const uint32_t n = uint32_t(gpu.preint.n);
        if (sheared) entries = preint_sheared(entries, gpu.preint.n);
        gpu.preint_tex = create_texture(ctx, VK_IMAGE_TYPE_2D, VK_FORMAT_R32G32B32A32_SFLOAT, {n, n, 1}, entries.data(), sizeof(glm::vec4), 1,
                                        false, storage);
        entries.assign(1, none);
    } else {
        gpu.preint_tex = create_texture(ctx, VK_IMAGE_TYPE_2D, VK_FORMAT_R32G32B32A32_SFLOAT, {1, 1, 1}, &none, sizeof(glm::vec4), 1, false, storage);
    }
    if (gpu.preint.n == 0)
        entries = resample(scene.tf, kTransferTableSize, classified_kind(scene.render.mode), sample_distance(scene, vol)).entries;
    gpu.table = create_host_buffer(ctx, entries.size() * sizeof(glm::vec4), VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    std::memcpy(gpu.table.data, entries.data(), entries.size() * sizeof(glm::vec4));
    write_descriptors(ctx, gpu);
}

// The tiles these frames dispatch (gpu.tiles and the indirect size): with render.skip_empty, those
// whose rays may meet the box under one of the frames' cameras (cpu/screen_tiles.h), else all.
// The pixels of the others get here what a ray that misses the box gives: nothing taken, 0, and
// X-ray's transmittance exp(-0) = 1. A sort-last part dispatches every tile (a MIP part writes its
// raw maximum, -inf where a ray takes nothing).
static void dispatch_tiles(RaycastGpu& gpu, const Scene& scene, const shader::FrameParams& p, const shader::CameraParams* cameras, size_t n) {
    const glm::ivec2 grid = (glm::ivec2(gpu.width, gpu.height) + gpu.workgroup - 1) / gpu.workgroup;
    const bool cull = scene.render.skip_empty && gpu.slab.axis < 0;
    gpu.dispatched.assign(size_t(grid.x) * grid.y, cull ? 0 : 1);
    for (size_t f = 0; cull && f < n; ++f) {
        const shader::CameraParams& c = cameras[f];
        const RayCamera cam{p.perspective > 0.5f, glm::dvec3(c.eye), glm::dvec3(c.forward), glm::dvec3(c.right), glm::dvec3(c.up),
                            double(c.lens), gpu.width, gpu.height};
        for (glm::ivec2 t : tiles_meeting_box(cam, glm::dvec3(p.box_half), gpu.workgroup)) gpu.dispatched[size_t(t.y) * grid.x + t.x] = 1;
    }
    auto* tiles = static_cast<glm::uvec2*>(gpu.tiles.data);
    uint32_t count = 0;
    for (int r = 0; r < grid.y; ++r)
        for (int c = 0; c < grid.x; ++c)
            if (gpu.dispatched[size_t(r) * grid.x + c]) tiles[count++] = glm::uvec2(c, r);
    *static_cast<VkDispatchIndirectCommand*>(gpu.dispatch.data) = {count, 1, uint32_t(n)};
    if (count == gpu.dispatched.size()) return;
    const glm::vec4 miss = scene.render.mode == Mode::Xray ? glm::vec4(0, 1, 0, 0) : glm::vec4(0);
    const size_t pixels = size_t(gpu.width) * gpu.height;
    for (size_t f = 0; f < n; ++f) {
        auto* out = static_cast<glm::vec4*>(gpu.output.data) + f * pixels;
        auto* counts = static_cast<glm::uvec2*>(gpu.samples.data) + f * pixels;
        for (int r = 0; r < grid.y; ++r)
            for (int c = 0; c < grid.x; ++c) {
                if (gpu.dispatched[size_t(r) * grid.x + c]) continue;
                for (int y = r * gpu.workgroup.y; y < std::min(gpu.height, (r + 1) * gpu.workgroup.y); ++y) {
                    const size_t row = size_t(y) * gpu.width;
                    const int x0 = c * gpu.workgroup.x, x1 = std::min(gpu.width, x0 + gpu.workgroup.x);
                    std::fill(out + row + x0, out + row + x1, miss);
                    std::fill(counts + row + x0, counts + row + x1, glm::uvec2(0));
                }
            }
    }
}

// Sets up and submits the frames of scenes that differ only in their cameras (at most gpu.batch)
// in one dispatch, then `after` (recorded commands, or VK_NULL_HANDLE) in the same submission,
// and waits. Returns the milliseconds from set-up to the fence, and the empty bricks.
static double submit_frames(Context& ctx, RaycastGpu& gpu, std::span<const Scene> scenes, const Volume& vol, VkCommandBuffer after,
                            size_t& empty) {
    const size_t n = scenes.size();
    if (n < 1 || n > size_t(gpu.batch)) throw UserError("raycast-gpu: a batch of " + std::to_string(n) + " frames, at most " + std::to_string(gpu.batch));
    const Scene& scene = scenes[0];
    shader::FrameParams params = make_params(gpu, scene, vol);
    auto* cameras = static_cast<shader::CameraParams*>(gpu.cameras.data);
    for (size_t f = 0; f < n; ++f) {
        const Scene& s = scenes[f];
        if (s.output.width != gpu.width || s.output.height != gpu.height || mode_constant(s.render.mode) != gpu.mode ||
            flag_constants(s) != gpu.flags)
            throw UserError("raycast-gpu: the image size, mode or flags changed since init");
        cameras[f] = camera_params(f == 0 ? params : make_params(gpu, s, vol));
    }
    std::memcpy(gpu.params.data, &params, sizeof params);
    auto start = std::chrono::steady_clock::now();
    dispatch_tiles(gpu, scene, params, cameras, n);
    empty = 0;
    if (gpu.flags & shader::kFlagSkipEmpty) {
        // Rebuilt from the ranges when the transfer function or the mapping changes (7 ms for the
        // 135,168 bricks of lidc2 at 4 voxels); the step changes no brick's emptiness. The frames
        // of a batch share both (the caller's to ensure: only cameras differ).
        std::string key = occupancy_key(scene);
        if (key != gpu.occupancy_key) {
            Occupancy occ = occupancy(gpu.ranges, scene);
            upload_texture(ctx, gpu.occupancy, occ.distance.data());
            gpu.occupancy_key = key;
            gpu.empty_bricks = occ.empty;
        }
        empty = gpu.empty_bricks;
    }
    if (ctx.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU && ++gpu.frames_on_pipelines > kLavapipePipelineFrames)
        rebuild_pipelines(ctx, gpu);
    const bool skip = (gpu.flags & shader::kFlagSkipEmpty) &&
                      double(gpu.empty_bricks) >= scene.render.skip_min_empty * double(gpu.ranges.range.size());
    VkCommandBuffer frame = frame_commands(ctx, gpu, (gpu.flags & shader::kFlagSkipEmpty) && !skip);
    if (after) submit_recorded_and_wait(ctx, {frame, after});
    else submit_recorded_and_wait(ctx, {frame});
    auto end = std::chrono::steady_clock::now();
    return std::chrono::duration<double, std::milli>(end - start).count();
}

double render_raycast_gpu_on_device(Context& ctx, RaycastGpu& gpu, std::span<const Scene> scenes, const Volume& vol, VkCommandBuffer after) {
    size_t empty = 0;
    return submit_frames(ctx, gpu, scenes, vol, after, empty);
}

std::vector<Image> render_raycast_gpu_batch(Context& ctx, RaycastGpu& gpu, std::span<const Scene> scenes, const Volume& vol,
                                            std::vector<GpuFrameStats>* stats) {
    size_t empty = 0;
    const double ms = submit_frames(ctx, gpu, scenes, vol, VK_NULL_HANDLE, empty);
    const Scene& scene = scenes[0];
    const size_t n = scenes.size();
    bool xray = scene.render.mode == Mode::Xray;
    const size_t pixels = size_t(gpu.width) * gpu.height;
    std::vector<Image> images;
    if (stats) stats->assign(n, {});
    for (size_t f = 0; f < n; ++f) {
        Image img = make_image(gpu.width, gpu.height, output_channels(xray ? Mode::Xray : Mode::Composite));
        const auto* out = static_cast<const glm::vec4*>(gpu.output.data) + f * pixels;
        const auto* counts = static_cast<const glm::uvec2*>(gpu.samples.data) + f * pixels;
        const size_t nc = img.channels.size();
        uint64_t total = 0, skipped = 0;
        for (size_t i = 0; i < pixels; ++i) {
            for (size_t c = 0; c < nc; ++c) img.pixels[i * nc + c] = out[i][int(c)];
            total += counts[i].x;
            skipped += counts[i].y;
        }
        if (stats) (*stats)[f] = {total, skipped, empty, ms / double(n)};
        images.push_back(std::move(img));
    }
    return images;
}

Image render_raycast_gpu(Context& ctx, RaycastGpu& gpu, const Scene& scene, const Volume& vol, GpuFrameStats* stats) {
    std::vector<GpuFrameStats> s;
    std::vector<Image> images = render_raycast_gpu_batch(ctx, gpu, std::span<const Scene>(&scene, 1), vol, stats ? &s : nullptr);
    if (stats) *stats = s[0];
    return std::move(images[0]);
}

uint64_t raycast_gpu_memory(const RaycastGpu& gpu) {
    return volume_textures_memory(gpu.tex) + gpu.params.size + gpu.output.size + gpu.samples.size + gpu.occupancy.bytes + gpu.table.size + gpu.preint_tex.bytes +
           gpu.volume_buffer.size + gpu.cameras.size + gpu.tiles.size + gpu.dispatch.size;
}

void destroy_raycast_gpu(Context& ctx, RaycastGpu& gpu) {
    vkDeviceWaitIdle(ctx.device);
    free_frame_commands(ctx, gpu);
    destroy_buffer(ctx, gpu.samples);
    destroy_texture(ctx, gpu.occupancy);
    if (gpu.occupancy_sampler) vkDestroySampler(ctx.device, gpu.occupancy_sampler, nullptr);
    destroy_buffer(ctx, gpu.table);
    destroy_texture(ctx, gpu.preint_tex);
    destroy_buffer(ctx, gpu.volume_buffer);
    destroy_buffer(ctx, gpu.output);
    destroy_buffer(ctx, gpu.params);
    destroy_buffer(ctx, gpu.cameras);
    destroy_buffer(ctx, gpu.tiles);
    destroy_buffer(ctx, gpu.dispatch);
    destroy_volume_textures(ctx, gpu.tex);
    if (gpu.pool) vkDestroyDescriptorPool(ctx.device, gpu.pool, nullptr);
    if (gpu.pipeline) vkDestroyPipeline(ctx.device, gpu.pipeline, nullptr);
    if (gpu.pipeline_plain) vkDestroyPipeline(ctx.device, gpu.pipeline_plain, nullptr);
    if (gpu.pipeline_layout) vkDestroyPipelineLayout(ctx.device, gpu.pipeline_layout, nullptr);
    if (gpu.set_layout) vkDestroyDescriptorSetLayout(ctx.device, gpu.set_layout, nullptr);
    gpu = {};
}

}  // namespace sc
