#pragma once
// The registration's similarity on the device (issue 17): glsl/similarity.comp reads the DRR
// raycast-gpu left in its output buffer and writes per-workgroup sums; only those (9 floats per
// 8 x 8 pixels) come back, and the host forms NCC and gradient correlation from them in double
// (cpu/similarity.h, CorrelationSums). The target's side of every sum is the host's, from the
// floats it uploaded.
#include "cpu/similarity.h"
#include "cpu/target.h"
#include "renderer/context.h"
#include "renderer/resources.h"

namespace sc {

struct SimilarityGpu {
    VkDescriptorSetLayout set_layout = VK_NULL_HANDLE;
    VkPipelineLayout pipeline_layout = VK_NULL_HANDLE;
    VkPipeline pipeline = VK_NULL_HANDLE;
    VkDescriptorPool pool = VK_NULL_HANDLE;
    VkDescriptorSet set = VK_NULL_HANDLE;
    Buffer params, target, sums;
    VkCommandBuffer commands = VK_NULL_HANDLE;  // recorded once: barrier, dispatch, barrier to the host
    int width = 0, height = 0;
    uint32_t groups = 0;  // workgroups per frame
    // The target's half of each correlation: n, sum b and sum b^2 over its mask.
    CorrelationSums ncc, gx, gy;
};

struct SimilarityValues {
    double ncc = 0;       // normalised cross-correlation
    double gradient = 0;  // gradient correlation (the mean of the two Sobel NCCs)
};

// `image`: the buffer the DRR is rendered into (RaycastGpu::output, one frame of the target's size).
void init_similarity_gpu(Context& ctx, SimilarityGpu& sim, const Target& target, const Buffer& image);
// Sets the shift subtracted from the DRR's L before its sums: a guess at the DRR's mean over the
// mask (the last DRR's is a good one), so that sum a^2 does not swamp n var a in float.
void set_similarity_shift(SimilarityGpu& sim, double shift);
// After a submission of sim.commands: the measures, and the DRR's mean L over the mask.
SimilarityValues read_similarity(const SimilarityGpu& sim, double* mean = nullptr);
void destroy_similarity_gpu(Context& ctx, SimilarityGpu& sim);

}  // namespace sc
