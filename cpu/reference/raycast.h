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
    uint64_t skipped = 0;  // samples in the box left out as empty space (cpu/empty_space.h)
};

Image raycast_cpu(const Scene& scene, const Volume& vol, RaycastStats* stats = nullptr);

}  // namespace sc
