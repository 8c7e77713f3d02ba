// Pre-integrated classification (cpu/preintegration.h): the table's arithmetic against exact
// integrals, the X-ray segment mean, and pre-integrated images against post-classified ones.
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/phantom.h"
#include "cpu/preintegration.h"
#include "cpu/reference/raycast.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;
using json = nlohmann::json;

namespace {

// Entries are stored as floats: half an ulp of numbers up to 1.
constexpr double kStored = 6e-8;

TransferFunction narrow_peak() {
    // Constant colour; opacity 0 up to 95, a triangle peaking at 0.5 at 100, 0 again from 105.
    return {{{0, {0.9, 0.6, 0.3, 0}}, {95, {0.9, 0.6, 0.3, 0}}, {100, {0.9, 0.6, 0.3, 0.5}}, {105, {0.9, 0.6, 0.3, 0}},
             {200, {0.9, 0.6, 0.3, 0}}},
            2.0};
}

// The exact optical depth of a segment of length delta whose value runs linearly from a to b:
// delta / (b - a) times the integral over v of tau(v) = -ln(1 - alpha(v)) / unit, alpha linear
// on each piece of the transfer function: the antiderivative of -ln(1 - p - q v) in closed form.
double exact_depth(const TransferFunction& tf, double a, double b, double delta) {
    double lo = std::min(a, b), hi = std::max(a, b), sum = 0;
    for (size_t k = 0; k + 1 < tf.points.size(); ++k) {
        const double v0 = std::max(lo, tf.points[k].value), v1 = std::min(hi, tf.points[k + 1].value);
        if (v1 <= v0) continue;
        const double a0 = evaluate(tf, v0).a, a1 = evaluate(tf, v1).a;
        // u = 1 - alpha runs linearly from u0 to u1 over [v0, v1]: integral of -ln u dv.
        const double u0 = 1 - a0, u1 = 1 - a1;
        if (std::abs(u1 - u0) < 1e-15) {
            sum += -(v1 - v0) * std::log(u0);
        } else {
            auto F = [](double u) { return u * std::log(u) - u; };
            sum += -(v1 - v0) * (F(u1) - F(u0)) / (u1 - u0);
        }
    }
    return delta / (hi - lo) * sum / tf.opacity_unit_mm;
}

}  // namespace

// A segment of one value is the post-classified sample of length delta: at every node, for a
// table over a CT transfer function's range.
TEST(Preintegration, AConstantSegmentIsThePostClassifiedSample) {
    const TransferFunction tf = tf_preset("ct-bone");
    const double delta = 0.7;
    const PreintTable t = build_preint_table(tf, -1024, 3071, delta, 65, 2);
    for (int i = 0; i < t.n; ++i) {
        const double v = t.lo + i * (t.hi - t.lo) / (t.n - 1);
        const glm::dvec4 want = classify(tf, v, Classified::Composite, delta), got = preint_lookup(t, v, v);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], want[c], kStored) << "value " << v << " channel " << c;
    }
}

