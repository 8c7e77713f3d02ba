#pragma once
// Rendering X-ray images from the fragmented-line database (thesis section 4.2.3).
#include "cpu/fli/fli.h"
#include "cpu/image.h"

namespace sc {

struct FliRenderStats {
    uint64_t lookups = 0;  // interpolated block lookups, the work of the method
};

// The xray image (L, I) of the scene's camera. A ray's path through the reconstruction domain,
// [t0, t1], is split into equal segments no longer than delta (render.step); each segment's
// length times the mean mu the database gives at its midpoint, in the ray's direction, adds to
// L (docs/FLI.md, "Normalisation"). With position_filter bilinear-major-axis the segments are
// instead centred where the ray crosses the planes of block centres along its major axis.
Image render_fli(const Scene& scene, const FliDatabase& db, FliRenderStats* stats = nullptr);

}  // namespace sc
