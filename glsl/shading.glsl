// Gradient and head-light Blinn-Phong, the formulas of cpu/field.h, for every shader that
// defines scalar_at(texcoord) and reads `frame`.
// World-space gradient by central differences one voxel apart, clamped at the border. Written
// out per axis: a loop indexing vector components dynamically runs slower on lavapipe. `unit`
// picks the axis: dot(d, unit) is d's component exactly.
float central_difference(vec3 tc, vec3 unit) {
    vec3 lo = 0.5 * frame.tex_voxel, hi = vec3(1.0) - lo;
    vec3 e = unit * frame.tex_voxel;
    vec3 tp = min(tc + e, hi), tm = max(tc - e, lo);
    float dist = dot(tp - tm, unit) / dot(frame.tex_voxel, unit) * dot(frame.spacing, unit);
    return (scalar_at(tp) - scalar_at(tm)) / dist;
}
vec3 gradient(vec3 tc) {
    return vec3(central_difference(tc, vec3(1.0, 0.0, 0.0)), central_difference(tc, vec3(0.0, 1.0, 0.0)),
                central_difference(tc, vec3(0.0, 0.0, 1.0)));
}

// Head-light Blinn-Phong with render.shading's coefficients (frame.shading), the formulas of
// cpu/field.h: iso's opaque colour, where x = 1 if the gradient vanishes.
vec3 shade(vec3 colour, vec3 g, vec3 dir) {
    float len = length(g);
    float x = len > 0.0 ? abs(dot(g / len, dir)) : 1.0;
    return colour * (frame.shading.x + frame.shading.y * x) + frame.shading.z * pow(x, frame.shading.w);
}

// A composite sample (associated colour): lit where the gradient is longer than the threshold,
// the white highlight weighted by its opacity, then scaled by the gradient opacity.
vec4 shade_sample(vec4 s, vec3 g, vec3 dir) {
    float len = length(g);
    vec3 c = s.rgb;
    if (len > frame.shading_gradient.x) {
        float x = abs(dot(g / len, dir));
        c = c * (frame.shading.x + frame.shading.y * x) + s.a * frame.shading.z * pow(x, frame.shading.w);
    }
    float lo = frame.shading_gradient.y, hi = frame.shading_gradient.z;
    float f = hi > 0.0 ? clamp((len - lo) / (hi - lo), 0.0, 1.0) : 1.0;
    return vec4(c * f, s.a * f);
}

// A composite sample or pre-integrated piece lit where render.shading asks (kFlagShaded, set for
// composite only) with the gradient at tc; none is taken where it has opacity 0 (lavapipe takes it
// anyway, masked: docs/BENCHMARKS.md, "Shading").
vec4 lit(vec4 s, vec3 tc, vec3 dir) {
    if ((kFlags & kFlagShaded) != 0 && s.a > 0.0) return shade_sample(s, gradient(tc), dir);
    return s;
}
