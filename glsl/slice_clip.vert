#version 450
// Full-size quads on the view-aligned sample planes, clipped to the box (or its occupied part:
// slice.clip_centre, clip_half) by the six gl_ClipDistance planes and given texture coordinates
// here (thesis section 3.3.8.4).
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "slice_common.glsl"
#include "frame.glsl"

layout(location = 0) in vec4 in_position;
layout(location = 1) in vec4 in_attr;
layout(location = 0) out vec3 v_world;
layout(location = 1) out vec4 v_attr;
layout(location = 2) flat out float v_radius;
layout(location = 3) flat out float v_k;

out gl_PerVertex {
    vec4 gl_Position;
    float gl_ClipDistance[6];
};

void main() {
    // Instance i lies on the plane dot(n, x) = first - i * delta.
    float offset = slice.first - float(gl_InstanceIndex) * slice.instance_step;
    // The quad is centred where the plane meets the line through the region's centre along n.
    vec3 c = slice.clip_centre;
    vec3 world = offset * slice.normal + (c - dot(c, slice.normal) * slice.normal) + in_position.x * slice.u + in_position.y * slice.v;
    // Signed distances to the six faces of the region grown by the coverage margin: the fragment,
    // not the clipper, decides at the faces (glsl/slice_sample.glsl, takes_sample).
    float reach = slice.reach;
    for (int a = 0; a < 3; ++a) {
        gl_ClipDistance[2 * a] = c[a] + slice.clip_half[a] + reach - world[a];
        gl_ClipDistance[2 * a + 1] = slice.clip_half[a] + reach + world[a] - c[a];
    }
    v_k = round(offset / frame.delta);
    v_world = world;
    v_attr = vec4(texcoord_of(world), 0.0);  // interpolated: the affine map, unclamped
    v_radius = 0.0;
    gl_Position = view_proj() * vec4(world, 1.0);
}
