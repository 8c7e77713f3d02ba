#pragma once
// Buffers and sampled images: plain structs with create/destroy functions.
#include "renderer/context.h"
#include <functional>

namespace sc {

struct Buffer {
    VkBuffer buffer = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    void* data = nullptr;  // mapped when host visible
    VkDeviceSize size = 0;
};

// Host-visible and coherent: uniforms, read-back and staging. Small enough here not to need
// device-local copies (the outputs are a few MiB).
Buffer create_host_buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage);
// Device-local, not mapped: data only the device writes and reads.
Buffer create_device_buffer(Context& ctx, VkDeviceSize size, VkBufferUsageFlags usage);
void destroy_buffer(Context& ctx, Buffer& b);

struct Texture {
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkExtent3D extent{};
    uint32_t layers = 1;
    VkDeviceSize bytes = 0;
    size_t texel_bytes = 0;
    // Where its uploads leave it: GENERAL for a texture that is also a storage image (descriptors
    // of either kind then name GENERAL), else SHADER_READ_ONLY_OPTIMAL.
    VkImageLayout layout = VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL;
};

// Writes texels [first, first + count) of an image, in its linear order (x fastest, then y, then
// z or layer), to `dst`, `texel_bytes` each: how the texels are made (converted, reordered,
// classified) while they are uploaded, so that no full-size copy exists beside the texture.
using TexelFill = std::function<void(void* dst, size_t first, size_t count)>;

// A 1D, 3D or (layers > 1 or array) 2D-array sampled image in device-local memory, filled
// through a staging buffer and left in t.layout: SHADER_READ_ONLY_OPTIMAL, or GENERAL where
// `storage` makes it a storage image too. `texel_bytes` is the size of one texel.
Texture create_texture(Context& ctx, VkImageType type, VkFormat format, VkExtent3D extent, size_t texel_bytes,
                       const TexelFill& fill, uint32_t layers = 1, bool array = false, bool storage = false);
// The same from texels already in memory (layer after layer).
Texture create_texture(Context& ctx, VkImageType type, VkFormat format, VkExtent3D extent, const void* texels,
                       size_t texel_bytes, uint32_t layers = 1, bool array = false, bool storage = false);

// A device-local storage buffer of `count` elements of `element_bytes` (the size rounded up to
// whole 32-bit words, the padding zero), filled through a staging buffer a few MiB at a time as
// create_texture fills an image, and left readable by shaders.
Buffer create_filled_buffer(Context& ctx, size_t count, size_t element_bytes, const TexelFill& fill);

// Replaces all texels of a sampled texture (same size), waiting for the queue. The staging
// buffer holds a few MiB of whole slices (or layers) at a time.
void upload_texture(Context& ctx, const Texture& t, size_t texel_bytes, const TexelFill& fill);
void upload_texture(Context& ctx, const Texture& t, const void* texels);

// A colour attachment that can also be copied from (and read as an input attachment).
Texture create_attachment(Context& ctx, VkFormat format, uint32_t width, uint32_t height, VkImageUsageFlags extra_usage);
void destroy_texture(Context& ctx, Texture& t);

// Whether `format` can be sampled with a linear filter from optimal-tiling images.
bool supports_linear_filter(Context& ctx, VkFormat format);
// Whether optimal-tiling images of `format` can be storage images.
bool supports_storage_image(Context& ctx, VkFormat format);

uint32_t find_memory_type(Context& ctx, uint32_t type_bits, VkMemoryPropertyFlags flags);

}  // namespace sc
