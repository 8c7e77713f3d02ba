#pragma once
// The CPU reference ray caster: double-precision accumulation, every mode, filter and
// classification, samples exactly where docs/CONVENTIONS.md puts them. Simple before fast.
#include "cpu/image.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cstdint>
#include <functional>

namespace sc {

struct RaycastStats {
    uint64_t samples = 0;  // samples actually taken
};

Image raycast_cpu(const Scene& scene, const Volume& vol, RaycastStats* stats = nullptr);
// Calls body(row) for every row, the rows shared among all cores.
void parallel_rows(int height, const std::function<void(int row)>& body);

// Distance between samples in mm: step times the finest spacing.
double sample_distance(const Scene& scene, const Volume& vol);

// The classified form a mode samples (see transfer.h).
Classified classified_kind(Mode m);

// The jitter offset in [0, 1) of a pixel, the same integer hash the shader uses.
double jitter_offset(uint32_t seed, uint32_t pixel);

}  // namespace sc
