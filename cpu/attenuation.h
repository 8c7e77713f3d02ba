#pragma once
// xray.model: Hounsfield units to linear attenuation (1/mm) at an effective photon energy
// (docs/CONVENTIONS.md, "X-ray models"), from NIST's tabulated mass attenuation coefficients.
#include "cpu/scene.h"
#include <string>

namespace sc {

// mu/rho (cm^2/g) of liquid water and of ICRU-44 cortical bone at `kev`, 40 to 150 keV,
// interpolated log-log between the table's energies; outside that range, UserError naming `where`.
double water_mass_attenuation(double kev, const std::string& where);
double bone_mass_attenuation(double kev, const std::string& where);
constexpr double kCorticalBoneDensity = 1.92;  // g/cm^3, ICRU Report 44

// "water": mu = mu_water(E) (1 + HU/1000), 0 below -1000 HU. "water-bone": that up to 0 HU, above
// it a water-bone mixture whose bone fraction the CT number gives at the CT's own effective energy
// (the bilinear model of Kinahan et al., Med. Phys. 25(10), 1998, pp. 2046-2053).
XrayMapping xray_model(const std::string& model, double kev, double ct_kev, const std::string& where);

}  // namespace sc
