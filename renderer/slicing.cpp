#include "renderer/slicing.h"
#include "cpu/camera.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "glsl/shared.h"
#include "renderer/frame_params.h"
#include "renderer/pipeline.h"
#include "slice.frag.h"
#include "slice.vert.h"
#include "slice_clip.vert.h"
#include "slice_mip.frag.h"
#include "slice_range.comp.h"
#include <chrono>
#include <cfloat>
#include <cmath>
#include <cstring>
#include <optional>

namespace sc {


// Object-aligned stacks (thesis section 3.2.1): for axis a, n_a layers of n_b x n_c texels,
// b and c the next two axes, in the volume's device formats. A copy of the volume per axis, the
// method's memory price, paid for an axis only when a view first needs it (ensure_stack).
static void build_stack(Context& ctx, SlicingGpu& gpu, const Scene& scene, const Volume& vol, int a) {
    const ScalarFormat& sf = gpu.tex.scalar;
    const ClassifiedFormat& cf = gpu.tex.classified_as;
    const int b = (a + 1) % 3, c = (a + 2) % 3;
    const glm::ivec3 n = vol.dims;
    // Texel o of the stack: array layer o / (W H), then y, then x fastest; untiled, W = n_b and
    // H = n_c; tiled, tile (x / n_b, y / n_c) of the array layer holds its layer (StackTiles).
    const StackTiles& t = gpu.tiles[a];
    const size_t W = size_t(t.grid.x) * size_t(n[b]), H = size_t(t.grid.y) * size_t(n[c]);
    auto voxel_of = [&](size_t first) {
        return [&, first](size_t i) {
            const size_t o = first + i, x = o % W, y = o / W % H;
            const int tile = int(y / size_t(n[c])) * t.grid.x + int(x / size_t(n[b]));
            const int layer = int(o / (W * H)) * t.per_layer + tile;
            if (layer >= n[a]) return size_t(0);  // a tile past the last layer
            glm::ivec3 idx;
            idx[a] = layer, idx[b] = int(x % size_t(n[b])), idx[c] = int(y % size_t(n[c]));
            return voxel_index(vol, idx.x, idx.y, idx.z);
        };
    };
    const VkExtent3D e{uint32_t(W), uint32_t(H), 1};
    if (samples_scalar(scene)) {
        destroy_texture(ctx, gpu.stacks[a]);
        gpu.stacks[a] = create_texture(ctx, VK_IMAGE_TYPE_2D, sf.format, e, sf.texel_bytes, [&](void* dst, size_t first, size_t count) {
            scalar_texels(vol, sf, dst, count, voxel_of(first));
        }, uint32_t(t.array_layers), true);
    }
    if (scene.render.pre_classification) {
        const Field field = make_field(scene, vol, sample_distance(scene, vol));
        const std::vector<unsigned char> packed = packed_classified(field, cf);
        destroy_texture(ctx, gpu.classified_stacks[a]);
        gpu.classified_stacks[a] = create_texture(ctx, VK_IMAGE_TYPE_2D, cf.format, e, cf.texel_bytes, [&](void* dst, size_t first, size_t count) {
            classified_texels(field, cf, packed, dst, count, voxel_of(first));
        }, uint32_t(t.array_layers), true);
    }
    gpu.stack_built[a] = true;
}

// 1x1 stand-ins until a stack is built (and for the view-aligned paths, which never build one).
static void create_dummy_stacks(Context& ctx, SlicingGpu& gpu) {
    const float zero[4] = {0, 0, 0, 0};
    for (int a = 0; a < 3; ++a) {
        gpu.stacks[a] = create_texture(ctx, VK_IMAGE_TYPE_2D, gpu.tex.scalar.format, {1, 1, 1}, zero, gpu.tex.scalar.texel_bytes, 1, true);
        gpu.classified_stacks[a] = create_texture(ctx, VK_IMAGE_TYPE_2D, gpu.tex.classified_as.format, {1, 1, 1}, zero,
                                                  gpu.tex.classified_as.texel_bytes, 1, true);
        gpu.stack_built[a] = false;
    }
}

static void write_descriptors(Context& ctx, SlicingGpu& gpu, bool mip) {
    VkDescriptorBufferInfo ub{gpu.params.buffer, 0, VK_WHOLE_SIZE}, rb{gpu.ranges.buffer, 0, VK_WHOLE_SIZE},
        bb{gpu.tex.brick_origins.buffer, 0, VK_WHOLE_SIZE};
    const VkImageLayout ro = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
    VkDescriptorImageInfo vi{gpu.tex.volume_sampler, gpu.tex.volume.view, gpu.tex.volume.layout}, ci{gpu.tex.volume_sampler, gpu.tex.classified.view, ro},
        ti{gpu.tex.table_sampler, gpu.tex.transfer.view, gpu.tex.transfer.layout}, pi{gpu.tex.table_sampler, gpu.preint.view, ro}, mi{VK_NULL_HANDLE, gpu.max_value.view, ro}, si[3], csi[3];
    for (int a = 0; a < 3; ++a) {
        si[a] = {gpu.tex.volume_sampler, gpu.stacks[a].view, ro};
        csi[a] = {gpu.tex.volume_sampler, gpu.classified_stacks[a].view, ro};
    }
    std::vector<DescriptorWrite> w = {
        {shader::kSliceBindingParams, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, nullptr, &ub},
        {shader::kSliceBindingVolume, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &vi},
        {shader::kSliceBindingClassified, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &ci},
        {shader::kSliceBindingTransfer, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &ti},
        {shader::kSliceBindingStack, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 3, si},
        {shader::kSliceBindingClassifiedStack, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 3, csi},
        {shader::kSliceBindingRanges, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &rb},
        {shader::kSliceBindingPreint, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, &pi},
        {shader::kSliceBindingBricks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &bb}};
    if (mip) w.push_back({shader::kSliceBindingMax, VK_DESCRIPTOR_TYPE_INPUT_ATTACHMENT, 1, &mi});
    write_descriptor_set(ctx, gpu.set, w);
}

static void create_descriptors(Context& ctx, SlicingGpu& gpu, bool mip) {
    std::vector<BindingSpec> bindings = {
        {shader::kSliceBindingParams, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1,
         VK_SHADER_STAGE_VERTEX_BIT | VK_SHADER_STAGE_FRAGMENT_BIT | VK_SHADER_STAGE_COMPUTE_BIT},
        {shader::kSliceBindingRanges, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT | VK_SHADER_STAGE_COMPUTE_BIT},
        {shader::kSliceBindingVolume, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT},
        {shader::kSliceBindingClassified, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT},
        {shader::kSliceBindingTransfer, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT},
        {shader::kSliceBindingStack, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 3, VK_SHADER_STAGE_FRAGMENT_BIT},
        {shader::kSliceBindingClassifiedStack, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 3, VK_SHADER_STAGE_FRAGMENT_BIT},
        {shader::kSliceBindingPreint, VK_DESCRIPTOR_TYPE_COMBINED_IMAGE_SAMPLER, 1, VK_SHADER_STAGE_FRAGMENT_BIT},
        {shader::kSliceBindingBricks, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, VK_SHADER_STAGE_FRAGMENT_BIT}};
    if (mip) bindings.push_back({shader::kSliceBindingMax, VK_DESCRIPTOR_TYPE_INPUT_ATTACHMENT, 1, VK_SHADER_STAGE_FRAGMENT_BIT});
    create_descriptor_set(ctx, bindings, gpu.set_layout, gpu.pool, gpu.set);
    gpu.pipeline_layout = create_pipeline_layout(ctx, gpu.set_layout);
}

static int geometry_constant(SliceGeometry g) {
    switch (g) {
        case SliceGeometry::Va3d: return shader::kSliceVa3d;
        case SliceGeometry::Va3dClip: return shader::kSliceVa3dClip;
        case SliceGeometry::Shells: return shader::kSliceShells;
        case SliceGeometry::Oa2d: return shader::kSliceOa2d;
        case SliceGeometry::Oa2dTrilinear: return shader::kSliceOa2dTrilinear;
    }
    return 0;
}

// The geometries whose samples are the ray caster's (docs/CONVENTIONS.md, "Samples"): spherical
// shells, and view-aligned planes under orthographic projection. The shaders read the decision
// from kFlagRayCasterSamples.
static bool samples_as_ray_caster(SliceGeometry g, bool perspective) {
    return g == SliceGeometry::Shells || (!perspective && (g == SliceGeometry::Va3d || g == SliceGeometry::Va3dClip));
}
static bool object_aligned(SliceGeometry g) { return g == SliceGeometry::Oa2d || g == SliceGeometry::Oa2dTrilinear; }
static bool samples_as_ray_caster(const SlicingGpu& gpu) { return gpu.flags & shader::kFlagRayCasterSamples; }

static void create_pipelines(Context& ctx, SlicingGpu& gpu) {
    if (samples_as_ray_caster(gpu))
        gpu.range_pipeline = create_compute_pipeline(ctx, gpu.pipeline_layout, {spirv_slice_range_comp, sizeof(spirv_slice_range_comp)});
    bool clip = gpu.geometry == SliceGeometry::Va3dClip;
    ShaderCode vert = clip ? ShaderCode{spirv_slice_clip_vert, sizeof(spirv_slice_clip_vert)}
                           : ShaderCode{spirv_slice_vert, sizeof(spirv_slice_vert)};
    GraphicsPipelineSpec spec;
    spec.layout = gpu.pipeline_layout;
    spec.render_pass = gpu.render_pass;
    spec.vertex = vert;
    spec.fragment = {spirv_slice_frag, sizeof(spirv_slice_frag)};
    spec.constants.resize(3);
    spec.constants[shader::kSpecMode] = gpu.mode;
    spec.constants[shader::kSpecFlags] = gpu.flags;
    spec.constants[shader::kSpecGeometry] = geometry_constant(gpu.geometry);
    spec.width = gpu.width, spec.height = gpu.height;
    spec.vertex_stride = sizeof(SliceVertex);
    switch (gpu.mode) {
        case shader::kModeComposite: spec.blend = Blend::PremultipliedOver; break;
        case shader::kModeXray: spec.blend = Blend::Additive; break;
        case shader::kModeMip: spec.blend = Blend::Max; break;
        default: spec.blend = Blend::None; break;
    }
    gpu.pipeline = create_graphics_pipeline(ctx, spec);
    if (gpu.mode == shader::kModeMip) {
        spec.subpass = 1;
        spec.fragment = {spirv_slice_mip_frag, sizeof(spirv_slice_mip_frag)};
        spec.constants[shader::kSpecFlags] = gpu.flags | shader::kFlagMipSecondPass;
        spec.blend = Blend::None;
        gpu.mip_colour_pipeline = create_graphics_pipeline(ctx, spec);
    }
}

void init_slicing(Context& ctx, SlicingGpu& gpu, const Scene& scene, const Volume& vol) {
    if (scene.render.filter == Filter::Tricubic)
        throw UserError(scene.path + ": render.filter: slicing filters nearest or trilinear (tricubic is raycast-cpu only)");
    if (scene.render.jitter) throw UserError(scene.path + ": render.jitter: slicing samples on fixed slices; jitter is for ray casting");
    gpu.geometry = slice_geometry(scene.render.method);
    if (gpu.geometry == SliceGeometry::Va3dClip && !ctx.clip_distance)
        throw UserError(std::string("vulkan: ") + ctx.properties.deviceName + " lacks shaderClipDistance, which slices-va3d-clip needs");
    if (gpu.geometry == SliceGeometry::Shells && !scene.camera.perspective)
        throw UserError(scene.path + ": camera.projection: shells need a perspective camera");
    gpu.width = scene.output.width, gpu.height = scene.output.height;
    gpu.mode = mode_constant(scene.render.mode);
    gpu.flags = flag_constants(scene) | (samples_as_ray_caster(gpu.geometry, scene.camera.perspective) ? shader::kFlagRayCasterSamples : 0);
    const bool stacks = object_aligned(gpu.geometry);
    create_volume_textures(ctx, gpu.tex, scene, vol, !stacks);
    if (gpu.tex.atlas.bricked()) gpu.flags |= shader::kFlagBricked;
    if (stacks) {
        const VkPhysicalDeviceLimits& lim = ctx.properties.limits;
        for (int a = 0; a < 3; ++a) {
            const glm::ivec2 layer(vol.dims[(a + 1) % 3], vol.dims[(a + 2) % 3]);
            gpu.tiles[a] = stack_tiles(vol.dims[a], layer, scene.render.brick_voxels, int(lim.maxImageArrayLayers),
                                       int(lim.maxImageDimension2D), scene.path);
            if (gpu.tiles[a].tiled()) gpu.flags |= shader::kFlagBricked;
        }
    }
    gpu.table_delta = sample_distance(scene, vol);
    create_dummy_stacks(ctx, gpu);
    bool mip = gpu.mode == shader::kModeMip;
    gpu.colour = create_attachment(ctx, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(gpu.width), uint32_t(gpu.height), VK_IMAGE_USAGE_TRANSFER_SRC_BIT);
    if (mip) gpu.max_value = create_attachment(ctx, VK_FORMAT_R32_SFLOAT, uint32_t(gpu.width), uint32_t(gpu.height), VK_IMAGE_USAGE_INPUT_ATTACHMENT_BIT);
    gpu.render_pass = mip ? create_max_then_colour_pass(ctx) : create_colour_pass(ctx);
    std::vector<VkImageView> views = mip ? std::vector<VkImageView>{gpu.max_value.view, gpu.colour.view} : std::vector<VkImageView>{gpu.colour.view};
    gpu.framebuffer = create_framebuffer(ctx, gpu.render_pass, views, uint32_t(gpu.width), uint32_t(gpu.height));
    gpu.params = create_host_buffer(ctx, sizeof(shader::SliceBlock), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    gpu.readback = create_host_buffer(ctx, VkDeviceSize(gpu.width) * gpu.height * sizeof(glm::vec4), VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    gpu.ranges = create_device_buffer(ctx, samples_as_ray_caster(gpu) ? VkDeviceSize(gpu.width) * gpu.height * sizeof(glm::vec2) : 256,
                                    VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    std::vector<glm::vec4> preint = preint_entries(scene, vol, gpu.preint_layout);
    if (preint.empty()) preint.assign(1, glm::vec4(0));  // a stand-in the descriptor can bind
    const uint32_t n = uint32_t(std::max(gpu.preint_layout.n, 1));
    gpu.preint = create_texture(ctx, VK_IMAGE_TYPE_2D, VK_FORMAT_R32G32B32A32_SFLOAT, {n, n, 1}, preint.data(), sizeof(glm::vec4));
    create_descriptors(ctx, gpu, mip);
    write_descriptors(ctx, gpu, mip);
    create_pipelines(ctx, gpu);
    bool clips = gpu.geometry == SliceGeometry::Va3d || gpu.geometry == SliceGeometry::Va3dClip || stacks;  // not shells (yet)
    if (clips && skips_empty_space(scene)) gpu.bricks = brick_ranges(vol, scene.render.skip_brick);
}

// World to clip space for the conventions' camera: x right, image row 0 at the top (Vulkan's
// y points down). Nothing tests depth, so depth is the constant z = w/2: the clip test
// 0 <= z <= w then only removes what lies behind the eye (w < 0), and never a slice inside the box.
// (A near plane at a fraction of delta made z and w differ by less than their float rounding
// around w ~ 1000 mm, so the far-plane test cut random patches out of slices at fine steps.)
static glm::mat4 view_projection(const CameraFrame& f) {
    double aspect = double(f.width) / f.height;
    glm::dmat4 rows(0.0);  // rows[i] is row i
    auto set_row = [&](int i, glm::dvec3 axis, double scale) { rows[i] = glm::dvec4(axis * scale, -glm::dot(axis, f.eye) * scale); };
    if (f.perspective) {
        // Any pinhole (orbit, detector, matrix): clip x w = s x / aspect, y w = -s y, w = s, with
        // (s, s x, s y) = to_lens (p - eye) (cpu/camera.h).
        const glm::dmat3 L = to_lens(f);
        auto lens_row = [&](int i) { return glm::dvec3(L[0][i], L[1][i], L[2][i]); };
        set_row(0, lens_row(1), 1 / aspect);
        set_row(1, lens_row(2), -1);
        set_row(3, lens_row(0), 1);
    } else {
        set_row(0, f.right, 1 / (f.half_height_mm * aspect));
        set_row(1, f.up, -1 / f.half_height_mm);
        rows[3] = glm::dvec4(0, 0, 0, 1);
    }
    rows[2] = 0.5 * rows[3];
    return glm::mat4(glm::transpose(rows));
}

static shader::SliceBlock make_params(const SlicingGpu& gpu, const Scene& s, const Volume& vol, const CameraFrame& f,
                                      const SliceMesh& mesh) {
    shader::SliceBlock b{};
    b.frame = frame_params(s, vol, f, gpu.tex.scalar);
    b.frame.table_length = float(gpu.table_delta);
    describe_preint(b.frame, gpu.preint_layout);
    describe_bricks(b.frame, gpu.tex.atlas);
    shader::SliceParams& p = b.slice;
    glm::mat4 m = view_projection(f);
    for (int c = 0; c < 4; ++c) p.view_proj[c] = m[c];
    p.normal = glm::vec3(mesh.normal);
    p.stack_axis = std::max(mesh.stack_axis, 0);
    glm::dvec3 helper = std::abs(mesh.normal.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
    glm::dvec3 u = glm::length(mesh.normal) > 0 ? glm::normalize(glm::cross(helper, mesh.normal)) : glm::dvec3(1, 0, 0);
    p.u = glm::vec3(u);
    p.v = glm::vec3(glm::cross(mesh.normal, u));
    p.first = float(mesh.first_offset);
    p.instance_step = float(sample_distance(s, vol));
    p.reach = float(mesh.reach_mm);
    p.spacing = float(mesh.spacing_mm);
    p.layers = mesh.stack_axis >= 0 ? vol.dims[mesh.stack_axis] : 0;
    const StackTiles& t = gpu.tiles[p.stack_axis];
    p.tiles_per_layer = t.per_layer, p.tiles_x = t.grid.x, p.tiles_y = t.grid.y;
    p.clip_centre = glm::vec3(mesh.region.centre);
    p.clip_half = glm::vec3(mesh.region.half);
    return b;
}

// Object-aligned stacks under orthographic projection: every sample of the frame stands for the
// same length of ray, spacing / |cos|, so the table is corrected for it once per frame, as the
// thesis does (section 3.2.2), instead of per fragment. (Pre-classified stacks keep delta.)
static void retune_table(Context& ctx, SlicingGpu& gpu, const Scene& s, const CameraFrame& f, const SliceMesh& mesh) {
    if (!object_aligned(gpu.geometry) || f.perspective || s.render.pre_classification || s.render.pre_integrated ||
        s.render.mode != Mode::Composite)
        return;
    double length = mesh.spacing_mm / std::abs(glm::dot(f.forward, mesh.normal));
    if (float(length) == float(gpu.table_delta)) return;
    TfTable table = resample(s.tf, kTransferTableSize, Classified::Composite, length);
    upload_texture(ctx, gpu.tex.transfer, table.entries.data());
    gpu.table_delta = length;
}

// The stack a frame draws, built if this is the first frame that needs it; the descriptor set is
// rewritten between frames (each frame records its command buffer afresh).
static void ensure_stack(Context& ctx, SlicingGpu& gpu, const Scene& s, const Volume& vol, int axis) {
    if (!object_aligned(gpu.geometry) || axis < 0 || gpu.stack_built[axis]) return;
    build_stack(ctx, gpu, s, vol, axis);
    write_descriptors(ctx, gpu, gpu.mode == shader::kModeMip);
}

// Grows a host buffer to hold `bytes`.
static void ensure_buffer(Context& ctx, Buffer& b, VkDeviceSize bytes, VkBufferUsageFlags usage) {
    if (b.buffer && b.size >= bytes) return;
    if (b.buffer) destroy_buffer(ctx, b);
    b = create_host_buffer(ctx, std::max<VkDeviceSize>(bytes, 256), usage);
}

static void record_draw(VkCommandBuffer cmd, const SlicingGpu& gpu, const SliceMesh& mesh) {
    VkDeviceSize zero = 0;
    vkCmdBindVertexBuffers(cmd, 0, 1, &gpu.vertices.buffer, &zero);
    if (!mesh.indices.empty()) {
        // The instance index picks the radius in glsl/slice.vert.
        vkCmdBindIndexBuffer(cmd, gpu.indices.buffer, 0, VK_INDEX_TYPE_UINT32);
        for (const DrawRange& d : mesh.draws) vkCmdDrawIndexed(cmd, d.index_count, 1, d.first_index, 0, d.instance);
    } else if (!mesh.vertices.empty()) {
        vkCmdDraw(cmd, uint32_t(mesh.vertices.size()), mesh.instances, 0, 0);
    }
}

// The colour target as an image: RGBA, or for X-ray L and the display image I = exp(-L).
static Image read_back(const SlicingGpu& gpu) {
    bool xray = gpu.mode == shader::kModeXray;
    Image img = make_image(gpu.width, gpu.height, output_channels(xray ? Mode::Xray : Mode::Composite));
    const auto* px = static_cast<const glm::vec4*>(gpu.readback.data);
    for (size_t i = 0; i < size_t(gpu.width) * gpu.height; ++i) {
        if (xray) {
            img.pixels[2 * i] = px[i].r;
            img.pixels[2 * i + 1] = std::exp(-px[i].r);  // the display image, I = exp(-L)
        } else {
            for (int c = 0; c < 4; ++c) img.pixels[4 * i + size_t(c)] = px[i][c];
        }
    }
    return img;
}

Image render_slicing(Context& ctx, SlicingGpu& gpu, const Scene& scene, const Volume& vol, SliceFrameStats* stats) {
    if (scene.output.width != gpu.width || scene.output.height != gpu.height ||
        scene.camera.perspective != bool(gpu.flags & shader::kFlagPerspective))
        throw UserError("slicing: the image size or projection changed since init");
    auto start = std::chrono::steady_clock::now();
    CameraFrame f = make_frame(scene.camera, vol, gpu.width, gpu.height);
    // View- and object-aligned slices cover only the part of the box that may contribute; the
    // samples they leave out would add exactly zero (docs/CONVENTIONS.md, "Empty space").
    const Box* region = nullptr;
    Box grown;
    if (!gpu.bricks.range.empty()) {
        std::string key = occupancy_key(scene);
        if (key != gpu.region_key) {
            gpu.region = occupied_box(occupancy(gpu.bricks, scene), vol, domain_half_extent(scene, vol)), gpu.region_key = key;
            // Pre-integration: the fragment one step past the region takes the segment out of it.
            if (scene.render.pre_integrated) gpu.region.half += sample_distance(scene, vol);
        }
        region = &gpu.region;
        if (scene.render.pre_integrated && !samples_as_ray_caster(gpu)) {
            // Planar segments (the stacks', view-aligned planes' under perspective) are longer
            // than a step and change with the view.
            grown = gpu.region;
            grown.half += longest_segment(scene, vol, f, 2 * glm::length(domain_half_extent(scene, vol)));
            region = &grown;
        }
    }
    SliceMesh mesh = build_slice_mesh(gpu.geometry, scene, vol, f, region);
    if (mesh.instances == 0) mesh.vertices.clear(), mesh.indices.clear();
    ensure_buffer(ctx, gpu.vertices, mesh.vertices.size() * sizeof(SliceVertex), VK_BUFFER_USAGE_VERTEX_BUFFER_BIT);
    if (!mesh.vertices.empty()) std::memcpy(gpu.vertices.data, mesh.vertices.data(), mesh.vertices.size() * sizeof(SliceVertex));
    if (!mesh.indices.empty()) {
        ensure_buffer(ctx, gpu.indices, mesh.indices.size() * sizeof(uint32_t), VK_BUFFER_USAGE_INDEX_BUFFER_BIT);
        std::memcpy(gpu.indices.data, mesh.indices.data(), mesh.indices.size() * sizeof(uint32_t));
    }
    retune_table(ctx, gpu, scene, f, mesh);
    ensure_stack(ctx, gpu, scene, vol, mesh.stack_axis);
    shader::SliceBlock params = make_params(gpu, scene, vol, f, mesh);
    std::memcpy(gpu.params.data, &params, sizeof params);
    bool mip = gpu.mode == shader::kModeMip;
    if (ctx.pipeline_statistics && !gpu.statistics) {
        VkQueryPoolCreateInfo qi{VK_STRUCTURE_TYPE_QUERY_POOL_CREATE_INFO};
        qi.queryType = VK_QUERY_TYPE_PIPELINE_STATISTICS;
        qi.queryCount = 1;
        qi.pipelineStatistics = VK_QUERY_PIPELINE_STATISTIC_FRAGMENT_SHADER_INVOCATIONS_BIT;
        VK_CHECK(vkCreateQueryPool(ctx.device, &qi, nullptr, &gpu.statistics));
    }
    submit_and_wait(ctx, [&](VkCommandBuffer cmd) {
        if (gpu.statistics) vkCmdResetQueryPool(cmd, gpu.statistics, 0, 1);
        if (gpu.range_pipeline) {
            // The ray caster's sample range per pixel, read by the fragments below.
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, gpu.range_pipeline);
            vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_COMPUTE, gpu.pipeline_layout, 0, 1, &gpu.set, 0, nullptr);
            uint32_t k = shader::kWorkgroupSize;
            vkCmdDispatch(cmd, (uint32_t(gpu.width) + k - 1) / k, (uint32_t(gpu.height) + k - 1) / k, 1);
            VkMemoryBarrier rb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            rb.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
            rb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, 0, 1, &rb, 0, nullptr, 0, nullptr);
        }
        VkClearValue clears[2];
        clears[0].color = {{mip ? -FLT_MAX : 0.0f, 0, 0, 0}};
        clears[1].color = {{0, 0, 0, 0}};
        VkRenderPassBeginInfo bi{VK_STRUCTURE_TYPE_RENDER_PASS_BEGIN_INFO};
        bi.renderPass = gpu.render_pass;
        bi.framebuffer = gpu.framebuffer;
        bi.renderArea = {{0, 0}, {uint32_t(gpu.width), uint32_t(gpu.height)}};
        bi.clearValueCount = mip ? 2 : 1;
        bi.pClearValues = clears;
        if (gpu.statistics) vkCmdBeginQuery(cmd, gpu.statistics, 0, 0);
        vkCmdBeginRenderPass(cmd, &bi, VK_SUBPASS_CONTENTS_INLINE);
        vkCmdBindDescriptorSets(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, gpu.pipeline_layout, 0, 1, &gpu.set, 0, nullptr);
        vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, gpu.pipeline);
        record_draw(cmd, gpu, mesh);
        if (mip) {
            vkCmdNextSubpass(cmd, VK_SUBPASS_CONTENTS_INLINE);
            vkCmdBindPipeline(cmd, VK_PIPELINE_BIND_POINT_GRAPHICS, gpu.mip_colour_pipeline);
            record_draw(cmd, gpu, mesh);
        }
        vkCmdEndRenderPass(cmd);
        if (gpu.statistics) vkCmdEndQuery(cmd, gpu.statistics, 0);
        VkBufferImageCopy copy{};
        copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 0, 1};
        copy.imageExtent = {uint32_t(gpu.width), uint32_t(gpu.height), 1};
        vkCmdCopyImageToBuffer(cmd, gpu.colour.image, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL, gpu.readback.buffer, 1, &copy);
        VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
        mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
        mb.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
        vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
    });
    auto end = std::chrono::steady_clock::now();

