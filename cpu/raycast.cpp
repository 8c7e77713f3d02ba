#include "cpu/raycast.h"
#include "cpu/camera.h"
#include "cpu/filter.h"
#include "cpu/geometry.h"
#include <atomic>
#include <cmath>
#include <limits>
#include <thread>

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

namespace {

// What a pixel's ray sees: the volume, its classified copy for pre-classification, the filter.
struct Field {
    const Volume& vol;
    std::vector<glm::vec4> classified;  // pre-classification: classify() per voxel
    std::vector<float> mu;              // xray pre-classification: mu per voxel
    Filter filter;

    template <class T, class F>
    T sample(const F& fetch, glm::dvec3 c) const {
        switch (filter) {
            case Filter::Nearest: return sample_nearest<T>(fetch, vol.dims, c);
            case Filter::Trilinear: return sample_trilinear<T>(fetch, vol.dims, c);
            case Filter::Tricubic: return sample_tricubic<T>(fetch, vol.dims, c);
        }
        return T(0);
    }
    double scalar(glm::dvec3 c) const {
        return sample<double>([&](int i, int j, int k) { return double(voxel(vol, i, j, k)); }, c);
    }
    glm::dvec4 rgba(glm::dvec3 c) const {
        return sample<glm::dvec4>([&](int i, int j, int k) { return glm::dvec4(classified[voxel_index(vol, i, j, k)]); }, c);
    }
    double mu_pre(glm::dvec3 c) const {
        return sample<double>([&](int i, int j, int k) { return double(mu[voxel_index(vol, i, j, k)]); }, c);
    }
    // World-space gradient by central differences one voxel apart on each axis.
    glm::dvec3 gradient(glm::dvec3 c) const {
        glm::dvec3 g, hi = glm::dvec3(vol.dims - 1);
        for (int a = 0; a < 3; ++a) {
            glm::dvec3 p = c, m = c;
            p[a] = std::min(c[a] + 1, hi[a]);
            m[a] = std::max(c[a] - 1, 0.0);
            g[a] = (scalar(p) - scalar(m)) / ((p[a] - m[a]) * vol.spacing[a]);
        }
        return g;
    }
};

double mu_of(const XrayMapping& x, double value) { return std::max(0.0, x.mu_scale * value + x.mu_offset); }

// Head-light Blinn-Phong: light and eye along -dir, so the half vector is -dir too. Two-sided.
glm::dvec3 shade(glm::dvec3 colour, glm::dvec3 gradient, glm::dvec3 dir) {
    double len = glm::length(gradient);
    double ndotl = len > 0 ? std::abs(glm::dot(gradient / len, dir)) : 1.0;
    constexpr double ka = 0.1, kd = 0.7, ks = 0.2, shininess = 32;
    return colour * (ka + kd * ndotl) + ks * std::pow(ndotl, shininess);
}

struct PixelResult { glm::dvec4 value{0}; uint64_t samples = 0; bool ambiguous = false; };

PixelResult trace(const Scene& s, const Field& field, const Ray& ray, double delta, double offset, glm::dvec3 half,
                  const Ambiguity* amb) {
    PixelResult out;
    Interval iv = ray_box(ray, half);
    if (s.camera.perspective) iv.t0 = std::max(iv.t0, 0.0);
    SampleRange range = sample_range(iv, delta, offset);
    if (amb && !iv.empty()) {
        // Within rounding of an integer, the other implementation may take one sample more or less.
        for (double t : {iv.t0 / delta - offset, iv.t1 / delta - offset}) {
            double frac = std::abs(t - std::round(t));
            out.ambiguous |= frac <= amb->t_rel_eps * (1 + std::abs(t));
        }
    }
    const Mode mode = s.render.mode;
    const bool pre = s.render.pre_classification;
    const double eps = amb ? amb->value_eps : -1;
    double prev = 0, best = -std::numeric_limits<double>::infinity();
    glm::dvec3 best_c{0};
    for (long long k = range.first; k <= range.last; ++k) {
        double t = (double(k) + offset) * delta;
        glm::dvec3 c = glm::clamp(world_to_index(field.vol, ray.origin + t * ray.dir), glm::dvec3(0), glm::dvec3(field.vol.dims - 1));
        ++out.samples;
        switch (mode) {
            case Mode::Composite: {
                glm::dvec4 smp = pre ? field.rgba(c) : classify(s.tf, field.scalar(c), Classified::Composite, delta);
                out.value += (1 - out.value.a) * smp;
                if (s.render.early_termination) {
                    out.ambiguous |= amb && std::abs(out.value.a - kEarlyTerminationAlpha) < amb->value_eps;
                    if (out.value.a >= kEarlyTerminationAlpha) return out;
                }
                break;
            }
            case Mode::Xray:
                out.value.x += (pre ? field.mu_pre(c) : mu_of(s.xray, field.scalar(c))) * delta;
                break;
            case Mode::Mip: {
                double v = field.scalar(c);
                if (pre && v > best - 2 * eps && k > range.first) out.ambiguous |= amb && std::abs(v - best) <= 2 * eps;
                if (v > best) best = v, best_c = c;
                break;
            }
            case Mode::Iso: {
                double v = field.scalar(c);
                out.ambiguous |= amb && std::abs(v - s.render.isovalue) <= eps;
                if (k > range.first && (prev < s.render.isovalue) != (v < s.render.isovalue)) {
                    // Linear refinement between the two samples that bracket the crossing.
                    double w = (s.render.isovalue - prev) / (v - prev);
                    glm::dvec3 hit = world_to_index(field.vol, ray.origin + (t - (1 - w) * delta) * ray.dir);
                    hit = glm::clamp(hit, glm::dvec3(0), glm::dvec3(field.vol.dims - 1));
                    glm::dvec3 colour = pre ? glm::dvec3(field.rgba(hit))
                                            : glm::dvec3(classify(s.tf, s.render.isovalue, Classified::Iso, delta));
                    out.value = {shade(colour, field.gradient(hit), ray.dir), 1.0};
                    return out;
                }
                prev = v;
                break;
            }
        }
    }
    if (mode == Mode::Xray) out.value.y = std::exp(-out.value.x);
    if (mode == Mode::Mip && out.samples > 0)
        out.value = pre ? field.rgba(best_c) : classify(s.tf, best, Classified::Mip, delta);
    return out;
}

}  // namespace

