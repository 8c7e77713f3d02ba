#include "cpu/field.h"
#include <algorithm>

namespace sc {

double sample_distance(const Scene& scene, const Volume& vol) {
    return scene.render.step * std::min({vol.spacing.x, vol.spacing.y, vol.spacing.z});
}

double jitter_offset(uint32_t seed, uint32_t pixel) {
    // A 32-bit integer hash (Wellons' "lowbias32"); 24 bits so the float shader gets the same number.
    uint32_t x = seed * 0x9E3779B9u + pixel;
    x ^= x >> 16; x *= 0x7feb352du; x ^= x >> 15; x *= 0x846ca68bu; x ^= x >> 16;
    return double(x >> 8) / double(1u << 24);
}

Classified classified_kind(Mode m) {
    return m == Mode::Composite ? Classified::Composite : m == Mode::Mip ? Classified::Mip : Classified::Iso;
}

Field make_field(const Scene& s, const Volume& vol, double delta) {
    Field field{vol, {}, {}, s.render.filter, classified_kind(s.render.mode)};
    if (!s.render.pre_classification) return field;
    if (s.render.mode == Mode::Xray) {
        field.mu.resize(vol.data.size());
        for (size_t i = 0; i < vol.data.size(); ++i) field.mu[i] = float(mu_of(s.xray, vol.data[i]));
    } else {
        field.classified.resize(vol.data.size());
        for (size_t i = 0; i < vol.data.size(); ++i) field.classified[i] = glm::vec4(classify(s.tf, vol.data[i], field.kind, delta));
    }
    return field;
}

}  // namespace sc
