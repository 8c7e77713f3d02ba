#version 450
// Compute ray caster: one invocation per pixel. Samples lie exactly where docs/CONVENTIONS.md
// puts them (t_k = (k + jitter) * delta from the ray origin), as in the CPU reference
// cpu/reference/raycast.cpp, so the two agree to float rounding and filter precision.
#extension GL_GOOGLE_include_directive : require
#extension GL_KHR_shader_subgroup_basic : require  // gl_SubgroupSize: invocation_pixel()
#ifdef SC_SKIP_ROUNDS
// The variants raycast_rounds_comp and raycast_{r16,rg8,r32f}_rounds_comp (CMakeLists.txt): the
// occupancy lookups in rounds per subgroup (render.skip_lookups, main()).
#extension GL_KHR_shader_subgroup_ballot : require
#endif
#include "shared.h"

// The workgroup's shape is a specialisation constant (render.workgroup, default 8 x 8).
layout(local_size_x_id = kSpecWorkgroupX, local_size_y_id = kSpecWorkgroupY) in;
// Specialisation constants, so each pipeline holds only the branch of its mode and flags.
layout(constant_id = kSpecMode) const int kMode = 0;
layout(constant_id = kSpecFlags) const int kFlags = 0;

// The uniform block is copied into `frame` once, before any branch: lavapipe (Mesa 22.3) compiled
// the sample loops' reads of the block as eight scalar loads with a bounds check each, lane by
// lane, several per sample or cell (its JIT code, docs/BENCHMARKS.md, "Lane by lane": lung1's DRR
// 1.2 times as fast sampled, 1.35 times by siddon). Every include reads the copy.
layout(std140, binding = kBindingParams) uniform Params { FrameParams frame_block; };
FrameParams frame;
layout(binding = kBindingVolume) uniform sampler3D volume_tex;
layout(binding = kBindingClassified) uniform sampler3D classified_tex;
layout(binding = kBindingTransfer) uniform sampler1D transfer_tex;
layout(std430, binding = kBindingOutput) writeonly buffer Output { vec4 pixels[]; };
layout(std430, binding = kBindingSamples) writeonly buffer Samples { uvec2 sample_count[]; };
layout(binding = kBindingOccupancy) uniform isampler3D occupancy_tex;
layout(std430, binding = kBindingTable) readonly buffer Table { vec4 table[]; };
layout(std430, binding = kBindingVolumeBuffer) readonly buffer VolumeWords { uint volume_words[]; };
layout(std430, binding = kBindingCameras) readonly buffer Cameras { CameraParams cameras[]; };
layout(std430, binding = kBindingBricks) readonly buffer Bricks { ivec4 brick_origin[]; };
layout(binding = kBindingPreint) uniform sampler2D preint_tex;
layout(std430, binding = kBindingTiles) readonly buffer Tiles { uvec2 tiles[]; };  // workgroup x's (column, row)
#ifdef SC_VOLUME_IMAGE
// The variants raycast_{r16,rg8,r32f}_comp and their rounds (CMakeLists.txt): the scalar volume and
// the transfer table bound again as storage images, the volume's of its format SC_VOLUME_IMAGE.
layout(binding = kBindingVolumeImage, SC_VOLUME_IMAGE) uniform readonly image3D volume_img;
layout(binding = kBindingTableImage, rgba32f) uniform readonly image1D table_img;
layout(binding = kBindingPreintImage, rgba32f) uniform readonly image2D preint_img;
#define SC_PREINT_IMAGE 1
#endif
#define SC_TABLE_BUFFER 1
#define SC_PREINT_SAMPLER 1

#include "ray.glsl"
#include "frame.glsl"
#ifdef SC_VOLUME_IMAGE
#include "volume_image.glsl"
#endif
#include "classify.glsl"
#include "preintegration.glsl"
#include "bricks.glsl"

