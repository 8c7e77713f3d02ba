// What a slicing fragment samples, by geometry: the 3D texture (view-aligned, shells) or the
// object-aligned stack (bilinear in a layer, or two layers interpolated, thesis 3.2.3).
layout(binding = kSliceBindingVolume) uniform sampler3D volume_tex;
layout(binding = kSliceBindingClassified) uniform sampler3D classified_tex;
layout(binding = kSliceBindingTransfer) uniform sampler1D transfer_tex;
layout(binding = kSliceBindingStack) uniform sampler2DArray stack_tex[3];
layout(binding = kSliceBindingClassifiedStack) uniform sampler2DArray classified_stack_tex[3];

#include "frame.glsl"
#include "classify.glsl"
layout(binding = kSliceBindingPreint) uniform sampler2D preint_tex;
#define SC_PREINT_SAMPLER 1
#include "preintegration.glsl"
#include "ray.glsl"
layout(std430, binding = kSliceBindingBricks) readonly buffer Bricks { ivec4 brick_origin[]; };
#include "bricks.glsl"

layout(location = 0) in vec3 v_world;
layout(location = 1) in vec4 v_attr;
layout(location = 2) flat in float v_radius;
layout(location = 3) flat in float v_k;

const bool kPre = (kFlags & kFlagPre) != 0;
const bool kPreIntegrated = (kFlags & kFlagPreIntegrated) != 0;
const bool kPerspective = (kFlags & kFlagPerspective) != 0;
const bool kObjectAligned = kGeometry == kSliceOa2d || kGeometry == kSliceOa2dTrilinear;

// Stack coordinates (u, v, layer) of a texture coordinate on stack `a`: u, v along the next two axes.
vec3 stack_coord(vec3 tc, int a) {
    float layer = tc[a] * float(slice.layers) - 0.5;
    return vec3(tc[(a + 1) % 3], tc[(a + 2) % 3], layer);
}

// Where layer `layer` (a whole number) of stack `a` is read at (u, v): the texture's own
// coordinate, or in a tiled stack (kFlagBricked; cpu/brick_atlas.h, StackTiles) its tile's, the
// texel coordinate clamped to the tile as clamp-to-edge clamps it to the layer (Vulkan 1.3
// section 16.9), so the filter reads that layer's texels only.
vec3 layer_coord(vec2 uv, float layer, int a) {
    if ((kFlags & kFlagBricked) == 0) return vec3(uv, layer);
    const int per = slice.tiles_per_layer, l = int(layer), tile = l % per;
    const vec2 n = vec2(frame.voxels[(a + 1) % 3], frame.voxels[(a + 2) % 3]);
    const vec2 x = clamp(uv * n, vec2(0.5), n - 0.5) + vec2(tile % slice.tiles_x, tile / slice.tiles_x) * n;
    return vec3(x / (vec2(slice.tiles_x, slice.tiles_y) * n), float(l / per));
}

vec4 layer_fetch(bool classified, int a, vec2 uv, float layer) {
    vec3 c = layer_coord(uv, layer, a);
    return classified ? textureLod(classified_stack_tex[a], c, 0.0) : textureLod(stack_tex[a], c, 0.0);
}

vec4 stack_fetch(bool classified, int a, vec3 sc) {
    // One layer for the bilinear method, two interpolated for the trilinear one.
    float top = float(slice.layers - 1);
    if (kGeometry == kSliceOa2d) return layer_fetch(classified, a, sc.xy, clamp(floor(sc.z + 0.5), 0.0, top));
    float l0 = clamp(floor(sc.z), 0.0, top), l1 = min(l0 + 1.0, top), w = clamp(sc.z - l0, 0.0, 1.0);
    return mix(layer_fetch(classified, a, sc.xy, l0), layer_fetch(classified, a, sc.xy, l1), w);
}

