#include "cpu/empty_space.h"
#include "cpu/brick_atlas.h"
#include "cpu/preintegration.h"
#include "cpu/field.h"
#include "cpu/geometry.h"
#include "cpu/parallel.h"
#include "cpu/transfer.h"
#include <glm/gtx/component_wise.hpp>
#include <algorithm>
#include <climits>
#include <cstdint>
#include <cstdio>

namespace sc {

// A brick's grid coordinates from its index (x fastest) in a grid of n bricks, and back.
static glm::ivec3 brick_coord(glm::ivec3 n, size_t b) {
    return {int(b % size_t(n.x)), int(b / size_t(n.x) % size_t(n.y)), int(b / (size_t(n.x) * size_t(n.y)))};
}
static size_t brick_index(glm::ivec3 n, glm::ivec3 p) { return (size_t(p.z) * n.y + p.y) * n.x + p.x; }

BrickRanges brick_ranges(const Volume& vol, int size) {
    BrickRanges r;
    r.size = size;
    r.bricks = brick_grid(vol.dims, size);
    const glm::ivec3 n = vol.dims, nb = r.bricks;
    r.range.assign(size_t(nb.x) * nb.y * nb.z, glm::vec2(INFINITY, -INFINITY));
    // Brick b's voxels along axis a: [b*size - 1, (b+1)*size + 1], clamped to the volume.
    auto first = [&](int b) { return std::max(0, b * size - 1); };
    auto last = [&](int b, int a) { return std::min(n[a] - 1, (b + 1) * size + 1); };
    auto widen = [](glm::vec2& m, glm::vec2 o) { m.x = std::min(m.x, o.x), m.y = std::max(m.y, o.y); };
    // Separably, one brick layer per task (each reads the voxel layers of its range and writes only
    // its own bricks): the range of each row over each brick's x-span, then those of the rows
    // whose y a brick's y-span holds. Voxel by voxel (each widening the up to eight bricks that
    // hold it, its value read through the type switch) this took 4 to 5 times as long at every
    // renderer's set-up (docs/BENCHMARKS.md, "Set-up"). Each brick still meets its voxels in the
    // order (k, j, i), so the ranges are the same to the bit (even which of 0 and -0 one keeps).
    parallel_for(size_t(nb.z), [&](size_t task) {
        const int bz = int(task);
        std::vector<glm::vec2> row(size_t(nb.x)), layer(size_t(nb.x) * nb.y, glm::vec2(INFINITY, -INFINITY));
        std::visit(
            [&](const auto& data) {
                for (int k = first(bz); k <= last(bz, 2); ++k)
                    for (int j = 0; j < n.y; ++j) {
                        const auto* line = data.data() + voxel_index(vol, 0, j, k);
                        for (int bx = 0; bx < nb.x; ++bx) {
                            glm::vec2 m(INFINITY, -INFINITY);
                            for (int i = first(bx); i <= last(bx, 0); ++i) {
                                const float v = float(double(line[i]) * vol.scale + vol.offset);  // voxel_value's
                                widen(m, {v, v});
                            }
                            row[size_t(bx)] = m;
                        }
                        // The bricks whose y-span holds j: from (j - 1)/size - 1 to (j + 1)/size, trimmed.
                        int y0 = std::max(0, (j - 1) / size - 1), y1 = std::min(nb.y - 1, (j + 1) / size);
                        while (y0 <= y1 && last(y0, 1) < j) ++y0;
                        while (y1 >= y0 && first(y1) > j) --y1;
                        for (int by = y0; by <= y1; ++by)
                            for (int bx = 0; bx < nb.x; ++bx) widen(layer[size_t(by) * nb.x + bx], row[size_t(bx)]);
                    }
            },
            vol.voxels);
        std::copy(layer.begin(), layer.end(), r.range.begin() + ptrdiff_t(size_t(bz) * nb.x * nb.y));
    });
    return r;
}

// Opacity zero everywhere on [a, b]: alpha is linear between control points, so zero at both ends
// and at every control point between them.
static bool transparent_over(const TransferFunction& tf, double a, double b) {
    if (evaluate(tf, a).a != 0 || evaluate(tf, b).a != 0) return false;
    return std::none_of(tf.points.begin(), tf.points.end(), [&](const TfPoint& p) { return p.value > a && p.value < b && p.rgba.a != 0; });
}

size_t brick_of(const Occupancy& o, glm::dvec3 c) {
    return brick_index(o.bricks, glm::clamp(glm::ivec3(glm::floor(c / double(o.size))), glm::ivec3(0), o.bricks - 1));
}

long long sample_after_cube(const Occupancy& o, const Volume& vol, const Ray& ray, glm::dvec3 c, double delta, double offset) {
    glm::dvec3 b = glm::clamp(glm::floor(c / double(o.size)), glm::dvec3(0), glm::dvec3(o.bricks - 1));
    double reach = double(std::abs(o.distance[brick_of(o, c)])) - 1;  // bricks of the cube on each side of b
    // The cube's box in world coordinates: index i lies at (i - (n - 1)/2) spacing.
    glm::dvec3 centre = (glm::dvec3(vol.dims) - 1.0) * 0.5;
    glm::dvec3 lo = ((b - reach) * double(o.size) - centre) * vol.spacing, hi = ((b + reach + 1.0) * double(o.size) - centre) * vol.spacing;
    Interval iv = ray_aabb(ray, lo, hi);
    if (iv.empty()) return LLONG_MIN;  // the sample lies on the cube by rounding only: no jump
    return (long long)std::floor(iv.t1 / delta - offset) + 1;
}

Box occupied_box(const Occupancy& o, const Volume& vol, glm::dvec3 domain_half) {
    glm::ivec3 lo(INT32_MAX), hi(INT32_MIN);
    for (size_t b = 0; b < o.distance.size(); ++b)
        if (o.distance[b] < 0) {
            glm::ivec3 p = brick_coord(o.bricks, b);
            lo = glm::min(lo, p), hi = glm::max(hi, p);
        }
    if (lo.x == INT32_MAX) return {glm::dvec3(0), glm::dvec3(-1)};
    glm::dvec3 centre = (glm::dvec3(vol.dims) - 1.0) * 0.5, top = glm::dvec3(vol.dims - 1);
    glm::dvec3 a = (glm::clamp(glm::dvec3(lo * o.size), glm::dvec3(0), top) - centre) * vol.spacing;
    glm::dvec3 z = (glm::clamp(glm::dvec3((hi + 1) * o.size), glm::dvec3(0), top) - centre) * vol.spacing;
    // Bricks on the volume's faces reach the domain's faces (half a voxel further in voxel-cells).
    for (int k = 0; k < 3; ++k) {
        if (lo[k] == 0) a[k] = -domain_half[k];
        if (hi[k] == o.bricks[k] - 1) z[k] = domain_half[k];
    }
    return {(a + z) * 0.5, (z - a) * 0.5};
}

std::string occupancy_key(const Scene& s) {
    std::string key = std::to_string(int(s.render.mode)) + (s.render.skip_empty ? "s" : "-") + (s.render.pre_integrated ? "p" : "-") +
                      std::to_string(int(s.render.filter));
    char buf[64];
    for (const TfPoint& p : s.tf.points) {
        std::snprintf(buf, sizeof buf, " %a %a", p.value, p.rgba.a);
        key += buf;
    }
    std::snprintf(buf, sizeof buf, " %a %a %a %a", s.xray.mu_scale, s.xray.mu_offset, s.xray.knee, s.xray.mu_scale_above);
    return key + buf;
}

bool skips_empty_space(const Scene& s) {
    // Catmull-Rom overshoots its footprint's range, so a brick's range does not bound a tricubic
    // sample's value.
    return s.render.skip_empty && s.render.filter != Filter::Tricubic && (s.render.mode == Mode::Composite || s.render.mode == Mode::Xray);
}

// Per brick, the max-norm distance in bricks to the nearest source brick (0 for a source), by a
// multi-source breadth-first search over the 26 neighbours: one king's move changes each
// coordinate by at most one, so the number of moves is that distance. Without sources: the
// grid's largest side plus one, farther than any ray goes.
static std::vector<int32_t> chebyshev_distance(glm::ivec3 n, const std::vector<uint8_t>& source) {
    const int32_t far = glm::compMax(n) + 1;
    std::vector<int32_t> d(source.size(), far);
    std::vector<size_t> frontier;
    for (size_t b = 0; b < source.size(); ++b)
        if (source[b]) d[b] = 0, frontier.push_back(b);
    for (int32_t step = 1; !frontier.empty() && step < far; ++step) {
        std::vector<size_t> next;
        for (size_t b : frontier) {
            glm::ivec3 p = brick_coord(n, b);
            for (int dz = -1; dz <= 1; ++dz)
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        glm::ivec3 q = p + glm::ivec3(dx, dy, dz);
                        if (glm::any(glm::lessThan(q, glm::ivec3(0))) || glm::any(glm::greaterThanEqual(q, n))) continue;
                        size_t i = brick_index(n, q);
                        if (d[i] == far) d[i] = step, next.push_back(i);
                    }
        }
        frontier.swap(next);
    }
    return d;
}

