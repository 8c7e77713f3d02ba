#include "renderer/resources.h"
#include "cpu/error.h"
#include <algorithm>
#include <cstring>

namespace sc {

uint32_t find_memory_type(Context& ctx, uint32_t type_bits, VkMemoryPropertyFlags flags) {
    for (uint32_t i = 0; i < ctx.memory.memoryTypeCount; ++i)
        if ((type_bits & (1u << i)) && (ctx.memory.memoryTypes[i].propertyFlags & flags) == flags) return i;
    throw UserError("vulkan: no memory type with the needed properties");
}

static VkDeviceMemory allocate(Context& ctx, VkMemoryRequirements req, VkMemoryPropertyFlags flags) {
    VkMemoryAllocateInfo ai{VK_STRUCTURE_TYPE_MEMORY_ALLOCATE_INFO};
    ai.allocationSize = req.size;
    ai.memoryTypeIndex = find_memory_type(ctx, req.memoryTypeBits, flags);
    VkDeviceMemory memory;
    VkResult r = vkAllocateMemory(ctx.device, &ai, nullptr, &memory);
    if (r == VK_ERROR_OUT_OF_DEVICE_MEMORY || r == VK_ERROR_OUT_OF_HOST_MEMORY)
        throw UserError("vulkan: out of memory allocating " + std::to_string(req.size >> 20) + " MiB");
    VK_CHECK(r);
    return memory;
}

static Buffer create_buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage, VkMemoryPropertyFlags memory) {
    Buffer b;
    b.size = size;
    VkBufferCreateInfo bi{VK_STRUCTURE_TYPE_BUFFER_CREATE_INFO};
    bi.size = size;
    bi.usage = usage;
    VK_CHECK(vkCreateBuffer(ctx.device, &bi, nullptr, &b.buffer));
    VkMemoryRequirements req;
    vkGetBufferMemoryRequirements(ctx.device, b.buffer, &req);
    b.memory = allocate(ctx, req, memory);
    VK_CHECK(vkBindBufferMemory(ctx.device, b.buffer, b.memory, 0));
    if (memory & VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT) VK_CHECK(vkMapMemory(ctx.device, b.memory, 0, VK_WHOLE_SIZE, 0, &b.data));
    return b;
}

Buffer create_host_buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage) {
    return create_buffer(ctx, size, usage, VK_MEMORY_PROPERTY_HOST_VISIBLE_BIT | VK_MEMORY_PROPERTY_HOST_COHERENT_BIT);
}

