#include "cpu/reference/exact.h"
#include "cpu/field.h"
#include "cpu/filter.h"
#include "cpu/geometry.h"
#include <algorithm>
#include <cmath>
#include <limits>

namespace sc {
namespace {

// Walks the ray's part inside the box through the cells whose faces lie at index j + face on
// each axis (face 0.5: the voxels' own cells; 0: the cells between centres), calling
// segment(ta, tb) for each piece in order. t is in mm along the unit direction.
template <class Segment>
void traverse(const Volume& vol, const Ray& ray, glm::dvec3 half, bool perspective, double face, Segment segment) {
    Interval iv = ray_path(ray, half, perspective);
    if (iv.empty() || iv.t1 <= iv.t0) return;
    const glm::dvec3 p0 = world_to_index(vol, ray.origin), q = ray.dir / vol.spacing;
    const double inf = std::numeric_limits<double>::infinity();
    glm::dvec3 next(inf), step(inf);
    for (int a = 0; a < 3; ++a) {
        if (q[a] == 0) continue;
        // The first face beyond the entry point, in the ray's direction along this axis.
        double c = p0[a] + iv.t0 * q[a] - face;
        double j = q[a] > 0 ? std::floor(c) + 1 : std::ceil(c) - 1;
        next[a] = (j + face - p0[a]) / q[a];
        step[a] = 1 / std::abs(q[a]);
    }
    double t = iv.t0;
    while (t < iv.t1) {
        int a = next.x <= next.y && next.x <= next.z ? 0 : next.y <= next.z ? 1 : 2;
        double tb = std::min(next[a], iv.t1);
        if (tb > t) segment(t, tb);
        t = std::max(t, tb);
        next[a] += step[a];
    }
}

// ∫_0^3 max(0, c0 + c1 x + c2 x² + c3 x³) dx: the cubic's sign changes found in each interval
// where it is monotone (between the roots of its derivative) by bisection to double precision,
// each positive piece integrated exactly.
double positive_integral(double c0, double c1, double c2, double c3) {
    auto g = [&](double x) { return ((c3 * x + c2) * x + c1) * x + c0; };
    auto G = [&](double x) { return (((c3 / 4 * x + c2 / 3) * x + c1 / 2) * x + c0) * x; };
    std::vector<double> cuts = {0.0, 3.0};
    // g' = 3 c3 x² + 2 c2 x + c1.
    double A = 3 * c3, B = 2 * c2, C = c1;
    if (A != 0) {
        double d = B * B - 4 * A * C;
        if (d >= 0) {
            double s = std::sqrt(d);
            for (double r : {(-B - s) / (2 * A), (-B + s) / (2 * A)})
                if (r > 0 && r < 3) cuts.push_back(r);
        }
    } else if (B != 0 && -C / B > 0 && -C / B < 3) {
        cuts.push_back(-C / B);
    }
    std::sort(cuts.begin(), cuts.end());
    std::vector<double> points = {0.0};
    for (size_t i = 0; i + 1 < cuts.size(); ++i) {
        double lo = cuts[i], hi = cuts[i + 1], glo = g(lo), ghi = g(hi);
        if ((glo < 0) != (ghi < 0)) {
            for (int it = 0; it < 200 && hi - lo > 1e-15; ++it) {
                double mid = 0.5 * (lo + hi);
                if ((g(mid) < 0) == (glo < 0)) lo = mid;
                else hi = mid;
            }
            points.push_back(0.5 * (lo + hi));
        }
    }
    points.push_back(3.0);
    double sum = 0;
    for (size_t i = 0; i + 1 < points.size(); ++i)
        if (g(0.5 * (points[i] + points[i + 1])) > 0) sum += G(points[i + 1]) - G(points[i]);
    return sum;
}

}  // namespace

double siddon_integral(const Volume& vol, const XrayMapping& x, const Ray& ray, glm::dvec3 half, bool perspective, uint64_t* cells) {
    double sum = 0;
    uint64_t n = 0;
    const glm::dvec3 p0 = world_to_index(vol, ray.origin), q = ray.dir / vol.spacing;
    auto fetch = [&](int i, int j, int k) { return voxel(vol, i, j, k); };
    traverse(vol, ray, half, perspective, 0.5, [&](double ta, double tb) {
        // The cell is the one its middle lies in; mu is constant over it.
        glm::dvec3 c = p0 + 0.5 * (ta + tb) * q;
        sum += mu_of(x, sample_nearest<double>(fetch, vol.dims, c)) * (tb - ta);
        ++n;
    });
    if (cells) *cells += n;
    return sum;
}

double trilinear_exact_integral(const Volume& vol, const XrayMapping& x, const Ray& ray, glm::dvec3 half, bool perspective, bool pre,
                                uint64_t* cells) {
    double sum = 0;
    uint64_t n = 0;
    const glm::dvec3 p0 = world_to_index(vol, ray.origin), q = ray.dir / vol.spacing;
    auto fetch = [&](int i, int j, int k) { return pre ? mu_of(x, voxel(vol, i, j, k)) : voxel(vol, i, j, k); };
    // Post-classified, the interpolated value f; pre-classified, the interpolated mu.
    auto g = [&](double t) { return sample_trilinear<double>(fetch, vol.dims, glm::clamp(p0 + t * q, glm::dvec3(0), glm::dvec3(vol.dims - 1))); };
    // With a knee (xray.model water-bone), mu(f) = max(0, a f + b) + (a' - a) max(0, f - knee):
    // the models keep a f + b >= 0 at the knee and a' >= 0, so above it the first term is the
    // line and the second turns it to slope a'. Each term is a clipped cubic in the cell.
    const bool knee = !pre && std::isfinite(x.knee);
    traverse(vol, ray, half, perspective, 0.0, [&](double ta, double tb) {
        const double h = tb - ta;
        // The trilinear interpolant is a weighted mean of the cell's eight corners, so where mu is
        // positive at all of them it is positive throughout (no roots to find), and where it is
        // zero or negative at all of them it adds nothing; likewise f against the knee.
        bool positive = pre, none = false, above = false, below = true;
        if (!pre) {
            glm::ivec3 i0 = glm::clamp(glm::ivec3(glm::floor(p0 + 0.5 * (ta + tb) * q)), glm::ivec3(0), glm::max(vol.dims - 2, glm::ivec3(0)));
            double lo = std::numeric_limits<double>::infinity(), hi = -lo, vlo = lo, vhi = hi;
            for (int c = 0; c < 8; ++c) {
                glm::ivec3 i = glm::min(i0 + glm::ivec3(c & 1, (c >> 1) & 1, (c >> 2) & 1), vol.dims - 1);
                double v = voxel(vol, i.x, i.y, i.z), m = x.mu_scale * v + x.mu_offset;
                lo = std::min(lo, m), hi = std::max(hi, m), vlo = std::min(vlo, v), vhi = std::max(vhi, v);
            }
            positive = lo >= 0, none = hi <= 0;
            above = knee && vlo >= x.knee, below = !knee || vhi <= x.knee;
        }
        ++n;
        if (none) return;  // f below the point where a f + b = 0, hence below the knee too
        // Inside one cell the trilinear interpolant along the ray is a cubic: four values at
        // x = 0, 1, 2, 3 (t = ta + x h / 3) fix it; Newton's forward differences give its
        // coefficients in x.
        double y0 = g(ta), y1 = g(ta + h / 3), y2 = g(ta + 2 * h / 3), y3 = g(tb);
        double d1 = y1 - y0, d2 = y2 - 2 * y1 + y0, d3 = y3 - 3 * y2 + 3 * y1 - y0;
        double c3 = d3 / 6, c2 = d2 / 2 - d3 / 2, c1 = d1 - d2 / 2 + d3 / 3, c0 = y0;
        // ∫_0^3 of a cubic, whole (no root inside) or clipped at 0.
        auto whole = [](double e0, double e1, double e2, double e3) { return ((e3 * 81 / 4 + e2 * 9) + e1 * 9 / 2) + e0 * 3; };
        const double a = pre ? 1.0 : x.mu_scale, b = pre ? 0.0 : x.mu_offset;
        double part = positive ? whole(a * c0 + b, a * c1, a * c2, a * c3) : positive_integral(a * c0 + b, a * c1, a * c2, a * c3);
        if (!below) {
            const double k = x.mu_scale_above - x.mu_scale;
            part += k * (above ? whole(c0 - x.knee, c1, c2, c3) : positive_integral(c0 - x.knee, c1, c2, c3));
        }
        // dt = h dx / 3.
        sum += h / 3 * part;
    });
    if (cells) *cells += n;
    return sum;
}

}  // namespace sc
