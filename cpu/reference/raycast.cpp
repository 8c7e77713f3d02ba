#include "cpu/reference/raycast.h"
#include "cpu/reference/exact.h"
#include "cpu/camera.h"
#include "cpu/empty_space.h"
#include "cpu/field.h"
#include "cpu/geometry.h"
#include "cpu/parallel.h"
#include "cpu/preintegration.h"
#include <atomic>
#include <cmath>
#include <limits>

namespace sc {

namespace {

struct PixelResult { glm::dvec4 value{0}; uint64_t samples = 0, skipped = 0; };

// What the segment between consecutive samples of value a and b adds (cpu/preintegration.h).
// X-ray's carries no opacity, so compositing it "over" is the plain sum of the integrals.
glm::dvec4 segment(const Scene& s, const PreintTable* table, double a, double b, double delta) {
    if (s.render.mode == Mode::Xray) return {mu_segment_mean(s.xray, a, b) * delta, 0, 0, 0};
    return preint_lookup(*table, a, b);
}

// `occ`: the bricks that may contribute, or null where nothing is skipped. `preint`: the
// composite table of pre-integrated classification (X-ray's needs none).
PixelResult trace(const Scene& s, const Field& field, const Occupancy* occ, const PreintTable* preint, const Ray& ray, double delta,
                  double offset, glm::dvec3 half) {
    PixelResult out;
    SampleRange range = ray_samples(ray, half, delta, offset, s.camera.perspective);
    const Mode mode = s.render.mode;
    const bool pre = s.render.pre_classification, pre_int = s.render.pre_integrated;
    double prev = 0, best = -std::numeric_limits<double>::infinity();
    bool has_prev = false;  // pre-integration: `prev` holds sample k - 1's value
    long long prev_k = 0;   // and the sample it came from
    const Interval span = pre_int ? ray_path(ray, half, s.camera.perspective) : Interval{};
    glm::dvec3 best_c{0};
    auto index_at_t = [&](double t) {
        return glm::clamp(world_to_index(field.vol, ray.origin + t * ray.dir), glm::dvec3(0), glm::dvec3(field.vol.dims - 1));
    };
    auto index_at = [&](long long k) { return index_at_t((double(k) + offset) * delta); };
    // The field where the ray crosses the box at t (X-ray's end pieces run from there to the sample).
    auto face_value = [&](double t) { return mode == Mode::Xray ? field.scalar(index_at_t(t)) : 0.0; };
    // A composite sample or pre-integrated piece, lit with the gradient at voxel index c (a
    // segment at its back sample, an end piece at its sample: docs/CONVENTIONS.md, "Shading").
    // One of opacity 0 adds nothing lit or not: its gradient is not taken.
    auto lit = [&](glm::dvec4 smp, glm::dvec3 c) {
        return s.render.shading.composite && smp.a > 0 ? shade_sample(s.render.shading, smp, field.gradient(c), ray.dir) : smp;
    };
    long long check = range.first;  // skipping: the next sample whose brick is looked up
    for (long long k = range.first; k <= range.last; ++k) {
        double t = (double(k) + offset) * delta;
        glm::dvec3 c = index_at(k);
        // In an empty cube of bricks: the first sample past it. (A flag of its own: sample indices
        // count from the ray's origin and are negative where the box lies partly behind it, as
        // under orthographic projection, so no index can mean "none".)
        bool empty = false;
        long long next = 0;
        if (occ && k >= check) {
            long long exit_k = sample_after_cube(*occ, field.vol, ray, c, delta, offset);
            if (occ->distance[brick_of(*occ, c)] > 0) {
                // Every sample up to the cube's exit adds nothing; the next one keeps its position.
                empty = true;
                next = std::min(std::max(k + 1, exit_k), range.last + 1);
                if (!pre_int) {
                    out.skipped += uint64_t(next - k);
                    k = next - 1;
                    continue;
                }
            } else {
                check = exit_k;  // the samples before it lie in bricks that may contribute
            }
        }
        if (pre_int) {
            // As glsl/raycast.comp does it, one fetch per pass. In an empty cube, the segment
            // into it is drawn where its front sample was taken; those inside it have both ends
            // in empty bricks, whose value ranges chain into one interval of opacity 0 (or mu
            // 0): they add nothing, and a ray with no front sample there passes the cube
            // without a fetch. Where it resumes, the pass takes the sample before it (the front
            // of the segment out of the cube) and comes back to this one.
            if (!has_prev && empty && next > k + 1) {
                out.skipped += uint64_t(next - k);
                k = next - 1;
                continue;
            }
            const bool resume = !has_prev && k > range.first && !empty;
            const double v = field.scalar(resume ? index_at(k - 1) : c);
            ++out.samples;
            if (resume) {
                prev = v, prev_k = k - 1, has_prev = true;
                --k;  // this sample again, next pass (its brick is not looked up again: k < check)
                continue;
            }
            if (has_prev) {
                out.value += (1 - out.value.a) * lit(segment(s, preint, prev, v, delta), c);
            } else if (!empty) {
                // The ray's first sample: the piece before it, then it opens the first segment.
                out.value += lit(end_piece(s, preint, v, t - span.t0, delta, face_value(span.t0)), c);
            }  // otherwise the first sample lies in an empty brick, its piece too, and it opens a segment
            prev = v, prev_k = k, has_prev = true;
            if (mode == Mode::Composite && s.render.early_termination && out.value.a >= kEarlyTerminationAlpha) return out;
            if (empty) {
                has_prev = next == k + 1;
                out.skipped += uint64_t(next - k - 1);
                k = next - 1;
            }
            continue;
        }
        ++out.samples;
        switch (mode) {
            case Mode::Composite: {
                glm::dvec4 smp = pre ? field.rgba(c) : classify(s.tf, field.scalar(c), Classified::Composite, delta);
                out.value += (1 - out.value.a) * lit(smp, c);
                if (s.render.early_termination && out.value.a >= kEarlyTerminationAlpha) return out;
                break;
            }
            case Mode::Xray:
                out.value.x += (pre ? field.mu_pre(c) : mu_of(s.xray, field.scalar(c))) * delta;
                break;
            case Mode::Mip: {
                double v = field.scalar(c);
                if (v > best) best = v, best_c = c;
                break;
            }
            case Mode::Iso: {
                double v = field.scalar(c);
                if (k > range.first && prev < s.render.isovalue && v >= s.render.isovalue) {
                    // The first crossing from below to at-or-above, refined linearly between its two samples.
                    double w = (s.render.isovalue - prev) / (v - prev);
                    glm::dvec3 hit = world_to_index(field.vol, ray.origin + (t - (1 - w) * delta) * ray.dir);
                    hit = glm::clamp(hit, glm::dvec3(0), glm::dvec3(field.vol.dims - 1));
                    glm::dvec3 colour = pre ? glm::dvec3(field.rgba(hit))
                                            : glm::dvec3(classify(s.tf, s.render.isovalue, Classified::Iso, delta));
                    out.value = {shade(s.render.shading, colour, field.gradient(hit), ray.dir), 1.0};
                    return out;
                }
                prev = v;
                break;
            }
        }
    }
    // The piece after the last sample, where the ray took it (else it lay in an empty brick: 0).
    if (pre_int && has_prev && prev_k == range.last)
        out.value += (1 - out.value.a) *
                     lit(end_piece(s, preint, prev, span.t1 - (double(range.last) + offset) * delta, delta, face_value(span.t1)), index_at(range.last));
    if (mode == Mode::Xray) out.value.y = std::exp(-out.value.x);
    if (mode == Mode::Mip && out.samples > 0)
        out.value = pre ? field.rgba(best_c) : classify(s.tf, best, Classified::Mip, delta);
    return out;
}

}  // namespace

Image raycast_cpu(const Scene& s, const Volume& vol, RaycastStats* stats, const BrickRanges* bricks, const PreintTable* table) {
    const int W = s.output.width, H = s.output.height;
    const double delta = sample_distance(s, vol);
    const Field field = make_field(s, vol, delta);
    Image img = make_image(W, H, output_channels(s.render.mode));
    const CameraFrame frame = make_frame(s.camera, vol, W, H);
    const glm::dvec3 half = domain_half_extent(s, vol);
    Occupancy occ;
    if (skips_empty_space(s)) occ = occupancy(bricks && bricks->size == s.render.skip_brick ? *bricks : brick_ranges(vol, s.render.skip_brick), s);
    const Occupancy* skip = occ.distance.empty() ? nullptr : &occ;
    PreintTable own;
    if (s.render.pre_integrated && s.render.mode == Mode::Composite && !table) {
        own = preint_table(s, vol);
        table = &own;
    }
    std::atomic<uint64_t> samples{0}, skipped{0};
    parallel_for(size_t(H), [&](size_t row) {
        const int v = int(row);
        uint64_t local = 0, local_skipped = 0;
        for (int u = 0; u < W; ++u) {
            uint32_t pixel = uint32_t(v) * uint32_t(W) + uint32_t(u);
            double offset = s.render.jitter ? jitter_offset(s.render.seed, pixel) : 0.0;
            PixelResult r;
            if (s.render.integration == Integration::Sampled) {
                r = trace(s, field, skip, table, pixel_ray(frame, u, v), delta, offset, half);
            } else {
                const Ray ray = pixel_ray(frame, u, v);
                r.value.x = s.render.integration == Integration::Siddon
                                ? siddon_integral(vol, s.xray, ray, half, s.camera.perspective, &r.samples)
                                : trilinear_exact_integral(vol, s.xray, ray, half, s.camera.perspective, s.render.pre_classification, &r.samples);
                r.value.y = std::exp(-r.value.x);
            }
            local += r.samples;
            local_skipped += r.skipped;
            for (size_t c = 0; c < img.channels.size(); ++c) img.at(u, v, int(c)) = float(r.value[int(c)]);
        }
        samples += local;
        skipped += local_skipped;
    });
    if (stats) stats->samples = samples, stats->skipped = skipped;
    return img;
}

}  // namespace sc
