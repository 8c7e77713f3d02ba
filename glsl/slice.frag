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

// Whether a planar slicing sample's neighbour `p`, `layers` layers along the stack from this
// fragment's (stacks) or a plane on (view-aligned planes under perspective), is one the method
// takes. On the stacks by its layer index (v_attr.z, the same at every vertex of a slice) and its
// place in the layer's plane, not by its position along the stack axis, which for the outermost
// layers lies on the box faces up to rounding; on view-aligned planes as takes_sample decides, and
// only in front of the eye, where the planes begin.
bool neighbour_taken(vec3 p, float layers) {
    if (kObjectAligned) {
        const int a = slice.stack_axis, b = (a + 1) % 3, c = (a + 2) % 3;
        const float per = slice.spacing / frame.spacing[a];  // layers per slice (render.slices)
        const float layer = v_attr.z + layers;
        return layer >= -0.5 * per && layer <= frame.voxels[a] - 1.0 + 0.5 * per && abs(p[b]) <= frame.box_half[b] &&
               abs(p[c]) <= frame.box_half[c];
    }
    return inside_box(p) && dot(p - frame.eye, frame.forward) > 0.5 * frame.delta;
}

// Pre-integration where the fragments are not the ray caster's samples: the object-aligned
// stacks' layers and view-aligned planes under perspective lie `spacing` (= spacing / cos) apart
// along the ray, so this fragment takes the segment from the sample on the slice before it
// (nearer the eye) to its own; where that one is not taken (past the stack's ends, off the box)
// the piece from where the ray enters the box instead, and where the sample on the slice after
// it is not taken, also the piece to where the ray leaves (docs/CONVENTIONS.md, "Pre-integration").
vec4 planar_segment(vec3 world, vec3 tc, vec3 dir, float spacing) {
    // Layers per slice, signed toward the eye (the stacks only).
    const float per = kObjectAligned ? slice.spacing / frame.spacing[slice.stack_axis] : 0.0;
    const float toward_eye = kObjectAligned && dir[slice.stack_axis] > 0.0 ? -per : per;
    vec3 front = world - spacing * dir, back = world + spacing * dir;
    bool has_front = neighbour_taken(front, toward_eye), has_back = neighbour_taken(back, -toward_eye);
    float v = scalar_at(tc);
    vec4 col;
    Ray ray = camera_ray(ivec2(gl_FragCoord.xy));
    vec2 span = (has_front && has_back) ? vec2(0.0) : ray_span(ray);
    float t = dot(world - ray.origin, ray.dir);
    if (has_front) {
        col = lit(preint_segment_over(scalar_at(sample_texcoord(front)), v, spacing), tc, dir);
    } else {
        float face = kMode == kModeXray ? scalar_at(sample_texcoord(ray.origin + span.x * ray.dir)) : v;
        col = lit(end_piece(v, clamp(t - span.x, 0.0, spacing), face), tc, dir);
    }
    if (!has_back) {
        float face = kMode == kModeXray ? scalar_at(sample_texcoord(ray.origin + span.y * ray.dir)) : v;
        col += (1.0 - col.a) * lit(end_piece(v, clamp(span.y - t, 0.0, spacing), face), tc, dir);
    }
    return col;
}

void main() {
    vec3 world, tc;
    fragment_sample(world, tc);
    if (!takes_sample(world)) discard;
    vec3 dir = ray_dir(world);
    float spacing = sample_spacing(dir);
    if (kPreIntegrated && !ray_caster_samples()) {
        out_colour = planar_segment(world, tc, dir, spacing);
        return;
    }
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
