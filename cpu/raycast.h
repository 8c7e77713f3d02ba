#pragma once
// The CPU reference ray caster: double-precision accumulation, every mode, filter and
// classification, samples exactly where docs/CONVENTIONS.md puts them. Simple before fast.
#include "cpu/image.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cstdint>

namespace sc {

struct RaycastStats {
    uint64_t samples = 0;  // samples actually taken
};

// Per-pixel flags for comparisons against another implementation: a pixel is ambiguous where a
// perturbation of `value_eps` in a sampled value, or float rounding of the ray parameter, could
// change a discrete decision (which samples lie in the box, where the iso-surface is first
// crossed, where early termination stops, which sample is the maximum).
struct Ambiguity {
    double value_eps = 0;
    double t_rel_eps = 0;  // relative error of t/delta in the other implementation
    std::vector<uint8_t> flags;
};

Image raycast_cpu(const Scene& scene, const Volume& vol, RaycastStats* stats = nullptr, Ambiguity* ambiguity = nullptr);

// Distance between samples in mm: step times the finest spacing.
double sample_distance(const Scene& scene, const Volume& vol);

// The jitter offset in [0, 1) of a pixel, the same integer hash the shader uses.
double jitter_offset(uint32_t seed, uint32_t pixel);

}  // namespace sc
