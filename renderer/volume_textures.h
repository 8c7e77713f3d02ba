#pragma once
// The textures every GPU path samples: the scalar volume (R32F, 3D), its pre-classified copy
// (RGBA32F, 3D; 1x1x1 when unused), and the transfer-function table (RGBA32F, 1D), with their
// samplers. Rebuilt (destroy, create) when the scene's volume, transfer function or step changes.
#include "cpu/scene.h"
#include "cpu/volume.h"
#include "renderer/resources.h"

namespace sc {

struct VolumeTextures {
    VkSampler volume_sampler = VK_NULL_HANDLE, table_sampler = VK_NULL_HANDLE;
    Texture volume, classified, transfer;
};

// `with_volume` false: 1x1x1 stand-ins for the 3D textures (the object-aligned paths sample stacks).
void create_volume_textures(Context& ctx, VolumeTextures& t, const Scene& scene, const Volume& vol, bool with_volume = true);
void destroy_volume_textures(Context& ctx, VolumeTextures& t);
uint64_t volume_textures_memory(const VolumeTextures& t);
// What pre-classification samples, per voxel: classify() for the scene's mode, or (mu, 0, 0, 0) for X-ray.
std::vector<glm::vec4> classified_voxels(const Scene& scene, const Volume& vol);
// Clamp-to-edge, no mipmaps.
VkSampler make_sampler(Context& ctx, VkFilter filter);

}  // namespace sc
