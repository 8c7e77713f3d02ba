#pragma once
// Transfer functions: piecewise-linear RGBA over the scalar value, opacity per opacity_unit_mm
// of path (docs/CONVENTIONS.md, "Classification and compositing").
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace sc {

struct TfPoint {
    double value;
    glm::dvec4 rgba;  // colour not associated; alpha is the opacity of opacity_unit_mm of path
};

struct TransferFunction {
    std::vector<TfPoint> points;  // sorted by value, at least one
    double opacity_unit_mm = 1.0;
};

// Exact piecewise-linear evaluation; constant beyond the first and last points.
glm::dvec4 evaluate(const TransferFunction& tf, double value);

// Opacity of a path of length delta when alpha is the opacity of `unit` (thesis section 3.2.2,
// eq. for opacity correction): 1 - (1 - alpha)^(delta/unit).
double correct_opacity(double alpha, double delta_mm, double unit_mm);

// What one classified sample holds, by mode. Composite: associated colour and corrected opacity.
// Mip: associated colour and the opacity as given. Iso: colour not associated, opacity 1.
enum class Classified { Composite, Mip, Iso };
glm::dvec4 classify(const TransferFunction& tf, double value, Classified kind, double delta_mm);

// The table the GPU samples with a linear filter: `size` entries, entry i holds classify() at
// value lo + i*(hi - lo)/(size - 1), lo and hi the first and last control points.
// Entries of the table the GPU samples.
constexpr int kTransferTableSize = 4096;

struct TfTable {
    std::vector<glm::vec4> entries;
    double lo = 0, hi = 1;
};
TfTable resample(const TransferFunction& tf, int size, Classified kind, double delta_mm);
// Linear interpolation of a table the way a sampler does it (clamp to edge), in double.
glm::dvec4 lookup(const TfTable& table, double value);

// Presets: "ct-bone", "ct-soft-tissue" (Hounsfield units), "mr" (8-bit MR), "phantom"
// (Shepp-Logan densities), "marschner-lobb". Throws UserError naming transfer_function.preset.
TransferFunction tf_preset(const std::string& name);
std::vector<std::string> tf_preset_names();

}  // namespace sc
