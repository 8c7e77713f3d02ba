#pragma once
// What a ray samples, and where: the volume through a filter, its pre-classified copy, the X-ray
// mapping, gradients and shading, the sample distance and the jitter offset. Shared by the
// reference ray caster, its error bounds, and the GPU paths that must sample as it does.
#include "cpu/filter.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <algorithm>
#include <cmath>
#include <vector>

namespace sc {

// What a pixel's ray sees: the volume, its classified form for pre-classification, the filter.
// Classification depends on a voxel's value alone, so for an integer volume it is kept per stored
// value (256 or 65536 entries, indexed by stored - value_base) instead of per voxel: the same
// numbers at a fraction of the memory. Float volumes keep one entry per voxel.
struct Field {
    const Volume& vol;
    std::vector<glm::vec4> classified;  // pre-classification: classify() per voxel or per stored value
    std::vector<float> mu;              // xray pre-classification: mu per voxel or per stored value
    Filter filter;
    Classified kind = Classified::Composite;
    bool by_value = false;              // the tables above are indexed by stored value
    int value_base = 0;                 // the stored value of entry 0

    size_t entry(size_t n) const { return by_value ? size_t(stored_integer(vol, n) - value_base) : n; }
    glm::vec4 classified_at(size_t n) const { return classified[entry(n)]; }
    float mu_at(size_t n) const { return mu[entry(n)]; }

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
        return sample<double>([&](int i, int j, int k) { return voxel(vol, i, j, k); }, c);
    }
    glm::dvec4 rgba(glm::dvec3 c) const {
        return sample<glm::dvec4>([&](int i, int j, int k) { return glm::dvec4(classified_at(voxel_index(vol, i, j, k))); }, c);
    }
    double mu_pre(glm::dvec3 c) const {
        return sample<double>([&](int i, int j, int k) { return double(mu_at(voxel_index(vol, i, j, k))); }, c);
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

inline double mu_of(const XrayMapping& x, double value) {
    if (value > x.knee) return std::max(0.0, x.mu_scale * x.knee + x.mu_offset + x.mu_scale_above * (value - x.knee));
    return std::max(0.0, x.mu_scale * value + x.mu_offset);
}

// Head-light Blinn-Phong (render.shading, cpu/scene.h): light and eye along -dir, so the half
// vector is -dir too; two-sided, so x = |n . dir| serves as both n.l and n.h.
inline double head_light(glm::dvec3 gradient, double len, glm::dvec3 dir) { return std::abs(glm::dot(gradient / len, dir)); }

// Iso: the opaque colour at the crossing, lit; x = 1 where the gradient vanishes.
inline glm::dvec3 shade(const Shading& sh, glm::dvec3 colour, glm::dvec3 gradient, glm::dvec3 dir) {
    double len = glm::length(gradient);
    double x = len > 0 ? head_light(gradient, len, dir) : 1.0;
    return colour * (sh.ambient + sh.diffuse * x) + sh.specular * std::pow(x, sh.shininess);
}

// Gradient-magnitude opacity modulation: the factor a composite sample's opacity and colour take.
inline double gradient_opacity(const Shading& sh, double len) {
    if (sh.opacity_hi <= 0) return 1.0;
    return std::clamp((len - sh.opacity_lo) / (sh.opacity_hi - sh.opacity_lo), 0.0, 1.0);
}

// Composite: a classified sample with associated colour (opacity-corrected already) lit as
// C (ambient + diffuse x) + a specular x^shininess, the specular highlight white and weighted by
// the sample's opacity so the colour stays associated; unlit where the gradient is no longer
// than gradient_threshold (its direction is noise there). Then the gradient opacity.
inline glm::dvec4 shade_sample(const Shading& sh, glm::dvec4 s, glm::dvec3 gradient, glm::dvec3 dir) {
    const double len = glm::length(gradient);
    glm::dvec3 c(s);
    if (len > sh.gradient_threshold) {
        const double x = head_light(gradient, len, dir);
        c = c * (sh.ambient + sh.diffuse * x) + s.a * sh.specular * std::pow(x, sh.shininess);
    }
    const double f = gradient_opacity(sh, len);
    return glm::dvec4(c * f, s.a * f);
}

// Distance between samples in mm: step times the finest spacing.
double sample_distance(const Scene& scene, const Volume& vol);

// Half the size of the box rays integrate over (volume.domain, docs/CONVENTIONS.md): between the
// outermost voxel centres ("voxel-centres"), or half a voxel further on each side, each voxel a
// cell of its spacing with the border voxel's value held to the cell's edge ("voxel-cells").
inline glm::dvec3 domain_half_extent(const Scene& scene, const Volume& vol) {
    return half_extent(vol) + (scene.volume.cells_domain ? 0.5 * vol.spacing : glm::dvec3(0.0));
}

// The classified form a mode samples (see transfer.h).
Classified classified_kind(Mode m);

// The jitter offset in [0, 1) of a pixel, the same integer hash the shader uses.
double jitter_offset(uint32_t seed, uint32_t pixel);

// Entries of a pre-classified table: one per stored value an integer type can hold, one per
// voxel of a float volume.
size_t classified_entries(const Volume& vol);
// Builds the classified tables that pre-classification samples.
Field make_field(const Scene& s, const Volume& vol, double delta);

}  // namespace sc
