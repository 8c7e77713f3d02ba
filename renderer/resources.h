#pragma once
// Buffers and sampled images: plain structs with create/destroy functions.
#include "renderer/context.h"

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
void destroy_buffer(Context& ctx, Buffer& b);

struct Texture {
    VkImage image = VK_NULL_HANDLE;
    VkDeviceMemory memory = VK_NULL_HANDLE;
    VkImageView view = VK_NULL_HANDLE;
    VkFormat format = VK_FORMAT_UNDEFINED;
    VkExtent3D extent{};
    VkDeviceSize bytes = 0;
};

// A 1D or 3D sampled image in device-local memory, filled from `texels` through a staging
// buffer and left in SHADER_READ_ONLY_OPTIMAL. `texel_bytes` is the size of one texel.
Texture create_texture(Context& ctx, VkImageType type, VkFormat format, VkExtent3D extent, const void* texels,
                       size_t texel_bytes);
void destroy_texture(Context& ctx, Texture& t);

// Whether `format` can be sampled with a linear filter from optimal-tiling images.
bool supports_linear_filter(Context& ctx, VkFormat format);

uint32_t find_memory_type(Context& ctx, uint32_t type_bits, VkMemoryPropertyFlags flags);

}  // namespace sc