Image raycast_cpu(const Scene& s, const Volume& vol, RaycastStats* stats, Ambiguity* amb) {
    const int W = s.output.width, H = s.output.height;
    const double delta = sample_distance(s, vol);
    Field field{vol, {}, {}, s.render.filter};
    if (s.render.pre_classification && s.render.mode != Mode::Xray) {
        Classified kind = s.render.mode == Mode::Composite ? Classified::Composite
                          : s.render.mode == Mode::Mip     ? Classified::Mip
                                                           : Classified::Iso;
        field.classified.resize(vol.data.size());
        for (size_t i = 0; i < vol.data.size(); ++i) field.classified[i] = glm::vec4(classify(s.tf, vol.data[i], kind, delta));
    }
    if (s.render.pre_classification && s.render.mode == Mode::Xray) {
        field.mu.resize(vol.data.size());
        for (size_t i = 0; i < vol.data.size(); ++i) field.mu[i] = float(mu_of(s.xray, vol.data[i]));
    }
    Image img = make_image(W, H, s.render.mode == Mode::Xray ? std::vector<std::string>{"L", "I"}
                                                             : std::vector<std::string>{"R", "G", "B", "A"});
    if (amb) amb->flags.assign(size_t(W) * H, 0);
    const CameraFrame frame = make_frame(s.camera, vol, W, H);
    const glm::dvec3 half = half_extent(vol);
    std::atomic<int> next_row{0};
    std::atomic<uint64_t> samples{0};
    auto worker = [&] {
        uint64_t local = 0;
        for (int v; (v = next_row++) < H;)
            for (int u = 0; u < W; ++u) {
                uint32_t pixel = uint32_t(v) * uint32_t(W) + uint32_t(u);
                double offset = s.render.jitter ? jitter_offset(s.render.seed, pixel) : 0.0;
                PixelResult r = trace(s, field, pixel_ray(frame, u, v), delta, offset, half, amb);
                local += r.samples;
                for (size_t c = 0; c < img.channels.size(); ++c) img.at(u, v, int(c)) = float(r.value[int(c)]);
                if (amb) amb->flags[pixel] = r.ambiguous;
            }
        samples += local;
    };
    unsigned n = std::max(1u, std::thread::hardware_concurrency());
    std::vector<std::thread> threads;
    for (unsigned i = 0; i < n; ++i) threads.emplace_back(worker);
    for (auto& t : threads) t.join();
    if (stats) stats->samples = samples;
    return img;
}

}  // namespace sc
