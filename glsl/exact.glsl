// Exact X-ray integrals (render.integration; docs/CONVENTIONS.md, "Integration"): the same cells
// and integrals as cpu/reference/exact.cpp, in float (the cell's cubic formed from its corners
// directly, where the reference takes its values at the cell's thirds in double). Reads `frame`,
// `stored_texel` and `classified_tex` (raycast.comp).

// At voxel i (inside the volume): mu, the classified texel (pre); else the value, or (`line`)
// mu_scale value + mu_offset unclamped.
float voxel_value_inside(ivec3 i, bool pre, bool line) {
    if (pre) return texelFetch(classified_tex, volume_texel(i), 0).r;
    float v = stored_texel(volume_texel(i)) * frame.value_scale + frame.value_offset;
    return line ? frame.mu_scale * v + frame.mu_offset : v;
}
// The same at the voxel nearest i.
float voxel_value(ivec3 i, ivec3 n, bool pre, bool line) { return voxel_value_inside(clamp(i, ivec3(0), n - 1), pre, line); }
float voxel_value(ivec3 i, ivec3 n, bool pre) { return voxel_value(i, n, pre, false); }
float voxel_mu(ivec3 i, ivec3 n, bool pre) { return pre ? voxel_value(i, n, true) : mu_of(voxel_value(i, n, false)); }

float cubic(vec4 c, float x) { return ((c.w * x + c.z) * x + c.y) * x + c.x; }
vec3 cubic(vec4 c, vec3 x) { return ((c.w * x + c.z) * x + c.y) * x + c.x; }
vec3 cubic_antiderivative(vec4 c, vec3 x) { return (((c.w / 4.0 * x + c.z / 3.0) * x + c.y / 2.0) * x + c.x) * x; }

// ∫_0^3 max(0, c0 + c1 x + c2 x² + c3 x³) dx, the integral cpu/reference/exact.cpp's
// positive_integral takes to double precision. The derivative's roots e0 <= e1 (3 where there is
// none in (0, 3)) cut [0, 3] into three pieces on each of which the cubic is monotone, so its
// positive part is the whole piece, none of it, or one side of its single root. The root is
// bracketed by seven halvings and placed where the chord through the last bracket meets 0: a
// root error d costs at most d times the cubic's largest value on the bracket, and the chord
// leaves d second order in the bracket's width (3 / 128), which puts the integral at the float
// floor that forty halvings reach (docs/BENCHMARKS.md, "Exact integrals, root finding"). The
// three pieces go as one vec3 with a fixed count and no branch: lavapipe runs both sides of
// every branch under a lane mask, so the forty halvings per piece, each behind its own branch,
// had cost 80% of a trilinear-exact DRR of lung1, where 6% of the cells need roots.
float positive_integral(vec4 c) {
    const float A = 3.0 * c.w, B = 2.0 * c.z, C = c.y;
    // The roots of A x² + B x + C as q / A and C / q (no cancellation, and A = 0 leaves -C / B).
    const float d = B * B - 4.0 * A * C;
    const float q = -0.5 * (B + (B >= 0.0 ? 1.0 : -1.0) * sqrt(max(d, 0.0)));
    float r0 = d >= 0.0 && A != 0.0 ? q / A : 3.0, r1 = d >= 0.0 && q != 0.0 ? C / q : 3.0;
    r0 = r0 > 0.0 && r0 < 3.0 ? r0 : 3.0;
    r1 = r1 > 0.0 && r1 < 3.0 ? r1 : 3.0;
    const vec3 lo = vec3(0.0, min(r0, r1), max(r0, r1)), hi = vec3(lo.y, lo.z, 3.0);
    const bvec3 neg_lo = lessThan(cubic(c, lo), vec3(0.0)), neg_hi = lessThan(cubic(c, hi), vec3(0.0));
    vec3 a = lo, b = hi;
    for (int i = 0; i < 7; ++i) {
        const vec3 m = 0.5 * (a + b);
        const bvec3 before = equal(lessThan(cubic(c, m), vec3(0.0)), neg_lo);  // the root lies above m
        a = mix(a, m, before);
        b = mix(m, b, before);
    }
    const vec3 fa = cubic(c, a), fb = cubic(c, b);
    const vec3 gap = fa - fb;  // nonzero wherever the piece changes sign
    const vec3 x = clamp(a + (b - a) * fa / mix(gap, vec3(1.0), equal(gap, vec3(0.0))), a, b);
    // The positive side: [lo, hi] if neither end is negative, [lo, x] or [x, hi], else [x, x].
    const vec3 from = mix(lo, x, neg_lo), to = mix(hi, x, neg_hi);
    return dot(cubic_antiderivative(c, to) - cubic_antiderivative(c, from), vec3(1.0));
}