// Explicit level 0: compute shaders have no derivatives, and lavapipe would otherwise
// work out a level of detail per fetch.
// The value: the texel mapped back from its storage type (renderer/volume_textures.h, ScalarFormat).
#ifdef SC_VOLUME_IMAGE
float sampled_at(vec3 tc) { return image_texel_at(tc) * frame.value_scale + frame.value_offset; }
#else
float sampled_at(vec3 tc) { return textureLod(volume_tex, volume_coord(tc), 0.0).r * frame.value_scale + frame.value_offset; }
#endif
#include "volume_buffer.glsl"
float scalar_at(vec3 tc) { return (kFlags & kFlagVolumeBuffer) != 0 ? buffer_texel_at(tc) * frame.value_scale + frame.value_offset : sampled_at(tc); }
vec4 fetch_classified(vec3 tc) { return textureLod(classified_tex, volume_coord(tc), 0.0); }
// The stored texel t of the scalar volume, unfiltered (glsl/exact.glsl).
#ifdef SC_VOLUME_IMAGE
float stored_texel(ivec3 t) { return imageLoad(volume_img, t).r; }
#else
float stored_texel(ivec3 t) { return texelFetch(volume_tex, t, 0).r; }
#endif

#include "shading.glsl"

// Empty-space skipping (cpu/empty_space.cpp, the same rules in double): the brick holding texture
// coordinate tc; its signed distance (> 0 empty: to the nearest brick that may contribute; < 0:
// minus the distance to the nearest empty one); and the ray parameter where the ray
// tc_origin + t tc_dir leaves the cube of bricks within |distance| - 1 of it, all like b. A ray's
// CubeRay holds what these need of it, made once, so that a lookup divides nothing.
struct CubeRay { vec3 origin; vec3 inv_dir; vec3 far; vec3 side; float inv_brick; };
CubeRay cube_ray(vec3 tc_origin, vec3 tc_dir) {
    CubeRay c;
    c.origin = tc_origin;
    for (int a = 0; a < 3; ++a) {
        c.inv_dir[a] = tc_dir[a] != 0.0 ? 1.0 / tc_dir[a] : 0.0;
        c.far[a] = tc_dir[a] != 0.0 ? 0.0 : 3.0e38;  // parallel to the axis: never leaves through it
        c.side[a] = tc_dir[a] > 0.0 ? 1.0 : 0.0;      // leaves through the upper face
    }
    c.inv_brick = 1.0 / float(frame.brick_size);
    return c;
}
ivec3 brick_at(vec3 tc, CubeRay c) {
    return clamp(ivec3(floor((tc * frame.voxels - 0.5) * c.inv_brick)), ivec3(0), frame.bricks - 1);
}
int brick_distance(ivec3 b) { return texelFetch(occupancy_tex, b, 0).r; }
// The products and the multiplication by 1/dir round differently from a division; a position that
// lands a rounding past a brick's face still reads only voxels of the brick's range, which
// reaches a voxel past its faces (cpu/empty_space.h).
float cube_exit(ivec3 b, int distance, CubeRay c) {
    float reach = float(abs(distance) - 1);
    vec3 face = vec3(b) + mix(vec3(-reach), vec3(reach + 1.0), c.side);
    vec3 t = ((face * float(frame.brick_size) + 0.5) * frame.tex_voxel - c.origin) * c.inv_dir + c.far;
    return min(t.x, min(t.y, t.z));
}

#include "exact.glsl"

// Sort-last (kFlagSlab, cpu/sort_last.h): whether the sample at tc is this part's, by its index
// coordinate along the split axis; every part computes it alike, so each sample is one part's.
bool in_slab(vec3 tc) {
    const float p = dot(tc * frame.voxels - 0.5, frame.slab_axis);  // the axis's component, exactly
    return p >= frame.slab.x && p < frame.slab.y;
}
// The samples that may lie in the slab: those between where the ray crosses its two planes, one
// more each side for rounding (in_slab decides each).
vec2 slab_samples(vec3 tc_origin, vec3 tc_dir, float offset, vec2 range) {
    const float n = dot(frame.voxels, frame.slab_axis), o = dot(tc_origin, frame.slab_axis), d = dot(tc_dir, frame.slab_axis);
    if (d == 0.0) return in_slab(tc_origin) ? range : vec2(1.0, 0.0);
    float t0 = ((frame.slab.x + 0.5) / n - o) / d, t1 = ((frame.slab.y + 0.5) / n - o) / d;
    float k0 = floor(min(t0, t1) / frame.delta - offset) - 1.0, k1 = ceil(max(t0, t1) / frame.delta - offset) + 1.0;
    return vec2(max(range.x, k0), min(range.y, k1));
}