Buffer create_device_buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage) {
    return create_buffer(ctx, size, usage, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
}

void destroy_buffer(Context& ctx, Buffer& b) {
    if (b.buffer) vkDestroyBuffer(ctx.device, b.buffer, nullptr);
    if (b.memory) vkFreeMemory(ctx.device, b.memory, nullptr);
    b = {};
}

// Uploads go through a staging buffer of this size: a few MiB, so no full-size copy of a volume
// exists beside the device's.
constexpr size_t kStagingBytes = size_t(4) << 20;

Buffer create_filled_buffer(Context& ctx, size_t count, size_t element_bytes, const TexelFill& fill) {
    const VkDeviceSize bytes = (VkDeviceSize(count) * element_bytes + 3) / 4 * 4;
    const VkDeviceSize limit = ctx.properties.limits.maxStorageBufferRange;
    if (bytes > limit)
        throw UserError("vulkan: a storage buffer of " + std::to_string(bytes) + " bytes exceeds the device's maxStorageBufferRange (" +
                        std::to_string(limit) + ")");
    if (count == 0) throw UserError("vulkan: an empty storage buffer");
    Buffer b = create_device_buffer(ctx, bytes, VK_BUFFER_USAGE_STORAGE_BUFFER_BIT | VK_BUFFER_USAGE_TRANSFER_DST_BIT);
    const size_t per_chunk = std::max<size_t>(kStagingBytes / element_bytes / 4 * 4, 4);  // whole words per chunk
    Buffer staging = create_host_buffer(ctx, per_chunk * element_bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    for (size_t e0 = 0; e0 < count; e0 += per_chunk) {
        const size_t n = std::min(per_chunk, count - e0);
        // The last chunk's copy takes the padding to a whole word too (a full chunk is whole words).
        const VkDeviceSize offset = VkDeviceSize(e0) * element_bytes, size = std::min<VkDeviceSize>(per_chunk * element_bytes, bytes - offset);
        std::memset(staging.data, 0, size_t(size));
        fill(staging.data, e0, n);
        submit_and_wait(ctx, [&](VkCommandBuffer cmd) {
            VkBufferCopy copy{0, offset, size};
            vkCmdCopyBuffer(cmd, staging.buffer, b.buffer, 1, &copy);
            VkMemoryBarrier mb{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
            mb.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
            mb.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
            vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &mb, 0, nullptr, 0, nullptr);
        });
    }
    destroy_buffer(ctx, staging);
    return b;
}

bool supports_linear_filter(Context& ctx, VkFormat format) {
    VkFormatProperties p;
    vkGetPhysicalDeviceFormatProperties(ctx.physical, format, &p);
    return p.optimalTilingFeatures & VK_FORMAT_FEATURE_SAMPLED_IMAGE_FILTER_LINEAR_BIT;
}

Texture create_texture(Context& ctx, VkImageType type, VkFormat format, VkExtent3D extent, const void* texels,
                       size_t texel_bytes, uint32_t layers, bool array, bool storage) {
    auto copy = [&](void* dst, size_t first, size_t count) {
        std::memcpy(dst, static_cast<const char*>(texels) + first * texel_bytes, count * texel_bytes);
    };
    return create_texture(ctx, type, format, extent, texel_bytes, copy, layers, array, storage);
}

bool supports_storage_image(Context& ctx, VkFormat format) {
    VkFormatProperties p;
    vkGetPhysicalDeviceFormatProperties(ctx.physical, format, &p);
    return p.optimalTilingFeatures & VK_FORMAT_FEATURE_STORAGE_IMAGE_BIT;
}

Texture create_texture(Context& ctx, VkImageType type, VkFormat format, VkExtent3D extent, size_t texel_bytes,
                       const TexelFill& fill, uint32_t layers, bool array, bool storage) {
    Texture t;
    if (storage) t.layout = VK_IMAGE_LAYOUT_GENERAL;
    t.format = format;
    t.texel_bytes = texel_bytes;
    t.extent = extent;
    t.bytes = VkDeviceSize(extent.width) * extent.height * extent.depth * layers * texel_bytes;
    const VkPhysicalDeviceLimits& lim = ctx.properties.limits;
    uint32_t limit = type == VK_IMAGE_TYPE_3D ? lim.maxImageDimension3D
                     : type == VK_IMAGE_TYPE_2D ? lim.maxImageDimension2D
                                                : lim.maxImageDimension1D;
    if (extent.width > limit || extent.height > limit || extent.depth > limit || layers > lim.maxImageArrayLayers)
        throw UserError("vulkan: a " + std::to_string(extent.width) + "x" + std::to_string(extent.height) + "x" +
                        std::to_string(extent.depth) + " (" + std::to_string(layers) + " layers) texture exceeds the device limits (" +
                        std::to_string(limit) + ", " + std::to_string(lim.maxImageArrayLayers) + " layers)");

    VkImageCreateInfo ii{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ii.imageType = type;
    ii.format = format;
    ii.extent = extent;
    ii.mipLevels = 1;
    ii.arrayLayers = layers;
    ii.samples = VK_SAMPLE_COUNT_1_BIT;
    ii.tiling = VK_IMAGE_TILING_OPTIMAL;
    ii.usage = VK_IMAGE_USAGE_SAMPLED_BIT | VK_IMAGE_USAGE_TRANSFER_DST_BIT | (storage ? VK_IMAGE_USAGE_STORAGE_BIT : 0);
    ii.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    VK_CHECK(vkCreateImage(ctx.device, &ii, nullptr, &t.image));
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(ctx.device, t.image, &req);
    t.memory = allocate(ctx, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    VK_CHECK(vkBindImageMemory(ctx.device, t.image, t.memory, 0));

    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = t.image;
    vi.viewType = type == VK_IMAGE_TYPE_3D ? VK_IMAGE_VIEW_TYPE_3D
                  : type == VK_IMAGE_TYPE_2D ? (array || layers > 1 ? VK_IMAGE_VIEW_TYPE_2D_ARRAY : VK_IMAGE_VIEW_TYPE_2D)
                                             : VK_IMAGE_VIEW_TYPE_1D;
    vi.format = format;
    vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, layers};
    VK_CHECK(vkCreateImageView(ctx.device, &vi, nullptr, &t.view));

    t.layers = layers;
    upload_texture(ctx, t, texel_bytes, fill);
    return t;
}

void upload_texture(Context& ctx, const Texture& t, const void* texels) {
    upload_texture(ctx, t, t.texel_bytes, [&](void* dst, size_t first, size_t count) {
        std::memcpy(dst, static_cast<const char*>(texels) + first * t.texel_bytes, count * t.texel_bytes);
    });
}

void upload_texture(Context& ctx, const Texture& t, size_t texel_bytes, const TexelFill& fill) {
    // Slices are the extent's depth (3D) or its layers (arrays): copied a few at a time.
    const bool by_depth = t.extent.depth > 1;
    const uint32_t slices = by_depth ? t.extent.depth : t.layers;
    const size_t slice_texels = size_t(t.extent.width) * t.extent.height, slice_bytes = slice_texels * texel_bytes;
    const uint32_t per_chunk = uint32_t(std::clamp<size_t>(kStagingBytes / slice_bytes, 1, slices));
    Buffer staging = create_host_buffer(ctx, per_chunk * slice_bytes, VK_BUFFER_USAGE_TRANSFER_SRC_BIT);
    for (uint32_t s0 = 0; s0 < slices; s0 += per_chunk) {
        const uint32_t n = std::min(per_chunk, slices - s0);
        fill(staging.data, size_t(s0) * slice_texels, size_t(n) * slice_texels);
        const bool first = s0 == 0, last = s0 + n == slices;
        submit_and_wait(ctx, [&](VkCommandBuffer cmd) {
            VkImageMemoryBarrier b{VK_STRUCTURE_TYPE_IMAGE_MEMORY_BARRIER};
            b.srcQueueFamilyIndex = b.dstQueueFamilyIndex = VK_QUEUE_FAMILY_IGNORED;
            b.image = t.image;
            b.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, t.layers};
            // The first chunk replaces whatever the image held (from UNDEFINED); the chunks after it
            // keep what the earlier ones wrote (TRANSFER_DST stays); the last leaves it in t.layout.
            if (first) {
                b.oldLayout = VK_IMAGE_LAYOUT_UNDEFINED;
                b.newLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
                b.srcAccessMask = VK_ACCESS_SHADER_READ_BIT;
                b.dstAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
                vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
                                     VK_PIPELINE_STAGE_TRANSFER_BIT, 0, 0, nullptr, 0, nullptr, 1, &b);
            }
            VkBufferImageCopy copy{};
            copy.imageSubresource = {VK_IMAGE_ASPECT_COLOR_BIT, 0, by_depth ? 0 : s0, by_depth ? t.layers : n};
            copy.imageOffset = {0, 0, by_depth ? int32_t(s0) : 0};
            copy.imageExtent = {t.extent.width, t.extent.height, by_depth ? n : t.extent.depth};
            vkCmdCopyBufferToImage(cmd, staging.buffer, t.image, VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL, 1, &copy);
            if (last) {
                b.oldLayout = VK_IMAGE_LAYOUT_TRANSFER_DST_OPTIMAL;
                b.newLayout = t.layout;
                b.srcAccessMask = VK_ACCESS_TRANSFER_WRITE_BIT;
                b.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
                vkCmdPipelineBarrier(cmd, VK_PIPELINE_STAGE_TRANSFER_BIT,
                                     VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT | VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT, 0, 0, nullptr, 0,
                                     nullptr, 1, &b);
            }
        });
    }
    destroy_buffer(ctx, staging);
}

Texture create_attachment(Context& ctx, VkFormat format, uint32_t width, uint32_t height, VkImageUsageFlags extra_usage) {
    VkFormatProperties fp;
    vkGetPhysicalDeviceFormatProperties(ctx.physical, format, &fp);
    if (!(fp.optimalTilingFeatures & VK_FORMAT_FEATURE_COLOR_ATTACHMENT_BLEND_BIT))
        throw UserError(std::string("vulkan: ") + ctx.properties.deviceName + " cannot blend into 32-bit float colour targets");
    Texture t;
    t.format = format;
    t.extent = {width, height, 1};
    VkImageCreateInfo ii{VK_STRUCTURE_TYPE_IMAGE_CREATE_INFO};
    ii.imageType = VK_IMAGE_TYPE_2D;
    ii.format = format;
    ii.extent = t.extent;
    ii.mipLevels = 1;
    ii.arrayLayers = 1;
    ii.samples = VK_SAMPLE_COUNT_1_BIT;
    ii.tiling = VK_IMAGE_TILING_OPTIMAL;
    ii.usage = VK_IMAGE_USAGE_COLOR_ATTACHMENT_BIT | extra_usage;
    VK_CHECK(vkCreateImage(ctx.device, &ii, nullptr, &t.image));
    VkMemoryRequirements req;
    vkGetImageMemoryRequirements(ctx.device, t.image, &req);
    t.memory = allocate(ctx, req, VK_MEMORY_PROPERTY_DEVICE_LOCAL_BIT);
    t.bytes = req.size;
    VK_CHECK(vkBindImageMemory(ctx.device, t.image, t.memory, 0));
    VkImageViewCreateInfo vi{VK_STRUCTURE_TYPE_IMAGE_VIEW_CREATE_INFO};
    vi.image = t.image;
    vi.viewType = VK_IMAGE_VIEW_TYPE_2D;
    vi.format = format;
    vi.subresourceRange = {VK_IMAGE_ASPECT_COLOR_BIT, 0, 1, 0, 1};
    VK_CHECK(vkCreateImageView(ctx.device, &vi, nullptr, &t.view));
    return t;
}

void destroy_texture(Context& ctx, Texture& t) {
    if (t.view) vkDestroyImageView(ctx.device, t.view, nullptr);
    if (t.image) vkDestroyImage(ctx.device, t.image, nullptr);
    if (t.memory) vkFreeMemory(ctx.device, t.memory, nullptr);
    t = {};
}

}  // namespace sc
