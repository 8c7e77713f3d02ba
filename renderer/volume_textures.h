#pragma once
// The textures every GPU path samples: the scalar volume (3D, in its own type: docs/FORMATS.md
// "On the device"), its pre-classified copy (3D, half floats; 1x1x1 when unused), and the
// transfer-function table (RGBA32F, 1D), with their samplers. Rebuilt (destroy, create) when the
// scene's volume, transfer function or step changes.
#include "cpu/brick_atlas.h"
#include "cpu/field.h"
#include "cpu/reference/bounds.h"
#include "cpu/scene.h"
#include "cpu/sort_last.h"
#include "cpu/volume.h"
#include "renderer/resources.h"
#include <glm/gtc/packing.hpp>
#include <cstring>
#include <vector>

namespace sc {

// How a volume's voxels are held on the device: the format, and the map from a filtered texel
// t (UNORM: stored / (2^b - 1), after a bias that makes signed types unsigned) to the value,
// value = t * scale + offset, applied by the shaders.
struct ScalarFormat {
    VkFormat format = VK_FORMAT_R32_SFLOAT;
    size_t texel_bytes = 4;
    double scale = 1, offset = 0;
    int bias = 0;        // added to a stored integer before it is normalised
    int multiplier = 1;  // then multiplied: 257 puts an 8-bit value in a 16-bit texel, t unchanged
    // (texels are R32_SFLOAT or R16_UNORM: 8-bit volumes take 16-bit texels, scalar_format)
    // R8G8_UNORM: texel x holds voxels x and x + 1 along x (the last voxel twice), the bytes of the
    // R16 texel it replaces: raycast-gpu's storage image of an 8-bit volume, whose trilinear sample
    // then loads four texels instead of eight (create_volume_textures, glsl/volume_image.glsl).
    bool pairs = false;
};
// The stored type's UNORM format where the device filters it linearly; otherwise R32 float.
ScalarFormat scalar_format(Context& ctx, const Volume& vol);

// The pre-classified copy: RGBA (or, for X-ray, R: mu) half floats where the device filters them
// linearly, 32-bit floats otherwise. Half floats round to nearest: 2^-11 of a value, 2^-25 below
// 2^-14 (docs/CONFORMANCE.md carries it into the bound).
struct ClassifiedFormat {
    VkFormat format = VK_FORMAT_R32G32B32A32_SFLOAT;
    size_t texel_bytes = 16;
    int channels = 4;
    bool half = false;
};
ClassifiedFormat classified_format(Context& ctx, Mode mode);

// Whether the scene's shaders read the scalar volume: not pre-classified composite (unshaded) and
// X-ray, which sample only the classified copy (the scalar texture is then a 1x1x1 stand-in).
bool samples_scalar(const Scene& scene);

// What the conformance bound needs to know of these formats on this device (cpu/reference/bounds.h).
DevicePrecision device_precision(Context& ctx, const Scene& scene, const Volume& vol, const Slab& slab = {});

// How the scene's volume is laid out on this device: whole (size 0) where it fits, in bricks
// (cpu/brick_atlas.h) where render.brick_voxels asks, or where the device's 3D image limit, its
// largest allocation or render.device_memory_mb is exceeded (then bricks of kAutoBrickVoxels
// cells, or 64, 32, 16, the first whose atlas fits). Empty bricks share one slot where
// skipping applies: those the occupancy (cpu/empty_space.h) finds empty, not those within one
// brick of a contributing one when lit (a gradient tap reaches one voxel out), none when
// pre-integrated (a segment's front value counts wherever it lies). Throws UserError when the
// atlas needs more memory than the device has, saying how much.
// A sort-last part (cpu/sort_last.h) is always bricked, in its slab's brick size, and keeps only
// the bricks its samples read: those within one voxel of its slab (and of those, as above).
constexpr int kAutoBrickVoxels = 128;
BrickAtlas plan_bricks(Context& ctx, const Scene& scene, const Volume& vol, const Slab& slab = {});

struct VolumeTextures {
    VkSampler volume_sampler = VK_NULL_HANDLE, table_sampler = VK_NULL_HANDLE;
    Texture volume, classified, transfer;
    ScalarFormat scalar;
    ClassifiedFormat classified_as;
    BrickAtlas atlas;      // bricked: volume and classified are atlases of this layout
    Buffer brick_origins;  // ivec4 per brick (glsl/bricks.glsl); one stand-in entry unbricked
    bool images = false;   // volume and transfer are storage images too (reads_storage_images), in GENERAL
};

// Whether raycast-gpu reads the scalar volume (and, unless render.table_lookup says otherwise, the
// transfer table) as storage images and filters them in the shader (glsl/volume_image.glsl): for
// render.volume_fetch "image", and "auto" (the default) on a CPU device such as lavapipe, where
// the shader's filter measured faster than the sampler's (docs/BENCHMARKS.md, "Lane by lane"; a
// GPU's filtering hardware is left to filter), where the scalar volume is sampled, is one texture
// (not a brick atlas) and the device has storage images of its texel format (R32_SFLOAT;
// R16_UNORM with shaderStorageImageExtendedFormats; an 8-bit volume's pairs, ScalarFormat, are
// R8G8_UNORM where the device has those too, else R16). Elsewhere it reads through the samplers.
bool reads_storage_images(Context& ctx, const Scene& scene, const Volume& vol, const BrickAtlas& atlas);

// `with_volume` false: 1x1x1 stand-ins for the 3D textures (the object-aligned paths sample stacks).
// `storage` (raycast-gpu): where reads_storage_images, the volume and the transfer table are
// storage images as well (t.images; their layout GENERAL).
void create_volume_textures(Context& ctx, VolumeTextures& t, const Scene& scene, const Volume& vol, bool with_volume = true,
                            const Slab& slab = {}, bool storage = false);
void destroy_volume_textures(Context& ctx, VolumeTextures& t);
uint64_t volume_textures_memory(const VolumeTextures& t);
// Clamp-to-edge, no mipmaps.
VkSampler make_sampler(Context& ctx, VkFilter filter);

// Writes the device texels of voxels index(0), ..., index(count - 1) to `dst`: the volume's
// texels (scalar_texels) or its classified ones (classified_texels). `index` maps a texel of the
// chunk to a voxel (the identity plus `first` for the 3D texture, a transpose for the stacks).
template <class Index>
void scalar_texels(const Volume& vol, const ScalarFormat& f, void* dst, size_t count, Index index) {
    std::visit(
        [&](const auto& data) {
            if (f.format == VK_FORMAT_R32_SFLOAT) {
                float* out = static_cast<float*>(dst);
                for (size_t i = 0; i < count; ++i) out[i] = float(data[index(i)]);
            } else if (f.pairs) {
                uint8_t* out = static_cast<uint8_t*>(dst);
                const size_t nx = size_t(vol.dims.x);
                for (size_t i = 0; i < count; ++i) {
                    const size_t v = index(i), next = v % nx + 1 < nx ? v + 1 : v;
                    out[2 * i] = uint8_t(int(data[v]) + f.bias), out[2 * i + 1] = uint8_t(int(data[next]) + f.bias);
                }
            } else {
                uint16_t* out = static_cast<uint16_t*>(dst);
                for (size_t i = 0; i < count; ++i) out[i] = uint16_t((int(data[index(i)]) + f.bias) * f.multiplier);
            }
        },
        vol.voxels);
}
// The device texel of the field's classified entry `entry` (a voxel, or a stored value), as texel i of `out`.
inline void classified_texel(const Field& field, const ClassifiedFormat& f, void* out, size_t i, size_t entry) {
    const glm::vec4 c = field.mu.empty() ? field.classified[entry] : glm::vec4(field.mu[entry], 0, 0, 0);
    if (f.half && f.channels == 1) static_cast<uint16_t*>(out)[i] = glm::packHalf1x16(c.x);
    else if (f.half) static_cast<glm::uint64*>(out)[i] = glm::packHalf4x16(c);
    else if (f.channels == 1) static_cast<float*>(out)[i] = c.x;
    else static_cast<glm::vec4*>(out)[i] = c;
}
// By stored value (integer volumes): every entry's texel, packed once for the texture and then
// copied, not packed once a voxel (glm converts to half in software: 0.23 s of CPU for a
// pre-classified lung1, docs/BENCHMARKS.md, "Set-up"). Empty for a field by voxel.
inline std::vector<unsigned char> packed_classified(const Field& field, const ClassifiedFormat& f) {
    if (!field.by_value) return {};
    const size_t entries = field.mu.empty() ? field.classified.size() : field.mu.size();
    std::vector<unsigned char> packed(entries * f.texel_bytes);
    for (size_t e = 0; e < entries; ++e) classified_texel(field, f, packed.data(), e, e);
    return packed;
}
// `packed`: packed_classified(field, f).
template <class Index>
void classified_texels(const Field& field, const ClassifiedFormat& f, const std::vector<unsigned char>& packed, void* dst, size_t count,
                       Index index) {
    if (!field.by_value) {
        for (size_t i = 0; i < count; ++i) classified_texel(field, f, dst, i, index(i));
        return;
    }
    auto copy = [&]<size_t Bytes>() {
        unsigned char* out = static_cast<unsigned char*>(dst);
        for (size_t i = 0; i < count; ++i) std::memcpy(out + i * Bytes, packed.data() + field.entry(index(i)) * Bytes, Bytes);
    };
    switch (f.texel_bytes) {
        case 2: copy.template operator()<2>(); break;
        case 4: copy.template operator()<4>(); break;
        case 8: copy.template operator()<8>(); break;
        case 16: copy.template operator()<16>(); break;
        default:
            for (size_t i = 0; i < count; ++i) classified_texel(field, f, dst, i, field.entry(index(i)));
    }
}

}  // namespace sc
