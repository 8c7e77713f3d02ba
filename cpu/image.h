#pragma once
// Float images and their files: EXR (32-bit float, linear) and a PNG preview, both through
// OpenImageIO, each written to a temporary file and renamed so no partial file is left.
#include <map>
#include <cmath>
#include <string>
#include <vector>

namespace sc {

struct Image {
    int width = 0, height = 0;
    std::vector<std::string> channels;  // "R","G","B","A" or "L","I"
    std::vector<float> pixels;          // interleaved, row 0 at the top
    float& at(int x, int y, int c) { return pixels[(size_t(y) * width + x) * channels.size() + c]; }
    float at(int x, int y, int c) const { return pixels[(size_t(y) * width + x) * channels.size() + c]; }
};

Image make_image(int width, int height, std::vector<std::string> channels);

// Attributes go into the EXR header as strings or floats ("slicecast:method", ...).
struct ImageAttributes {
    std::map<std::string, std::string> strings;
    std::map<std::string, float> floats;
    std::string compression = "zip";  // OpenEXR compression; "none" writes fastest
};

void write_exr(const Image& img, const std::string& path, const ImageAttributes& attrs = {});
// sRGB preview: RGBA composited over `background`; an L/I image shows I.
void write_png_preview(const Image& img, const std::string& path, float background = 0.0f);
Image read_exr(const std::string& path);

struct DiffResult {
    double rmse = 0, max_abs = 0, psnr = 0, mean_abs = 0;
    int worst_x = 0, worst_y = 0, worst_channel = 0;
    size_t over = 0;  // pixels where some channel differs by more than `over_threshold`
};
// Compares channel by channel (OpenImageIO's ImageBufAlgo::compare); sizes and channels must match.
DiffResult diff_images(const Image& a, const Image& b, double over_threshold = INFINITY);
// |a - b| per pixel and channel, for a difference image written beside a failing test.
Image difference_image(const Image& a, const Image& b);

}  // namespace sc
