#include "renderer/volume_textures.h"
#include "cpu/error.h"
#include "cpu/field.h"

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

std::vector<glm::vec4> classified_voxels(const Scene& scene, const Volume& vol) {
    Field field = make_field(scene, vol, sample_distance(scene, vol));
    if (scene.render.mode != Mode::Xray) return std::move(field.classified);
    std::vector<glm::vec4> out(field.mu.size());
    for (size_t i = 0; i < field.mu.size(); ++i) out[i] = glm::vec4(field.mu[i], 0, 0, 0);
    return out;
}

void create_volume_textures(Context& ctx, VolumeTextures& t, const Scene& scene, const Volume& vol, bool with_volume) {
    if (!supports_linear_filter(ctx, VK_FORMAT_R32_SFLOAT) || !supports_linear_filter(ctx, VK_FORMAT_R32G32B32A32_SFLOAT))
        throw UserError(std::string("vulkan: ") + ctx.properties.deviceName + " cannot filter 32-bit float textures linearly");
    t.volume_sampler = make_sampler(ctx, scene.render.filter == Filter::Nearest ? VK_FILTER_NEAREST : VK_FILTER_LINEAR);
    t.table_sampler = make_sampler(ctx, VK_FILTER_LINEAR);
    VkExtent3D extent{uint32_t(vol.dims.x), uint32_t(vol.dims.y), uint32_t(vol.dims.z)}, one{1, 1, 1};
    const float zero[4] = {0, 0, 0, 0};
    if (with_volume) t.volume = create_texture(ctx, VK_IMAGE_TYPE_3D, VK_FORMAT_R32_SFLOAT, extent, vol.data.data(), sizeof(float));
    else t.volume = create_texture(ctx, VK_IMAGE_TYPE_3D, VK_FORMAT_R32_SFLOAT, one, zero, sizeof(float));
    // The classified copy is recomputed whenever the transfer function, mapping or step changes: init again.
    if (with_volume && scene.render.pre_classification) {
        std::vector<glm::vec4> classified = classified_voxels(scene, vol);
        t.classified = create_texture(ctx, VK_IMAGE_TYPE_3D, VK_FORMAT_R32G32B32A32_SFLOAT, extent, classified.data(), sizeof(glm::vec4));
    } else {
        t.classified = create_texture(ctx, VK_IMAGE_TYPE_3D, VK_FORMAT_R32G32B32A32_SFLOAT, one, zero, sizeof(glm::vec4));
    }
    TfTable table = resample(scene.tf, kTransferTableSize, classified_kind(scene.render.mode), sample_distance(scene, vol));
    t.transfer = create_texture(ctx, VK_IMAGE_TYPE_1D, VK_FORMAT_R32G32B32A32_SFLOAT, {uint32_t(kTransferTableSize), 1, 1},
                                table.entries.data(), sizeof(glm::vec4));
}

void destroy_volume_textures(Context& ctx, VolumeTextures& t) {
    destroy_texture(ctx, t.transfer);
    destroy_texture(ctx, t.classified);
    destroy_texture(ctx, t.volume);
    if (t.table_sampler) vkDestroySampler(ctx.device, t.table_sampler, nullptr);
    if (t.volume_sampler) vkDestroySampler(ctx.device, t.volume_sampler, nullptr);
    t = {};
}

uint64_t volume_textures_memory(const VolumeTextures& t) { return t.volume.bytes + t.classified.bytes + t.transfer.bytes; }

}  // namespace sc