// What a ray gathers from its samples outside pre-integration: the composite or the X-ray sum
// (result), the maximum and where it lies (MIP), the value before (iso), the samples taken.
struct Gather { vec4 result; float best; vec3 best_tc; float prev; uint taken; };

// Takes sample k at t (texture coordinate tc) into g; false where the ray ends with it (early
// termination, or the iso surface found).
bool take_sample(inout Gather g, float k, float t, vec3 tc, Ray ray, float first) {
    if ((kFlags & kFlagSlab) != 0 && !in_slab(tc)) return true;
    ++g.taken;
    if ((kFlags & kFlagFetchOnly) != 0) {
        g.result.x += scalar_at(tc);  // the roofline: the fetch alone, kept live by the sum
        return true;
    }
    const bool pre = (kFlags & kFlagPre) != 0;
    if (kMode == kModeComposite) {
        vec4 s = pre ? fetch_classified(tc) : classify(scalar_at(tc));
        g.result += (1.0 - g.result.a) * lit(s, tc, ray.dir);  // front-to-back "over", associated colours
        return !((kFlags & kFlagEarlyTermination) != 0 && g.result.a >= frame.early_termination_alpha);  // early ray termination
    } else if (kMode == kModeXray) {
        float mu = pre ? fetch_classified(tc).r : mu_of(scalar_at(tc));
        g.result.x += mu * frame.delta;
    } else if (kMode == kModeMip) {
        float v = scalar_at(tc);
        if (v > g.best) { g.best = v; g.best_tc = tc; }
    } else {
        float v = scalar_at(tc), iso = frame.isovalue;
        if (k > first && g.prev < iso && v >= iso) {
            // The first crossing from below to at-or-above, refined linearly between its two samples.
            float w = (iso - g.prev) / (v - g.prev);
            vec3 hit = sample_texcoord(ray.origin + (t - (1.0 - w) * frame.delta) * ray.dir);
            vec3 colour = pre ? fetch_classified(hit).rgb : frame.iso_colour;
            g.result = vec4(shade(colour, gradient(hit), ray.dir), 1.0);
            return false;
        }
        g.prev = v;
    }
    return true;
}

// The occupancy lookup for the sample at tc: the first sample past the cube of bricks like tc's
// (all empty, or all not), and whether they are empty.
float cube_after(vec3 tc, CubeRay cube, float offset, float inv_delta, out bool empty) {
    ivec3 b = brick_at(tc, cube);
    int distance = brick_distance(b);
    empty = distance > 0;
    return floor(cube_exit(b, distance, cube) * inv_delta - offset) + 1.0;
}

// This invocation's pixel: the workgroup renders the tile of pixels `tiles` names (only tiles whose
// rays may meet the box are dispatched, renderer/raycast_gpu.cpp). lavapipe runs a subgroup
// (invocations consecutive along x) as one SIMD vector; where the workgroup's shape allows, a
// subgroup of S invocations takes a block of the tile as near square as a power of two allows
// (S = 8: 4 x 2) instead of a row, so that its rays keep closer together in empty space and end
// closer in time (docs/BENCHMARKS.md, "Lane by lane"). Only the order changes, not the image.
ivec2 invocation_pixel() {
    const uint w = gl_WorkGroupSize.x, h = gl_WorkGroupSize.y, s = gl_SubgroupSize;
    const uvec2 origin = tiles[gl_WorkGroupID.x] * gl_WorkGroupSize.xy;
    const uint tw = 1u << uint((findMSB(s) + 1) / 2), th = s / tw;
    if (tw * th != s || w % tw != 0u || h % th != 0u) return ivec2(origin + gl_LocalInvocationID.xy);
    const uint local = gl_LocalInvocationID.y * w + gl_LocalInvocationID.x, group = local / s, lane = local % s, per_row = w / tw;
    return ivec2(origin + uvec2((group % per_row) * tw + lane % tw, (group / per_row) * th + lane / tw));
}

