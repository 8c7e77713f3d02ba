#version 450
// The similarity of DRRs to the registration's target, reduced per workgroup so that only the
// sums leave the device (renderer/similarity_gpu.h forms the measures; cpu/similarity.h defines
// them). One invocation per pixel; a tree sum over the workgroup in shared memory.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kSimilarityWorkgroup, local_size_y = kSimilarityWorkgroup) in;
layout(std140, binding = kSimilarityBindingParams) uniform Params { SimilarityParams params; };
layout(std430, binding = kSimilarityBindingImage) readonly buffer Image { vec4 image[]; };
layout(std430, binding = kSimilarityBindingTarget) readonly buffer Target { vec4 target[]; };
layout(std430, binding = kSimilarityBindingSums) writeonly buffer Sums { float sums[]; };

const uint kInvocations = kSimilarityWorkgroup * kSimilarityWorkgroup;
shared float partial[kSimilaritySums][kInvocations];

float line_integral(int x, int y) { return image[uint(y * params.image.x + x)].x; }

void main() {
    const ivec2 p = ivec2(gl_GlobalInvocationID.xy);
    const uint lane = gl_LocalInvocationIndex;
    float terms[kSimilaritySums];
    for (int k = 0; k < kSimilaritySums; ++k) terms[k] = 0.0;
    if (p.x < params.image.x && p.y < params.image.y) {
        const vec4 t = target[uint(p.y * params.image.x + p.x)];
        const uint masks = uint(t.w);
        if ((masks & 1u) != 0u) {
            const float a = line_integral(p.x, p.y) - params.shift;
            terms[0] = a, terms[1] = a * a, terms[2] = a * t.x;
        }
        if ((masks & 2u) != 0u) {
            // The 3 x 3 Sobel derivatives as cpu/similarity.cpp takes them: right minus left, down
            // minus up (the mask keeps these pixels off the border).
            float v[3][3];
            for (int dy = -1; dy <= 1; ++dy)
                for (int dx = -1; dx <= 1; ++dx) v[dy + 1][dx + 1] = line_integral(p.x + dx, p.y + dy);
            const float gx = (v[0][2] + 2.0 * v[1][2] + v[2][2]) - (v[0][0] + 2.0 * v[1][0] + v[2][0]);
            const float gy = (v[2][0] + 2.0 * v[2][1] + v[2][2]) - (v[0][0] + 2.0 * v[0][1] + v[0][2]);
            terms[3] = gx, terms[4] = gx * gx, terms[5] = gx * t.y;
            terms[6] = gy, terms[7] = gy * gy, terms[8] = gy * t.z;
        }
    }
    for (int k = 0; k < kSimilaritySums; ++k) partial[k][lane] = terms[k];
    barrier();
    for (uint half_width = kInvocations / 2u; half_width > 0u; half_width /= 2u) {
        if (lane < half_width)
            for (int k = 0; k < kSimilaritySums; ++k) partial[k][lane] += partial[k][lane + half_width];
        barrier();
    }
    if (lane == 0u) {
        const uint group = (gl_WorkGroupID.y * gl_NumWorkGroups.x + gl_WorkGroupID.x) * uint(kSimilaritySums);
        for (int k = 0; k < kSimilaritySums; ++k) sums[group + uint(k)] = partial[k][0];
    }
}
