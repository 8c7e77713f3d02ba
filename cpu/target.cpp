#include "cpu/target.h"
#include "cpu/error.h"
#include "cpu/formats/loaders.h"
#include <OpenImageIO/imagebuf.h>
#include <algorithm>
#include <cmath>
#include <filesystem>

namespace sc {

Target target_from_line_integrals(int w, int h, std::vector<float> line_integral, const std::string& where) {
    Target t;
    t.width = w, t.height = h;
    t.line_integral = std::move(line_integral);
    t.valid.assign(t.line_integral.size(), 0);
    for (size_t p = 0; p < t.line_integral.size(); ++p) {
        if (std::isfinite(t.line_integral[p])) t.valid[p] = 1, ++t.valid_count;
        else t.line_integral[p] = 0;
    }
    if (t.valid_count == 0) fail(where, "no valid pixel (every L is infinite or NaN, every intensity 0, or every value of a LIN image 0 or less)");
    return t;
}

namespace {

// A DICOM radiograph's L, up to a positive gain and an offset where the image is logarithmic
// (both similarity measures are blind to them): PS3.3 C.8.11.3 (DX image) says how its values
// follow the X-ray intensity I.
Target dicom_target(const std::string& path) {
    const DicomPlane d = load_dicom_plane(path);
    const std::string& rel = d.intensity_relationship;
    double sign = 0;  // L = sign * value for logarithmic images
    bool linear = false;
    if (rel == "LIN") {
        if (d.intensity_sign != 1) fail(path, "(0028,1041) Pixel Intensity Relationship Sign: -1 with LIN (values falling as I rises) is not supported");
        linear = true;  // value proportional to I: L = -ln value, up to an offset
    } else if (rel == "LOG") {
        sign = -double(d.intensity_sign);  // sign +1: value grows with I, so L grows as it falls
    } else if (rel.empty()) {
        // No relationship given: taken as a logarithmic image for display, attenuation shown
        // white (MONOCHROME2: higher values whiter) or black (MONOCHROME1).
        if (d.photometric != "MONOCHROME2" && d.photometric != "MONOCHROME1")
            fail(path, "(0028,0004) Photometric Interpretation: '" + d.photometric + "', an X-ray target is MONOCHROME1 or MONOCHROME2");
        sign = d.photometric == "MONOCHROME2" ? 1 : -1;
    } else {
        fail(path, "(0028,1040) Pixel Intensity Relationship: '" + rel + "' is not LIN or LOG");
    }
    std::vector<float> L(d.values.size());
    for (size_t p = 0; p < d.values.size(); ++p) {
        const double v = d.values[p];
        L[p] = float(linear ? (v > 0 ? -std::log(v) : NAN) : sign * v);
    }
    return target_from_line_integrals(d.width, d.height, std::move(L), path);
}

}  // namespace

Target read_target(const std::string& path) {
    if (!std::filesystem::exists(path)) fail(path, "no such file");
    if (!std::filesystem::is_directory(path) && is_dicom(path)) return dicom_target(path);
    OIIO::ImageBuf buf(path);
    if (!buf.read(0, 0, true, OIIO::TypeDesc::FLOAT)) fail(path, "cannot read image: " + buf.geterror());
    const OIIO::ImageSpec& spec = buf.spec();
    const std::vector<std::string>& names = spec.channelnames;
    auto index_of = [&](const char* name) { return int(std::find(names.begin(), names.end(), name) - names.begin()); };
    int channel = index_of("L");
    const bool line = channel < spec.nchannels;
    if (!line) channel = index_of("I");
    if (channel >= spec.nchannels) {
        if (spec.nchannels != 1)
            fail(path, "channels: needs an L or I channel, or a single intensity channel (it has " + std::to_string(spec.nchannels) + ")");
        channel = 0;
    }
    std::vector<float> all(size_t(spec.width) * size_t(spec.height) * size_t(spec.nchannels));
    buf.get_pixels(OIIO::ROI::All(), OIIO::TypeDesc::FLOAT, all.data());
    std::vector<float> L(size_t(spec.width) * size_t(spec.height));
    for (size_t p = 0; p < L.size(); ++p) {
        const float v = all[p * size_t(spec.nchannels) + size_t(channel)];
        L[p] = line ? v : (v > 0 ? -std::log(v) : NAN);
    }
    return target_from_line_integrals(spec.width, spec.height, std::move(L), path);
}

}  // namespace sc
