#include "cpu/fli/build.h"
#include "cpu/error.h"
#include "cpu/field.h"
#include "cpu/geometry.h"
#include "cpu/parallel.h"
#include <algorithm>
#include <cmath>
#include <atomic>

namespace sc {

double fli_chord_mean(const Volume& vol, const XrayMapping& xray, Filter filter, const FliParams& params, glm::ivec3 block,
                      glm::dvec3 dir, double sample_spacing_voxels) {
    const Field field{vol, {}, {}, filter};
    const int stride = params.block - params.overlap;
    glm::dvec3 centre_index = glm::dvec3(block * stride);
    glm::dvec3 centre = (centre_index - glm::dvec3(vol.dims - 1) * 0.5) * vol.spacing;
    glm::dvec3 half_block = 0.5 * double(params.block) * vol.spacing, domain = fli_domain_half(params, vol.dims, vol.spacing);
    // The chord's box: the block, cut to the reconstruction domain (nothing is sampled outside).
    // For a block over the border the chord runs through the centre of that cut box, so that
    // every entry is a mean over real samples (docs/FLI.md, "Blocks at the border").
    glm::dvec3 lo = glm::max(centre - half_block, -domain), hi = glm::min(centre + half_block, domain);
    glm::dvec3 mid = 0.5 * (lo + hi);
    Interval iv = ray_aabb({mid, dir}, lo, hi);
    double length = iv.empty() ? 0.0 : iv.t1 - iv.t0;
    if (length <= 0) {  // a box of zero width: its one point
        glm::dvec3 c = glm::clamp(world_to_index(vol, mid), glm::dvec3(0), glm::dvec3(vol.dims - 1));
        return mu_of(xray, field.scalar(c));
    }
    double h = sample_spacing_voxels * std::min({vol.spacing.x, vol.spacing.y, vol.spacing.z});
    int n = std::max(1, int(std::ceil(length / h)));
    double sum = 0;
    for (int k = 0; k < n; ++k) {  // midpoint rule
        double t = iv.t0 + (k + 0.5) * length / n;
        glm::dvec3 c = glm::clamp(world_to_index(vol, mid + t * dir), glm::dvec3(0), glm::dvec3(vol.dims - 1));
        sum += mu_of(xray, field.scalar(c));
    }
    return sum / n;  // the integral, sum * length / n, over the length
}

FliDatabase build_fli(const Volume& vol, const XrayMapping& xray, const FliParams& params, const FliProgress& progress,
                      const std::atomic<bool>* stop, double sample_spacing_voxels) {
    check_fli_params(params, vol.dims);
    FliDatabase db;
    db.params = params;
    db.grid = fli_grid(params, vol.dims);
    db.dims = vol.dims;
    db.spacing = vol.spacing;
    db.xray = xray;
    db.volume_crc = volume_checksum(vol);
    const size_t nb = db.grid.block_count(), nd = fli_direction_count(params);
    std::vector<glm::dvec3> dirs;
    for (int i = 0; i < params.res_theta; ++i)
        for (int j = 0; j < params.res_phi; ++j) dirs.push_back(fli_direction(params, i, j));

    // Every entry, position-first, then compressed and laid out.
    std::vector<float> all(nb * nd);
    std::atomic<size_t> done{0};
    std::atomic<bool> stopped{false};
    int tick = 0;
    parallel_for(
        nb,
        [&](size_t b) {
            if (stopped || (stop && *stop)) {
                stopped = true;
                return;
            }
            glm::ivec3 idx(int(b % size_t(db.grid.blocks.x)), int(b / size_t(db.grid.blocks.x) % size_t(db.grid.blocks.y)),
                           int(b / (size_t(db.grid.blocks.x) * size_t(db.grid.blocks.y))));
            for (size_t d = 0; d < nd; ++d)
                all[b * nd + d] = float(fli_chord_mean(vol, xray, params.filter, params, idx, dirs[d], sample_spacing_voxels));
            ++done;
        },
        [&] {
            if (progress && tick++ % 10 == 0) progress(done, nb);
        });
    if (stopped || (stop && *stop)) throw UserError("fli build: interrupted; nothing was written");
    if (progress) progress(nb, nb);

    // Variance-threshold compression (eq. 4.13, 4.14): a block whose entries vary less than the
    // threshold keeps only their mean.
    db.means.resize(nb);
    db.slot.resize(nb);
    for (size_t b = 0; b < nb; ++b) {
        double s = 0, s2 = 0;
        for (size_t d = 0; d < nd; ++d) s += all[b * nd + d], s2 += double(all[b * nd + d]) * all[b * nd + d];
        double mean = s / double(nd), variance = std::max(0.0, s2 / double(nd) - mean * mean);
        db.means[b] = float(mean);
        db.slot[b] = params.threshold > 0 && variance < params.threshold ? FliDatabase::kCompressed : uint32_t(db.stored_blocks++);
    }
    if (params.quantize == 0) db.values.resize(db.stored_blocks * nd);
    else db.codes.resize(db.stored_blocks * nd * size_t(params.quantize / 8)), db.code_lo.resize(db.stored_blocks), db.code_step.resize(db.stored_blocks);
    const double levels = std::ldexp(1.0, params.quantize) - 1;
    for (size_t b = 0; b < nb; ++b) {
        uint32_t s = db.slot[b];
        if (s == FliDatabase::kCompressed) continue;
        const float* e = &all[b * nd];
        if (params.quantize) {
            auto [lo, hi] = std::minmax_element(e, e + nd);
            db.code_lo[s] = *lo;
            db.code_step[s] = *hi > *lo ? float((double(*hi) - *lo) / levels) : 0.0f;
        }
        for (size_t d = 0; d < nd; ++d) {
            size_t i = fli_index(params.layout, s, d, db.stored_blocks, nd);
            if (!params.quantize) {
                db.values[i] = e[d];
                continue;
            }
            double code = db.code_step[s] > 0 ? std::round((double(e[d]) - db.code_lo[s]) / db.code_step[s]) : 0.0;
            unsigned c = unsigned(std::clamp(code, 0.0, levels));
            if (params.quantize == 8) db.codes[i] = uint8_t(c);
            else db.codes[2 * i] = uint8_t(c & 0xff), db.codes[2 * i + 1] = uint8_t(c >> 8);
        }
    }
    return db;
}

}  // namespace sc