Occupancy occupancy(const BrickRanges& ranges, const Scene& s) {
    Occupancy o;
    o.bricks = ranges.bricks;
    o.size = ranges.size;
    std::vector<uint8_t> empty(ranges.range.size(), 0), occupied(ranges.range.size(), 1);
    if (skips_empty_space(s)) {
        double entry = 0;  // one entry of the table the GPU interpolates, in value units
        if (s.render.mode == Mode::Composite && s.render.pre_integrated) {
            // The 2D table spans the volume's values too (preint_table); an entry (i, j) is 0
            // exactly where the opacity is 0 between its nodes, so a lookup within one node
            // spacing of a range where it is 0 everywhere is 0 (cpu/preintegration.h).
            double lo = s.tf.points.front().value, hi = s.tf.points.back().value;
            for (const glm::vec2& r : ranges.range) lo = std::min(lo, double(r.x)), hi = std::max(hi, double(r.y));
            entry = (hi > lo ? hi - lo : 1.0) / (s.render.preint_table_size - 1);
        } else if (s.render.mode == Mode::Composite) {
            double lo = s.tf.points.front().value, hi = s.tf.points.back().value;
            entry = (hi > lo ? hi - lo : 1.0) / (kTransferTableSize - 1);
        }
        for (size_t b = 0; b < ranges.range.size(); ++b) {
            double a = ranges.range[b].x, z = ranges.range[b].y;
            empty[b] = s.render.mode == Mode::Xray ? mu_of(s.xray, a) == 0 && mu_of(s.xray, z) == 0
                                                   : transparent_over(s.tf, a - entry, z + entry);
            occupied[b] = !empty[b];
            o.empty += empty[b];
        }
    }
    std::vector<int32_t> to_occupied = chebyshev_distance(o.bricks, occupied), to_empty = chebyshev_distance(o.bricks, empty);
    o.distance.resize(ranges.range.size());
    for (size_t b = 0; b < o.distance.size(); ++b) o.distance[b] = empty[b] ? to_occupied[b] : -to_empty[b];
    return o;
}

}  // namespace sc