    Image img = read_back(gpu);
    if (stats) {
        stats->milliseconds = std::chrono::duration<double, std::milli>(end - start).count();
        stats->slices = mesh.slices;
        stats->fragments = 0;
        if (gpu.statistics)
            VK_CHECK(vkGetQueryPoolResults(ctx.device, gpu.statistics, 0, 1, sizeof(uint64_t), &stats->fragments, sizeof(uint64_t),
                                           VK_QUERY_RESULT_64_BIT | VK_QUERY_RESULT_WAIT_BIT));
    }
    return img;
}

uint64_t slicing_stack_memory(const SlicingGpu& gpu) {
    uint64_t total = 0;
    for (int a = 0; a < 3; ++a)
        if (gpu.stack_built[a]) total += gpu.stacks[a].bytes + gpu.classified_stacks[a].bytes;
    return gpu.geometry == SliceGeometry::Oa2d || gpu.geometry == SliceGeometry::Oa2dTrilinear ? total : 0;
}

uint64_t slicing_memory(const SlicingGpu& gpu) {
    return volume_textures_memory(gpu.tex) + slicing_stack_memory(gpu) + gpu.colour.bytes + gpu.max_value.bytes + gpu.params.size +
           gpu.vertices.size + gpu.indices.size + gpu.readback.size + gpu.ranges.size + gpu.preint.bytes;
}

