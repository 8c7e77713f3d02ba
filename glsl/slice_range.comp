#version 450
// Per pixel, the first and last index of the samples the ray caster takes (glsl/ray.glsl, the
// code raycast.comp runs): slicing fragments that sample the ray caster's points read it to
// decide at the box faces exactly as the ray caster does. Computed once per frame, since on a
// SIMD rasteriser such as lavapipe every fragment would otherwise pay for the slab test.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kWorkgroupSize, local_size_y = kWorkgroupSize) in;
layout(std140, binding = kSliceBindingParams) uniform Params { SliceParams p; };
layout(std430, binding = kSliceBindingRanges) writeonly buffer Ranges { vec2 ranges[]; };

#include "ray.glsl"

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= p.config.x || pixel.y >= p.config.y) return;
    bool perspective = p.eye.w > 0.5;
    Ray r = camera_ray(pixel, p.config.xy, perspective, p.eye.xyz, p.forward.xyz, p.right, p.up.xyz);
    ranges[pixel.y * p.config.x + pixel.x] = sample_range(r, p.box_half.xyz, p.box_half.w, 0.0, perspective);
}
