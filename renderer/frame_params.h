#pragma once
// What every GPU path fills alike: the FrameParams block (glsl/shared.h) and the mode and flags
// its pipelines are specialised for. One definition, so the ray caster and the slicing paths
// cannot map a scene differently.
#include "cpu/camera.h"
#include "cpu/scene.h"
#include "cpu/volume.h"
#include "glsl/shared.h"
#include "renderer/volume_textures.h"

namespace sc {

// The camera, box, texture map, transfer table (corrected for the sample distance), X-ray
// mapping, image, and the map from the scalar texture's texels to values, of one frame.
shader::FrameParams frame_params(const Scene& s, const Volume& vol, const CameraFrame& f, const ScalarFormat& stored);

// The shaders' mode number (kMode*) and flags (kFlag*: perspective, pre-classification, early
// termination, jitter, empty-space skipping) for a scene.
int mode_constant(Mode m);
int flag_constants(const Scene& s);

}  // namespace sc
