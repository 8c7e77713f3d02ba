#version 450
// Per pixel, the first and last index of the samples the ray caster takes (glsl/ray.glsl, the
// code raycast.comp runs): slicing fragments that sample the ray caster's points read it to
// decide at the box faces exactly as the ray caster does. Computed once per frame, since on a
// SIMD rasteriser such as lavapipe every fragment would otherwise pay for the slab test.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"

layout(local_size_x = kWorkgroupSize, local_size_y = kWorkgroupSize) in;
layout(std140, binding = kSliceBindingParams) uniform Params { FrameParams frame; SliceParams slice; };
layout(std430, binding = kSliceBindingRanges) writeonly buffer Ranges { vec2 ranges[]; };

#include "ray.glsl"

void main() {
    ivec2 pixel = ivec2(gl_GlobalInvocationID.xy);
    if (pixel.x >= frame.image.x || pixel.y >= frame.image.y) return;
    ranges[pixel.y * frame.image.x + pixel.x] = sample_range(camera_ray(pixel), 0.0);
}
