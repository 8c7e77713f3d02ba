// Rays, texture coordinates, classification and shading shared by the ray-casting shaders.
// Mirrors cpu/camera.cpp, cpu/geometry.cpp and cpu/raycast.cpp.

struct Ray { vec3 origin; vec3 dir; };

Ray pixel_ray(ivec2 pixel) {
    float aspect = float(p.image.x) / float(p.image.y);
    float x = (2.0 * (float(pixel.x) + 0.5) / float(p.image.x) - 1.0) * aspect;
    float y = 1.0 - 2.0 * (float(pixel.y) + 0.5) / float(p.image.y);
    Ray r;
    if ((p.image.w & kFlagPerspective) != 0) {
        r.origin = p.eye.xyz;
        r.dir = normalize(p.forward.xyz + p.right.w * (x * p.right.xyz + y * p.up.xyz));
    } else {
        vec3 q = p.eye.xyz + p.right.w * (x * p.right.xyz + y * p.up.xyz);
        r.origin = q - dot(q, p.forward.xyz) * p.forward.xyz;  // on the plane through the world origin
        r.dir = p.forward.xyz;
    }
    return r;
}

// Slab method (as cpu/geometry.cpp's ray_box): a ray parallel to a slab lies inside it for every t
// or misses the box. Dividing by a stand-in for zero instead gives spans of 1e30 that a sample loop
// cannot step through in float. A miss returns an empty span (y < x) near zero.
vec2 ray_box(Ray r) {
    vec2 span = vec2(-3.0e38, 3.0e38);
    for (int a = 0; a < 3; ++a) {
        if (r.dir[a] == 0.0) {
            if (abs(r.origin[a]) > p.box_half[a]) return vec2(1.0, 0.0);
            continue;
        }
        float ta = (-p.box_half[a] - r.origin[a]) / r.dir[a], tb = (p.box_half[a] - r.origin[a]) / r.dir[a];
        span = vec2(max(span.x, min(ta, tb)), min(span.y, max(ta, tb)));
    }
    return span;
}

// Explicit level 0: compute shaders have no derivatives, and lavapipe would otherwise
// work out a level of detail per fetch.
float scalar_at(vec3 tc) { return textureLod(volume_tex, tc, 0.0).r; }
vec4 fetch_classified(vec3 tc) { return textureLod(classified_tex, tc, 0.0); }

// World mm to normalised texture coordinates, clamped to the voxel centres at the border.
vec3 to_texcoord(vec3 world) {
    vec3 tc = world * p.tex_scale.xyz + p.tex_offset.xyz;
    return clamp(tc, 0.5 * p.tex_voxel.xyz, vec3(1.0) - 0.5 * p.tex_voxel.xyz);
}

// Transfer-function table lookup: entry i sits at value lo + i (hi - lo)/(size - 1).
vec4 classify(float value) {
    float size = p.transfer.z;
    float x = clamp((value - p.transfer.x) * p.transfer.y, 0.0, 1.0);
    return textureLod(transfer_tex, (x * (size - 1.0) + 0.5) / size, 0.0);
}

// The same 24-bit hash as jitter_offset() in cpu/raycast.cpp.
float jitter_offset(uint seed, uint pixel) {
    uint x = seed * 0x9E3779B9u + pixel;
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return float(x >> 8) / 16777216.0;
}

#include "shading.glsl"
