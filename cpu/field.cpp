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

size_t classified_entries(const Volume& vol) {
    switch (voxel_type(vol)) {
        case VoxelType::Uint8: case VoxelType::Int8: return 256;
        case VoxelType::Uint16: case VoxelType::Int16: return 65536;
        case VoxelType::Float32: break;
    }
    return voxel_count(vol);
}

Field make_field(const Scene& s, const Volume& vol, double delta) {
    Field field{vol, {}, {}, s.render.filter, classified_kind(s.render.mode)};
    if (!s.render.pre_classification) return field;
    const VoxelType t = voxel_type(vol);
    field.by_value = t != VoxelType::Float32;
    const size_t entries = classified_entries(vol);
    if (field.by_value) field.value_base = t == VoxelType::Int8 || t == VoxelType::Int16 ? -int(entries / 2) : 0;
    auto value_of = [&](size_t e) { return field.by_value ? (double(e) + field.value_base) * vol.scale + vol.offset : voxel_value(vol, e); };
    if (s.render.mode == Mode::Xray) {
        field.mu.resize(entries);
        for (size_t e = 0; e < entries; ++e) field.mu[e] = float(mu_of(s.xray, value_of(e)));
    } else {
        field.classified.resize(entries);
        for (size_t e = 0; e < entries; ++e) field.classified[e] = glm::vec4(classify(s.tf, value_of(e), field.kind, delta));
    }
    return field;
}

}  // namespace sc
