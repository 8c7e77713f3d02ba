#pragma once
// What a ray samples, and where: the volume through a filter, its pre-classified copy, the X-ray
// mapping, gradients and shading, the sample distance and the jitter offset. Shared by the
// reference ray caster, its error bounds, and the GPU paths that must sample as it does.
#include "cpu/filter.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cmath>
#include <vector>

namespace sc {

// What a pixel's ray sees: the volume, its classified copy for pre-classification, the filter.
struct Field {
    const Volume& vol;
    std::vector<glm::vec4> classified;  // pre-classification: classify() per voxel
    std::vector<float> mu;              // xray pre-classification: mu per voxel
    Filter filter;
    Classified kind = Classified::Composite;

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

inline double mu_of(const XrayMapping& x, double value) { return std::max(0.0, x.mu_scale * value + x.mu_offset); }

// Head-light Blinn-Phong: light and eye along -dir, so the half vector is -dir too. Two-sided.
inline glm::dvec3 shade(glm::dvec3 colour, glm::dvec3 gradient, glm::dvec3 dir) {
    double len = glm::length(gradient);
    double ndotl = len > 0 ? std::abs(glm::dot(gradient / len, dir)) : 1.0;
    constexpr double ka = 0.1, kd = 0.7, ks = 0.2, shininess = 32;
    return colour * (ka + kd * ndotl) + ks * std::pow(ndotl, shininess);
}

// Distance between samples in mm: step times the finest spacing.
double sample_distance(const Scene& scene, const Volume& vol);

// The classified form a mode samples (see transfer.h).
Classified classified_kind(Mode m);

// The jitter offset in [0, 1) of a pixel, the same integer hash the shader uses.
double jitter_offset(uint32_t seed, uint32_t pixel);

// Builds the per-voxel copies that pre-classification samples.
Field make_field(const Scene& s, const Volume& vol, double delta);

}  // namespace sc
