#pragma once
// The geometry of 2D/3D registration (issue 17, docs/REGISTRATION.md): the six pose parameters,
// the coarse-to-fine levels' scenes and targets, and the error a registration is judged by.
// renderer/register.h runs the search on the device.
#include "cpu/scene.h"
#include "cpu/target.h"
#include "cpu/volume.h"
#include <array>
#include <span>
#include <string>
#include <vector>

namespace sc {

// A rigid change of the volume's pose: a rotation vector (degrees; the axis r / |r|, the angle
// |r|) about `centre` (world, mm), then a translation (mm):
//   world_from_volume = Tr(centre + t) R(r) Tr(-centre) start.
// Degrees and millimetres are alike in size here: one degree moves a point 100 mm from the centre
// by 1.7 mm, so the optimiser's one step length suits both.
using PoseParams = std::array<double, 6>;  // r (3), t (3)
glm::dmat4 moved_pose(const PoseParams& p, const glm::dmat4& start, glm::dvec3 centre);

// The volume's box centre in its own frame (centred: the origin; patient: the file's centre).
glm::dvec3 volume_centre(const Volume& vol, const VolumeSpec& spec);

// The points the target registration error is averaged over, in the volume's own frame: the
// 3 x 3 x 3 grid at -1/2, 0 and 1/2 of the half-extent along each of the box's axes (the box's
// inner half, where the anatomy is; van de Kraats et al., IEEE TMI 24(9), 2005, average over
// points of the volume of interest).
std::vector<glm::dvec3> error_points(const Volume& vol, const VolumeSpec& spec);
// mTRE: the mean distance between the points as `a` and as `b` place them in the world.
double mean_target_error(const glm::dmat4& a, const glm::dmat4& b, std::span<const glm::dvec3> points);

// A level of the coarse-to-fine search: the detector binned by `factor` (factor x factor pixels
// become one), DRRs sampled at `step` voxels.
struct RegistrationLevel {
    int factor = 1;
    double step = 1.0;
};
// The scene's camera with its detector (or image) binned: detectors get pixels / f of spacing
// f times; a projection matrix's u and v rows are divided by f (pixel (i, j)'s centre at
// (i + 1/2, j + 1/2) stays a pixel centre); an orbit camera's image is divided. Refused with one
// line where f does not divide the image's columns and rows.
Scene binned_scene(const Scene& scene, const RegistrationLevel& level);
// The target's L averaged over each f x f block; a block is valid where all its pixels are.
Target binned_target(const Target& target, int factor);

// A rigid 4 x 4 from INIT.json: the matrix itself (4 rows of 4, or 16 numbers, row-major) or an
// object whose "transform" holds it (a RESULT.json serves as an init). Refused with one line
// naming the file: unreadable, not JSON, not a rigid transform.
glm::dmat4 read_rigid_transform(const std::string& path);

}  // namespace sc