// The field at a texture coordinate, through this geometry's textures.
vec4 field_at(vec3 tc, bool classified) {
    if (kObjectAligned) {
        int a = slice.stack_axis;
        // Unrolled over the three stacks: sampler arrays take only dynamically uniform indices.
        if (a == 0) return stack_fetch(classified, 0, stack_coord(tc, 0));
        if (a == 1) return stack_fetch(classified, 1, stack_coord(tc, 1));
        return stack_fetch(classified, 2, stack_coord(tc, 2));
    }
    vec3 c = volume_coord(tc);
    return classified ? textureLod(classified_tex, c, 0.0) : textureLod(volume_tex, c, 0.0);
}
// The value: the texel mapped back from its storage type (renderer/volume_textures.h, ScalarFormat).
float scalar_at(vec3 tc) { return field_at(tc, false).r * frame.value_scale + frame.value_offset; }

// This fragment's sample: its world position and texture coordinate.
void fragment_sample(out vec3 world, out vec3 tc) {
    if (kGeometry == kSliceShells) {
        // Projected onto the sphere: the flat facet only decides which pixels the shell covers.
        world = frame.eye + v_radius * normalize(v_attr.xyz);
        tc = sample_texcoord(world);
    } else if (kGeometry == kSliceVa3dClip) {
        world = v_world;
        tc = v_attr.xyz;
    } else if (kObjectAligned) {
        // (u, v) interpolated from the rectangle's corners; the layer exact for the whole slice.
        world = v_world;
        int a = slice.stack_axis;
        tc[a] = (v_attr.z + 0.5) * frame.tex_voxel[a];
        tc[(a + 1) % 3] = v_attr.x;
        tc[(a + 2) % 3] = v_attr.y;
    } else {
        world = v_world;
        tc = v_attr.xyz;  // from the CPU, interpolated
    }
}

vec3 ray_dir(vec3 world) { return kPerspective ? normalize(world - frame.eye) : frame.forward; }

// Distance along the ray to the neighbouring slice: exactly delta for shells and for
// view-aligned planes under orthographic projection (no correction needed), spacing / cos for
// planes seen at an angle (perspective, object-aligned).
float sample_spacing(vec3 dir) {
    bool view_aligned = kGeometry == kSliceVa3d || kGeometry == kSliceVa3dClip;
    if (kGeometry == kSliceShells || (view_aligned && !kPerspective)) return frame.delta;
    return slice.spacing / abs(dot(dir, slice.normal));
}

// The table holds opacities corrected for frame.table_length of ray (delta, or the frame's slice spacing
// along the view for object-aligned stacks under orthographic projection); a sample standing for
// `length` of ray gets 1 - (1 - a)^(length/table_length) (thesis section 3.2.2), its colour alike.
vec4 correct(vec4 s, float length) {
    float ratio = length / frame.table_length;
    if (ratio == 1.0 || s.a <= 0.0) return s;
    float a = s.a >= 1.0 ? 1.0 : 1.0 - pow(1.0 - s.a, ratio);
    return vec4(s.rgb * (a / s.a), a);
}

bool inside_box(vec3 world) { return all(lessThanEqual(abs(world), frame.box_half)); }

// Whether this geometry samples the ray caster's points (kFlagRayCasterSamples, set by
// renderer/slicing.cpp: view-aligned planes under orthographic projection and spherical shells).
bool ray_caster_samples() { return (kFlags & kFlagRayCasterSamples) != 0; }

layout(std430, binding = kSliceBindingRanges) readonly buffer Ranges { vec2 ranges[]; };

// Whether the ray caster takes sample k of this fragment's pixel: its first and last index,
// computed per pixel by the ray caster's own code (glsl/slice_range.comp).
bool ray_caster_takes(float k) {
    vec2 range = ranges[int(gl_FragCoord.y) * frame.image.x + int(gl_FragCoord.x)];
    return k >= range.x && k <= range.y;
}

// Whether this fragment's sample is taken. The proxy geometry reaches past the box by a margin
// (slice.reach), so the rasteriser's edge rules never decide; the fragment does: as the ray caster
// where it samples the ray caster's points, else with the closed-box test on its position.
bool takes_sample(vec3 world) {
    if (ray_caster_samples()) return ray_caster_takes(v_k);
    if (kObjectAligned) {
        // The layer lies on its voxel plane by construction (the outermost on the faces); only
        // the in-plane axes are tested.
        int a = slice.stack_axis, b = (a + 1) % 3, c = (a + 2) % 3;
        return abs(world[b]) <= frame.box_half[b] && abs(world[c]) <= frame.box_half[c];
    }
    return inside_box(world);
}
