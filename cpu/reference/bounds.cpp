// Per-pixel error bounds for comparing a GPU path with the CPU reference.
//
// Per sample, the GPU's interpolated value differs from the reference's exact one by
//   eps_v = R * (3 * 2^-b + 3 * e_pos) + 4 * 2^-24 * |v|
// where R is the range of the 8 voxels around the sample (the interpolant's change across the
// cell bounds each partial derivative), 2^-b the weight quantisation of a sampler with b
// subtexel bits (Vulkan spec, "Texel Filtering": weights have b fractional bits), e_pos the
// float error of the sample position in voxels, and the last term float rounding of the result.
// A UNORM texture (renderer/volume_textures.h) adds 8 * 2^-24 * F, F the value span of its
// texel t in [0, 1]: t's conversion, the filter's float arithmetic on t (a few roundings of
// numbers up to 1) and the shader's t * F + offset each round at 2^-24 of F. A half-float
// pre-classified copy adds 2^-11 of the largest corner it filters, and 2^-25 below 2^-14, where
// half floats are subnormal (IEEE 754 binary16, round to nearest).
// Those errors then travel through classification and compositing to first order, with every
// factor bounded from the values the reference actually saw along the ray.
#include "cpu/reference/bounds.h"
#include "cpu/camera.h"
#include "cpu/field.h"
#include "cpu/geometry.h"
#include "cpu/parallel.h"
#include "cpu/preintegration.h"
#include <algorithm>
#include <cmath>

