// What every path computes alike from `frame` (glsl/shared.h, FrameParams): texture coordinates,
// the X-ray mapping, the jitter offset. Mirrors cpu/field.cpp.

// The affine map from world (mm) to normalised texture coordinates, (index + 0.5) / n: the one
// vertex attributes are interpolated with.
vec3 texcoord_of(vec3 world) { return world * frame.tex_scale + frame.tex_offset; }

// The texture coordinate of a point sample, clamped to the voxel centres at the border, as the
// reference clamps its index (cpu/reference/raycast.cpp); the gradient's differences start there.
vec3 sample_texcoord(vec3 world) {
    return clamp(texcoord_of(world), 0.5 * frame.tex_voxel, vec3(1.0) - 0.5 * frame.tex_voxel);
}

// mu of a scalar sample under the X-ray mapping (cpu/field.h, mu_of).
float mu_of(float value) {
    if ((kFlags & kFlagKnee) != 0 && value > frame.mu_knee) return max(0.0, frame.mu_scale * frame.mu_knee + frame.mu_offset + frame.mu_scale_above * (value - frame.mu_knee));
    return max(0.0, frame.mu_scale * value + frame.mu_offset);
}

// The same 24-bit hash as jitter_offset() in cpu/field.cpp.
float jitter_offset(uint seed, uint pixel) {
    uint x = seed * 0x9E3779B9u + pixel;
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return float(x >> 8) / 16777216.0;
}
