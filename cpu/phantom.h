#pragma once
// The built-in analytic volumes of docs/CONVENTIONS.md ("Phantoms").
#include "cpu/volume.h"

namespace sc {

// Kak & Slaney 3D Shepp-Logan head phantom; q in normalised coordinates [-1,1]^3.
double shepp_logan_density(glm::dvec3 q);
// Marschner & Lobb (IEEE Visualization 1994) test signal, q in [-1,1]^3; values in [0,1].
double marschner_lobb_density(glm::dvec3 q);

// Voxel centres span exactly [-extent/2, +extent/2] on each axis, so spacing = extent/(n-1).
Volume make_phantom(const std::string& name, glm::ivec3 dims, double extent_mm);

// Exact integral of the Shepp-Logan density along the segment o + t*d, t in [t0, t1]
// (world mm, d a unit vector): each ellipsoid adds its density times its chord length.
double shepp_logan_line_integral(glm::dvec3 o, glm::dvec3 d, double t0, double t1, double extent_mm);

}  // namespace sc
