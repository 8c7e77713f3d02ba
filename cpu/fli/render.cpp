#include "cpu/fli/render.h"
#include "cpu/camera.h"
#include "cpu/geometry.h"
#include "cpu/field.h"
#include "cpu/parallel.h"
#include <atomic>
#include <cmath>
#include <numbers>

namespace sc {
namespace {

struct DirectionTap {
    size_t index;
    double weight;
};

// Inter-ray interpolation (section 4.2.3.1): the grid directions around d and their weights.
std::vector<DirectionTap> direction_taps(const FliParams& p, glm::dvec3 d, FliDirectionFilter filter) {
    glm::dvec2 g = fli_grid_coordinates(p, d);
    bool octahedral = p.directions == FliDirections::Octahedral;
    // Grid point (i, j), clamped to the grid; in theta-phi, phi = pi wraps to phi = 0 of the
    // opposite direction.
    auto index = [&](int i, int j) {
        i = std::clamp(i, 0, p.res_theta - 1);
        if (octahedral) j = std::clamp(j, 0, p.res_phi - 1);
        else if (j >= p.res_phi) j -= p.res_phi, i = p.res_theta - 1 - i;
        return size_t(i) * size_t(p.res_phi) + size_t(j);
    };
    if (filter == FliDirectionFilter::Nearest) return {{index(int(std::floor(g.x + 0.5)), int(std::floor(g.y + 0.5))), 1.0}};
    int i0 = int(std::floor(g.x)), j0 = int(std::floor(g.y));
    double fu = g.x - i0, fw = g.y - j0;
    return {{index(i0, j0), (1 - fu) * (1 - fw)}, {index(i0 + 1, j0), fu * (1 - fw)},
            {index(i0, j0 + 1), (1 - fu) * fw}, {index(i0 + 1, j0 + 1), fu * fw}};
}

struct Lookup {
    const FliDatabase& db;
    std::vector<DirectionTap> taps;

    double at_block(glm::ivec3 b) const {
        const glm::ivec3 n = db.grid.blocks;
        b = glm::clamp(b, glm::ivec3(0), n - 1);
        size_t block = (size_t(b.z) * size_t(n.y) + size_t(b.y)) * size_t(n.x) + size_t(b.x);
        double v = 0;
        for (const DirectionTap& t : taps) v += t.weight * fli_value(db, block, t.index);
        return v;
    }
    // Inter-volume interpolation (section 4.2.3.2) at block coordinate q (block centres at
    // integers): nearest, trilinear, or bilinear across the axes other than `skip`.
    double at(glm::dvec3 q, FliPositionFilter filter, int skip = -1) const {
        if (filter == FliPositionFilter::Nearest) return at_block(glm::ivec3(glm::floor(q + 0.5)));
        glm::ivec3 b0(glm::floor(q));
        glm::dvec3 f = q - glm::dvec3(b0);
        if (skip >= 0) b0[skip] = int(std::floor(q[skip] + 0.5)), f[skip] = 0;
        double v = 0;
        for (int c = 0; c < 8; ++c) {
            glm::ivec3 o(c & 1, c >> 1 & 1, c >> 2 & 1);
            if (skip >= 0 && o[skip]) continue;
            double w = 1;
            for (int a = 0; a < 3; ++a) w *= o[a] ? f[a] : 1 - f[a];
            if (w != 0) v += w * at_block(b0 + o);
        }
        return v;
    }
};

}  // namespace

Image render_fli(const Scene& s, const FliDatabase& db, FliRenderStats* stats) {
    const int W = s.output.width, H = s.output.height;
    Volume shape;  // the volume's geometry is all the renderer needs
    shape.dims = db.dims;
    shape.spacing = db.spacing;
    const double delta = sample_distance(s, shape), stride = db.grid.stride;
    const glm::dvec3 half = fli_domain_half(db.params, db.dims, db.spacing);
    const CameraFrame frame = make_frame(s.camera, shape, W, H);
    const FliSettings& fs = s.render.fli;
    Image img = make_image(W, H, output_channels(Mode::Xray));
    std::atomic<uint64_t> lookups{0};
    auto block_coord = [&](glm::dvec3 p) { return world_to_index(shape, p) / stride; };
    parallel_for(size_t(H), [&](size_t row) {
        const int v = int(row);
        uint64_t local = 0;
        for (int u = 0; u < W; ++u) {
            Ray ray = pixel_ray(frame, u, v);
            Interval iv = ray_path(ray, half, s.camera.perspective);
            double L = 0;
            if (!iv.empty() && iv.t1 > iv.t0) {
                Lookup look{db, direction_taps(db.params, ray.dir, fs.direction)};
                if (fs.position == FliPositionFilter::BilinearMajorAxis) {
                    // Segments centred on the crossings of the block-centre planes of the major axis.
                    glm::dvec3 a = glm::abs(ray.dir);
                    int m = a.x >= a.y && a.x >= a.z ? 0 : (a.y >= a.z ? 1 : 2);
                    double q0 = block_coord(ray.origin + iv.t0 * ray.dir)[m], q1 = block_coord(ray.origin + iv.t1 * ray.dir)[m];
                    double dq = (q1 - q0) / (iv.t1 - iv.t0);  // block coordinate per mm along the ray
                    std::vector<double> ts;
                    for (double K = std::ceil(std::min(q0, q1)); K <= std::max(q0, q1); K += 1) ts.push_back(iv.t0 + (K - q0) / dq);
                    if (dq < 0) std::reverse(ts.begin(), ts.end());
                    if (ts.empty()) ts.push_back(0.5 * (iv.t0 + iv.t1));
                    for (size_t k = 0; k < ts.size(); ++k) {
                        double a0 = k == 0 ? iv.t0 : 0.5 * (ts[k - 1] + ts[k]), a1 = k + 1 == ts.size() ? iv.t1 : 0.5 * (ts[k] + ts[k + 1]);
                        L += look.at(block_coord(ray.origin + ts[k] * ray.dir), fs.position, m) * (a1 - a0);
                    }
                    local += ts.size();
                } else {
                    int n = std::max(1, int(std::ceil((iv.t1 - iv.t0) / delta)));
                    double seg = (iv.t1 - iv.t0) / n;
                    for (int k = 0; k < n; ++k) L += look.at(block_coord(ray.origin + (iv.t0 + (k + 0.5) * seg) * ray.dir), fs.position) * seg;
                    local += uint64_t(n);
                }
            }
            img.at(u, v, 0) = float(L);
            img.at(u, v, 1) = float(std::exp(-L));
        }
        lookups += local;
    });
    if (stats) stats->lookups = lookups;
    return img;
}

}  // namespace sc
