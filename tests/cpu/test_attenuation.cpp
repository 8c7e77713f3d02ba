// xray.model (cpu/attenuation.h): the NIST coefficients, the water model, the water-bone model's
// two lines and the energies it refuses.
#include "cpu/attenuation.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/scene.h"
#include <gtest/gtest.h>
#include <cmath>

using namespace sc;

namespace {

Scene with_xray(const nlohmann::json& xray) {
    return parse_scene({{"volume", {{"phantom", "shepp-logan"}}}, {"render", {{"method", "raycast-cpu"}, {"mode", "xray"}}}, {"xray", xray}}, "s.json");
}

std::string refusal(const nlohmann::json& xray) {
    try {
        with_xray(xray);
    } catch (const UserError& e) {
        return e.what();
    }
    return "(accepted)";
}

}  // namespace

// At the tabulated energies the table's own values; between them, log-log: at 70 keV the
// geometric mean of 60 and 80 keV's weighted by log(70/60) / log(80/60).
TEST(Attenuation, CoefficientsAreNistsAndInterpolateLogLog) {
    EXPECT_DOUBLE_EQ(water_mass_attenuation(60, "e"), 0.2059);
    EXPECT_DOUBLE_EQ(bone_mass_attenuation(40, "e"), 0.6655);
    const double w = std::log(70.0 / 60) / std::log(80.0 / 60);
    EXPECT_NEAR(water_mass_attenuation(70, "e"), std::pow(0.2059, 1 - w) * std::pow(0.1837, w), 1e-15);
    EXPECT_THROW(water_mass_attenuation(39.9, "e"), UserError);
    EXPECT_THROW(bone_mass_attenuation(151, "e"), UserError);
}

TEST(Attenuation, WaterIsMuWaterTimesOnePlusHuOverAThousand) {
    const XrayMapping x = with_xray({{"model", "water"}, {"energy_kev", 60}}).xray;
    EXPECT_NEAR(mu_of(x, 0), 0.02059, 1e-12);    // per mm: 0.2059 cm^2/g times 1 g/cm^3, over 10
    EXPECT_NEAR(mu_of(x, 1000), 0.04118, 1e-12);
    EXPECT_EQ(mu_of(x, -1000), 0.0);
    EXPECT_EQ(mu_of(x, -1300), 0.0);  // air and below clamped at 0
    EXPECT_FALSE(std::isfinite(x.knee));
}

// Bone at the CT's energy has CT number HU_b = 1000 (mu_b / mu_w - 1); the model maps that number
// to bone's mu at the DRR's energy, 0 HU to water's, and keeps water's line below 0 HU. At the
// CT's own energy the two lines are one (the CT number's definition).
TEST(Attenuation, WaterBoneMapsBoneToBoneAtTheDrrEnergy) {
    const XrayMapping x = with_xray({{"model", "water-bone"}, {"energy_kev", 40}, {"ct_energy_kev", 70}}).xray;
    const double hu_bone = 1000 * (bone_mass_attenuation(70, "e") * kCorticalBoneDensity / water_mass_attenuation(70, "e") - 1);
    EXPECT_NEAR(mu_of(x, hu_bone), 0.6655 * 1.92 / 10, 1e-12);
    EXPECT_NEAR(mu_of(x, 0), 0.02683, 1e-12);
    EXPECT_NEAR(mu_of(x, -500), 0.5 * 0.02683, 1e-12);
    EXPECT_GT(x.mu_scale_above, 1.5 * x.mu_scale);  // calcium's photoelectric absorption at 40 keV
    const XrayMapping same = with_xray({{"model", "water-bone"}, {"energy_kev", 70}, {"ct_energy_kev", 70}}).xray;
    EXPECT_NEAR(same.mu_scale_above, same.mu_scale, 1e-15);
}

TEST(Attenuation, TheSceneRefusesWhatDoesNotFit) {
    EXPECT_EQ(refusal({{"model", "water"}, {"mu_scale", 0.01}}).rfind("s.json: xray.mu_scale: xray.model water sets mu", 0), 0u);
    EXPECT_EQ(refusal({{"model", "water"}, {"energy_kev", 30}}), "s.json: xray.energy_kev: must lie in [40, 150] keV, the range of the tabulated coefficients");
    EXPECT_EQ(refusal({{"model", "water-bone"}, {"ct_energy_kev", 200}}).rfind("s.json: xray.ct_energy_kev: must lie in", 0), 0u);
    EXPECT_EQ(refusal({{"model", "water"}, {"ct_energy_kev", 70}}), "s.json: xray.ct_energy_kev: belongs to xray.model water-bone");
    EXPECT_EQ(refusal({{"energy_kev", 70}}), "s.json: xray.energy_kev: belongs to xray.model water or water-bone");
    EXPECT_EQ(refusal({{"model", "bone"}}).rfind("s.json: xray.model: 'bone' is not one of", 0), 0u);
}
