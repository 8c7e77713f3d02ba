// Rays, texture coordinates, classification and shading of the compute ray caster.
// Mirrors cpu/camera.cpp, cpu/geometry.cpp and cpu/field.cpp.

#include "ray.glsl"

Ray pixel_ray(ivec2 pixel) {
    return camera_ray(pixel, p.image.xy, (p.image.w & kFlagPerspective) != 0, p.eye.xyz, p.forward.xyz, p.right, p.up.xyz);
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

// The same 24-bit hash as jitter_offset() in cpu/field.cpp.
float jitter_offset(uint seed, uint pixel) {
    uint x = seed * 0x9E3779B9u + pixel;
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return float(x >> 8) / 16777216.0;
}

#include "shading.glsl"
