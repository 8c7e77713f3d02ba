#version 450
// Proxy geometry of view-aligned polygons, object-aligned rectangles and spherical shells: the
// vertices come from the CPU (cpu/slicing/); shells are one grid drawn once per radius.
#extension GL_GOOGLE_include_directive : require
#include "shared.h"
#include "slice_common.glsl"

layout(location = 0) in vec4 in_position;
layout(location = 1) in vec4 in_attr;
layout(location = 0) out vec3 v_world;
layout(location = 1) out vec4 v_attr;
layout(location = 2) flat out float v_radius;
layout(location = 3) flat out float v_k;  // the sample index of this slice or shell (t = k * delta)

out gl_PerVertex { vec4 gl_Position; };

void main() {
    vec3 world = in_position.xyz;
    v_radius = 0.0;
    if (kGeometry == kSliceShells) {
        // Instance i is the shell of radius first - i * delta, far to near.
        v_radius = slice.first - float(gl_InstanceIndex) * slice.instance_step;
        world = frame.eye + v_radius * normalize(in_attr.xyz);
    }
    v_k = kGeometry == kSliceShells ? round(v_radius / frame.delta) : in_attr.w;
    v_world = world;
    v_attr = in_attr;
    gl_Position = view_proj() * vec4(world, 1.0);
}
