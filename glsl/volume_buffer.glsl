// render.volume_fetch "buffer" (raycast-gpu): the scalar texels from the storage buffer
// `volume_words` (declared by the including shader), filtered here instead of by the sampler,
// to measure the one against the other (docs/BENCHMARKS.md, "Roofline"). The same texels as the
// texture's (renderer/volume_textures.h, ScalarFormat) in the same x-fastest order, and the same
// filter: Vulkan 1.3 section 16.9 (texel coordinates u = s n - 0.5, i0 = floor(u), weights
// u - i0) with clamp-to-edge addressing, here with float weights instead of the sampler's
// subTexelPrecisionBits. The result is t, before the value map.

// Voxels per axis: tex_voxel holds 1/n, whose float reciprocal rounds back to n exactly for n < 2^24.
// Set once per invocation (main, set_buffer_dims), not per sample.
ivec3 buffer_n;
void set_buffer_dims() { buffer_n = ivec3(round(1.0 / frame.tex_voxel)); }

float buffer_texel(ivec3 i, ivec3 n) {
    int index = (i.z * n.y + i.y) * n.x + i.x;
    if ((kFlags & kFlagVolumeWords16) != 0) {
        uint word = volume_words[index >> 1];
        return float((index & 1) != 0 ? word >> 16 : word & 0xffffu) * (1.0 / 65535.0);
    }
    return uintBitsToFloat(volume_words[index]);
}

float buffer_texel_at(vec3 tc) {
    const ivec3 n = buffer_n;
    vec3 u = tc * vec3(n) - 0.5;
    if ((kFlags & kFlagNearest) != 0) return buffer_texel(clamp(ivec3(floor(u + 0.5)), ivec3(0), n - 1), n);
    vec3 i0 = floor(u), w = u - i0;
    ivec3 lo = clamp(ivec3(i0), ivec3(0), n - 1), hi = clamp(ivec3(i0) + 1, ivec3(0), n - 1);
    float c00 = mix(buffer_texel(ivec3(lo.x, lo.y, lo.z), n), buffer_texel(ivec3(hi.x, lo.y, lo.z), n), w.x);
    float c10 = mix(buffer_texel(ivec3(lo.x, hi.y, lo.z), n), buffer_texel(ivec3(hi.x, hi.y, lo.z), n), w.x);
    float c01 = mix(buffer_texel(ivec3(lo.x, lo.y, hi.z), n), buffer_texel(ivec3(hi.x, lo.y, hi.z), n), w.x);
    float c11 = mix(buffer_texel(ivec3(lo.x, hi.y, hi.z), n), buffer_texel(ivec3(hi.x, hi.y, hi.z), n), w.x);
    return mix(mix(c00, c10, w.y), mix(c01, c11, w.y), w.z);
}
