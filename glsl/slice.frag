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
    if (kPreIntegrated) {
        // The segment from the sample before this one to this one (the ray caster's sample k - 1
        // and k: these paths take its samples); at the ray's first sample the piece from the box
        // face instead, and at its last the piece to the far face behind the segment
        // (cpu/reference/raycast.cpp). Composited back to front, each segment lands in order.
        vec2 range = ranges[int(gl_FragCoord.y) * frame.image.x + int(gl_FragCoord.x)];
        float v = scalar_at(tc), t = v_k * frame.delta;
        vec4 c;
        vec2 span = vec2(0.0);
        vec2 face = vec2(0.0);  // X-ray: the field where the ray enters and leaves the box
        if (v_k == range.x || v_k == range.y) {
            Ray ray = camera_ray(ivec2(gl_FragCoord.xy));
            span = ray_span(ray);
            if (kMode == kModeXray)
                face = vec2(scalar_at(sample_texcoord(ray.origin + span.x * ray.dir)), scalar_at(sample_texcoord(ray.origin + span.y * ray.dir)));
        }
        if (v_k > range.x) c = lit(preint_segment(scalar_at(sample_texcoord(world - frame.delta * dir)), v), tc, dir);
        else c = lit(end_piece(v, t - span.x, face.x), tc, dir);
        if (v_k == range.y) c += (1.0 - c.a) * lit(end_piece(v, span.y - t, face.y), tc, dir);  // X-ray's carry no opacity: a sum
        out_colour = c;
        return;
    }
    if (kMode == kModeComposite) {
        out_colour = lit(correct(kPre ? field_at(tc, true) : classify(scalar_at(tc)), spacing), tc, dir);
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