// ∫_0^3 max(0, c0 + c1 x + c2 x² + c3 x³) where its Bernstein coefficients on [0, 3] (c0,
// c0 + c1, c0 + 2 c1 + 3 c2, its value at 3) share a sign (they bound it: the convex hull
// property): 0 or the whole cubic's, with no roots to find (the same value as positive_integral
// to rounding; cpu/reference/exact.cpp always takes the roots). `roots` where they do not.
float hull_integral(vec4 c, out bool roots) {
    float b1 = c.x + c.y, b2 = c.x + 2.0 * c.y + 3.0 * c.z, b3 = cubic(c, 3.0);
    float lo = min(min(c.x, b3), min(b1, b2)), hi = max(max(c.x, b3), max(b1, b2));
    roots = hi > 0.0 && lo < 0.0;  // then the integral is positive_integral(c)
    return hi <= 0.0 ? 0.0 : 3.0 * c.x + 4.5 * c.y + 9.0 * c.z + 20.25 * c.w;
}

// The trilinear interpolant of the eight corners m (x fastest) at w = base + s along, s in [0, 1],
// as a cubic in x = 3 s (coefficients of 1, x, x², x³): the three stages of interpolation done on
// polynomials in s, each mix(p, r, b + s a) = p + (r - p) b + s (r - p) a raising the degree by
// one (x linear, y quadratic, z cubic). An axis on which the segment lies outside [0, 1] (the
// outer half voxel of voxel-cells, where the border voxel's value is held) is held at its clamp.
vec4 trilinear_cubic(float m[8], vec3 base, vec3 along) {
    const vec3 wm = base + 0.5 * along;
    const bvec3 held = bvec3(wm.x < 0.0 || wm.x > 1.0, wm.y < 0.0 || wm.y > 1.0, wm.z < 0.0 || wm.z > 1.0);
    const vec3 b = mix(base, clamp(wm, 0.0, 1.0), held), a = mix(along, vec3(0.0), held);
    // x: the four lines (y, z) = (0, 0), (1, 0), (0, 1), (1, 1), each l0 + s l1.
    const vec4 p = vec4(m[0], m[2], m[4], m[6]), dx = vec4(m[1], m[3], m[5], m[7]) - p;
    const vec4 l0 = p + dx * b.x, l1 = dx * a.x;
    // y: the two planes z = 0, 1, each q0 + s q1 + s² q2.
    const vec2 d0 = l0.yw - l0.xz, d1 = l1.yw - l1.xz;
    const vec2 q0 = l0.xz + d0 * b.y, q1 = l1.xz + d0 * a.y + d1 * b.y, q2 = d1 * a.y;
    // z: the cubic in s.
    const float e0 = q0.y - q0.x, e1 = q1.y - q1.x, e2 = q2.y - q2.x;
    const vec4 cs = vec4(q0.x + e0 * b.z, q1.x + e0 * a.z + e1 * b.z, q2.x + e1 * a.z + e2 * b.z, e2 * a.z);
    return cs * vec4(1.0, 1.0 / 3.0, 1.0 / 9.0, 1.0 / 27.0);
}

// Per axis the next face's index j (kept as a whole number, so t does not drift) and its t, for
// the traversal from t on; face 0.5 puts the faces between voxel centres (siddon's voxel cells).
// t = (j + face - p0) / q is formed as a product with 1 / q, made once per ray.
void faces_after(float t, vec3 p0, vec3 q, vec3 inv_q, float face, out vec3 j, out vec3 dj, out vec3 next) {
    j = vec3(0.0), dj = vec3(0.0), next = vec3(3.0e38);
    for (int a = 0; a < 3; ++a) {
        if (q[a] == 0.0) continue;
        float c = p0[a] + t * q[a] - face;
        dj[a] = q[a] > 0.0 ? 1.0 : -1.0;
        j[a] = q[a] > 0.0 ? floor(c) + 1.0 : ceil(c) - 1.0;
        next[a] = (j[a] + face - p0[a]) * inv_q[a];
    }
}

