#include "cpu/phantom.h"
#include "cpu/error.h"
#include "cpu/geometry.h"
#include <array>
#include <cmath>
#include <numbers>

namespace sc {
namespace {

struct Ellipsoid { double a, b, c, x0, y0, z0, phi_deg, density; };

// Kak & Slaney, Principles of Computerized Tomographic Imaging (1988), p. 102.
constexpr std::array<Ellipsoid, 10> kSheppLogan = {{
    {0.6900, 0.920, 0.900, 0, 0, 0, 0, 2.00},
    {0.6624, 0.874, 0.880, 0, 0, 0, 0, -0.98},
    {0.4100, 0.160, 0.210, -0.22, 0, -0.25, 108, -0.02},
    {0.3100, 0.110, 0.220, 0.22, 0, -0.25, 72, -0.02},
    {0.2100, 0.250, 0.500, 0, 0.35, -0.25, 0, 0.02},
    {0.0460, 0.046, 0.046, 0, 0.10, -0.25, 0, 0.02},
    {0.0460, 0.023, 0.020, -0.08, -0.65, -0.25, 0, 0.01},
    {0.0460, 0.023, 0.020, 0.06, -0.65, -0.25, 90, 0.01},
    {0.0560, 0.040, 0.100, 0.06, -0.105, 0.625, 90, 0.02},
    {0.0560, 0.056, 0.100, 0, 0.10, 0.625, 0, -0.02},
}};

// Ellipsoid frame: translate to its centre, rotate by -phi about z, scale by the semi-axes.
glm::dvec3 to_unit_sphere(const Ellipsoid& e, glm::dvec3 q, bool is_direction) {
    glm::dvec3 d = is_direction ? q : q - glm::dvec3(e.x0, e.y0, e.z0);
    double phi = e.phi_deg * std::numbers::pi / 180.0, c = std::cos(phi), s = std::sin(phi);
    return {(d.x * c + d.y * s) / e.a, (-d.x * s + d.y * c) / e.b, d.z / e.c};
}

}  // namespace

double shepp_logan_density(glm::dvec3 q) {
    double rho = 0;
    for (const Ellipsoid& e : kSheppLogan) {
        glm::dvec3 u = to_unit_sphere(e, q, false);
        if (glm::dot(u, u) <= 1.0) rho += e.density;
    }
    return rho;
}

double marschner_lobb_density(glm::dvec3 q) {
    constexpr double fM = 6.0, alpha = 0.25, pi = std::numbers::pi;
    double r = std::sqrt(q.x * q.x + q.y * q.y);
    double rho_r = std::cos(2.0 * pi * fM * std::cos(pi * r / 2.0));
    return (1.0 - std::sin(pi * q.z / 2.0) + alpha * (1.0 + rho_r)) / (2.0 * (1.0 + alpha));
}

Volume make_phantom(const std::string& name, glm::ivec3 dims, double extent_mm) {
    const std::string where = "volume.phantom";
    double (*density)(glm::dvec3) = nullptr;
    if (name == "shepp-logan") density = shepp_logan_density;
    else if (name == "marschner-lobb") density = marschner_lobb_density;
    else fail(where, "unknown phantom '" + name + "' (shepp-logan, marschner-lobb)");
    for (int a = 0; a < 3; ++a)
        if (dims[a] < 2) fail("volume.size", "each phantom dimension must be at least 2");
    if (!(extent_mm > 0) || !std::isfinite(extent_mm)) fail("volume.extent_mm", "must be a positive number");

    checked_voxel_count(dims, "volume.size");
    Volume v = float_volume(dims, glm::dvec3(extent_mm) / glm::dvec3(dims - 1));
    std::span<float> data = float_voxels(v);
    v.source = name + " phantom";
    for (int k = 0; k < dims.z; ++k)
        for (int j = 0; j < dims.y; ++j)
            for (int i = 0; i < dims.x; ++i) {
                glm::dvec3 q = glm::dvec3(2 * i, 2 * j, 2 * k) / glm::dvec3(dims - 1) - 1.0;
                data[voxel_index(v, i, j, k)] = float(density(q));
            }
    return v;
}

double shepp_logan_line_integral(glm::dvec3 o, glm::dvec3 d, double t0, double t1, double extent_mm) {
    // In normalised coordinates the line is q(t) = (o + t d) / h, h = extent/2.
    double h = extent_mm / 2.0, total = 0;
    for (const Ellipsoid& e : kSheppLogan) {
        glm::dvec3 uo = to_unit_sphere(e, o / h, false), ud = to_unit_sphere(e, d / h, true);
        // |uo + t ud|^2 = 1
        double A = glm::dot(ud, ud), B = 2 * glm::dot(uo, ud), C = glm::dot(uo, uo) - 1;
        double disc = B * B - 4 * A * C;
        if (disc <= 0) continue;
        double sq = std::sqrt(disc);
        double ta = (-B - sq) / (2 * A), tb = (-B + sq) / (2 * A);
        double lo = std::max(ta, t0), hi = std::min(tb, t1);
        if (hi > lo) total += e.density * (hi - lo);
    }
    return total;
}

}  // namespace sc
