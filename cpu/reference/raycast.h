#pragma once
// The CPU reference ray caster: double-precision accumulation, every mode, filter and
// classification, samples exactly where docs/CONVENTIONS.md puts them. Simple before fast.
#include "cpu/empty_space.h"
#include "cpu/image.h"
#include "cpu/preintegration.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cstdint>

namespace sc {

struct RaycastStats {
    uint64_t samples = 0;  // samples actually taken
    uint64_t skipped = 0;  // samples in the box left out as empty space (cpu/empty_space.h)
};

// `bricks`: the volume's brick ranges for empty-space skipping (cpu/empty_space.h), kept by a
// caller that renders many frames; without them, and where the scene skips, they are built here.
// `preint` likewise: the scene's pre-integration table (cpu/preintegration.h, preint_table), built
// here where absent.
Image raycast_cpu(const Scene& scene, const Volume& vol, RaycastStats* stats = nullptr, const BrickRanges* bricks = nullptr,
                  const PreintTable* preint = nullptr);

}  // namespace sc
