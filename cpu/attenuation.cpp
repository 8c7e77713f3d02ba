#include "cpu/attenuation.h"
#include "cpu/error.h"
#include <cmath>
#include <iterator>

namespace sc {
namespace {

// J. H. Hubbell and S. M. Seltzer, Tables of X-Ray Mass Attenuation Coefficients, NIST Standard
// Reference Database 126 (Table 4: "Water, Liquid" and "Bone, Cortical (ICRU-44)"), mu/rho with
// coherent scattering, cm^2/g.
struct Row { double kev, water, bone; };
constexpr Row kTable[] = {{40, 0.2683, 0.6655}, {50, 0.2269, 0.4242}, {60, 0.2059, 0.3148}, {80, 0.1837, 0.2229},
                          {100, 0.1707, 0.1855}, {150, 0.1505, 0.1480}};

// Log-log interpolation: between absorption edges mu/rho follows a power of the energy closely.
double interpolate(double kev, double Row::*column, const std::string& where) {
    const Row* end = std::end(kTable);
    if (!(kev >= kTable[0].kev && kev <= (end - 1)->kev))
        fail(where, "must lie in [40, 150] keV, the range of the tabulated coefficients");
    const Row* hi = kTable + 1;
    while (hi < end - 1 && hi->kev < kev) ++hi;
    const Row* lo = hi - 1;
    double w = std::log(kev / lo->kev) / std::log(hi->kev / lo->kev);
    return std::exp((1 - w) * std::log(lo->*column) + w * std::log(hi->*column));
}

}  // namespace

double water_mass_attenuation(double kev, const std::string& where) { return interpolate(kev, &Row::water, where); }
double bone_mass_attenuation(double kev, const std::string& where) { return interpolate(kev, &Row::bone, where); }

XrayMapping xray_model(const std::string& model, double kev, double ct_kev, const std::string& where) {
    // cm^2/g times g/cm^3 is 1/cm; a tenth of it per mm.
    const double mu_water = water_mass_attenuation(kev, where) / 10;
    XrayMapping x;
    x.mu_scale = mu_water / 1000;
    x.mu_offset = mu_water;
    if (model == "water") return x;
    // The CT number of cortical bone at the CT's energy fixes the bone fraction of a voxel above
    // 0 HU; its mu at the DRR's energy then follows from the mixture.
    const double mu_bone = bone_mass_attenuation(kev, where) * kCorticalBoneDensity / 10;
    const double ct_water = water_mass_attenuation(ct_kev, where), ct_bone = bone_mass_attenuation(ct_kev, where) * kCorticalBoneDensity;
    const double hu_bone = 1000 * (ct_bone / ct_water - 1);
    x.knee = 0;
    x.mu_scale_above = (mu_bone - mu_water) / hu_bone;
    return x;
}

}  // namespace sc
