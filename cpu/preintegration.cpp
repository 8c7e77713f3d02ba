#include "cpu/preintegration.h"
#include "cpu/field.h"
#include "cpu/parallel.h"
#include <algorithm>
#include <chrono>
#include <cmath>

namespace sc {

namespace {

// ln(1 - alpha) of a classified point: a sub-step of length h then has opacity
// 1 - exp(ln(1 - alpha) h / unit), correct_opacity's 1 - (1 - alpha)^(h / unit) with one exp.
double log_transmittance(double alpha) { return alpha >= 1 ? -HUGE_VAL : std::log1p(-std::max(alpha, 0.0)); }

}  // namespace

glm::dvec4 preint_segment(const TransferFunction& tf, double sf, double sb, double delta, int substeps) {
    const double h = delta / substeps;
    glm::dvec4 acc(0);
    for (int m = 0; m < substeps; ++m) {
        const glm::dvec4 c = glm::clamp(evaluate(tf, sf + (m + 0.5) / substeps * (sb - sf)), 0.0, 1.0);
        const double a = c.a >= 1 ? 1.0 : -std::expm1(log_transmittance(c.a) * h / tf.opacity_unit_mm);
        acc += (1 - acc.a) * glm::dvec4(glm::dvec3(c) * a, a);
    }
    return acc;
}

PreintTable build_preint_table(const TransferFunction& tf, double lo, double hi, double delta, int n, int substeps) {
    const auto t0 = std::chrono::steady_clock::now();
    PreintTable t;
    t.n = n, t.lo = lo, t.hi = hi > lo ? hi : lo + 1, t.delta = delta;
    t.entries.resize(size_t(n) * size_t(n));
    const double cell = (t.hi - t.lo) / (n - 1);
    // The sub-steps of segment (i, j), j != i, are the fine cells between fine nodes q i and q j
    // (q sub-steps per table cell, M = q |j - i|): their midpoints, classified once here.
    const int fine = substeps * (n - 1);
    std::vector<double> log_t(static_cast<size_t>(fine));
    std::vector<glm::dvec3> rgb(static_cast<size_t>(fine));
    for (int f = 0; f < fine; ++f) {
        const glm::dvec4 c = glm::clamp(evaluate(tf, t.lo + (f + 0.5) * cell / substeps), 0.0, 1.0);
        log_t[size_t(f)] = log_transmittance(c.a);
        rgb[size_t(f)] = glm::dvec3(c);
    }
    parallel_for(size_t(n), [&](size_t row) {
        const int i = int(row);
        for (int j = 0; j < n; ++j) {
            glm::dvec4 acc(0);
            if (j == i) {
                acc = preint_segment(tf, t.lo + i * cell, t.lo + i * cell, delta, 1);
            } else {
                const int m = substeps * std::abs(j - i), step = j > i ? 1 : -1;
                const double k = delta / m / tf.opacity_unit_mm;
                for (int s = 0, f = j > i ? substeps * i : substeps * i - 1; s < m; ++s, f += step) {
                    const double a = std::isinf(log_t[size_t(f)]) ? 1.0 : -std::expm1(log_t[size_t(f)] * k);
                    acc += (1 - acc.a) * glm::dvec4(rgb[size_t(f)] * a, a);
                }
            }
            t.entries[size_t(i) * size_t(n) + size_t(j)] = glm::vec4(acc);
        }
    });
    t.build_ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    return t;
}

PreintTable preint_table(const Scene& s, const Volume& vol) {
    const ValueRange r = value_range(vol);
    return build_preint_table(s.tf, std::min(s.tf.points.front().value, r.min), std::max(s.tf.points.back().value, r.max),
                              sample_distance(s, vol), s.render.preint_table_size);
}

glm::dvec4 preint_lookup(const PreintTable& t, double front, double back) {
    auto coord = [&](double v, int& i) {
        const double x = std::clamp((v - t.lo) / (t.hi - t.lo), 0.0, 1.0) * (t.n - 1);
        i = std::min(int(x), t.n - 2);
        return x - i;
    };
    int i, j;
    const double wi = coord(front, i), wj = coord(back, j);
    auto e = [&](int a, int b) { return glm::dvec4(t.entries[size_t(a) * size_t(t.n) + size_t(b)]); };
    return (e(i, j) * (1 - wj) + e(i, j + 1) * wj) * (1 - wi) + (e(i + 1, j) * (1 - wj) + e(i + 1, j + 1) * wj) * wi;
}

glm::dvec4 end_piece_from(glm::dvec4 d, double length, double delta) {
    if (!(d.a > 0)) return glm::dvec4(0);
    const double a = d.a >= 1 ? 1.0 : -std::expm1(std::log1p(-d.a) * length / delta);
    return {glm::dvec3(d) * (a / d.a), a};
}

glm::dvec4 end_piece(const Scene& s, const PreintTable* table, double v, double length, double delta, double face) {
    if (s.render.mode == Mode::Xray) return {mu_segment_mean(s.xray, face, v) * length, 0, 0, 0};
    return end_piece_from(preint_lookup(*table, v, v), length, delta);
}

double mu_segment_mean(const XrayMapping& x, double a, double b) {
    if (a > b) std::swap(a, b);
    if (!(b > a)) return mu_of(x, a);
    // Breakpoints of mu: the knee, and where each of its two lines crosses 0.
    double cuts[3];
    int n = 0;
    if (x.knee > a && x.knee < b) cuts[n++] = x.knee;
    if (x.mu_scale != 0) {
        const double z = -x.mu_offset / x.mu_scale;
        if (z > a && z < b && z < x.knee) cuts[n++] = z;
    }
    if (std::isfinite(x.knee) && x.mu_scale_above != 0) {
        const double z = x.knee - (x.mu_scale * x.knee + x.mu_offset) / x.mu_scale_above;
        if (z > a && z < b && z > x.knee) cuts[n++] = z;
    }
    std::sort(cuts, cuts + n);
    double sum = 0, from = a;
    for (int c = 0; c <= n; ++c) {
        const double to = c < n ? cuts[c] : b;
        sum += (to - from) * mu_of(x, 0.5 * (from + to));
        from = to;
    }
    return sum / (b - a);
}

}  // namespace sc