// The ray in voxel index space, as both exact integrals walk it: p(t) = p0 + t q with voxel
// centres at whole numbers, 1/q per axis (0 where q is 0), the grid's n, and the span of t inside
// the box (from the source on, for a perspective ray); false where the ray misses the box.
bool index_ray(Ray ray, out vec2 span, out ivec3 n, out vec3 p0, out vec3 q, out vec3 inv_q) {
    span = ray_box(ray, frame.box_half);
    if (perspective()) span.x = max(span.x, 0.0);
    n = ivec3(round(1.0 / frame.tex_voxel));
    p0 = texcoord_of(ray.origin) / frame.tex_voxel - 0.5, q = ray.dir * frame.tex_scale / frame.tex_voxel;
    inv_q = vec3(q.x != 0.0 ? 1.0 / q.x : 0.0, q.y != 0.0 ? 1.0 / q.y : 0.0, q.z != 0.0 ? 1.0 / q.z : 0.0);
    return span.y > span.x;
}

// One pass of Siddon's traversal: the segment from t to the nearest face (or the ray's exit
// te), its voxel v's mu times its length, and v stepped on across that face. The nearest face's
// axis (x before y before z at a tie) and its t come from two comparisons whose selects serve
// both: lavapipe's min() also tests for NaN, three instructions each. The pass has no branch:
// past the exit t stays at te, so a pass there adds max(mu, 0) times 0 (mu is finite, read at the
// voxel nearest v, which may then lie outside), which is what lets siddon_integral run several in
// a row. Faces come in order (the nearest is taken, and the crossed axis's next face lies beyond
// it), so h >= 0 without a max but where rounding puts the first face a hair before the entry:
// that h's few ulps come back in the next pass's (the sum telescopes).
void siddon_pass(vec3 c, vec3 inv_q, vec3 dv, ivec3 n, bool pre, float te, inout vec3 v, inout vec3 next,
                 inout float t, inout float sum, inout uint cells) {
    const bool x_first = next.x <= next.y;
    const float t_xy = x_first ? next.x : next.y;
    const bool xy_first = t_xy <= next.z;
    const bvec3 crossed = bvec3(x_first && xy_first, !x_first && xy_first, !xy_first);
    const float t_face = xy_first ? t_xy : next.z;
    const float tb = t_face < te ? t_face : te;
    const float h = tb - t;
    sum += max(voxel_mu(ivec3(v), n, pre), 0.0) * h;
    cells += h > 0.0 ? 1u : 0u;
    t = tb;
    // The crossed axis's next face, by selects rather than an index that differs from lane to lane.
    v = mix(v, v + dv, crossed);
    next = mix(next, fma(v, inv_q, c), crossed);
}

// Siddon's integral (render.integration "siddon"): the nearest-voxel field over the voxel cells
// the ray crosses, their faces between voxel centres. Eight passes to one loop test: lavapipe
// runs the loop's lanes in step, and each turn of a loop costs it the mask of the lanes still
// going and a masked write of every value the loop carries, about 80 instructions a turn
// (docs/BENCHMARKS.md, "Siddon's loop, eight passes a turn").
float siddon_integral(Ray ray, bool pre, out uint cells) {
    cells = 0u;
    vec2 span;
    ivec3 n;
    vec3 p0, q, inv_q, j, dj, next;
    if (!index_ray(ray, span, n, p0, q, inv_q)) return 0.0;
    faces_after(span.x, p0, q, inv_q, 0.5, j, dj, next);
    // The voxel from the faces ahead (Jacobs et al. 1998's incremental indices): with face j + 1/2
    // next, the ray is in voxel j going up an axis and j + 1 going down; an axis it does not move
    // along keeps the voxel it starts in (dj depends on the direction alone).
    const vec3 voxel_of_face = mix(vec3(0.5) - 0.5 * dj, floor(p0 + 0.5), equal(q, vec3(0.0)));
    // The traversal keeps the voxel v = j + voxel_of_face; the face ahead of it lies at
    // t = (v - voxel_of_face + 1/2 - p0) / q = v inv_q + c, c made once per ray.
    vec3 v = j + voxel_of_face;
    const vec3 c = (0.5 - voxel_of_face - p0) * inv_q;
    // A ray crosses at most n.x + n.y + n.z + 1 cells; the bound only stops a ray that float
    // rounding would keep from reaching its exit.
    const int guard_end = 3 * (n.x + n.y + n.z) + 8;
    float t = span.x, sum = 0.0;
    for (int guard = 0; guard < guard_end && t < span.y; guard += 8) {
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
        siddon_pass(c, inv_q, dj, n, pre, span.y, v, next, t, sum, cells);
    }
    return sum;
}

