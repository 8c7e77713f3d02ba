#pragma once
// Pre-integrated classification (Engel, Kraus & Ertl, "High-quality pre-integrated volume
// rendering using hardware-accelerated pixel shading", Graphics Hardware 2001; the thesis's
// reference [22]): the ray between two consecutive samples is a segment of length delta along
// which the value runs linearly from the front sample's sf to the back one's sb, and what the
// segment adds is the integral of the transfer function along it, attenuation inside it included,
// looked up instead of classifying the samples one by one (docs/CONVENTIONS.md, "Pre-integration").
#include "cpu/scene.h"
#include "cpu/transfer.h"
#include "cpu/volume.h"
#include <glm/glm.hpp>
#include <vector>

namespace sc {

// Sub-steps per table cell a segment's value crosses (the entries per axis are the scene's
// render.preintegration_table, 512 unless it says otherwise).
constexpr int kPreintSubsteps = 2;

// The composite table: entry (i, j) is the associated colour and opacity of a segment of length
// delta from value v_i to v_j, v_i = lo + i (hi - lo) / (n - 1). It is the front-to-back composite
// of q |j - i| sub-steps (at least 1), each classified at its midpoint value and corrected to its
// length delta / M (the midpoint rule for the optical depth: the opacity is exactly 1 - exp(-M(tau)),
// M(tau) the midpoint sum of the extinction tau(v) = -ln(1 - alpha(v)) / opacity_unit_mm).
// A segment of constant value is exactly the post-classified sample of length delta.
struct PreintTable {
    int n = 0;
    double lo = 0, hi = 1, delta = 0;
    std::vector<glm::vec4> entries;  // row-major: entries[i * n + j], i the front value's index
    double build_ms = 0;
};

// The table over [lo, hi]: the transfer function's points and the volume's value range together
// (a segment must not be clamped where the volume leaves the function's range), for sample
// distance delta, n entries per axis. Built on every core.
PreintTable build_preint_table(const TransferFunction& tf, double lo, double hi, double delta, int n, int substeps = kPreintSubsteps);

// The scene's table: its transfer function over its points' values and the volume's value range
// together, for its sample distance, at its table size.
PreintTable preint_table(const Scene& s, const Volume& vol);

// Bilinear in (front, back), clamped to the table's range, in double: what the shader does in float.
glm::dvec4 preint_lookup(const PreintTable& t, double front, double back);

// The entry a direct evaluation gives (what the table holds at nodes), for M sub-steps of a
// segment of length delta from sf to sb: the tests' handle on the table's arithmetic.
glm::dvec4 preint_segment(const TransferFunction& tf, double sf, double sb, double delta, int substeps);

// The pieces of a ray between the box face and its first sample, and between its last sample and
// the face (shorter than delta). Composite holds the sample's value, as a constant segment of its
// own length (the table is for segments of length delta): from the table's diagonal (the
// post-classified sample of length delta, opacity a) the piece has opacity 1 - (1 - a)^(length /
// delta) and the same colour per opacity, so both ray casters derive it alike. X-ray runs
// linearly from the field's value at the box face, `face`, to the sample's (exact for a linear piece).
glm::dvec4 end_piece(const Scene& s, const PreintTable* table, double v, double length, double delta, double face);
// The same from a diagonal entry d (the bounds vary d and the length).
glm::dvec4 end_piece_from(glm::dvec4 d, double length, double delta);

// X-ray: the exact mean of mu over values running linearly from a to b, mu the piecewise-linear
// mapping of cpu/field.h (clamped at 0, bent at the knee): on each piece between its breakpoints
// mu is linear, so the piece's mean is mu at its middle. The segment adds delta times this.
double mu_segment_mean(const XrayMapping& x, double a, double b);

}  // namespace sc