namespace sc {
namespace {

constexpr double kUlp = 1.0 / (1 << 23);  // float relative rounding (2^-23 covers both directions)

struct BoundContext {
    const Scene& s;
    const Field& field;
    double delta, w_quant;
    double texel_error;   // 8 * 2^-24 * F of a UNORM scalar texture, 0 for float
    bool classified_half;
    TfTable table;
    std::vector<double> table_step;  // per table cell: max over channels of |entry_{i+1} - entry_i|
    PreintTable preint;              // pre-integrated composite: the table both sides read
    double w_scalar = 0;             // the scalar volume's weight quantisation (w_quant, or the shader's own)
    double filter_rounding = 0;      // the shader's own filter: its lerps' rounding per unit of |v| + R
    double atlas_pos = 0;            // a bricked volume: the atlas coordinate's own rounding (voxels)
};

// Range of the 8 cell corners around c, of the scalar volume.
double cell_range(const Volume& v, glm::dvec3 c) {
    glm::ivec3 i0(glm::floor(c));
    double lo = INFINITY, hi = -INFINITY;
    for (int d = 0; d < 8; ++d) {
        double x = voxel(v, clamp_index(i0.x + (d & 1), v.dims.x), clamp_index(i0.y + (d >> 1 & 1), v.dims.y),
                        clamp_index(i0.z + (d >> 2), v.dims.z));
        lo = std::min(lo, double(x)), hi = std::max(hi, double(x));
    }
    return hi - lo;
}

// The same for the pre-classified copy, the largest range over the four channels; `largest`
// gets the largest magnitude of a corner.
double cell_range_rgba(const Field& f, glm::dvec3 c, double* largest = nullptr) {
    glm::ivec3 i0(glm::floor(c));
    glm::dvec4 lo(INFINITY), hi(-INFINITY);
    for (int d = 0; d < 8; ++d) {
        size_t i = voxel_index(f.vol, clamp_index(i0.x + (d & 1), f.vol.dims.x), clamp_index(i0.y + (d >> 1 & 1), f.vol.dims.y),
                               clamp_index(i0.z + (d >> 2), f.vol.dims.z));
        glm::dvec4 x = f.mu.empty() ? glm::dvec4(f.classified_at(i)) : glm::dvec4(f.mu_at(i), 0, 0, 0);
        lo = glm::min(lo, x), hi = glm::max(hi, x);
    }
    glm::dvec4 r = hi - lo, m = glm::max(glm::abs(lo), glm::abs(hi));
    if (largest) *largest = std::max(std::max(m.x, m.y), std::max(m.z, m.w));
    return std::max(std::max(r.x, r.y), std::max(r.z, r.w));
}

// Interpolation error, as a fraction of the cell's range: weight quantisation on 3 axes plus
// position error. Nearest picks a voxel exactly unless the position lies within rounding of a
// face between two voxels; then it may pick either, an error of up to the cell's range.
double interp_factor(const BoundContext& k, glm::dvec3 c, double e_pos) {
    if (k.s.render.filter == Filter::Nearest) {
        for (int a = 0; a < 3; ++a)
            if (std::abs(c[a] - std::floor(c[a]) - 0.5) <= e_pos) return 1.0;
        return 0;
    }
    return 3 * k.w_scalar + 3 * e_pos;
}

// Error of the classified sample of value v whose own error is eps_v (post-classification): the
// table's steepest slope within [v - eps_v, v + eps_v] times eps_v, the table's own resampling
// error at v, and the lookup's weight quantisation on the steepest cell it may land in.
double classified_error(const BoundContext& k, double v, double eps_v) {
    glm::dvec4 exact = classify(k.s.tf, v, k.field.kind, k.delta), approx = lookup(k.table, v);
    glm::dvec4 d = glm::abs(exact - approx);
    double table_err = std::max(std::max(d.x, d.y), std::max(d.z, d.w));
    const double n = double(k.table_step.size()), cell = (k.table.hi - k.table.lo) / n;
    auto cell_of = [&](double x) { return std::clamp((x - k.table.lo) / cell, 0.0, n - 1); };
    size_t lo = size_t(cell_of(v - eps_v)), hi = size_t(cell_of(v + eps_v));
    double step = 0;
    for (size_t i = lo; i <= hi; ++i) step = std::max(step, k.table_step[i]);
    return step / cell * eps_v + table_err + k.w_quant * step + 2 * kUlp;
}

// Pre-integrated composite: the GPU reads the same float table, so its segment errs by the
// table's slopes times the errors of its two values (the bilinear interpolant's partial
// derivative in a cell is at most the larger entry difference along that axis over the cell's
// two edges, per table cell), the weights and the three mixes. The sampler every GPU path reads
// it through (glsl/preintegration.glsl) quantises each weight to the subtexel bits (2^-b per
// axis, each times that axis's slope) after its coordinate x in [0, n - 1] went through
// (x + 0.5) / n and back (8 ulps of n); raycast-gpu's render.table_lookup "buffer" takes float
// weights, the coordinate's 4 ulps of n only.
double preint_error(const BoundContext& k, double vf, double ef, double vb, double eb) {
    const PreintTable& t = k.preint;
    const double cell = (t.hi - t.lo) / (t.n - 1);
    auto cell_of = [&](double v) { return int(std::clamp(std::floor((v - t.lo) / cell), 0.0, double(t.n - 2))); };
    auto e = [&](int i, int j) { return glm::dvec4(t.entries[size_t(i) * size_t(t.n) + size_t(j)]); };
    auto diff = [](glm::dvec4 a, glm::dvec4 b) { glm::dvec4 d = glm::abs(a - b); return std::max({d.x, d.y, d.z, d.w}); };
    double sf = 0, sb = 0;
    for (int i = cell_of(vf - ef); i <= cell_of(vf + ef); ++i)
        for (int j = cell_of(vb - eb); j <= cell_of(vb + eb); ++j) {
            sf = std::max({sf, diff(e(i + 1, j), e(i, j)), diff(e(i + 1, j + 1), e(i, j + 1))});
            sb = std::max({sb, diff(e(i, j + 1), e(i, j)), diff(e(i + 1, j + 1), e(i + 1, j))});
        }
    const bool sampler = !k.s.render.table_buffer;  // a raycast-gpu variant only
    const double weights = sampler ? k.w_quant + 8 * kUlp * t.n : 4 * kUlp * t.n;
    return sf * ef / cell + sb * eb / cell + weights * (sf + sb) + 6 * kUlp;
}

// An end piece (cpu/preintegration.h) from a diagonal entry that errs by e and a length that
// errs by dl: the piece grows with the entry's colour, its opacity and the length (its colour per
// opacity a / d.a grows with d.a for lengths up to delta), so its extremes lie at the two corners.
double end_piece_error(const glm::dvec4& d, double e, double length, double dl, double delta) {
    const glm::dvec4 mid = end_piece_from(d, length, delta);
    const glm::dvec4 lo = end_piece_from(glm::clamp(d - e, 0.0, 1.0), std::max(length - dl, 0.0), delta);
    const glm::dvec4 hi = end_piece_from(glm::clamp(d + e, 0.0, 1.0), std::min(length + dl, delta), delta);
    const glm::dvec4 spread = glm::max(glm::abs(mid - lo), glm::abs(hi - mid));
    return std::max({spread.x, spread.y, spread.z, spread.w}) + 8 * kUlp;
}

// The gradient the GPU takes at voxel index c (Field::gradient's central differences), and a
// bound on its error as a vector length. The taps c + e_a and c - e_a lie in cells one voxel
// apart with the same fractions, so the filter weights the same way in both, rounding and
// quantisation included: v(p) - v(m) is the filter applied to D_d = f(i0 + d + e_a) - f(i0 + d - e_a)
// over the cell's corners d, and errs by D's range times the interpolation factor (as a sample
// errs by its cell's range), not by the taps' own ranges. What is not shared: each tap's
// position rounds on its own (tc +- 1/n, n 2^-24 voxels), its value rounds (6 ulps) and a UNORM
// texel's conversion (texel_error). Where a tap is clamped at the border, or c's fraction along
// a lies within rounding of a point where the weights' quantisation steps (multiples of
// 2^-(b+1), which covers rounding and truncation; 1/2 for nearest), the taps may weight
// differently: each tap then errs as a sample does. The GPU's distance (tp - tm) / (1/n) *
// spacing rounds at n 2^-22 of itself.
double gradient_error(const BoundContext& k, glm::dvec3 c, double e_pos, glm::dvec3& g) {
    const Volume& vol = k.field.vol;
    g = k.field.gradient(c);
    const glm::dvec3 hi = glm::dvec3(vol.dims - 1);
    const glm::ivec3 i0(glm::floor(c));
    const double step = k.s.render.filter == Filter::Nearest ? 1.0 : k.w_scalar / 2;
    auto at = [&](glm::ivec3 x) {
        return double(voxel(vol, clamp_index(x.x, vol.dims.x), clamp_index(x.y, vol.dims.y), clamp_index(x.z, vol.dims.z)));
    };
    double sq = 0;
    for (int a = 0; a < 3; ++a) {
        glm::dvec3 p = c, m = c;
        p[a] = std::min(c[a] + 1, hi[a]);
        m[a] = std::max(c[a] - 1, 0.0);
        const double own = double(vol.dims[a]) * std::ldexp(1.0, -24) + k.atlas_pos;  // a tap's own position rounding (voxels)
        double err = 0;
        for (const glm::dvec3& tap : {p, m}) {
            const double v = std::abs(k.field.scalar(tap));
            err += 6 * kUlp * v + k.texel_error + k.filter_rounding * (v + cell_range(vol, tap));
        }
        const double frac = c[a] - std::floor(c[a]) - (k.s.render.filter == Filter::Nearest ? 0.5 : 0.0);
        const bool straddles = std::abs(frac / step - std::round(frac / step)) * step <= e_pos + own;
        if (p[a] != c[a] + 1 || m[a] != c[a] - 1 || straddles) {
            for (const glm::dvec3& tap : {p, m}) err += cell_range(vol, tap) * interp_factor(k, tap, e_pos + own);
        } else {
            double lo = INFINITY, top = -INFINITY;
            for (int d = 0; d < 8; ++d) {
                glm::ivec3 q = i0 + glm::ivec3(d & 1, d >> 1 & 1, d >> 2);
                glm::ivec3 qp = q, qm = q;
                qp[a] += 1, qm[a] -= 1;
                const double D = at(qp) - at(qm);
                lo = std::min(lo, D), top = std::max(top, D);
            }
            err += (top - lo) * interp_factor(k, c, e_pos);
            for (const glm::dvec3& tap : {p, m}) err += cell_range(vol, tap) * 3 * own;
        }
        const double dist = (p[a] - m[a]) * vol.spacing[a];
        const double e = dist > 0 ? err / dist + std::abs(g[a]) * (double(vol.dims[a]) * std::ldexp(1.0, -22) + 4 * kUlp) : 0;
        sq += e * e;
    }
    return std::sqrt(sq);
}

struct PixelBound {
    glm::dvec4 bound{0};
    bool flagged = false;
};

// One sample as the reference sees it, with the error bound of its interpolated scalar.
struct Sample {
    double t;
    glm::dvec3 c;   // continuous voxel index
    double v;       // interpolated scalar
    double e_pos;   // float error of its position, in voxels
    double factor;  // interpolation error per unit of cell range (interp_factor)
    double eps_v;   // bound on the GPU's error in v
};

struct Walk {
    const BoundContext& k;
    const Ray& ray;
    double offset, origin_len, smin;

