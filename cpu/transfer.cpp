#include "cpu/transfer.h"
#include "cpu/error.h"
#include <algorithm>
#include <cmath>

namespace sc {

glm::dvec4 evaluate(const TransferFunction& tf, double value) {
    const auto& p = tf.points;
    if (value <= p.front().value) return p.front().rgba;
    if (value >= p.back().value) return p.back().rgba;
    auto hi = std::upper_bound(p.begin(), p.end(), value, [](double v, const TfPoint& q) { return v < q.value; });
    auto lo = hi - 1;
    double w = (value - lo->value) / (hi->value - lo->value);
    return lo->rgba + w * (hi->rgba - lo->rgba);
}

double correct_opacity(double alpha, double delta_mm, double unit_mm) {
    alpha = std::clamp(alpha, 0.0, 1.0);
    if (alpha >= 1.0) return 1.0;
    return 1.0 - std::pow(1.0 - alpha, delta_mm / unit_mm);
}

glm::dvec4 classify(const TransferFunction& tf, double value, Classified kind, double delta_mm) {
    glm::dvec4 c = glm::clamp(evaluate(tf, value), 0.0, 1.0);
    switch (kind) {
        case Classified::Composite: {
            double a = correct_opacity(c.a, delta_mm, tf.opacity_unit_mm);
            return {glm::dvec3(c) * a, a};
        }
        case Classified::Mip: return {glm::dvec3(c) * c.a, c.a};
        case Classified::Iso: return {glm::dvec3(c), 1.0};
    }
    return c;
}

TfTable resample(const TransferFunction& tf, int size, Classified kind, double delta_mm) {
    TfTable t;
    t.lo = tf.points.front().value;
    t.hi = tf.points.back().value;
    if (t.hi <= t.lo) t.hi = t.lo + 1.0;  // a single point: a constant table
    t.entries.resize(size_t(size));
    for (int i = 0; i < size; ++i)
        t.entries[size_t(i)] = glm::vec4(classify(tf, t.lo + i * (t.hi - t.lo) / (size - 1), kind, delta_mm));
    return t;
}

glm::dvec4 lookup(const TfTable& table, double value) {
    double x = std::clamp((value - table.lo) / (table.hi - table.lo), 0.0, 1.0) * double(table.entries.size() - 1);
    size_t i = std::min(size_t(x), table.entries.size() - 2);
    double w = x - double(i);
    return glm::dvec4(table.entries[i]) * (1 - w) + glm::dvec4(table.entries[i + 1]) * w;
}

namespace {
TransferFunction make(std::vector<TfPoint> pts, double unit = 1.0) { return {std::move(pts), unit}; }
}  // namespace

TransferFunction tf_preset(const std::string& name) {
    if (name == "ct-bone")
        return make({{-1000, {0, 0, 0, 0}}, {150, {0.8, 0.5, 0.3, 0}}, {300, {0.95, 0.85, 0.7, 0.3}},
                     {1000, {1, 1, 0.95, 0.8}}, {3000, {1, 1, 1, 0.9}}});
    if (name == "ct-soft-tissue")
        return make({{-1000, {0, 0, 0, 0}}, {-150, {0.6, 0.3, 0.2, 0}}, {40, {0.9, 0.5, 0.4, 0.08}},
                     {200, {1, 0.8, 0.7, 0.2}}, {1000, {1, 1, 1, 0.6}}, {3000, {1, 1, 1, 0.6}}});
    if (name == "mr")
        return make({{0, {0, 0, 0, 0}}, {40, {0.3, 0.3, 0.4, 0}}, {100, {0.8, 0.7, 0.6, 0.05}},
                     {200, {1, 0.95, 0.9, 0.3}}, {255, {1, 1, 1, 0.5}}});
    if (name == "phantom")  // interior 1.02 nearly clear, ventricles (1.00) faint blue, lesions (1.03-1.04) orange, skull (2) white
        return make({{0, {0, 0, 0, 0}}, {0.98, {0.2, 0.4, 1.0, 0}}, {1.0, {0.2, 0.4, 1.0, 0.004}}, {1.022, {0.8, 0.8, 0.8, 0.0005}},
                     {1.028, {1.0, 0.6, 0.2, 0.05}}, {1.045, {1.0, 0.5, 0.1, 0.3}}, {1.06, {1, 1, 1, 0}}, {1.9, {1, 1, 1, 0}},
                     {2.0, {1, 1, 1, 0.05}}});
    if (name == "marschner-lobb")
        return make({{0, {0, 0, 0, 0}}, {0.4, {0.2, 0.3, 0.8, 0}}, {0.5, {1, 0.8, 0.4, 0.5}}, {0.6, {0.8, 0.2, 0.2, 0}},
                     {1, {0, 0, 0, 0}}});
    fail("transfer_function.preset", "unknown preset '" + name + "' (ct-bone, ct-soft-tissue, mr, phantom, marschner-lobb)");
}

std::vector<std::string> tf_preset_names() { return {"ct-bone", "ct-soft-tissue", "mr", "phantom", "marschner-lobb"}; }

}  // namespace sc