// trilinear-exact's L along the ray's part inside the box; `cells` counts the cells crossed,
// `skipped` the faces an empty-space jump passed.
// Skipping (kFlagSkipEmpty, raycast.comp's bricks; trilinear-exact only: siddon's cells are so
// cheap that the lookups cost more than the jumps save, 39.0 against 34.0 ms on lidc2's X-ray
// with mu 0 in air, docs/BENCHMARKS.md): in an empty cube of bricks mu is 0 at every
// voxel a position inside it reads (its nearest voxel, its cell's eight corners: the brick
// ranges are one voxel wider), so the cube adds exactly 0. The traversal resumes a quarter voxel
// before the cube's exit, still inside it, where the cell it lands in adds 0 as well; from the
// next face on it meets the same faces at the same t as without the jump (faces_after computes
// them as the loop does), so the image is bit-identical.
float exact_integral(Ray ray, bool pre, out uint cells, out uint skipped) {
    cells = 0u, skipped = 0u;
    vec2 span;
    ivec3 n;
    vec3 p0, q, inv_q, j, dj, next;
    if (!index_ray(ray, span, n, p0, q, inv_q)) return 0.0;
    faces_after(span.x, p0, q, inv_q, 0.0, j, dj, next);
    const vec3 tc_origin = texcoord_of(ray.origin), tc_dir = ray.dir * frame.tex_scale;
    const CubeRay cube = cube_ray(tc_origin, tc_dir);
    const float quarter = 0.25 / max(max(abs(q.x), abs(q.y)), abs(q.z));  // t along which no index moves more than 1/4
    float check = span.x;  // skipping: the t from which the brick is looked up again
    float t = span.x, sum = 0.0;
    // The clipped cubics whose roots are still to be found, oldest first: (c, weight). With rounds
    // (SC_SKIP_ROUNDS, the modules for CPU devices) a cell that needs roots queues them, and the
    // roots are found in rounds, one queued cubic per ray, entered once a ray of the subgroup
    // has a cell whose cubics do not fit in its queue: lavapipe runs a branch's body whether or
    // not a lane takes it, and on lung1 6% of the cells need roots (docs/BENCHMARKS.md, "Exact
    // integrals, root finding"). Without rounds they are found in the cell's own pass.
    vec4 q0 = vec4(0.0), q1 = vec4(0.0);
    float w0 = 0.0, w1 = 0.0;
    int queued = 0;
    const int guard_end = 3 * (n.x + n.y + n.z) + 8;
    int guard = 0;
    bool going = t < span.y;
    for (;;) {
        bool stalled = false;  // this ray's cell waits for a round
        while (going) {
            // Looked up only inside the bricks' grid (not in voxel-cells' outer half voxel, which
            // brick_at clamps to a border brick), so the position lies in the cube it names.
            const vec3 p = p0 + t * q;
            if ((kFlags & kFlagSkipEmpty) != 0 && t >= check && all(greaterThanEqual(p, vec3(0.0))) &&
                all(lessThanEqual(p, vec3(n - 1)))) {
                ivec3 b = brick_at(tc_origin + t * tc_dir, cube);
                int distance = brick_distance(b);
                float exit = cube_exit(b, distance, cube);
                check = exit;
                if (distance > 0 && exit - quarter > t) {
                    if (exit - quarter >= span.y) {  // the rest of the ray adds 0
                        going = false;
                        break;
                    }
                    vec3 j0 = j;
                    t = exit - quarter;
                    faces_after(t, p0, q, inv_q, 0.0, j, dj, next);
                    skipped += uint(dot(abs(j - j0), vec3(1.0)));
                }
            }
            // The nearest face's axis (x before y before z at a tie) and its t, from two comparisons
            // whose selects serve both: lavapipe's min() also tests for NaN, three instructions each.
            const bool x_first = next.x <= next.y;
            const float t_xy = x_first ? next.x : next.y;
            const bool xy_first = t_xy <= next.z;
            const bvec3 crossed = bvec3(x_first && xy_first, !x_first && xy_first, !xy_first);
            const float t_face = xy_first ? t_xy : next.z;
            float tb = t_face < span.y ? t_face : span.y;
            float add = 0.0;                       // the cell's integral where no roots are needed
            bool roots_mu = false, roots_knee = false;  // its clipped cubics that need them
            vec4 c_mu = vec4(0.0), c_knee = vec4(0.0);
            float w_mu = 0.0, w_knee = 0.0;
            if (tb > t) {
                vec3 mid = p0 + 0.5 * (t + tb) * q;
                // The cubic of the interpolated value (post) or mu (pre), as cpu/reference/exact.cpp:
                // mu(f) = max(0, a f + b) + (a' - a) max(0, f - knee), each term a clipped cubic.
                // Without a knee (a specialisation constant) the corners are mu itself, a = 1, b = 0.
                ivec3 i0 = clamp(ivec3(floor(mid)), ivec3(0), max(n - 2, ivec3(0)));
                const bool bent = !pre && (kFlags & kFlagKnee) != 0;
                const float a = bent ? frame.mu_scale : 1.0, b = bent ? frame.mu_offset : 0.0;
                float m[8];
                float lo = 3.0e38, hi = -3.0e38, vlo = 3.0e38, vhi = -3.0e38;
                const ivec3 i1 = min(i0 + 1, n - 1);  // the far corner, clamped once (n = 1 on an axis)
                for (int k = 0; k < 8; ++k) {
                    const ivec3 ik = ivec3((k & 1) != 0 ? i1.x : i0.x, (k & 2) != 0 ? i1.y : i0.y, (k & 4) != 0 ? i1.z : i0.z);
                    m[k] = voxel_value_inside(ik, pre, !bent);
                    float mu = a * m[k] + b;
                    lo = min(lo, mu), hi = max(hi, mu);
                    vlo = min(vlo, m[k]), vhi = max(vhi, m[k]);
                }
                if (hi > 0.0) {
                    float h = tb - t;
                    vec3 base = p0 + t * q - vec3(i0), along = h * q;
                    vec4 c = trilinear_cubic(m, base, along);
                    // Corners of one sign decide first: the Bernstein coefficients lie within the
                    // corners' range, but rounded they may stray below a corner value of 0 (CT's
                    // air) and send a cell that needs none to the roots.
                    c_mu = a * c + vec4(b, 0.0, 0.0, 0.0);
                    w_mu = h / 3.0;
                    float part = lo >= 0.0 ? 3.0 * c_mu.x + 4.5 * c_mu.y + 9.0 * c_mu.z + 20.25 * c_mu.w : hull_integral(c_mu, roots_mu);
                    if (roots_mu) part = 0.0;
                    if (bent && vhi > frame.mu_knee) {
                        c_knee = c - vec4(frame.mu_knee, 0.0, 0.0, 0.0);
                        w_knee = h / 3.0 * (frame.mu_scale_above - a);
                        float knee = vlo >= frame.mu_knee ? 3.0 * c_knee.x + 4.5 * c_knee.y + 9.0 * c_knee.z + 20.25 * c_knee.w
                                                          : hull_integral(c_knee, roots_knee);
                        if (!roots_knee) part += (frame.mu_scale_above - a) * knee;
                    }
                    add = h / 3.0 * part;
                }
            }
#ifdef SC_SKIP_ROUNDS
            stalled = queued + int(roots_mu) + int(roots_knee) > 2;
            if (!stalled) {
                if (roots_mu) {
                    if (queued == 0) q0 = c_mu, w0 = w_mu; else q1 = c_mu, w1 = w_mu;
                    ++queued;
                }
                if (roots_knee) {
                    if (queued == 0) q0 = c_knee, w0 = w_knee; else q1 = c_knee, w1 = w_knee;
                    ++queued;
                }
#else
            {
                if (roots_mu) add += w_mu * positive_integral(c_mu);
                if (roots_knee) add += w_knee * positive_integral(c_knee);
#endif
                if (tb > t) ++cells;
                sum += add;
                t = max(t, tb);
                // The crossed axis's next face, by selects rather than an index that differs from lane to lane.
                j = mix(j, j + dj, crossed);
                next = mix(next, (j - p0) * inv_q, crossed);
                going = ++guard < guard_end && t < span.y;
            }
#ifdef SC_SKIP_ROUNDS
            if (subgroupBallot(stalled) != uvec4(0)) break;  // a round
#endif
        }
        // A round: each ray's oldest queued cubic.
        if (queued > 0) {
            sum += w0 * positive_integral(q0);
            q0 = q1, w0 = w1;
            --queued;
        }
        if (!going && queued == 0) break;
    }
    return sum;
}
