#pragma once
// Small builders for what the graphics paths need: descriptor sets, render passes, framebuffers
// and pipelines, each named by intention (premultiplied over, additive, max).
#include "renderer/context.h"
#include <vector>

namespace sc {

struct BindingSpec {
    uint32_t binding;
    VkDescriptorType type;
    uint32_t count;
    VkShaderStageFlags stages;
};
void create_descriptor_set(Context& ctx, const std::vector<BindingSpec>& bindings, VkDescriptorSetLayout& layout,
                           VkDescriptorPool& pool, VkDescriptorSet& set);
VkPipelineLayout create_pipeline_layout(Context& ctx, VkDescriptorSetLayout layout);

// One binding's resources: `count` images or buffers.
struct DescriptorWrite {
    uint32_t binding;
    VkDescriptorType type;
    uint32_t count;
    const VkDescriptorImageInfo* images = nullptr;
    const VkDescriptorBufferInfo* buffers = nullptr;
};
void write_descriptor_set(Context& ctx, VkDescriptorSet set, const std::vector<DescriptorWrite>& writes);

// One RGBA32F colour attachment, cleared to 0, left for a transfer.
VkRenderPass create_colour_pass(Context& ctx);
// MIP: subpass 0 takes the maximum into an R32F attachment (cleared to -FLT_MAX); subpass 1
// reads it as an input attachment and writes the RGBA32F colour.
VkRenderPass create_max_then_colour_pass(Context& ctx);
VkFramebuffer create_framebuffer(Context& ctx, VkRenderPass pass, const std::vector<VkImageView>& views, uint32_t width,
                                 uint32_t height);

struct ShaderCode {
    const uint32_t* words;
    size_t bytes;
};

enum class Blend {
    None,               // the fragment replaces what is there
    PremultipliedOver,  // back to front: ONE, ONE_MINUS_SRC_ALPHA (Porter & Duff 1984)
    Additive,           // ONE, ONE
    Max,                // VK_BLEND_OP_MAX
};

struct GraphicsPipelineSpec {
    VkPipelineLayout layout = VK_NULL_HANDLE;
    VkRenderPass render_pass = VK_NULL_HANDLE;
    uint32_t subpass = 0;
    ShaderCode vertex{}, fragment{};
    std::vector<int> constants;  // specialisation constant i has id i (glsl/shared.h, kSpec*), for both stages
    int width = 0, height = 0;
    uint32_t vertex_stride = 0;  // shader::SliceVertex: its two vec4 attributes, locations 0 and 1
    Blend blend = Blend::None;
};
VkPipeline create_graphics_pipeline(Context& ctx, const GraphicsPipelineSpec& spec);
// A compute pipeline of one shader; specialisation constant i of `constants` has id i.
VkPipeline create_compute_pipeline(Context& ctx, VkPipelineLayout layout, ShaderCode code, const std::vector<int>& constants = {});

}  // namespace sc