void main() {
    frame = frame_block;
    ivec2 pixel = invocation_pixel();
    if (pixel.x >= frame.image.x || pixel.y >= frame.image.y) return;
    // Frame z of the batch: its camera, and its image after the z before it. The pixel index
    // within the frame seeds the jitter, so a frame is the same in a batch or alone.
    const uint z = gl_GlobalInvocationID.z;
    const CameraParams cam = cameras[z];
    uint pixel_index = uint(pixel.y * frame.image.x + pixel.x);
    uint index = z * uint(frame.image.x * frame.image.y) + pixel_index;
    const int flags = kFlags, mode = kMode;
    if ((flags & kFlagVolumeBuffer) != 0) set_buffer_dims();
    bool pre = (flags & kFlagPre) != 0;

    Ray ray = camera_ray(pixel, cam.eye, cam.forward, cam.right, cam.up, cam.lens);
    if (mode == kModeXray && (flags & (kFlagSiddon | kFlagTrilinearExact)) != 0) {
        uint cells, skipped = 0u;
        float L = (flags & kFlagSiddon) != 0 ? siddon_integral(ray, pre, cells) : exact_integral(ray, pre, cells, skipped);
        pixels[index] = vec4(L, exp(-L), 0.0, 0.0);
        sample_count[index] = uvec2(cells, skipped);
        return;
    }
    float delta = frame.delta;
    float offset = (flags & kFlagJitter) != 0 ? jitter_offset(frame.seed, pixel_index) : 0.0;
    vec2 range = sample_range(ray, offset);
    const bool slab = (flags & kFlagSlab) != 0;
    if (slab) range = slab_samples(texcoord_of(ray.origin), ray.dir * frame.tex_scale, offset, range);
    float first = range.x, last = range.y;

    Gather g = Gather(vec4(0.0), -1.0 / 0.0, vec3(0.0), 0.0, 0u);
    const bool pre_int = (flags & kFlagPreIntegrated) != 0;
    const bool skip = (flags & kFlagSkipEmpty) != 0;
    uint skipped = 0u;
    float check = first;  // skipping: the next sample whose brick is looked up
    // The ray in texture coordinates: tc(t) = tc_origin + t * tc_dir. Samples within half a voxel
    // outside the domain (rounding at the box faces) read the border voxel, as the CPU's clamp does.
    vec3 tc_origin = texcoord_of(ray.origin), tc_dir = ray.dir * frame.tex_scale;
    const CubeRay cube = cube_ray(tc_origin, tc_dir);
    const float inv_delta = 1.0 / delta;
    bool has_prev = false;  // pre-integration: `g.prev` holds sample k - 1's value (as in cpu/reference/raycast.cpp)
    float prev_k = 0.0;     // and the sample it came from
    const vec2 span = pre_int ? ray_span(ray) : vec2(0.0);
#ifdef SC_SKIP_ROUNDS
    // (Not `const`: glslang emits a spec-constant expression of it that refers to itself.)
    bool rounds = !pre_int || (!slab && (flags & kFlagFetchOnly) == 0);
#else
    bool rounds = false;
#endif
    if (rounds && !pre_int) {
#ifdef SC_SKIP_ROUNDS
        // render.skip_lookups "subgroup" (the default on a CPU device). lavapipe runs an if's body
        // under a lane mask even where no lane takes it, so a lookup inside the sample loop costs
        // every sample of every ray (a third more per sample on lidc2; docs/BENCHMARKS.md, "Lane by
        // lane"). Here the lookups are a round of their own, entered once no ray of the subgroup
        // is short of the sample its lookup is due at (a loop's exit is lavapipe's one real
        // branch); in a round a ray in empty space jumps on until it meets a brick that may
        // contribute. Between rounds a ray samples on past its due sample: one in an empty brick
        // adds exactly nothing (docs/CONVENTIONS.md, "Empty space"), so the image is the same and
        // only the samples taken differ. Each sample keeps its position k.
        float k = first;
        bool more = k <= last;
        while (more) {
            while (skip && k >= check && k <= last) {
                bool empty;
                float exit_k = cube_after(tc_origin + (k + offset) * delta * tc_dir, cube, offset, inv_delta, empty);
                if (empty) {
                    float next = min(max(k + 1.0, exit_k), last + 1.0);
                    skipped += uint(next - k);
                    k = next;
                } else {
                    check = max(exit_k, k + 1.0);  // the next lookup past this sample, whatever the rounding
                }
            }
            for (;;) {
                if (k > last) { more = false; break; }
                float t = (k + offset) * delta;
                bool goes_on = take_sample(g, k, t, tc_origin + t * tc_dir, ray, first);
                k += 1.0;
                if (!goes_on) { more = false; break; }
                if (skip && subgroupBallot(k < check) == uvec4(0)) break;  // every ray due: a round
            }
        }
#endif
    } else if (rounds) {
#ifdef SC_SKIP_ROUNDS
        // Pre-integration in rounds, as above; segment (k - 1, k) is drawn where sample k is taken.
        // A segment with both ends in empty bricks adds nothing (their value ranges chain into one
        // interval of opacity 0, or mu 0: the CPU's reasoning), those with one end outside do. So
        // a round that finds a ray with a front sample at an empty cube leaves the jump pending:
        // the ray's next pass takes that sample (the segment into the cube) and then jumps to the
        // sample before the cube's exit, which opens the segment out of it. A ray with no front
        // sample (its first in the cube, or just past another empty cube) jumps in the round and
        // backs up one sample there. Between rounds a ray samples on past its due sample: every
        // segment it takes is exact, in empty bricks or not.
        float k = first;
        float jump_to = -1.0;  // after the pass: where the pending jump leads
        // The ray's first sample, unless it lies in an empty cube, with the piece before it
        // (outside the sampling loop: X-ray's end piece fetches the value at the face as well).
        if (k <= last) {
            bool empty = false;
            if (skip) {
                float exit_k = cube_after(tc_origin + (k + offset) * delta * tc_dir, cube, offset, inv_delta, empty);
                if (!empty) check = max(exit_k, k + 1.0);
            }
            if (!empty) {
                const float t = (k + offset) * delta;
                const vec3 tc = tc_origin + t * tc_dir;
                g.prev = scalar_at(tc);
                ++g.taken;
                g.result += lit(end_piece(g.prev, t - span.x, mode == kModeXray ? scalar_at(tc_origin + span.x * tc_dir) : 0.0), tc, ray.dir);
                prev_k = k;
                has_prev = true;
                k += 1.0;
            }
        }
        bool more = k <= last && !(mode == kModeComposite && (flags & kFlagEarlyTermination) != 0 && g.result.a >= frame.early_termination_alpha);
        while (more) {
            bool passed = false;  // a cube passed without a front sample: back up one
            while (skip && k >= check && k <= last) {
                bool empty;
                float exit_k = cube_after(tc_origin + (k + offset) * delta * tc_dir, cube, offset, inv_delta, empty);
                if (empty) {
                    float next = min(max(k + 1.0, exit_k), last + 1.0);
                    if (has_prev) {
                        // (A break: with `jump_to < 0.0` in the loop's condition instead, which
                        // should be the same, lavapipe of Mesa 22.3 stopped rays short; not
                        // looked into further.)
                        jump_to = next;
                        break;
                    } else {
                        skipped += uint(next - k);
                        k = next;
                        passed = true;
                    }
                } else {
                    check = max(exit_k, k + 1.0);
                }
            }
            if (passed && k <= last) {
                k -= 1.0;  // inside the cube passed (k was its first sample past it)
                --skipped;
            }
            for (;;) {
                if (k > last) { more = false; break; }
                const float t = (k + offset) * delta;
                const vec3 tc = tc_origin + t * tc_dir;
                const float v = scalar_at(tc);
                ++g.taken;
                if (has_prev) g.result += (1.0 - g.result.a) * lit(preint_segment(g.prev, v), tc, ray.dir);
                g.prev = v;
                prev_k = k;
                has_prev = true;
                k += 1.0;
                if (mode == kModeComposite && (flags & kFlagEarlyTermination) != 0 && g.result.a >= frame.early_termination_alpha) {
                    more = false;
                    break;
                }
                if (jump_to >= 0.0) {
                    if (jump_to - 1.0 > k) {
                        skipped += uint(jump_to - 1.0 - k);
                        k = jump_to - 1.0;  // inside the cube: it opens the segment out of it
                        has_prev = false;
                    }
                    jump_to = -1.0;
                }
                if (skip && subgroupBallot(k < check) == uvec4(0)) break;  // every ray due: a round
            }
        }
#endif
    }
    for (float k = first; !rounds && k <= last; k += 1.0) {
        float t = (k + offset) * delta;
        vec3 tc = tc_origin + t * tc_dir;
        // In an empty cube of bricks: the first sample past it (a flag of its own: sample indices
        // are negative where the box lies partly behind the ray's origin, cpu/reference/raycast.cpp).
        bool empty = false;
        float next = 0.0;
        if (skip && k >= check) {
            // The first sample past the cube of bricks like b (all empty, or all not).
            float exit_k = cube_after(tc, cube, offset, inv_delta, empty);
            if (empty) {
                // Every sample to the cube's exit adds nothing; the next keeps its position k.
                next = min(max(k + 1.0, exit_k), last + 1.0);
                if (!pre_int) {
                    skipped += uint(next - k);
                    k = next - 1.0;
                    continue;
                }
            } else {
                // The samples before exit_k lie in bricks that may contribute (one rounded across the
                // cube's face is taken needlessly, never lost): no lookup until then.
                check = exit_k;
            }
        }
        if (!pre_int) {
            if (!take_sample(g, k, t, tc, ray, first)) break;
            continue;
        }
        if ((flags & kFlagSlab) != 0 && !in_slab(tc)) continue;
        if ((flags & kFlagFetchOnly) != 0) {
            ++g.taken;
            g.result.x += scalar_at(tc);
            continue;
        }
        // One fetch per pass, whichever part the sample plays (lavapipe runs a workgroup's
        // lanes in step, so a fetch in each of the parts would cost every lane all of them).
        // In an empty cube of bricks, the segment into it is drawn where its front sample was
        // taken; those inside it add nothing (both ends in empty bricks, whose value ranges
        // chain into one interval of opacity 0 or mu 0: the CPU's reasoning), so a ray that
        // has no front sample there passes the cube without a fetch. Where it resumes, the
        // pass fetches the sample before it, the front of the segment out of the cube, and
        // comes back to this sample.
        if (!has_prev && empty && next > k + 1.0) {
            skipped += uint(next - k);
            k = next - 1.0;
            continue;
        }
        const bool resume = !has_prev && k > first && !empty;
        float v = scalar_at(resume ? tc_origin + (k - 1.0 + offset) * delta * tc_dir : tc);
        ++g.taken;
        if (resume) {
            g.prev = v;
            prev_k = k - 1.0;
            has_prev = true;
            k -= 1.0;  // this sample again, next pass (its brick is not looked up again: k < check)
            continue;
        }
        if (has_prev) {
            g.result += (1.0 - g.result.a) * lit(preint_segment(g.prev, v), tc, ray.dir);  // X-ray's segments carry no opacity: a plain sum
        } else if (!empty) {
            // The ray's first sample: the piece before it, then it opens the first segment.
            g.result += lit(end_piece(v, t - span.x, mode == kModeXray ? scalar_at(tc_origin + span.x * tc_dir) : 0.0), tc, ray.dir);
        }  // otherwise the first sample lies in an empty brick, its piece too, and it opens a segment
        g.prev = v;
        prev_k = k;
        has_prev = true;
        if (mode == kModeComposite && (flags & kFlagEarlyTermination) != 0 && g.result.a >= frame.early_termination_alpha) break;
        if (empty) {
            has_prev = next == k + 1.0;
            skipped += uint(next - k - 1.0);
            k = next - 1.0;
        }
        continue;
    }
    // The piece after the last sample, where the ray took it (an early stop leaves it out: the
    // loop breaks before k reaches last, or at last with the opacity already past the threshold).
    if (pre_int && has_prev && prev_k == last && !(mode == kModeComposite && (flags & kFlagEarlyTermination) != 0 &&
                                                   g.result.a >= frame.early_termination_alpha))
        g.result += (1.0 - g.result.a) * lit(end_piece(g.prev, span.y - (last + offset) * delta, mode == kModeXray ? scalar_at(tc_origin + span.y * tc_dir) : 0.0),
                                         tc_origin + (last + offset) * delta * tc_dir, ray.dir);
    if (mode == kModeXray) g.result.y = exp(-g.result.x);
    if (mode == kModeMip && slab) g.result = vec4(g.best, 0.0, 0.0, g.taken > 0u ? 1.0 : 0.0);  // classified once the parts are combined
    else if (mode == kModeMip && g.taken > 0u && (flags & kFlagFetchOnly) == 0) g.result = pre ? fetch_classified(g.best_tc) : classify(g.best);
    pixels[index] = g.result;
    sample_count[index] = uvec2(g.taken, skipped);
}