// A ramp through the narrow peak, at table nodes (no interpolation): the table's opacity is
// 1 - exp(-D), D the midpoint sum of the optical depth over its M sub-steps of length h. Per
// sub-step the midpoint rule errs by at most h^3 / 24 max|f''| where f(t) = tau(v(t)) is smooth,
// and by |J| h^2 / 8 more where a transfer-function point puts a kink of slope jump J into it.
// With g = dv/dt: f'' = tau''(v) g^2, tau'' = q^2 / (1 - alpha)^2 / unit <= q^2 / 0.25 / unit
// (alpha <= 1/2, q = 0.1 the opacity's slope per unit value), and the slope jumps of tau at 95,
// 100 and 105 are at most 2 q / (1 - alpha) / unit <= 0.4 / unit per unit value. 1 - exp(-x) has slope at most
// 1, and the colour is constant, so each channel errs by at most that bound times its colour.
TEST(Preintegration, ARampThroughANarrowPeakIsIntegratedToTheDerivedBound) {
    const TransferFunction tf = narrow_peak();
    const double delta = 1.5;
    const PreintTable t = build_preint_table(tf, 0, 200, delta, 257, kPreintSubsteps);
    const double cell = 200.0 / 256;
    for (auto [i, j] : {std::pair{115, 141}, {141, 115}, {100, 160}, {127, 129}, {64, 192}, {126, 128}}) {
        const double a = i * cell, b = j * cell;
        const int m = kPreintSubsteps * std::abs(j - i);
        const double h = delta / m, g = std::abs(b - a) / delta;
        const double smooth = m * h * h * h / 24 * (0.1 * 0.1 / 0.25 / tf.opacity_unit_mm) * g * g;
        int kinks = 0;
        for (double p : {95.0, 100.0, 105.0}) kinks += p > std::min(a, b) && p < std::max(a, b);
        const double kink = kinks * (0.4 / tf.opacity_unit_mm) * g * h * h / 8;
        const double alpha = 1 - std::exp(-exact_depth(tf, a, b, delta));
        const glm::dvec4 got = preint_lookup(t, a, b);
        const double bound = smooth + kink + kStored;
        EXPECT_NEAR(got.a, alpha, bound) << a << " to " << b;
        EXPECT_NEAR(got.r, 0.9 * alpha, 0.9 * (smooth + kink) + kStored) << a << " to " << b;
        // The table's node holds what the direct evaluation of its M sub-steps gives.
        const glm::dvec4 direct = preint_segment(tf, a, b, delta, m);
        for (int c = 0; c < 4; ++c) EXPECT_NEAR(got[c], direct[c], 4 * kStored);
    }
    // Through the whole peak: its ends classify to opacity 0, the segment holds the peak's share
    // of its length (exactly 0.0227 here, checked above).
    EXPECT_GT(preint_lookup(t, 64 * cell, 192 * cell).a, 0.02);
}

// X-ray: the mean of mu over a linear segment against a fine midpoint sum of the same integral.
// mu (water-bone from HU, its knee at 0 HU and its zero at -1000) is piecewise linear, so the
// midpoint sum over N cells errs only in the cells holding a kink, by |J| h^2 / 8 each.
TEST(Preintegration, TheXraySegmentMeanIsExact) {
    json j = {{"volume", {{"phantom", "shepp-logan"}}}, {"xray", {{"model", "water-bone"}}}, {"render", {{"mode", "xray"}}}};
    const XrayMapping x = parse_scene(j, "s.json").xray;
    const double slope = std::max(x.mu_scale, x.mu_scale_above);
    for (auto [a, b] : {std::pair{-1200.0, 800.0}, {800.0, -1200.0}, {-500.0, -400.0}, {-1100.0, -1050.0}, {300.0, 300.0}, {-10.0, 20.0}}) {
        const int n = 200000;
        const double h = (b - a) / n;
        double sum = 0;
        for (int k = 0; k < n; ++k) sum += mu_of(x, a + (k + 0.5) * h);
        const double mean = a == b ? mu_of(x, a) : sum / n;
        EXPECT_NEAR(mu_segment_mean(x, a, b), mean, 2 * (2 * slope * h * h / 8) / std::max(std::abs(b - a), 1e-300) + 1e-15)
            << a << " to " << b;
    }
    // A segment of mu linear in value is the trapezoid of its ends.
    EXPECT_NEAR(mu_segment_mean(x, 100, 300), 0.5 * (mu_of(x, 100) + mu_of(x, 300)), 1e-15);
}