void destroy_slicing(Context& ctx, SlicingGpu& gpu) {
    vkDeviceWaitIdle(ctx.device);
    if (gpu.statistics) vkDestroyQueryPool(ctx.device, gpu.statistics, nullptr);
    for (VkPipeline p : {gpu.pipeline, gpu.mip_colour_pipeline, gpu.range_pipeline})
        if (p) vkDestroyPipeline(ctx.device, p, nullptr);
    if (gpu.pipeline_layout) vkDestroyPipelineLayout(ctx.device, gpu.pipeline_layout, nullptr);
    if (gpu.pool) vkDestroyDescriptorPool(ctx.device, gpu.pool, nullptr);
    if (gpu.set_layout) vkDestroyDescriptorSetLayout(ctx.device, gpu.set_layout, nullptr);
    if (gpu.framebuffer) vkDestroyFramebuffer(ctx.device, gpu.framebuffer, nullptr);
    if (gpu.render_pass) vkDestroyRenderPass(ctx.device, gpu.render_pass, nullptr);
    for (Buffer* b : {&gpu.params, &gpu.vertices, &gpu.indices, &gpu.readback, &gpu.ranges}) destroy_buffer(ctx, *b);
    destroy_texture(ctx, gpu.preint);
    destroy_texture(ctx, gpu.colour);
    destroy_texture(ctx, gpu.max_value);
    for (int a = 0; a < 3; ++a) destroy_texture(ctx, gpu.stacks[a]), destroy_texture(ctx, gpu.classified_stacks[a]);
    destroy_volume_textures(ctx, gpu.tex);
    gpu = {};
}

}  // namespace sc
