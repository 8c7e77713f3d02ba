// Gradient and head-light Blinn-Phong, the formulas of cpu/field.h, for every shader that
// defines scalar_at(texcoord) and reads `frame`.
// World-space gradient by central differences one voxel apart, clamped at the border.
vec3 gradient(vec3 tc) {
    vec3 g;
    vec3 lo = 0.5 * frame.tex_voxel, hi = vec3(1.0) - lo;
    for (int a = 0; a < 3; ++a) {
        vec3 e = vec3(0.0);
        e[a] = frame.tex_voxel[a];
        vec3 tp = min(tc + e, hi), tm = max(tc - e, lo);
        float dist = (tp[a] - tm[a]) / frame.tex_voxel[a] * frame.spacing[a];
        g[a] = (scalar_at(tp) - scalar_at(tm)) / dist;
    }
    return g;
}

// Head-light Blinn-Phong, two-sided: light and eye along -dir, so the half vector is -dir.
vec3 shade(vec3 colour, vec3 g, vec3 dir) {
    float len = length(g);
    float ndotl = len > 0.0 ? abs(dot(g / len, dir)) : 1.0;
    return colour * (0.1 + 0.7 * ndotl) + 0.2 * pow(ndotl, 32.0);
}
