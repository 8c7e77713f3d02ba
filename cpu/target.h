#pragma once
// The X-ray image a 2D/3D registration matches DRRs to (issue 17): line integrals L per pixel and
// the pixels that are valid. Read through OpenImageIO, so EXR, PNG and TIFF alike:
// - an image with an L channel (slicecast's X-ray EXRs): L as stored;
// - else one with an I channel: L = -ln I;
// - else a single channel (a 16-bit PNG or TIFF from a detector): the intensity I, an integer
//   image's full scale being 1 (OpenImageIO's conversion), and L = -ln I.
// - a DICOM file (a single-frame radiograph, cpu/formats/loaders.h): L from its values by the
//   Pixel Intensity Relationship, "LIN" (L = -ln value) or "LOG" (L = -sign value, up to a gain
//   and an offset, to which both similarity measures are blind), or where it is absent by the
//   photometric interpretation of a display image (MONOCHROME2: L = value; MONOCHROME1: -value).
// A pixel is valid where its L is finite: I = 0 (no signal, a collimator's shadow) and NaN are not.
#include <cstdint>
#include <string>
#include <vector>

namespace sc {

struct Target {
    int width = 0, height = 0;
    std::vector<float> line_integral;  // L, row 0 at the top; 0 where not valid
    std::vector<uint8_t> valid;
    size_t valid_count = 0;
};

// A w x h target from per-pixel L (row 0 at the top): valid where L is finite, 0 elsewhere.
// Refused with one line naming `where` where no pixel is valid.
Target target_from_line_integrals(int w, int h, std::vector<float> line_integral, const std::string& where);

// Throws UserError naming the file: unreadable, no L or I channel and more than one channel, or
// no valid pixel.
Target read_target(const std::string& path);

}  // namespace sc
