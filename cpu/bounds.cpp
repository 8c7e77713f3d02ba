// Per-pixel error bounds for comparing a GPU path with the CPU reference.
//
// Per sample, the GPU's interpolated value differs from the reference's exact one by
//   eps_v = R * (3 * 2^-b + 3 * e_pos) + 4 * 2^-24 * |v|
// where R is the range of the 8 voxels around the sample (the interpolant's change across the
// cell bounds each partial derivative), 2^-b the weight quantisation of a sampler with b
// subtexel bits (Vulkan spec, "Texel Filtering": weights have b fractional bits), e_pos the
// float error of the sample position in voxels, and the last term float rounding of the result.
// Those errors then travel through classification and compositing to first order, with every
// factor bounded from the values the reference actually saw along the ray.
#include "cpu/bounds.h"
#include "cpu/camera.h"
#include "cpu/field.h"
#include "cpu/geometry.h"
#include "cpu/raycast.h"
#include <cmath>

namespace sc {
namespace {

constexpr double kUlp = 1.0 / (1 << 23);  // float relative rounding (2^-23 covers both directions)

struct Context {
    const Scene& s;
    const Field& field;
    double delta, w_quant;
    TfTable table;
    double table_slope;  // max |entry_{i+1} - entry_i| per unit value, over all channels
};

// Range of the 8 cell corners around c, of the scalar volume.
double cell_range(const Volume& v, glm::dvec3 c) {
    glm::ivec3 i0(glm::floor(c));
    double lo = INFINITY, hi = -INFINITY;
    for (int d = 0; d < 8; ++d) {
        float x = voxel(v, clamp_index(i0.x + (d & 1), v.dims.x), clamp_index(i0.y + (d >> 1 & 1), v.dims.y),
                        clamp_index(i0.z + (d >> 2), v.dims.z));
        lo = std::min(lo, double(x)), hi = std::max(hi, double(x));
    }
    return hi - lo;
}

// The same for the pre-classified copy, the largest range over the four channels.
double cell_range_rgba(const Field& f, glm::dvec3 c) {
    glm::ivec3 i0(glm::floor(c));
    glm::dvec4 lo(INFINITY), hi(-INFINITY);
    for (int d = 0; d < 8; ++d) {
        size_t i = voxel_index(f.vol, clamp_index(i0.x + (d & 1), f.vol.dims.x), clamp_index(i0.y + (d >> 1 & 1), f.vol.dims.y),
                               clamp_index(i0.z + (d >> 2), f.vol.dims.z));
        glm::dvec4 x = f.mu.empty() ? glm::dvec4(f.classified[i]) : glm::dvec4(f.mu[i], 0, 0, 0);
        lo = glm::min(lo, x), hi = glm::max(hi, x);
    }
    glm::dvec4 r = hi - lo;
    return std::max(std::max(r.x, r.y), std::max(r.z, r.w));
}

// Interpolation error, as a fraction of the cell's range: weight quantisation on 3 axes plus
// position error. Nearest picks a voxel exactly unless the position lies within rounding of a
// face between two voxels; then it may pick either, an error of up to the cell's range.
double interp_factor(const Context& k, glm::dvec3 c, double e_pos) {
    if (k.s.render.filter == Filter::Nearest) {
        for (int a = 0; a < 3; ++a)
            if (std::abs(c[a] - std::floor(c[a]) - 0.5) <= e_pos) return 1.0;
        return 0;
    }
    return 3 * k.w_quant + 3 * e_pos;
}

// Error of the classified sample of value v whose own error is eps_v (post-classification):
// table slope times eps_v, the table's own resampling error, and the table lookup's weight quantisation.
double classified_error(const Context& k, double v, double eps_v) {
    glm::dvec4 exact = classify(k.s.tf, v, k.field.kind, k.delta), approx = lookup(k.table, v);
    glm::dvec4 d = glm::abs(exact - approx);
    double table_err = std::max(std::max(d.x, d.y), std::max(d.z, d.w));
    double cell = (k.table.hi - k.table.lo) / double(k.table.entries.size() - 1);
    return k.table_slope * eps_v + table_err + k.w_quant * k.table_slope * cell + 2 * kUlp;
}

struct PixelBound {
    glm::dvec4 bound{0};
    bool flagged = false;
};

PixelBound bound_pixel(const Context& k, const Ray& ray, double offset) {
    const Scene& s = k.s;
    const Volume& vol = k.field.vol;
    PixelBound out;
    Interval iv = ray_box(ray, half_extent(vol));
    if (s.camera.perspective) iv.t0 = std::max(iv.t0, 0.0);
    if (iv.empty()) return out;
    const double smin = std::min({vol.spacing.x, vol.spacing.y, vol.spacing.z});
    // t0/delta within rounding of an integer: the GPU may take one sample more or less. Its t0 is
    // (+-half - origin)/dir in float, a few roundings of numbers as large as |origin|.
    double t_err = 8 * kUlp * (glm::length(ray.origin) + std::abs(iv.t1)) / k.delta;
    for (double t : {iv.t0 / k.delta - offset, iv.t1 / k.delta - offset})
        out.flagged |= std::abs(t - std::round(t)) <= t_err;
    SampleRange range = sample_range(iv, k.delta, offset);
    const bool pre = s.render.pre_classification;
    glm::dvec4 acc{0};
    double dC = 0, dA = 0, dL = 0, et_slack = 0, best = -INFINITY, best_eps = 0, prev = 0, prev_eps = 0, prev2 = 0, prev2_eps = 0;
    glm::dvec3 best_c{0};
    struct Candidate { double v, eps; glm::dvec3 c; };
    std::vector<Candidate> candidates;
    for (long long i = range.first; i <= range.last; ++i) {
        double t = (double(i) + offset) * k.delta;
        glm::dvec3 c = glm::clamp(world_to_index(vol, ray.origin + t * ray.dir), glm::dvec3(0), glm::dvec3(vol.dims - 1));
        double e_pos = 8 * kUlp * (glm::length(ray.origin) + std::abs(t)) / smin;
        double factor = interp_factor(k, c, e_pos);
        double v = k.field.scalar(c);
        double eps_v = cell_range(vol, c) * factor + 4 * kUlp * std::abs(v);
        switch (s.render.mode) {
            case Mode::Composite: {
                glm::dvec4 smp = pre ? k.field.rgba(c) : classify(s.tf, v, Classified::Composite, k.delta);
                double e = pre ? cell_range_rgba(k.field, c) * factor + 2 * kUlp : classified_error(k, v, eps_v);
                // Front-to-back over, first order: A' = A + (1-A) a, C' = C + (1-A) c.
                double nA = dA * (1 - smp.a) + (1 - acc.a) * e + dA * e + 2 * kUlp;
                double nC = dC + dA * std::max({smp.r, smp.g, smp.b}) + (1 - acc.a) * e + dA * e + 2 * kUlp;
                acc += (1 - acc.a) * smp;
                dA = nA, dC = nC;
                if (s.render.early_termination && std::abs(acc.a - kEarlyTerminationAlpha) <= dA) {
                    // The GPU may stop a sample earlier or go on: what it adds or leaves out is
                    // bounded by the transmittance left, at most 1 - threshold + dA.
                    et_slack = 1 - kEarlyTerminationAlpha + dA;
                }
                if (s.render.early_termination && acc.a >= kEarlyTerminationAlpha) i = range.last;
                break;
            }
            case Mode::Xray: {
                double e = pre ? cell_range_rgba(k.field, c) * factor : std::abs(s.xray.mu_scale) * eps_v;
                double mu = pre ? k.field.mu_pre(c) : mu_of(s.xray, v);
                acc.x += mu * k.delta;
                dL += (e + 2 * kUlp * mu) * k.delta + 2 * kUlp * acc.x;  // the sample, then the float sum
                break;
            }
            case Mode::Mip:
                candidates.push_back({v, eps_v, c});
                if (v > best) best = v, best_eps = eps_v, best_c = c;
                break;
            case Mode::Iso: {
                double iso = s.render.isovalue;
                bool crossing = i > range.first && (prev < iso) != (v < iso);
                // A sample within its error of the isovalue whose neighbours lie on one side (a
                // touch) may give the GPU a crossing the reference lacks, or the reverse. Within
                // a real crossing it only moves the crossing point continuously (bounded below).
                if (i > range.first + 1 && std::abs(prev - iso) <= prev_eps && (prev2 < iso) == (prev < iso) &&
                    (prev < iso) == (v < iso))
                    out.flagged = true;
                if (crossing) {
                    // The crossing t* = t_prev + delta (iso - prev)/(v - prev) moves by at most dt; where
                    // an end sample is within its error of iso, the GPU may use the neighbouring pair.
                    double w = (iso - prev) / (v - prev), ts = t - (1 - w) * k.delta;
                    double dt = k.delta * (prev_eps + eps_v) / std::abs(v - prev) + 4 * kUlp * std::abs(ts);
                    if (std::abs(prev - iso) <= prev_eps)
                        dt += i > range.first + 1 ? k.delta * (prev_eps + prev2_eps) / std::max(std::abs(prev - prev2), 1e-300) : k.delta;
                    if (std::abs(v - iso) <= eps_v) {
                        if (i < range.last) {
                            glm::dvec3 cn = glm::clamp(world_to_index(vol, ray.origin + (t + k.delta) * ray.dir), glm::dvec3(0), glm::dvec3(vol.dims - 1));
                            double vn = k.field.scalar(cn), en = cell_range(vol, cn) * factor + 4 * kUlp * std::abs(vn);
                            if ((vn < iso) == (v < iso)) out.flagged = true;  // the GPU may see no crossing here at all
                            dt += k.delta * (eps_v + en) / std::max(std::abs(vn - v), 1e-300);
                        } else {
                            out.flagged = true;
                        }
                    }
                    dt = std::min(dt, 2 * k.delta);
                    auto shaded = [&](double tt) {
                        glm::dvec3 h = glm::clamp(world_to_index(vol, ray.origin + tt * ray.dir), glm::dvec3(0), glm::dvec3(vol.dims - 1));
                        glm::dvec3 col = pre ? glm::dvec3(k.field.rgba(h)) : glm::dvec3(classify(s.tf, iso, Classified::Iso, k.delta));
                        return glm::dvec4(shade(col, k.field.gradient(h), ray.dir), 1.0);
                    };
                    glm::dvec4 mid = shaded(ts);
                    double spread = std::max(glm::length(shaded(ts - dt) - mid), glm::length(shaded(ts + dt) - mid));
                    glm::dvec3 hc = glm::clamp(world_to_index(vol, ray.origin + ts * ray.dir), glm::dvec3(0), glm::dvec3(vol.dims - 1));
                    glm::dvec3 g = k.field.gradient(hc);
                    // Each gradient tap errs by eps at most, over two voxels' distance; n.l moves by
                    // at most 2|dg|/|g| and the shading by 0.7 + 0.2*32 = 7.1 per unit of n.l.
                    double tap_eps = 2 * std::max(eps_v, prev_eps) + cell_range(vol, hc) * factor;
                    double dg = std::sqrt(3.0) * tap_eps / (2 * smin);
                    double len = glm::length(g);
                    if (len < 4 * dg) out.flagged = true;  // the normal is not determined
                    double shading = len > 0 ? 7.1 * 2 * dg / len : 0;
                    double colour = pre ? cell_range_rgba(k.field, hc) * factor : 0;
                    out.bound = glm::dvec4(glm::dvec3(spread + shading + colour + 1e-5), 0);
                    return out;
                }
                prev2 = prev, prev2_eps = prev_eps, prev = v, prev_eps = eps_v;
                break;
            }
        }
    }
    switch (s.render.mode) {
        case Mode::Composite: out.bound = glm::dvec4(dC, dC, dC, dA) + et_slack; break;
        case Mode::Xray: out.bound = {dL, dL + 2 * kUlp, 0, 0}; break;
        case Mode::Mip: {
            if (candidates.empty()) break;
            // Any sample within the error of the maximum may be the GPU's maximum.
            double e = 0;
            glm::dvec4 at_best = pre ? k.field.rgba(best_c) : classify(s.tf, best, Classified::Mip, k.delta);
            double worst_eps = 0;
            for (const Candidate& cand : candidates) {
                worst_eps = std::max(worst_eps, cand.eps);
                if (pre && cand.v >= best - cand.eps - best_eps) {
                    glm::dvec4 d = glm::abs(k.field.rgba(cand.c) - at_best);
                    e = std::max({e, d.x, d.y, d.z, d.w});
                }
            }
            e += pre ? cell_range_rgba(k.field, best_c) * (3 * k.w_quant) + 2 * kUlp : classified_error(k, best, worst_eps);
            out.bound = glm::dvec4(e);
            break;
        }
        case Mode::Iso: break;  // no crossing: both images are empty
    }
    return out;
}

}  // namespace

ConformanceBound conformance_bound(const Scene& s, const Volume& vol, DevicePrecision precision) {
    const double delta = sample_distance(s, vol);
    const Field field = make_field(s, vol, delta);
    Context k{s, field, delta, std::ldexp(1.0, -precision.subtexel_bits), {}, 0};
    k.table = resample(s.tf, kTransferTableSize, field.kind, delta);
    double cell = (k.table.hi - k.table.lo) / double(k.table.entries.size() - 1);
    for (size_t i = 0; i + 1 < k.table.entries.size(); ++i) {
        glm::dvec4 d = glm::abs(glm::dvec4(k.table.entries[i + 1]) - glm::dvec4(k.table.entries[i]));
        k.table_slope = std::max({k.table_slope, d.x / cell, d.y / cell, d.z / cell, d.w / cell});
    }
    ConformanceBound out;
    int W = s.output.width, H = s.output.height;
    out.bound = make_image(W, H, s.render.mode == Mode::Xray ? std::vector<std::string>{"L", "I"}
                                                             : std::vector<std::string>{"R", "G", "B", "A"});
    out.flags.assign(size_t(W) * H, 0);
    const CameraFrame frame = make_frame(s.camera, vol, W, H);
    parallel_rows(H, [&](int v) {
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