    glm::dvec3 index_at(double t) const {
        const Volume& vol = k.field.vol;
        return glm::clamp(world_to_index(vol, ray.origin + t * ray.dir), glm::dvec3(0), glm::dvec3(vol.dims - 1));
    }
    Sample at(long long i) const { return at_t((double(i) + offset) * k.delta); }
    // The field at ray parameter t (a sample, or where the ray crosses the box).
    Sample at_t(double t) const {
        Sample s;
        s.t = t;
        s.c = index_at(s.t);
        s.e_pos = 8 * kUlp * (origin_len + std::abs(s.t)) / smin + k.atlas_pos;
        s.factor = interp_factor(k, s.c, s.e_pos);
        s.v = k.field.scalar(s.c);
        const double range = cell_range(k.field.vol, s.c);
        s.eps_v = range * s.factor + 4 * kUlp * std::abs(s.v) + k.texel_error + k.filter_rounding * (std::abs(s.v) + range);
        return s;
    }
    double rgba_error(const Sample& s) const {
        double largest = 0, range = cell_range_rgba(k.field, s.c, &largest);
        double stored = k.classified_half ? std::ldexp(largest, -11) + std::ldexp(1.0, -25) : 0;
        return range * s.factor + 2 * kUlp + stored;
    }
};

// A composite sample lit by shade_sample (cpu/field.h), and the bound on its error, from the
// unlit sample's (colour and opacity off by at most e) and the gradient's (off by at most dg, a
// length). The lit colour C (ambient + diffuse x) + a specular x^s grows with C, a and x, and the
// gradient opacity's factor with |g|, so the GPU's sample lies between the formula at the low
// ends and at the high ends: x = cos(theta) with theta the angle between g and the view, and
// the GPU's gradient lies within asin(dg / |g|) of g's direction (plus 16 ulps for the
// normalisation and the ray's own direction). Near x = 1, where the highlight is steepest, x
// then moves only to second order. The GPU's pow is exp2(s log2 x) (Vulkan spec, "Precision and
// Operation of SPIR-V Instructions": log2 absolute error 2^-21, exp2 3 + 2|y| ulps): a relative
// error under (s ln2 + 1) 2^-21 of x^s plus 1.25 2^-23 (|log2 x| x^s is at most 1 / (e s ln2)).
// Where |g| lies within dg of the threshold either side may light the sample, and where the
// opacity is within e of 0 the GPU may skip it (it then adds 0): the range covers both.
glm::dvec4 shaded_sample(const Walk& w, const Sample& x, glm::dvec4 smp, double& e) {
    const BoundContext& k = w.k;
    const Shading& sh = k.s.render.shading;
    glm::dvec3 g;
    const double dg = gradient_error(k, x.c, x.e_pos, g), len = glm::length(g);
    const glm::dvec4 lit = shade_sample(sh, smp, g, w.ray.dir);
    const double a_lo = std::max(0.0, smp.a - e), a_hi = smp.a + e;
    // The factor of the gradient opacity, its range over |g| +- dg.
    auto factor = [&](double l) { return gradient_opacity(sh, std::max(0.0, l)); };
    const double f_lo = factor(len - dg), f_hi = factor(len + dg);
    // The lit form's range for x in [x_lo, x_hi], with the pow's own error.
    double x_lo = 0, x_hi = 1;
    if (len > 0) {
        const double theta = std::acos(std::min(1.0, head_light(g, len, w.ray.dir)));
        const double spread = (dg < len ? std::asin(dg / len) : M_PI / 2) + 16 * kUlp;
        x_lo = std::cos(std::min(M_PI / 2, theta + spread)), x_hi = std::cos(std::max(0.0, theta - spread));
    }
    auto pow_err = [&](double p) { return p * (sh.shininess * std::log(2.0) + 1) * std::ldexp(1.0, -21) + 1.25 * kUlp; };
    const double pow_lo = std::pow(x_lo, sh.shininess), pow_hi = std::pow(x_hi, sh.shininess);
    const double p_lo = std::max(0.0, pow_lo - pow_err(pow_lo)), p_hi = pow_hi + pow_err(pow_hi);
    const bool may_light = len + dg > sh.gradient_threshold, may_not = len - dg <= sh.gradient_threshold;
    double worst = 0;
    for (int ch = 0; ch < 3; ++ch) {
        const double c_lo = std::max(0.0, smp[ch] - e), c_hi = smp[ch] + e;
        double lo = INFINITY, hi = -INFINITY;
        if (may_light) {
            lo = c_lo * (sh.ambient + sh.diffuse * x_lo) + a_lo * sh.specular * p_lo;
            hi = c_hi * (sh.ambient + sh.diffuse * x_hi) + a_hi * sh.specular * p_hi;
        }
        if (may_not) lo = std::min(lo, c_lo), hi = std::max(hi, c_hi);
        lo *= f_lo, hi *= f_hi;
        if (smp.a <= e) lo = 0;
        worst = std::max({worst, lit[ch] - lo + 8 * kUlp * hi, hi - lit[ch] + 8 * kUlp * hi});  // and the GPU's products and sums
    }
    const double a_range = std::max(lit.a - (smp.a <= e ? 0.0 : a_lo * f_lo), a_hi * f_hi - lit.a);
    e = std::max(worst, a_range) + 4 * kUlp;
    return lit;
}

// Front-to-back over to first order: A' = A + (1-A) a, C' = C + (1-A) c, each sample's
// classified value off by at most e.
PixelBound bound_composite(const Walk& w, SampleRange range) {
    const BoundContext& k = w.k;
    const bool pre = k.s.render.pre_classification, et = k.s.render.early_termination;
    const bool pre_int = k.s.render.pre_integrated;
    glm::dvec4 acc{0};
    double dC = 0, dA = 0, et_slack = 0;
    Sample last{};
    // Pre-integration's end pieces: their lengths err by the float error of t and of the box
    // entry and exit (the t_err of bound_pixel, in mm).
    const double dl = 8 * kUlp * (w.origin_len + std::abs((double(range.last) + w.offset) * k.delta) + k.delta);
    auto piece = [&](const Sample& x, double length, glm::dvec4& smp, double& e) {
        const glm::dvec4 d = preint_lookup(k.preint, x.v, x.v);
        smp = end_piece_from(d, length, k.delta);
        e = end_piece_error(d, preint_error(k, x.v, x.eps_v, x.v, x.eps_v), length, dl, k.delta);
        if (k.s.render.shading.composite) smp = shaded_sample(w, x, smp, e);  // lit at its sample
    };
    auto add = [&](const glm::dvec4& smp, double e) {
        double nA = dA * (1 - smp.a) + (1 - acc.a) * e + dA * e + 2 * kUlp;
        double nC = dC + dA * std::max({smp.r, smp.g, smp.b}) + (1 - acc.a) * e + dA * e + 2 * kUlp;
        acc += (1 - acc.a) * smp;
        dA = nA, dC = nC;
    };
    const Interval span = pre_int ? ray_path(w.ray, domain_half_extent(k.s, k.field.vol), k.s.camera.perspective) : Interval{};
    bool stopped = false;
    for (long long i = range.first; i <= range.last; ++i) {
        Sample x = w.at(i);
        if (pre_int && i == range.first) {
            glm::dvec4 smp;
            double e;
            piece(x, x.t - span.t0, smp, e);  // the piece before the first sample, which opens the first segment
            add(smp, e);
            last = x;
            if (et && std::abs(acc.a - kEarlyTerminationAlpha) <= dA) et_slack = 1 - kEarlyTerminationAlpha + dA;
            if (et && acc.a >= kEarlyTerminationAlpha) { stopped = true; break; }
            continue;
        }
        glm::dvec4 smp = pre_int ? preint_lookup(k.preint, last.v, x.v)
                         : pre   ? k.field.rgba(x.c)
                                 : classify(k.s.tf, x.v, Classified::Composite, k.delta);
        double e = pre_int ? preint_error(k, last.v, last.eps_v, x.v, x.eps_v) : pre ? w.rgba_error(x) : classified_error(k, x.v, x.eps_v);
        if (k.s.render.shading.composite) smp = shaded_sample(w, x, smp, e);
        last = x;
        add(smp, e);
        // Near the threshold the GPU may stop a sample earlier or go on: what it adds or leaves
        // out is bounded by the transmittance left, at most 1 - threshold + dA.
        if (et && std::abs(acc.a - kEarlyTerminationAlpha) <= dA) et_slack = 1 - kEarlyTerminationAlpha + dA;
        if (et && acc.a >= kEarlyTerminationAlpha) { stopped = true; break; }
    }
    if (pre_int && !stopped && range.last >= range.first) {
        glm::dvec4 smp;
        double e;
        piece(last, span.t1 - last.t, smp, e);  // the piece after the last sample
        add(smp, e);
    }
    return {glm::dvec4(dC, dC, dC, dA) + et_slack, false};
}

// X-ray: each sample's mu errs by mu_scale * eps_v (post) or by the mu volume's interpolation
// error (pre); the float sum adds 2^-23 of the running total per step.
PixelBound bound_xray(const Walk& w, SampleRange range) {
    const BoundContext& k = w.k;
    const bool pre = k.s.render.pre_classification, pre_int = k.s.render.pre_integrated;
    double L = 0, dL = 0;
    Sample last{};
    const Interval span = pre_int ? ray_path(w.ray, domain_half_extent(k.s, k.field.vol), k.s.camera.perspective) : Interval{};
    for (long long i = range.first; i <= range.last; ++i) {
        Sample x = w.at(i);
        // The mapping's steepest slope (beyond a knee it may be steeper).
        const double slope = std::max(std::abs(k.s.xray.mu_scale), std::isfinite(k.s.xray.knee) ? std::abs(k.s.xray.mu_scale_above) : 0.0);
        if (pre_int) {
            // The end pieces: the mean of mu from the field at the face to the sample's, times a
            // length that errs by dl (as composite's); the mean moves with either end as a
            // segment's does (below), and the face's value errs as a sample's.
            auto piece = [&](const Sample& y, double t_face, double length) {
                const Sample f = w.at_t(t_face);
                const double mean = mu_segment_mean(k.s.xray, f.v, y.v), dl = 8 * kUlp * (w.origin_len + std::abs(y.t) + k.delta);
                const double top = std::max(mu_of(k.s.xray, f.v), mu_of(k.s.xray, y.v)) + slope * (f.eps_v + y.eps_v);
                L += mean * length;
                dL += slope * (f.eps_v + y.eps_v) * length + top * dl + 8 * kUlp * top * length + 2 * kUlp * L;
            };
            if (i == range.first) piece(x, span.t0, x.t - span.t0);
            if (i == range.last) piece(x, span.t1, span.t1 - x.t);
            // The segment's mean mu moves by at most the slope times each end's error (its
            // derivative in either end is (mu(end) - mean) / (b - a), at most the slope); the
            // float pieces round at a few ulps of the largest mu they reach.
            if (i > range.first) {
                const double mean = mu_segment_mean(k.s.xray, last.v, x.v);
                const double top = std::max(mu_of(k.s.xray, last.v), mu_of(k.s.xray, x.v)) + slope * (last.eps_v + x.eps_v);
                L += mean * k.delta;
                dL += (slope * (last.eps_v + x.eps_v) + 8 * kUlp * top) * k.delta + 2 * kUlp * L;
            }
            last = x;
            continue;
        }
        double e = pre ? w.rgba_error(x) : slope * x.eps_v;
        double mu = pre ? k.field.mu_pre(x.c) : mu_of(k.s.xray, x.v);
        L += mu * k.delta;
        dL += (e + 2 * kUlp * mu) * k.delta + 2 * kUlp * L;
    }
    return {{dL, dL + 2 * kUlp, 0, 0}, false};  // I = exp(-L) moves by at most |dL|
}

// MIP: the maximum value moves by at most the largest eps_v. With pre-classification the colour
// is the one at the maximum's sample, and any sample within the errors of the maximum may be the
// GPU's maximum: the bound takes the largest colour difference among them.
PixelBound bound_mip(const Walk& w, SampleRange range) {
    const BoundContext& k = w.k;
    const bool pre = k.s.render.pre_classification;
    std::vector<Sample> samples;
    for (long long i = range.first; i <= range.last; ++i) samples.push_back(w.at(i));
    if (samples.empty()) return {};
    const Sample* best = &samples[0];
    double worst_eps = 0;
    for (const Sample& x : samples) {
        if (x.v > best->v) best = &x;
        worst_eps = std::max(worst_eps, x.eps_v);
    }
    if (!pre) return {glm::dvec4(classified_error(k, best->v, worst_eps)), false};
    glm::dvec4 at_best = k.field.rgba(best->c);
    double e = 0;
    for (const Sample& x : samples)
        if (x.v >= best->v - x.eps_v - best->eps_v) {
            glm::dvec4 d = glm::abs(k.field.rgba(x.c) - at_best);
            e = std::max({e, d.x, d.y, d.z, d.w});
        }
    return {glm::dvec4(e + w.rgba_error(*best)), false};
}

// The shaded colour at the crossing ts, and how far it may move when the crossing moves by dt
// and each gradient tap errs by tap_eps.
PixelBound bound_iso_hit(const Walk& w, double ts, double dt, double tap_eps) {
    const BoundContext& k = w.k;
    const bool pre = k.s.render.pre_classification;
    auto shaded = [&](double tt) {
        glm::dvec3 h = w.index_at(tt);
        glm::dvec3 col = pre ? glm::dvec3(k.field.rgba(h)) : glm::dvec3(classify(k.s.tf, k.s.render.isovalue, Classified::Iso, k.delta));
        return glm::dvec4(shade(k.s.render.shading, col, k.field.gradient(h), w.ray.dir), 1.0);
    };
    PixelBound out;
    glm::dvec4 mid = shaded(ts);
    double spread = std::max(glm::length(shaded(ts - dt) - mid), glm::length(shaded(ts + dt) - mid));
    glm::dvec3 hc = w.index_at(ts);
    glm::dvec3 g = k.field.gradient(hc);
    // Central differences over two voxels: each component errs by at most 2 tap_eps / (2 s);
    // n.l then moves by at most 2|dg|/|g|, and the shading by diffuse + specular * shininess per
    // unit of n.l (7.1 with the defaults).
    double dg = std::sqrt(3.0) * tap_eps / (2 * w.smin), len = glm::length(g);
    out.flagged = len < 4 * dg;  // the normal is not determined
    const Shading& sh = k.s.render.shading;
    double shading = len > 0 ? (sh.diffuse + sh.specular * sh.shininess) * 2 * dg / len : 0;
    double largest = 0, colour = pre ? cell_range_rgba(k.field, hc, &largest) * 3 * k.w_quant : 0;
    if (pre && k.classified_half) colour += std::ldexp(largest, -11) + std::ldexp(1.0, -25);
    out.bound = glm::dvec4(glm::dvec3(spread + shading + colour + 1e-5), 0);
    return out;
}

// Iso: the first pair of samples with prev < iso <= v. A sample within its error of the isovalue
// may lie on the other side on the GPU. Where its two neighbours lie on one side (or it has only
// one), that makes or removes a crossing: flagged. Where they lie on opposite sides, the crossing
// only moves to the neighbouring pair, where it sits at the same sample: continuous, into dt.
PixelBound bound_iso(const Walk& w, SampleRange range) {
    const BoundContext& k = w.k;
    const double iso = k.s.render.isovalue;
    std::vector<Sample> xs;
    long long hit = -1;
    for (long long i = range.first; i <= range.last && (hit < 0 || long(xs.size()) <= hit + 1); ++i) {
        xs.push_back(w.at(i));
        size_t j = xs.size() - 1;
        if (hit < 0 && j > 0 && xs[j - 1].v < iso && xs[j].v >= iso) hit = (long long)j;
    }
    bool flagged = false;
    size_t last = hit < 0 ? xs.size() : std::min(xs.size(), size_t(hit) + 1);
    for (size_t j = 0; j < last; ++j) {
        if (std::abs(xs[j].v - iso) > xs[j].eps_v) continue;
        bool both = j > 0 && j + 1 < xs.size();
        if (!both || (xs[j - 1].v < iso) == (xs[j + 1].v < iso)) flagged = true;
    }
    if (hit < 0) return {glm::dvec4(0), flagged};  // no crossing: both images are empty
    const Sample &prev = xs[size_t(hit) - 1], &x = xs[size_t(hit)];
    double frac = (iso - prev.v) / (x.v - prev.v), ts = x.t - (1 - frac) * k.delta;
    double dt = k.delta * (prev.eps_v + x.eps_v) / std::abs(x.v - prev.v) + 4 * kUlp * std::abs(ts);
    if (std::abs(prev.v - iso) <= prev.eps_v && hit >= 2) {
        const Sample& p2 = xs[size_t(hit) - 2];
        dt += k.delta * (prev.eps_v + p2.eps_v) / std::max(std::abs(prev.v - p2.v), 1e-300);
    }
    if (std::abs(x.v - iso) <= x.eps_v && size_t(hit) + 1 < xs.size()) {
        const Sample& n = xs[size_t(hit) + 1];
        dt += k.delta * (x.eps_v + n.eps_v) / std::max(std::abs(n.v - x.v), 1e-300);
    }
    double tap_eps = 2 * std::max(x.eps_v, prev.eps_v) + cell_range(k.field.vol, w.index_at(ts)) * x.factor;
    PixelBound out = bound_iso_hit(w, ts, std::min(dt, 2 * k.delta), tap_eps);
    out.flagged |= flagged;
    return out;
}

PixelBound bound_pixel(const BoundContext& k, const Ray& ray, double offset) {
    const Volume& vol = k.field.vol;
    // An eye inside the box starts its ray at exactly t = 0 on both sides: no ambiguity there.
    const glm::dvec3 domain = domain_half_extent(k.s, vol);  // volume.domain
    bool starts_at_eye = k.s.camera.perspective && ray_box(ray, domain).t0 < 0;
    Interval iv = ray_path(ray, domain, k.s.camera.perspective);
    if (iv.empty()) return {};
    Walk w{k, ray, offset, glm::length(ray.origin), std::min({vol.spacing.x, vol.spacing.y, vol.spacing.z})};
    // t/delta within rounding of an integer: the GPU may take one sample more or fewer. Its t0 is
    // (+-half - origin)/dir in float, a few roundings of numbers as large as |origin|.
    bool flagged = false;
    double t_err = 8 * kUlp * (w.origin_len + std::abs(iv.t1)) / k.delta;
    double ends[2] = {iv.t0 / k.delta - offset, iv.t1 / k.delta - offset};
    for (int e = starts_at_eye ? 1 : 0; e < 2; ++e) flagged |= std::abs(ends[e] - std::round(ends[e])) <= t_err;
    SampleRange range = ray_samples(ray, domain, k.delta, offset, k.s.camera.perspective);
    PixelBound out;
    switch (k.s.render.mode) {
        case Mode::Composite: out = bound_composite(w, range); break;
        case Mode::Xray: out = bound_xray(w, range); break;
        case Mode::Mip: out = bound_mip(w, range); break;
        case Mode::Iso: out = bound_iso(w, range); break;
    }
    out.flagged |= flagged;
    return out;
}

}  // namespace

ConformanceBound conformance_bound(const Scene& s, const Volume& vol, DevicePrecision precision) {
    const double delta = sample_distance(s, vol);
    const Field field = make_field(s, vol, delta);
    BoundContext k{s, field, delta, std::ldexp(1.0, -precision.subtexel_bits), 8 * std::ldexp(precision.texel_full_scale, -24),
                   precision.classified_half && s.render.pre_classification, {}, {}};
    // render.volume_fetch buffer filters the scalar volume in the shader, with float weights.
    k.w_scalar = precision.scalar_weight_bits > 0 ? std::ldexp(1.0, -precision.scalar_weight_bits) : k.w_quant;
    k.filter_rounding = precision.scalar_weight_bits > 0 ? 8 * kUlp : 0;
    // glsl/bricks.glsl: (o + (p - bB) + 0.5) / A, then the sampler's times A and - 0.5: at most six
    // roundings, each half an ulp of a number below 2^m, m = ceil(log2 A); and where p / B by a
    // float multiply lands one brick off at a face, the clamp to the slot moves p by up to 2 ulps
    // of p (p < n).
    if (precision.atlas_extent > 0) {
        const int n = std::max({vol.dims.x, vol.dims.y, vol.dims.z});
        k.atlas_pos = 3 * std::ldexp(1.0, int(std::ceil(std::log2(double(precision.atlas_extent)))) - 23) +
                      2 * std::ldexp(1.0, int(std::ceil(std::log2(double(n)))) - 23);
    }
    k.table = resample(s.tf, kTransferTableSize, field.kind, delta);
    if (s.render.pre_integrated && s.render.mode == Mode::Composite) k.preint = preint_table(s, vol);
    for (size_t i = 0; i + 1 < k.table.entries.size(); ++i) {
        glm::dvec4 d = glm::abs(glm::dvec4(k.table.entries[i + 1]) - glm::dvec4(k.table.entries[i]));
        k.table_step.push_back(std::max({d.x, d.y, d.z, d.w}));
    }
    ConformanceBound out;
    int W = s.output.width, H = s.output.height;
    out.bound = make_image(W, H, output_channels(s.render.mode));
    out.flags.assign(size_t(W) * H, 0);
    const CameraFrame frame = make_frame(s.camera, vol, W, H);
    parallel_for(size_t(H), [&](size_t row) {
        const int v = int(row);
        for (int u = 0; u < W; ++u) {
            uint32_t pixel = uint32_t(v) * uint32_t(W) + uint32_t(u);
            double offset = s.render.jitter ? jitter_offset(s.render.seed, pixel) : 0.0;
            PixelBound b = bound_pixel(k, pixel_ray(frame, u, v), offset);
            for (size_t c = 0; c < out.bound.channels.size(); ++c) out.bound.at(u, v, int(c)) = float(b.bound[int(c)]);
            out.flags[pixel] = b.flagged;
        }
    });
    return out;
}

}  // namespace sc
