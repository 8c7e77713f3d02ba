// Pre-integrated classification (cpu/preintegration.h, the same arithmetic in float): the
// segment between consecutive samples of values `front` and `back`. Composite: the 2D table,
// frame.tf_size entries per axis over [tf_lo, tf_lo + 1 / tf_inv_range], bilinear: through the
// sampler `preint_tex` (row i the front value's; its weights quantised to the device's subtexel
// bits; one filtered fetch, on lavapipe half the cost of the four indexed loads,
// docs/BENCHMARKS.md), or where the shader defines SC_TABLE_BUFFER (raycast.comp) and
// render.table_lookup is "buffer", from the buffer `table` with float weights; or, in the
// storage-image variants of raycast.comp (SC_PREINT_IMAGE) with kFlagTableImage, from the same
// table as the storage image `preint_img`, sheared (entry (i, j) at texel (i, (j - i) mod n),
// renderer/raycast_gpu.cpp's preint_sheared), four loads with float weights (on lavapipe an image
// load is inlined where the sampler's fetch is a call: docs/BENCHMARKS.md, "Pre-integration, the
// table as a storage image"). X-ray: delta times the exact mean of mu over the values between.

#ifdef SC_TABLE_BUFFER
// Entry (i, j) of the n x n table: row i the front value's, column j the back value's. (Only
// raycast.comp defines SC_TABLE_BUFFER, and SC_PREINT_IMAGE in its storage-image variants.)
vec4 preint_entry(int i, int j, int n) {
#ifdef SC_PREINT_IMAGE
    if ((kFlags & kFlagTableImage) != 0) {
        const int d = j - i;
        return imageLoad(preint_img, ivec2(i, d < 0 ? d + n : d));
    }
#endif
    return table[i * n + j];
}
#endif

vec4 preint_lookup(float front, float back) {
    const float last = frame.tf_size - 1.0;
    const int n = int(frame.tf_size);
    float x = clamp((front - frame.tf_lo) * frame.tf_inv_range, 0.0, 1.0) * last;
    float y = clamp((back - frame.tf_lo) * frame.tf_inv_range, 0.0, 1.0) * last;
#ifdef SC_PREINT_SAMPLER
#ifdef SC_TABLE_BUFFER
    if ((kFlags & (kFlagTableBuffer | kFlagTableImage)) == 0)  // (raycast.comp's flags)
#endif
        return textureLod(preint_tex, (vec2(y, x) + 0.5) / frame.tf_size, 0.0);
#endif
#ifdef SC_TABLE_BUFFER
    int i = min(int(x), n - 2), j = min(int(y), n - 2);
    float wi = x - float(i), wj = y - float(j);
    vec4 a = mix(preint_entry(i, j, n), preint_entry(i, j + 1, n), wj);
    vec4 b = mix(preint_entry(i + 1, j, n), preint_entry(i + 1, j + 1, n), wj);
    return mix(a, b, wi);
#endif
}

// mu is linear between its breakpoints (the knee; where either of its lines crosses 0), so the
// mean over [a, b] is the sum over the pieces of their length times mu at their middle. Written
// without arrays or loops: each breakpoint is clamped into [lo, hi] (outside it, a piece of
// length 0), the three sorted by a min/max network, four pieces summed. (A private array indexed
// per lane made lavapipe's SIMD code gather through memory.)
float mu_segment_mean(float a, float b) {
    float lo = min(a, b), hi = max(a, b);
    if (!(hi > lo)) return mu_of(lo);
    const bool knee = (kFlags & kFlagKnee) != 0;
    float c0 = knee ? frame.mu_knee : hi;
    float z = frame.mu_scale != 0.0 ? -frame.mu_offset / frame.mu_scale : hi;
    float c1 = (!knee || z < frame.mu_knee) ? z : hi;
    float z2 = knee && frame.mu_scale_above != 0.0
                   ? frame.mu_knee - (frame.mu_scale * frame.mu_knee + frame.mu_offset) / frame.mu_scale_above : hi;
    float c2 = z2 > frame.mu_knee ? z2 : hi;
    c0 = clamp(c0, lo, hi), c1 = clamp(c1, lo, hi), c2 = clamp(c2, lo, hi);
    float s0 = min(c0, c1), s1 = max(c0, c1);
    float s2 = max(s1, c2);
    s1 = min(s1, c2);
    float t = min(s0, s1);
    s1 = max(s0, s1);
    s0 = t;
    float sum = (s0 - lo) * mu_of(0.5 * (lo + s0)) + (s1 - s0) * mu_of(0.5 * (s0 + s1)) + (s2 - s1) * mu_of(0.5 * (s1 + s2)) +
                (hi - s2) * mu_of(0.5 * (s2 + hi));
    return sum / (hi - lo);
}

vec4 preint_segment(float front, float back) {
    if (kMode == kModeXray) return vec4(mu_segment_mean(front, back) * frame.delta, 0.0, 0.0, 0.0);
    return preint_lookup(front, back);
}

// A segment of another length than delta from `front` to `back` (planar slicing's, the stacks'
// and the perspective planes', whose samples lie spacing / cos apart): X-ray exactly, the mean of
// mu times the length; composite from the table's entry for delta with its opacity taken to the length, 1 - (1 - a)^(len / delta),
// which is exact (the value runs linearly over the fraction of the segment, so its optical depth
// is proportional to its length), and the colour per opacity kept, exact where the colour is
// constant along the segment (docs/CONVENTIONS.md, "Pre-integration").
vec4 preint_segment_over(float front, float back, float len) {
    if (kMode == kModeXray) return vec4(mu_segment_mean(front, back) * len, 0.0, 0.0, 0.0);
    vec4 d = preint_lookup(front, back);
    if (!(d.a > 0.0)) return vec4(0.0);
    float a = d.a >= 1.0 ? 1.0 : 1.0 - exp(log(1.0 - d.a) * len / frame.delta);
    return vec4(d.rgb * (a / d.a), a);
}

// The pieces between the box faces and the first and last samples (cpu/preintegration.h,
// end_piece): X-ray's from the field's value at the face, `face`, linearly to the sample's;
// composite's at the sample's value as a constant segment of its own length.
vec4 end_piece(float v, float len, float face) {
    return kMode == kModeXray ? preint_segment_over(face, v, len) : preint_segment_over(v, v, len);
}
