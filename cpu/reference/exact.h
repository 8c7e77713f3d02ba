#pragma once
// Exact X-ray line integrals (render.integration, docs/CONVENTIONS.md "Integration"): the integral
// of mu along a pixel's ray through the box between the outermost voxel centres, cell by cell,
// instead of the sampled sum. `half`: the box's half extent (cpu/field.h, domain_half_extent); beyond
// the outermost centres the border voxels' values hold. Each returns L = ∫ mu dt in the units of mu times mm, and adds the
// cells it crossed to `cells` (the work, where a sampled ray counts samples).
#include "cpu/camera.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include <cstdint>

namespace sc {

// "siddon": the nearest-voxel field, constant over each voxel's cell (boundaries half-way between
// centres), traversed incrementally (Siddon 1985, in Jacobs et al. 1998's incremental form).
// `pre`: mu classified per voxel (the same as mapping the nearest voxel's value).
double siddon_integral(const Volume& vol, const XrayMapping& x, const Ray& ray, glm::dvec3 half, bool perspective, uint64_t* cells = nullptr);

// "trilinear-exact": the trilinear field, a cubic in t inside each cell between centres; with the
// clamp of mu at 0 (post-classified) the cubic's roots split the cell, and each positive piece is
// integrated in closed form. `pre`: the trilinear interpolant of the voxels' mu, never negative.
double trilinear_exact_integral(const Volume& vol, const XrayMapping& x, const Ray& ray, glm::dvec3 half, bool perspective, bool pre,
                                uint64_t* cells = nullptr);

}  // namespace sc
