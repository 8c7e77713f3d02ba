// Voxels in their own type (docs/FORMATS.md, "Voxel types"): what goes to the device maps back to
// each stored value within the bound the conformance tests use, and the per-value classified
// tables give exactly the numbers of a per-voxel copy.
#include "cpu/field.h"
#include "cpu/scene.h"
#include "renderer/volume_textures.h"
#include <gtest/gtest.h>
#include <cmath>
#include <cstring>
#include <limits>

using namespace sc;

namespace {

template <class T>
Volume ramp_volume(std::vector<T> values, double scale = 1, double offset = 0) {
    Volume v;
    v.dims = {int(values.size()), 1, 1};
    v.voxels = std::move(values);
    v.scale = scale, v.offset = offset;
    return v;
}

// The texel as the shader reads it (UNORM: c / (2^16 - 1), rounded to float), mapped back as
// glsl/raycast.comp's scalar_at does, in float.
double shader_value(const ScalarFormat& f, const std::vector<uint8_t>& texels, size_t i) {
    float t;
    if (f.format == VK_FORMAT_R32_SFLOAT) std::memcpy(&t, &texels[i * 4], 4);
    else if (f.texel_bytes == 2) {
        uint16_t c;
        std::memcpy(&c, &texels[i * 2], 2);
        t = float(c) / 65535.0f;
    } else {
        t = float(texels[i]) / 255.0f;
    }
    return double(t * float(f.scale) + float(f.offset));
}

}  // namespace

TEST(VoxelTypes, DeviceTexelsMapBackToEveryStoredValue) {
    Context ctx;
    create_context(ctx, -1, true);
    using L8 = std::numeric_limits<int8_t>;
    using L16 = std::numeric_limits<int16_t>;
    const Volume cases[] = {ramp_volume<uint8_t>({0, 1, 127, 128, 254, 255}),
                            ramp_volume<int8_t>({L8::min(), -1, 0, 1, L8::max()}),
                            ramp_volume<uint16_t>({0, 1, 1000, 32768, 65534, 65535}),
                            ramp_volume<int16_t>({L16::min(), -1024, -1, 0, 1, 3071, L16::max()}),
                            ramp_volume<int16_t>({-1024, 0, 3071}, 0.5, -7.25),  // NIfTI slope and intercept
                            ramp_volume<float>({-3.5f, 0.0f, 1e-3f, 1234.5f})};
    for (const Volume& vol : cases) {
        const ScalarFormat f = scalar_format(ctx, vol);
        const size_t n = voxel_count(vol);
        std::vector<uint8_t> texels(n * f.texel_bytes);
        scalar_texels(vol, f, texels.data(), n, [](size_t i) { return i; });
        // The bound of cpu/reference/bounds.cpp: 8 * 2^-24 of the texel's value span for UNORM,
        // one float rounding of the value for float texels.
        const double F = f.format == VK_FORMAT_R32_SFLOAT ? 0.0 : std::abs(f.scale);
        for (size_t i = 0; i < n; ++i) {
            const double want = voxel_value(vol, i), got = shader_value(f, texels, i);
            EXPECT_LE(std::abs(got - want), 8 * std::ldexp(F, -24) + std::ldexp(std::abs(want), -23))
                << kept_type_name(voxel_type(vol)) << " voxel " << i << ": " << got << " for " << want;
        }
        if (voxel_type(vol) != VoxelType::Float32 && supports_linear_filter(ctx, VK_FORMAT_R16_UNORM)) {
            EXPECT_EQ(f.format, VK_FORMAT_R16_UNORM) << kept_type_name(voxel_type(vol));
        }
    }
    destroy_context(ctx);
}

TEST(VoxelTypes, ClassifiedTablesByValueEqualAPerVoxelCopy) {
    // An int16 volume and its float copy: the first classifies per stored value, the second per voxel.
    std::vector<int16_t> stored;
    for (int i = 0; i < 5 * 4 * 3; ++i) stored.push_back(int16_t(-1024 + 97 * i));
    Volume ints = ramp_volume(stored, 1.5, -10);
    ints.dims = {5, 4, 3};
    Volume floats = float_volume(ints.dims);
    for (size_t i = 0; i < stored.size(); ++i) float_voxels(floats)[i] = float(voxel_value(ints, i));
    for (const char* mode : {"composite", "xray"}) {
        nlohmann::json j = {{"volume", {{"phantom", "shepp-logan"}}},
                            {"transfer_function", {{"points", {{0, 0, 0, 0, 0}, {2000, 1, 0.5, 0.2, 0.8}}}}},
                            {"xray", {{"mu_scale", 1e-4}, {"mu_offset", 0.02}}},
                            {"render", {{"mode", mode}, {"classification", "pre"}}}};
        Scene s = parse_scene(j, "test");
        Field a = make_field(s, ints, 0.5), b = make_field(s, floats, 0.5);
        EXPECT_TRUE(a.by_value);
        EXPECT_FALSE(b.by_value);
        EXPECT_EQ(a.classified.size() + a.mu.size(), 65536u) << mode;
        for (size_t i = 0; i < stored.size(); ++i) {
            if (std::string(mode) == "xray") {
                EXPECT_EQ(a.mu_at(i), b.mu_at(i)) << mode << " voxel " << i;
            } else {
                EXPECT_EQ(a.classified_at(i), b.classified_at(i)) << mode << " voxel " << i;
            }
        }
        // The device texels, in every classified format and through an index that reverses the
        // voxels: the int volume's (its entries packed once, then copied) are the float copy's
        // (packed voxel by voxel) byte for byte.
        for (const ClassifiedFormat& f : {ClassifiedFormat{VK_FORMAT_R16_SFLOAT, 2, 1, true}, ClassifiedFormat{VK_FORMAT_R32_SFLOAT, 4, 1, false},
                                          ClassifiedFormat{VK_FORMAT_R16G16B16A16_SFLOAT, 8, 4, true},
                                          ClassifiedFormat{VK_FORMAT_R32G32B32A32_SFLOAT, 16, 4, false}}) {
            const size_t n = stored.size();
            std::vector<uint8_t> from_ints(n * f.texel_bytes), from_floats(n * f.texel_bytes);
            auto reversed = [n](size_t i) { return n - 1 - i; };
            EXPECT_FALSE(packed_classified(a, f).empty());
            EXPECT_TRUE(packed_classified(b, f).empty());
            classified_texels(a, f, packed_classified(a, f), from_ints.data(), n, reversed);
            classified_texels(b, f, packed_classified(b, f), from_floats.data(), n, reversed);
            EXPECT_EQ(from_ints, from_floats) << mode << " texel bytes " << f.texel_bytes;
        }
    }
}
