#pragma once
// The one renderer whose images are exact: X-ray images of the Shepp-Logan phantom from its
// ellipsoids' chords (cpu/phantom.h), the reference the X-ray sweeps and tests converge to.
#include "cpu/image.h"
#include "cpu/scene.h"

namespace sc {

// The exact X-ray image (L, I) of a Shepp-Logan scene: mu_scale times each pixel ray's exact
// chord integrals within the reconstruction domain, plus mu_offset times its path length there
// (valid while mu stays non-negative, as it does for mu_offset >= 0). render.method "analytic".
Image shepp_logan_xray_image(const Scene& scene);

}  // namespace sc
