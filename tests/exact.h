#pragma once
// Exact X-ray images of the Shepp-Logan phantom for tests, computed independently of
// cpu/phantom.cpp, and the relative L1 error of an X-ray image against them.
#include "cpu/camera.h"
#include "cpu/image.h"
#include <cmath>

namespace sc {

// The exact line integral, computed here independently of cpu/phantom.cpp: Kak & Slaney's table
// again, each ellipsoid as a matrix M taking normalised coordinates to its unit sphere, and the
// chord from the half-b form of the quadratic |M (q0 + s dq) - M c|^2 = 1.
inline double exact_integral(glm::dvec3 origin, glm::dvec3 dir, double extent) {
    struct E { double a, b, c, x, y, z, phi, rho; };
    static const E table[10] = {{0.69, 0.92, 0.9, 0, 0, 0, 0, 2},          {0.6624, 0.874, 0.88, 0, 0, 0, 0, -0.98},
                                {0.41, 0.16, 0.21, -0.22, 0, -0.25, 108, -0.02}, {0.31, 0.11, 0.22, 0.22, 0, -0.25, 72, -0.02},
                                {0.21, 0.25, 0.5, 0, 0.35, -0.25, 0, 0.02},  {0.046, 0.046, 0.046, 0, 0.1, -0.25, 0, 0.02},
                                {0.046, 0.023, 0.02, -0.08, -0.65, -0.25, 0, 0.01}, {0.046, 0.023, 0.02, 0.06, -0.65, -0.25, 90, 0.01},
                                {0.056, 0.04, 0.1, 0.06, -0.105, 0.625, 90, 0.02}, {0.056, 0.056, 0.1, 0, 0.1, 0.625, 0, -0.02}};
    double h = extent / 2, total = 0;
    for (const E& e : table) {
        double ang = e.phi * M_PI / 180;
        // Rows: x' = x cos + y sin, y' = -x sin + y cos, z' = z; then divided by the semi-axes.
        glm::dmat3 rot_t(glm::dvec3(std::cos(ang), -std::sin(ang), 0), glm::dvec3(std::sin(ang), std::cos(ang), 0), glm::dvec3(0, 0, 1));
        glm::dmat3 m = glm::dmat3(glm::dvec3(1 / e.a, 0, 0), glm::dvec3(0, 1 / e.b, 0), glm::dvec3(0, 0, 1 / e.c)) * rot_t;
        glm::dvec3 p = m * (origin / h - glm::dvec3(e.x, e.y, e.z)), q = m * (dir / h);
        double qq = glm::dot(q, q), pq = glm::dot(p, q), disc = pq * pq - qq * (glm::dot(p, p) - 1);
        if (disc > 0) total += e.rho * 2 * std::sqrt(disc) / qq;  // the chord length in world mm
    }
    return total;
}

// Sum over pixels of |L - exact| over the sum of exact, for an image of `scene` (mu = mu_scale * density).
inline double xray_relative_l1(const Image& img, const Scene& scene, const Volume& vol, double mu_scale) {
    CameraFrame f = make_frame(scene.camera, vol, img.width, img.height);
    double err = 0, total = 0;
    for (int v = 0; v < img.height; ++v)
        for (int u = 0; u < img.width; ++u) {
            Ray r = pixel_ray(f, u, v);
            double exact = mu_scale * exact_integral(r.origin, r.dir, 256);
            err += std::abs(img.at(u, v, 0) - exact), total += exact;
        }
    return err / total;
}

}  // namespace sc
