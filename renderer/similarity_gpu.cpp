#include "renderer/similarity_gpu.h"
#include "renderer/pipeline.h"
#include "cpu/error.h"
#include "glsl/shared.h"
#include "similarity.comp.h"
#include <cstring>

namespace sc {

namespace {

// Values minus their mean over `mask`, and the target's half of their correlation sums, taken
// from the floats the device will read.
std::vector<float> centred(std::span<const float> v, const std::vector<uint8_t>& mask, CorrelationSums& sums) {
    double total = 0, n = 0;
    for (size_t i = 0; i < v.size(); ++i)
        if (mask[i]) total += v[i], n += 1;
    const double mean = n > 0 ? total / n : 0;
    std::vector<float> out(v.size(), 0.0f);
    sums = {};
    sums.n = n;
    for (size_t i = 0; i < v.size(); ++i)
        if (mask[i]) {
            out[i] = float(v[i] - mean);
            sums.b += out[i], sums.bb += double(out[i]) * out[i];
        }
    return out;
}

void record_commands(Context& ctx, SimilarityGpu& sim) {
    sim.commands = begin_reusable(ctx);
    // The DRR was written by the ray caster's dispatch, earlier in the same submission.
    VkMemoryBarrier before{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    before.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    before.dstAccessMask = VK_ACCESS_SHADER_READ_BIT;
    vkCmdPipelineBarrier(sim.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, 0, 1, &before, 0,
                         nullptr, 0, nullptr);
    vkCmdBindPipeline(sim.commands, VK_PIPELINE_BIND_POINT_COMPUTE, sim.pipeline);
    vkCmdBindDescriptorSets(sim.commands, VK_PIPELINE_BIND_POINT_COMPUTE, sim.pipeline_layout, 0, 1, &sim.set, 0, nullptr);
    const uint32_t w = uint32_t(shader::kSimilarityWorkgroup);
    vkCmdDispatch(sim.commands, (uint32_t(sim.width) + w - 1) / w, (uint32_t(sim.height) + w - 1) / w, 1);
    VkMemoryBarrier after{VK_STRUCTURE_TYPE_MEMORY_BARRIER};
    after.srcAccessMask = VK_ACCESS_SHADER_WRITE_BIT;
    after.dstAccessMask = VK_ACCESS_HOST_READ_BIT;
    vkCmdPipelineBarrier(sim.commands, VK_PIPELINE_STAGE_COMPUTE_SHADER_BIT, VK_PIPELINE_STAGE_HOST_BIT, 0, 1, &after, 0, nullptr, 0, nullptr);
    VK_CHECK(vkEndCommandBuffer(sim.commands));
}

}  // namespace

void init_similarity_gpu(Context& ctx, SimilarityGpu& sim, const Target& target, const Buffer& image) {
    sim.width = target.width, sim.height = target.height;
    const size_t pixels = size_t(sim.width) * size_t(sim.height);
    if (image.size < VkDeviceSize(pixels * sizeof(glm::vec4))) throw UserError("registration: the DRR buffer is smaller than the target");
    const std::vector<uint8_t> grad = gradient_mask(sim.width, sim.height, target.valid);
    const std::vector<float> b = centred(target.line_integral, target.valid, sim.ncc);
    const std::vector<float> hx = centred(sobel(target.line_integral, sim.width, sim.height, false), grad, sim.gx);
    const std::vector<float> hy = centred(sobel(target.line_integral, sim.width, sim.height, true), grad, sim.gy);
    sim.target = create_filled_buffer(ctx, pixels, sizeof(glm::vec4), [&](void* dst, size_t first, size_t count) {
        auto* t = static_cast<glm::vec4*>(dst);
        for (size_t i = 0; i < count; ++i) {
            const size_t p = first + i;
            t[i] = glm::vec4(b[p], hx[p], hy[p], float((target.valid[p] ? 1 : 0) | (grad[p] ? 2 : 0)));
        }
    });
    const uint32_t w = uint32_t(shader::kSimilarityWorkgroup);
    sim.groups = ((uint32_t(sim.width) + w - 1) / w) * ((uint32_t(sim.height) + w - 1) / w);
    sim.sums = create_host_buffer(ctx, size_t(sim.groups) * shader::kSimilaritySums * sizeof(float),
                                  VK_BUFFER_USAGE_STORAGE_BUFFER_BIT);
    sim.params = create_host_buffer(ctx, sizeof(shader::SimilarityParams), VK_BUFFER_USAGE_UNIFORM_BUFFER_BIT);
    set_similarity_shift(sim, 0);

    const VkShaderStageFlags c = VK_SHADER_STAGE_COMPUTE_BIT;
    create_descriptor_set(ctx,
                          {{shader::kSimilarityBindingParams, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, c},
                           {shader::kSimilarityBindingImage, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kSimilarityBindingTarget, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c},
                           {shader::kSimilarityBindingSums, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, c}},
                          sim.set_layout, sim.pool, sim.set);
    sim.pipeline_layout = create_pipeline_layout(ctx, sim.set_layout);
    sim.pipeline = create_compute_pipeline(ctx, sim.pipeline_layout, {spirv_similarity_comp, sizeof(spirv_similarity_comp)});
    VkDescriptorBufferInfo pb{sim.params.buffer, 0, VK_WHOLE_SIZE}, ib{image.buffer, 0, VK_WHOLE_SIZE}, tb{sim.target.buffer, 0, VK_WHOLE_SIZE},
        sb{sim.sums.buffer, 0, VK_WHOLE_SIZE};
    write_descriptor_set(ctx, sim.set,
                         {{shader::kSimilarityBindingParams, VK_DESCRIPTOR_TYPE_UNIFORM_BUFFER, 1, nullptr, &pb},
                          {shader::kSimilarityBindingImage, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &ib},
                          {shader::kSimilarityBindingTarget, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &tb},
                          {shader::kSimilarityBindingSums, VK_DESCRIPTOR_TYPE_STORAGE_BUFFER, 1, nullptr, &sb}});
    record_commands(ctx, sim);
}

void set_similarity_shift(SimilarityGpu& sim, double shift) {
    shader::SimilarityParams p{};
    p.image = glm::ivec2(sim.width, sim.height);
    p.shift = float(shift);
    std::memcpy(sim.params.data, &p, sizeof p);
}

SimilarityValues read_similarity(const SimilarityGpu& sim, double* mean) {
    const float shift = static_cast<const shader::SimilarityParams*>(sim.params.data)->shift;
    const float* s = static_cast<const float*>(sim.sums.data);
    double t[shader::kSimilaritySums] = {};
    for (uint32_t g = 0; g < sim.groups; ++g)
        for (int k = 0; k < shader::kSimilaritySums; ++k) t[k] += s[size_t(g) * shader::kSimilaritySums + size_t(k)];
    CorrelationSums ncc = sim.ncc, gx = sim.gx, gy = sim.gy;
    // The device's a are the DRR's, the host's b the target's: swap the roles into one struct.
    auto with_drr = [](CorrelationSums c, double a, double aa, double ab) {
        CorrelationSums r;
        r.n = c.n, r.a = a, r.aa = aa, r.b = c.b, r.bb = c.bb, r.ab = ab;
        return r;
    };
    if (mean) *mean = ncc.n > 0 ? t[0] / ncc.n + double(shift) : 0;
    SimilarityValues v;
    v.ncc = correlation(with_drr(ncc, t[0], t[1], t[2]));
    v.gradient = 0.5 * (correlation(with_drr(gx, t[3], t[4], t[5])) + correlation(with_drr(gy, t[6], t[7], t[8])));
    return v;
}

void destroy_similarity_gpu(Context& ctx, SimilarityGpu& sim) {
    vkDeviceWaitIdle(ctx.device);
    if (sim.commands) vkFreeCommandBuffers(ctx.device, ctx.command_pool, 1, &sim.commands);
    destroy_buffer(ctx, sim.params);
    destroy_buffer(ctx, sim.target);
    destroy_buffer(ctx, sim.sums);
    if (sim.pool) vkDestroyDescriptorPool(ctx.device, sim.pool, nullptr);
    if (sim.pipeline) vkDestroyPipeline(ctx.device, sim.pipeline, nullptr);
    if (sim.pipeline_layout) vkDestroyPipelineLayout(ctx.device, sim.pipeline_layout, nullptr);
    if (sim.set_layout) vkDestroyDescriptorSetLayout(ctx.device, sim.set_layout, nullptr);
    sim = {};
}

}  // namespace sc
