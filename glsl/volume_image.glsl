// The storage-image variants of raycast.comp (SC_VOLUME_IMAGE, the volume's format qualifier r16,
// r32f, or rg8 with SC_VOLUME_PAIRS for an 8-bit volume's pairs of x-neighbours; CMakeLists.txt):
// the scalar volume `volume_img` and the transfer table `table_img` (declared by the including
// shader) are loaded texel by texel and filtered here. On lavapipe
// (Mesa 22.3) an image load is inlined where a texture fetch calls the sampler's code, and these
// filters cost less than the sampler's (docs/BENCHMARKS.md, "Lane by lane"). The filter is the
// sampler's (Vulkan 1.3 section 16.9: u = s n - 0.5, i0 = floor(u), weights u - i0, clamp to the
// edge) with float weights instead of subTexelPrecisionBits, as glsl/volume_buffer.glsl. The
// volume is one texture here, not a brick atlas (renderer/volume_textures.h, reads_storage_images).

float image_texel(ivec3 i, ivec3 n) { return imageLoad(volume_img, clamp(i, ivec3(0), n - 1)).r; }

// t at texture coordinate tc, before the value map.
float image_texel_at(vec3 tc) {
    const ivec3 n = ivec3(frame.voxels);
    const vec3 u = tc * frame.voxels - 0.5;
    if ((kFlags & kFlagNearest) != 0) return image_texel(ivec3(floor(u + 0.5)), n);
    const vec3 i0 = floor(u), w = u - i0;
    // The two texels per axis, clamped once for the eight loads.
    const ivec3 a = clamp(ivec3(i0), ivec3(0), n - 1), b = clamp(ivec3(i0) + 1, ivec3(0), n - 1);
#ifdef SC_VOLUME_PAIRS
    // Texel x holds voxels x and x + 1 along x, the last voxel twice (renderer/volume_textures.h,
    // ScalarFormat): four loads. Half a voxel below the first (i0.x = -1) both ends are voxel 0.
    const vec2 p00 = imageLoad(volume_img, a).rg, p10 = imageLoad(volume_img, ivec3(a.x, b.y, a.z)).rg;
    const vec2 p01 = imageLoad(volume_img, ivec3(a.x, a.y, b.z)).rg, p11 = imageLoad(volume_img, ivec3(a.x, b.y, b.z)).rg;
    const bool below = i0.x < 0.0;
    const float c00 = mix(p00.x, below ? p00.x : p00.y, w.x), c10 = mix(p10.x, below ? p10.x : p10.y, w.x);
    const float c01 = mix(p01.x, below ? p01.x : p01.y, w.x), c11 = mix(p11.x, below ? p11.x : p11.y, w.x);
#else
    const float c00 = mix(imageLoad(volume_img, a).r, imageLoad(volume_img, ivec3(b.x, a.y, a.z)).r, w.x);
    const float c10 = mix(imageLoad(volume_img, ivec3(a.x, b.y, a.z)).r, imageLoad(volume_img, ivec3(b.x, b.y, a.z)).r, w.x);
    const float c01 = mix(imageLoad(volume_img, ivec3(a.x, a.y, b.z)).r, imageLoad(volume_img, ivec3(b.x, a.y, b.z)).r, w.x);
    const float c11 = mix(imageLoad(volume_img, ivec3(a.x, b.y, b.z)).r, imageLoad(volume_img, b).r, w.x);
#endif
    return mix(mix(c00, c10, w.y), mix(c01, c11, w.y), w.z);
}

// The table at x in [0, 1] (its first to last entry), as the buffer's lookup in glsl/classify.glsl.
vec4 table_image_at(float x) {
    float p = x * (frame.tf_size - 1.0);
    int i = min(int(p), int(frame.tf_size) - 2);
    return mix(imageLoad(table_img, i), imageLoad(table_img, i + 1), p - float(i));
}
