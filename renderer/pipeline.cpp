#include "renderer/pipeline.h"
#include "glsl/shared.h"
#include <cstddef>

namespace sc {

void create_descriptor_set(Context& ctx, const std::vector<BindingSpec>& bindings, VkDescriptorSetLayout& layout,
                           VkDescriptorPool& pool, VkDescriptorSet& set) {
    std::vector<VkDescriptorSetLayoutBinding> b;
    std::vector<VkDescriptorPoolSize> sizes;
    for (const BindingSpec& s : bindings) {
        b.push_back({s.binding, s.type, s.count, s.stages, nullptr});
        sizes.push_back({s.type, s.count});
    }
    VkDescriptorSetLayoutCreateInfo li{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_LAYOUT_CREATE_INFO};
    li.bindingCount = uint32_t(b.size());
    li.pBindings = b.data();
    VK_CHECK(vkCreateDescriptorSetLayout(ctx.device, &li, nullptr, &layout));
    VkDescriptorPoolCreateInfo pi{VK_STRUCTURE_TYPE_DESCRIPTOR_POOL_CREATE_INFO};
    pi.maxSets = 1;
    pi.poolSizeCount = uint32_t(sizes.size());
    pi.pPoolSizes = sizes.data();
    VK_CHECK(vkCreateDescriptorPool(ctx.device, &pi, nullptr, &pool));
    VkDescriptorSetAllocateInfo ai{VK_STRUCTURE_TYPE_DESCRIPTOR_SET_ALLOCATE_INFO};
    ai.descriptorPool = pool;
    ai.descriptorSetCount = 1;
    ai.pSetLayouts = &layout;
    VK_CHECK(vkAllocateDescriptorSets(ctx.device, &ai, &set));
}

void write_descriptor_set(Context& ctx, VkDescriptorSet set, const std::vector<DescriptorWrite>& writes) {
    std::vector<VkWriteDescriptorSet> w;
    for (const DescriptorWrite& d : writes) {
        VkWriteDescriptorSet x{VK_STRUCTURE_TYPE_WRITE_DESCRIPTOR_SET};
        x.dstSet = set, x.dstBinding = d.binding, x.descriptorCount = d.count, x.descriptorType = d.type;
        x.pImageInfo = d.images, x.pBufferInfo = d.buffers;
        w.push_back(x);
    }
    vkUpdateDescriptorSets(ctx.device, uint32_t(w.size()), w.data(), 0, nullptr);
}

VkPipelineLayout create_pipeline_layout(Context& ctx, VkDescriptorSetLayout layout) {
    VkPipelineLayoutCreateInfo pli{VK_STRUCTURE_TYPE_PIPELINE_LAYOUT_CREATE_INFO};
    pli.setLayoutCount = 1;
    pli.pSetLayouts = &layout;
    VkPipelineLayout out;
    VK_CHECK(vkCreatePipelineLayout(ctx.device, &pli, nullptr, &out));
    return out;
}

static VkAttachmentDescription attachment(VkFormat format, VkAttachmentStoreOp store, VkImageLayout final_layout) {
    VkAttachmentDescription a{};
    a.format = format;
    a.samples = VK_SAMPLE_COUNT_1_BIT;
    a.loadOp = VK_ATTACHMENT_LOAD_OP_CLEAR;
    a.storeOp = store;
    a.stencilLoadOp = VK_ATTACHMENT_LOAD_OP_DONT_CARE;
    a.stencilStoreOp = VK_ATTACHMENT_STORE_OP_DONT_CARE;
    a.initialLayout = VK_IMAGE_LAYOUT_UNDEFINED;
    a.finalLayout = final_layout;
    return a;
}

// The colour is copied out after the pass: make its writes visible to the transfer.
static VkSubpassDependency to_transfer(uint32_t subpass) {
    return {subpass, VK_SUBPASS_EXTERNAL, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_TRANSFER_BIT,
            VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_ACCESS_TRANSFER_READ_BIT, 0};
}

VkRenderPass create_colour_pass(Context& ctx) {
    VkAttachmentDescription a = attachment(VK_FORMAT_R32G32B32A32_SFLOAT, VK_ATTACHMENT_STORE_OP_STORE, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL);
    VkAttachmentReference ref{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sp{};
    sp.pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sp.colorAttachmentCount = 1;
    sp.pColorAttachments = &ref;
    VkSubpassDependency dep = to_transfer(0);
    VkRenderPassCreateInfo ri{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    ri.attachmentCount = 1, ri.pAttachments = &a;
    ri.subpassCount = 1, ri.pSubpasses = &sp;
    ri.dependencyCount = 1, ri.pDependencies = &dep;
    VkRenderPass pass;
    VK_CHECK(vkCreateRenderPass(ctx.device, &ri, nullptr, &pass));
    return pass;
}

VkRenderPass create_max_then_colour_pass(Context& ctx) {
    VkAttachmentDescription a[2] = {
        attachment(VK_FORMAT_R32_SFLOAT, VK_ATTACHMENT_STORE_OP_DONT_CARE, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL),
        attachment(VK_FORMAT_R32G32B32A32_SFLOAT, VK_ATTACHMENT_STORE_OP_STORE, VK_IMAGE_LAYOUT_TRANSFER_SRC_OPTIMAL)};
    VkAttachmentReference max_out{0, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL}, max_in{0, VK_IMAGE_LAYOUT_SHADER_READ_ONLY_OPTIMAL},
        colour{1, VK_IMAGE_LAYOUT_COLOR_ATTACHMENT_OPTIMAL};
    VkSubpassDescription sp[2]{};
    sp[0].pipelineBindPoint = sp[1].pipelineBindPoint = VK_PIPELINE_BIND_POINT_GRAPHICS;
    sp[0].colorAttachmentCount = 1, sp[0].pColorAttachments = &max_out;
    sp[1].inputAttachmentCount = 1, sp[1].pInputAttachments = &max_in;
    sp[1].colorAttachmentCount = 1, sp[1].pColorAttachments = &colour;
    VkSubpassDependency deps[2] = {
        {0, 1, VK_PIPELINE_STAGE_COLOR_ATTACHMENT_OUTPUT_BIT, VK_PIPELINE_STAGE_FRAGMENT_SHADER_BIT,
         VK_ACCESS_COLOR_ATTACHMENT_WRITE_BIT, VK_ACCESS_INPUT_ATTACHMENT_READ_BIT, VK_DEPENDENCY_BY_REGION_BIT},
        to_transfer(1)};
    VkRenderPassCreateInfo ri{VK_STRUCTURE_TYPE_RENDER_PASS_CREATE_INFO};
    ri.attachmentCount = 2, ri.pAttachments = a;
    ri.subpassCount = 2, ri.pSubpasses = sp;
    ri.dependencyCount = 2, ri.pDependencies = deps;
    VkRenderPass pass;
    VK_CHECK(vkCreateRenderPass(ctx.device, &ri, nullptr, &pass));
    return pass;
}

VkFramebuffer create_framebuffer(Context& ctx, VkRenderPass pass, const std::vector<VkImageView>& views, uint32_t width,
                                 uint32_t height) {
    VkFramebufferCreateInfo fi{VK_STRUCTURE_TYPE_FRAMEBUFFER_CREATE_INFO};
    fi.renderPass = pass;
    fi.attachmentCount = uint32_t(views.size());
    fi.pAttachments = views.data();
    fi.width = width, fi.height = height, fi.layers = 1;
    VkFramebuffer fb;
    VK_CHECK(vkCreateFramebuffer(ctx.device, &fi, nullptr, &fb));
    return fb;
}

static VkPipelineColorBlendAttachmentState blend_state(Blend b) {
    VkPipelineColorBlendAttachmentState s{};
    s.colorWriteMask = VK_COLOR_COMPONENT_R_BIT | VK_COLOR_COMPONENT_G_BIT | VK_COLOR_COMPONENT_B_BIT | VK_COLOR_COMPONENT_A_BIT;
    if (b == Blend::None) return s;
    s.blendEnable = VK_TRUE;
    s.colorBlendOp = s.alphaBlendOp = b == Blend::Max ? VK_BLEND_OP_MAX : VK_BLEND_OP_ADD;
    s.srcColorBlendFactor = s.srcAlphaBlendFactor = VK_BLEND_FACTOR_ONE;
    s.dstColorBlendFactor = s.dstAlphaBlendFactor = b == Blend::PremultipliedOver ? VK_BLEND_FACTOR_ONE_MINUS_SRC_ALPHA : VK_BLEND_FACTOR_ONE;
    return s;
}

static VkShaderModule create_module(Context& ctx, ShaderCode code) {
    VkShaderModuleCreateInfo mi{VK_STRUCTURE_TYPE_SHADER_MODULE_CREATE_INFO};
    mi.codeSize = code.bytes;
    mi.pCode = code.words;
    VkShaderModule module;
    VK_CHECK(vkCreateShaderModule(ctx.device, &mi, nullptr, &module));
    return module;
}

// Specialisation constants 0..n-1, one int each; `entries` must outlive the returned info.
static VkSpecializationInfo specialisation(const std::vector<int>& constants, std::vector<VkSpecializationMapEntry>& entries) {
    entries.clear();
    for (uint32_t i = 0; i < constants.size(); ++i) entries.push_back({i, uint32_t(i * sizeof(int)), sizeof(int)});
    return {uint32_t(entries.size()), entries.data(), constants.size() * sizeof(int), constants.data()};
}

VkPipeline create_compute_pipeline(Context& ctx, VkPipelineLayout layout, ShaderCode code, const std::vector<int>& constants) {
    VkShaderModule module = create_module(ctx, code);
    std::vector<VkSpecializationMapEntry> entries;
    VkSpecializationInfo si = specialisation(constants, entries);
    VkComputePipelineCreateInfo ci{VK_STRUCTURE_TYPE_COMPUTE_PIPELINE_CREATE_INFO};
    ci.stage = {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_COMPUTE_BIT, module, "main", &si};
    ci.layout = layout;
    VkPipeline pipeline;
    VK_CHECK(vkCreateComputePipelines(ctx.device, VK_NULL_HANDLE, 1, &ci, nullptr, &pipeline));
    vkDestroyShaderModule(ctx.device, module, nullptr);
    return pipeline;
}

VkPipeline create_graphics_pipeline(Context& ctx, const GraphicsPipelineSpec& spec) {
    VkShaderModule modules[2] = {create_module(ctx, spec.vertex), create_module(ctx, spec.fragment)};
    std::vector<VkSpecializationMapEntry> entries;
    VkSpecializationInfo si = specialisation(spec.constants, entries);
    VkPipelineShaderStageCreateInfo stages[2] = {
        {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_VERTEX_BIT, modules[0], "main", &si},
        {VK_STRUCTURE_TYPE_PIPELINE_SHADER_STAGE_CREATE_INFO, nullptr, 0, VK_SHADER_STAGE_FRAGMENT_BIT, modules[1], "main", &si}};
    VkVertexInputBindingDescription vb{0, spec.vertex_stride, VK_VERTEX_INPUT_RATE_VERTEX};
    VkVertexInputAttributeDescription va[2] = {
        {0, 0, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(offsetof(shader::SliceVertex, position))},
        {1, 0, VK_FORMAT_R32G32B32A32_SFLOAT, uint32_t(offsetof(shader::SliceVertex, attr))}};
    VkPipelineVertexInputStateCreateInfo vi{VK_STRUCTURE_TYPE_PIPELINE_VERTEX_INPUT_STATE_CREATE_INFO};
    vi.vertexBindingDescriptionCount = 1, vi.pVertexBindingDescriptions = &vb;
    vi.vertexAttributeDescriptionCount = 2, vi.pVertexAttributeDescriptions = va;
    VkPipelineInputAssemblyStateCreateInfo ia{VK_STRUCTURE_TYPE_PIPELINE_INPUT_ASSEMBLY_STATE_CREATE_INFO};
    ia.topology = VK_PRIMITIVE_TOPOLOGY_TRIANGLE_LIST;
    VkViewport viewport{0, 0, float(spec.width), float(spec.height), 0, 1};
    VkRect2D scissor{{0, 0}, {uint32_t(spec.width), uint32_t(spec.height)}};
    VkPipelineViewportStateCreateInfo vp{VK_STRUCTURE_TYPE_PIPELINE_VIEWPORT_STATE_CREATE_INFO};
    vp.viewportCount = 1, vp.pViewports = &viewport, vp.scissorCount = 1, vp.pScissors = &scissor;
    VkPipelineRasterizationStateCreateInfo rs{VK_STRUCTURE_TYPE_PIPELINE_RASTERIZATION_STATE_CREATE_INFO};
    rs.polygonMode = VK_POLYGON_MODE_FILL;
    rs.cullMode = VK_CULL_MODE_NONE;
    rs.lineWidth = 1;
    VkPipelineMultisampleStateCreateInfo ms{VK_STRUCTURE_TYPE_PIPELINE_MULTISAMPLE_STATE_CREATE_INFO};
    ms.rasterizationSamples = VK_SAMPLE_COUNT_1_BIT;
    VkPipelineColorBlendAttachmentState att = blend_state(spec.blend);
    VkPipelineColorBlendStateCreateInfo cb{VK_STRUCTURE_TYPE_PIPELINE_COLOR_BLEND_STATE_CREATE_INFO};
    cb.attachmentCount = 1, cb.pAttachments = &att;
    VkGraphicsPipelineCreateInfo gi{VK_STRUCTURE_TYPE_GRAPHICS_PIPELINE_CREATE_INFO};
    gi.stageCount = 2, gi.pStages = stages;
    gi.pVertexInputState = &vi, gi.pInputAssemblyState = &ia, gi.pViewportState = &vp;
    gi.pRasterizationState = &rs, gi.pMultisampleState = &ms, gi.pColorBlendState = &cb;
    gi.layout = spec.layout, gi.renderPass = spec.render_pass, gi.subpass = spec.subpass;
    VkPipeline pipeline;
    VK_CHECK(vkCreateGraphicsPipelines(ctx.device, VK_NULL_HANDLE, 1, &gi, nullptr, &pipeline));
    for (VkShaderModule m : modules) vkDestroyShaderModule(ctx.device, m, nullptr);
    return pipeline;
}

}  // namespace sc