// Images: pre-integration converges to the same image as post-classification as the step
// shrinks, and where the transfer function has a narrow peak (0.59 to 0.61) it is closer to the
// converged image at a coarse step than post-classification is (measured at 64 x 64, step 1:
// RMSE 0.055 against 0.105; not a tolerance, the property the method exists for). Skipping
// empty bricks changes no pixel.
TEST(Preintegration, ImagesConvergeAndSkippingChangesNothing) {
    json j = {{"volume", {{"phantom", "marschner-lobb"}, {"size", {41, 41, 41}}}},
              {"transfer_function", {{"points", {{0, 0.2, 0.3, 0.8, 0}, {0.59, 0.2, 0.3, 0.8, 0}, {0.6, 1, 0.8, 0.4, 0.3}, {0.61, 0.8, 0.2, 0.2, 0},
                                                  {1, 0.8, 0.2, 0.2, 0}}}}},
              {"camera", {{"projection", "orthographic"}, {"azimuth_deg", 30}, {"elevation_deg", 20}}},
              {"render", {{"method", "raycast-cpu"}, {"mode", "composite"}, {"early_termination", false}}},
              {"output", {{"width", 48}, {"height", 48}}}};
    const Scene fine = parse_scene(j, "s.json", {"render.step=0.03125"});
    const Volume vol = make_phantom(fine.volume.phantom, fine.volume.size, fine.volume.extent_mm);
    const Image ref = raycast_cpu(fine, vol);
    auto rmse = [&](const Image& img) {
        double s = 0;
        for (size_t i = 0; i < img.pixels.size(); ++i) s += (img.pixels[i] - ref.pixels[i]) * (img.pixels[i] - ref.pixels[i]);
        return std::sqrt(s / double(img.pixels.size()));
    };
    const Image post = raycast_cpu(parse_scene(j, "s.json", {"render.step=1"}), vol);
    const Image pre = raycast_cpu(parse_scene(j, "s.json", {"render.step=1", "render.classification=\"pre-integrated\""}), vol);
    EXPECT_LT(rmse(pre), 0.75 * rmse(post)) << "pre-integrated " << rmse(pre) << ", post " << rmse(post);
    const Image pre_fine = raycast_cpu(parse_scene(j, "s.json", {"render.step=0.125", "render.classification=\"pre-integrated\""}), vol);
    EXPECT_LT(rmse(pre_fine), rmse(pre));
    const Image no_skip = raycast_cpu(
        parse_scene(j, "s.json", {"render.step=1", "render.classification=\"pre-integrated\"", "render.skip_empty=false"}), vol);
    RaycastStats stats;
    raycast_cpu(parse_scene(j, "s.json", {"render.step=1", "render.classification=\"pre-integrated\""}), vol, &stats);
    EXPECT_GT(stats.skipped, 0u);
    EXPECT_EQ(pre.pixels, no_skip.pixels);
}

TEST(Preintegration, BadSettingsAreRefused) {
    json j = {{"volume", {{"phantom", "shepp-logan"}}}, {"render", {{"classification", "pre-integrated"}}}};
    auto refusal = [&](std::vector<std::string> sets) {
        try {
            parse_scene(j, "s.json", sets);
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string("(accepted)");
    };
    EXPECT_EQ(refusal({}), "(accepted)");
    EXPECT_EQ(refusal({"render.mode=\"mip\""}).rfind("s.json: render.classification: pre-integrated: modes composite and xray", 0), 0u);
    EXPECT_EQ(refusal({"render.method=\"fli\""}).rfind("s.json: render.classification: pre-integrated: the ray casters and the slicing", 0), 0u);
    EXPECT_EQ(refusal({"render.method=\"slices-oa2d\""}), "(accepted)");
    EXPECT_EQ(refusal({"render.mode=\"xray\"", "render.integration=\"siddon\""}).rfind("s.json: render.classification: pre-integrated belongs", 0), 0u);
}

// render.preintegration_table sizes the table every path reads (512 unless the scene says), and
// more entries follow the function closer between nodes: a segment whose front value lies
// midway between the two nodes round the peak's foot at 95 (a kink of the transfer function) is
// interpolated across that kink, which bilinear interpolation errs on by O(node spacing), so 16
// times the entries must at least halve the error against the direct evaluation (the check
// fails if the size did not reach the table).
TEST(Preintegration, TheSceneSizesTheTable) {
    json j = {{"volume", {{"phantom", "shepp-logan"}, {"size", {8, 8, 8}}}}, {"render", {{"classification", "pre-integrated"}}}};
    const Scene plain = parse_scene(j, "s.json");
    const Volume vol = make_phantom(plain.volume.phantom, plain.volume.size, plain.volume.extent_mm);
    EXPECT_EQ(preint_table(plain, vol).n, 512);
    const PreintTable t96 = preint_table(parse_scene(j, "s.json", {"render.preintegration_table=96"}), vol);
    EXPECT_EQ(t96.n, 96);
    EXPECT_EQ(t96.entries.size(), size_t(96 * 96));
    const TransferFunction tf = narrow_peak();
    const double delta = 1.0;
    auto error_between_nodes = [&](int n) {
        const PreintTable t = build_preint_table(tf, 0, 200, delta, n);
        const double cell = 200.0 / (n - 1), a = (std::floor(95 / cell) + 0.5) * cell, b = a + 8;
        const glm::dvec4 direct = preint_segment(tf, a, b, delta, 64), got = preint_lookup(t, a, b);
        return std::abs(got.a - direct.a);
    };
    const double coarse = error_between_nodes(65), fine = error_between_nodes(1025);
    EXPECT_GT(coarse, 0);
    EXPECT_LT(fine, coarse / 2) << "65 entries: " << coarse << ", 1025: " << fine;
}
