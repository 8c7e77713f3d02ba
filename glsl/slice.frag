#version 450
// One sample per fragment, composited by the fixed-function blender (thesis chapter 3):
// composite (premultiplied over, back to front), xray (additive), mip (max, first subpass),
// iso (no blending: the front-most crossing is drawn last and stays).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "slice_common.glsl"
#include "slice_sample.glsl"
#include "shading.glsl"

layout(location = 0) out vec4 out_colour;

void main() {
    vec3 world, tc;
    fragment_sample(world, tc);
    if (!takes_sample(world)) discard;
    vec3 dir = ray_dir(world);
    float spacing = sample_spacing(dir);
    if (kMode == kModeComposite) {
        out_colour = correct(kPre ? field_at(tc, true) : classify(scalar_at(tc)), spacing);
    } else if (kMode == kModeXray) {
        float mu = kPre ? field_at(tc, true).r : mu_of(scalar_at(tc));
        out_colour = vec4(mu * spacing, 0.0, 0.0, 0.0);
    } else if (kMode == kModeMip) {
        out_colour = vec4(scalar_at(tc), 0.0, 0.0, 0.0);
    } else {
        // Iso: this sample and the one a slice nearer the eye must bracket the isovalue upward.
        vec3 prev_world = world - spacing * dir;
        bool prev_taken = inside_box(prev_world);
        if (ray_caster_samples()) prev_taken = ray_caster_takes(v_k - 1.0);
        if (!prev_taken) discard;
        float v = scalar_at(tc), prev = scalar_at(sample_texcoord(prev_world)), iso = frame.isovalue;
        if (!(prev < iso && v >= iso)) discard;
        float w = (iso - prev) / (v - prev);
        vec3 hit = sample_texcoord(world - (1.0 - w) * spacing * dir);
        vec3 colour = kPre ? field_at(hit, true).rgb : frame.iso_colour;
        out_colour = vec4(shade(colour, gradient(hit), dir), 1.0);
    }
}
