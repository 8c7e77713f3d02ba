#pragma once
// Precomputation of the fragmented-line database (thesis section 4.2.1), on all cores.
#include "cpu/fli/fli.h"
#include <atomic>
#include <functional>

namespace sc {

// Called about twice a second from the calling thread with blocks done and the total.
using FliProgress = std::function<void(size_t done, size_t total)>;

// Builds the database; `stop` set (by a signal handler) ends it early with a UserError.
// Along each chord mu is sampled at midpoints at most `sample_spacing_voxels` apart.
FliDatabase build_fli(const Volume& vol, const XrayMapping& xray, const FliParams& params, const FliProgress& progress,
                      const std::atomic<bool>* stop, double sample_spacing_voxels = 0.25);

// The chord integral of one block and direction: mean mu along the line through the centre of
// the block's part inside the reconstruction domain (the block itself, away from the border).
double fli_chord_mean(const Volume& vol, const XrayMapping& xray, Filter filter, const FliParams& params, glm::ivec3 block,
                      glm::dvec3 dir, double sample_spacing_voxels);

}  // namespace sc
