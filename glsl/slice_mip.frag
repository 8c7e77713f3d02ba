#version 450
// MIP, second subpass: the slice whose sample equals the maximum of the first subpass writes the
// colour; drawn back to front without blending, the front-most such sample stays, as in the
// ray caster (the first sample that is strictly the largest).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "slice_common.glsl"
#include "slice_sample.glsl"

layout(input_attachment_index = 0, binding = kSliceBindingMax) uniform subpassInput max_value;
layout(location = 0) out vec4 out_colour;

void main() {
    vec3 world, tc;
    fragment_sample(world, tc);
    if (!takes_sample(world)) discard;
    float v = scalar_at(tc);
    if (v != subpassLoad(max_value).r) discard;
    out_colour = kPre ? field_at(tc, true) : classify(v);
}
