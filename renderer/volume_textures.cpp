#include "renderer/volume_textures.h"
#include "cpu/empty_space.h"
#include "cpu/error.h"
#include <algorithm>
#include <cmath>
#include <cstring>

namespace sc {

VkSampler make_sampler(Context& ctx, VkFilter filter) {
    VkSamplerCreateInfo si{VK_STRUCTURE_TYPE_SAMPLER_CREATE_INFO};
    si.magFilter = si.minFilter = filter;
    si.mipmapMode = VK_SAMPLER_MIPMAP_MODE_NEAREST;
    si.addressModeU = si.addressModeV = si.addressModeW = VK_SAMPLER_ADDRESS_MODE_CLAMP_TO_EDGE;
    si.maxLod = 0;
    VkSampler s;
    VK_CHECK(vkCreateSampler(ctx.device, &si, nullptr, &s));
    return s;
}

ScalarFormat scalar_format(Context& ctx, const Volume& vol) {
    ScalarFormat f{VK_FORMAT_R32_SFLOAT, 4, vol.scale, vol.offset, 0};
    const VoxelType t = voxel_type(vol);
    if (t == VoxelType::Float32) return f;
    const bool wide = t == VoxelType::Uint16 || t == VoxelType::Int16;
    const bool is_signed = t == VoxelType::Int8 || t == VoxelType::Int16;
    // 8-bit types too go up as 16-bit texels: lavapipe filters R8_UNORM to 8 bits, which cost
    // lidc2 46 times the error of a float texture (docs/FORMATS.md, "On the device").
    const VkFormat unorm = VK_FORMAT_R16_UNORM;
    // Without a linear filter for the type, the texels go up as floats: stored, unscaled.
    if (!supports_linear_filter(ctx, unorm)) return f;
    const double full = wide ? 65535.0 : 255.0;  // t = stored' / full either way
    f.format = unorm;
    f.texel_bytes = 2;
    f.multiplier = wide ? 1 : 257;
    f.bias = is_signed ? (wide ? 32768 : 128) : 0;
    // value = (t * full - bias) * scale + offset
    f.scale = full * vol.scale;
    f.offset = vol.offset - f.bias * vol.scale;
    return f;
}

ClassifiedFormat classified_format(Context& ctx, Mode mode) {
    const bool xray = mode == Mode::Xray;
    const VkFormat half = xray ? VK_FORMAT_R16_SFLOAT : VK_FORMAT_R16G16B16A16_SFLOAT;
    if (supports_linear_filter(ctx, half)) return {half, xray ? 2u : 8u, xray ? 1 : 4, true};
    return {xray ? VK_FORMAT_R32_SFLOAT : VK_FORMAT_R32G32B32A32_SFLOAT, xray ? 4u : 16u, xray ? 1 : 4, false};
}

bool samples_scalar(const Scene& s) {
    const Mode m = s.render.mode;
    // Shading takes the gradient of the scalar field whichever classification colours the sample.
    return !s.render.pre_classification || m == Mode::Mip || m == Mode::Iso || s.render.fetch_only || s.render.shading.composite;
}

bool reads_storage_images(Context& ctx, const Scene& scene, const Volume& vol, const BrickAtlas& atlas) {
    const VkFormat f = scalar_format(ctx, vol).format;
    const bool format = f == VK_FORMAT_R32_SFLOAT || (f == VK_FORMAT_R16_UNORM && ctx.image_extended_formats);
    const bool asked = scene.render.volume_image || (!scene.render.volume_sampler && ctx.properties.deviceType == VK_PHYSICAL_DEVICE_TYPE_CPU);
    return asked && !scene.render.volume_buffer && samples_scalar(scene) && !atlas.bricked() && format &&
           supports_storage_image(ctx, f) && supports_storage_image(ctx, VK_FORMAT_R32G32B32A32_SFLOAT);
}

DevicePrecision device_precision(Context& ctx, const Scene& scene, const Volume& vol, const Slab& slab) {
    const ScalarFormat f = scalar_format(ctx, vol);
    DevicePrecision p{int(ctx.properties.limits.subTexelPrecisionBits), f.format == VK_FORMAT_R32_SFLOAT ? 0.0 : std::abs(f.scale),
                      classified_format(ctx, scene.render.mode).half};
    // The shader's own weights (glsl/volume_buffer.glsl): w = u - floor(u) with u = tc n - 0.5
    // below n, two roundings at 2^-24 of n, so good to 22 - ceil(log2 n) bits. Pre-classified
    // scenes keep the sampler's bits: their classified copy is filtered by the sampler.
    // A brick atlas adds a few roundings of its texel coordinate at the atlas's size (glsl/bricks.glsl).
    // (The object-aligned stacks are not atlases: renderer/slicing.cpp.)
    const bool stacks = scene.render.method.rfind("slices-oa2d", 0) == 0;
    const BrickAtlas atlas = stacks ? BrickAtlas{} : plan_bricks(ctx, scene, vol, slab);
    if (atlas.bricked()) p.atlas_extent = std::max({atlas.texels.x, atlas.texels.y, atlas.texels.z});
    // raycast-gpu's storage images (glsl/volume_image.glsl) filter with the same float weights.
    const bool images = scene.render.method == "raycast-gpu" && reads_storage_images(ctx, scene, vol, atlas);
    if ((scene.render.volume_buffer || images) && !scene.render.pre_classification) {
        const int n = std::max({vol.dims.x, vol.dims.y, vol.dims.z});
        p.scalar_weight_bits = 22 - int(std::ceil(std::log2(double(n))));
    }
    return p;
}

// The largest device-local heap, and the largest single allocation (Vulkan 1.1, maintenance3).
static VkDeviceSize device_local_bytes(Context& ctx) {
    VkDeviceSize most = 0;
    for (uint32_t h = 0; h < ctx.memory.memoryHeapCount; ++h)
        if (ctx.memory.memoryHeaps[h].flags & VK_MEMORY_HEAP_DEVICE_LOCAL_BIT) most = std::max(most, ctx.memory.memoryHeaps[h].size);
    return most;
}
static VkDeviceSize max_allocation(Context& ctx) {
    VkPhysicalDeviceMaintenance3Properties m3{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_MAINTENANCE_3_PROPERTIES};
    VkPhysicalDeviceProperties2 p2{VK_STRUCTURE_TYPE_PHYSICAL_DEVICE_PROPERTIES_2, &m3};
    vkGetPhysicalDeviceProperties2(ctx.physical, &p2);
    return m3.maxMemoryAllocationSize;
}

BrickAtlas plan_bricks(Context& ctx, const Scene& scene, const Volume& vol, const Slab& slab) {
    const int limit = int(ctx.properties.limits.maxImageDimension3D);
    const ScalarFormat f = scalar_format(ctx, vol);
    const ClassifiedFormat cf = classified_format(ctx, scene.render.mode);
    const bool scalar = samples_scalar(scene), classified = scene.render.pre_classification;
    const double texel_bytes = double((scalar ? f.texel_bytes : 0) + (classified ? cf.texel_bytes : 0));
    const double largest_texel = double(std::max(scalar ? f.texel_bytes : 0, classified ? cf.texel_bytes : 0));
    const double budget = scene.render.device_memory_mb > 0 ? scene.render.device_memory_mb * 1048576.0 : double(device_local_bytes(ctx));
    const double allocation = double(max_allocation(ctx));
    const int forced = slab.axis >= 0 ? slab.brick_size : scene.render.brick_voxels;
    if (forced == 0) {
        const double voxels = double(voxel_count(vol));
        const bool fits = vol.dims.x <= limit && vol.dims.y <= limit && vol.dims.z <= limit && voxels * largest_texel <= allocation &&
                          voxels * texel_bytes <= budget;
        if (fits || scene.render.volume_buffer) return {};
    }
    // Forced, that size; else the largest of these whose atlas fits (smaller bricks share more
    // empty space, at the price of more overlap and a larger table).
    std::vector<int> sizes = forced > 0 ? std::vector<int>{forced} : std::vector<int>{kAutoBrickVoxels, 64, 32, 16};
    BrickAtlas a;
    for (int size : sizes) {
        std::vector<uint8_t> keep;
        if (skips_empty_space(scene) && !scene.render.pre_integrated) {
            const Occupancy occ = occupancy(brick_ranges(vol, size), scene);
            const int reach = scene.render.shading.composite ? 1 : 0;
            keep.resize(occ.distance.size());
            for (size_t b = 0; b < keep.size(); ++b) keep[b] = occ.distance[b] <= reach;
        }
        if (slab.axis >= 0) {
            // The slab's own bricks: a sample of the slab lies in one of them, whose slot holds both
            // ends of its cell, and glsl/bricks.glsl keeps the float lookup's one brick off at a face
            // among them. A lit sample's gradient taps reach one voxel out: the bricks beside too.
            // The bricks left out are never read (the stand-in's slot they share need not be empty).
            const int margin = scene.render.shading.composite ? 1 : 0;
            const glm::ivec3 grid = brick_grid(vol.dims, size);
            if (keep.empty()) keep.assign(size_t(grid.x) * grid.y * grid.z, 1);
            for (size_t b = 0; b < keep.size(); ++b) {
                const glm::ivec3 c(int(b % size_t(grid.x)), int(b / size_t(grid.x) % size_t(grid.y)), int(b / (size_t(grid.x) * grid.y)));
                if (c[slab.axis] < slab.first_brick - margin || c[slab.axis] >= slab.end_brick + margin) keep[b] = 0;
            }
        }
        a = brick_atlas(vol.dims, size, keep, limit, scene.path);
        const double texels = double(a.texel_count());
        if (texels * texel_bytes <= budget && texels * largest_texel <= allocation) return a;
    }
    char msg[320];
    std::snprintf(msg, sizeof msg, ": the volume's %zu bricks that may contribute, of %d x %d x %d texels, need %.2f MiB of device memory (one image %.2f MiB); "
                  "%s %.2f MiB, at most %.2f MiB in one allocation", a.resident, a.stored.x, a.stored.y, a.stored.z,
                  double(a.texel_count()) * texel_bytes / 1048576.0, double(a.texel_count()) * largest_texel / 1048576.0,
                  scene.render.device_memory_mb > 0 ? "render.device_memory_mb allows" : "the device has", budget / 1048576.0,
                  allocation / 1048576.0);
    throw UserError(scene.path + msg);
}

void create_volume_textures(Context& ctx, VolumeTextures& t, const Scene& scene, const Volume& vol, bool with_volume, const Slab& slab,
                            bool storage) {
    if (!supports_linear_filter(ctx, VK_FORMAT_R32_SFLOAT) || !supports_linear_filter(ctx, VK_FORMAT_R32G32B32A32_SFLOAT))
        throw UserError(std::string("vulkan: ") + ctx.properties.deviceName + " cannot filter 32-bit float textures linearly");
    t.volume_sampler = make_sampler(ctx, scene.render.filter == Filter::Nearest ? VK_FILTER_NEAREST : VK_FILTER_LINEAR);
    t.table_sampler = make_sampler(ctx, VK_FILTER_LINEAR);
    t.scalar = scalar_format(ctx, vol);
    t.classified_as = classified_format(ctx, scene.render.mode);
    VkExtent3D extent{uint32_t(vol.dims.x), uint32_t(vol.dims.y), uint32_t(vol.dims.z)}, one{1, 1, 1};
    // Bricked: the 3D textures are atlases, texel i of which holds voxel atlas_voxel(i).
    if (with_volume) t.atlas = plan_bricks(ctx, scene, vol, slab);
    const BrickAtlas& atlas = t.atlas;
    t.images = storage && with_volume && reads_storage_images(ctx, scene, vol, atlas);
    const VoxelType type = voxel_type(vol);
    if (t.images && t.scalar.format == VK_FORMAT_R16_UNORM && (type == VoxelType::Uint8 || type == VoxelType::Int8) &&
        supports_storage_image(ctx, VK_FORMAT_R8G8_UNORM)) {
        // The same t = stored' / 255, the same value map, in pairs of x-neighbours (ScalarFormat).
        t.scalar.format = VK_FORMAT_R8G8_UNORM;
        t.scalar.multiplier = 1;
        t.scalar.pairs = true;
    }
    auto voxel_at = [&](size_t first) {
        return [&, first](size_t i) {
            if (!atlas.bricked()) return first + i;
            const size_t o = first + i, row = size_t(atlas.texels.x), plane = row * size_t(atlas.texels.y);
            const glm::ivec3 v = atlas_voxel(atlas, glm::ivec3(int(o % row), int(o / row % size_t(atlas.texels.y)), int(o / plane)));
            return voxel_index(vol, v.x, v.y, v.z);
        };
    };
    if (atlas.bricked()) extent = {uint32_t(atlas.texels.x), uint32_t(atlas.texels.y), uint32_t(atlas.texels.z)};
    t.brick_origins = atlas.bricked() ? create_filled_buffer(ctx, atlas.origin.size(), sizeof(glm::ivec4), [&](void* dst, size_t first, size_t count) {
        std::memcpy(dst, atlas.origin.data() + first, count * sizeof(glm::ivec4));
    }) : create_filled_buffer(ctx, 1, sizeof(glm::ivec4), [](void* dst, size_t, size_t) { std::memset(dst, 0, sizeof(glm::ivec4)); });
    // The 1x1x1 stand-ins hold one zero texel.
    auto zero = [](size_t texel_bytes) { return [texel_bytes](void* dst, size_t, size_t count) { std::memset(dst, 0, count * texel_bytes); }; };
    // render.volume_fetch "buffer": raycast-gpu holds the texels in a buffer instead (raycast_gpu.cpp).
    if (with_volume && samples_scalar(scene) && !scene.render.volume_buffer) {
        const ScalarFormat& f = t.scalar;
        t.volume = create_texture(ctx, VK_IMAGE_TYPE_3D, f.format, extent, f.texel_bytes, [&](void* dst, size_t first, size_t count) {
            scalar_texels(vol, f, dst, count, voxel_at(first));
        }, 1, false, t.images);
    } else {
        t.volume = create_texture(ctx, VK_IMAGE_TYPE_3D, t.scalar.format, one, t.scalar.texel_bytes, zero(t.scalar.texel_bytes));
    }
    // The classified copy is recomputed whenever the transfer function, mapping or step changes: init again.
    const ClassifiedFormat& cf = t.classified_as;
    if (with_volume && scene.render.pre_classification) {
        const Field field = make_field(scene, vol, sample_distance(scene, vol));
        const std::vector<unsigned char> packed = packed_classified(field, cf);
        t.classified = create_texture(ctx, VK_IMAGE_TYPE_3D, cf.format, extent, cf.texel_bytes, [&](void* dst, size_t first, size_t count) {
            classified_texels(field, cf, packed, dst, count, voxel_at(first));
        });
    } else {
        t.classified = create_texture(ctx, VK_IMAGE_TYPE_3D, cf.format, one, cf.texel_bytes, zero(cf.texel_bytes));
    }
    TfTable table = resample(scene.tf, kTransferTableSize, classified_kind(scene.render.mode), sample_distance(scene, vol));
    t.transfer = create_texture(ctx, VK_IMAGE_TYPE_1D, VK_FORMAT_R32G32B32A32_SFLOAT, {uint32_t(kTransferTableSize), 1, 1},
                                table.entries.data(), sizeof(glm::vec4), 1, false, t.images);
}

void destroy_volume_textures(Context& ctx, VolumeTextures& t) {
    destroy_buffer(ctx, t.brick_origins);
    destroy_texture(ctx, t.transfer);
    destroy_texture(ctx, t.classified);
    destroy_texture(ctx, t.volume);
    if (t.table_sampler) vkDestroySampler(ctx.device, t.table_sampler, nullptr);
    if (t.volume_sampler) vkDestroySampler(ctx.device, t.volume_sampler, nullptr);
    t = {};
}

uint64_t volume_textures_memory(const VolumeTextures& t) {
    return t.volume.bytes + t.classified.bytes + t.transfer.bytes + t.brick_origins.size;
}

}  // namespace sc
