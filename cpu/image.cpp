#include "cpu/image.h"
#include "cpu/error.h"
#include "cpu/io.h"
#include "cpu/scene.h"
#include <OpenImageIO/imagebuf.h>
#include <OpenImageIO/imagebufalgo.h>
#include <OpenImageIO/imageio.h>
#include <algorithm>
#include <cfloat>
#include <cmath>
#include <filesystem>

namespace sc {
namespace fs = std::filesystem;
using namespace OIIO;

Image make_image(int width, int height, std::vector<std::string> channels) {
    Image img{width, height, std::move(channels), {}};
    img.pixels.assign(size_t(width) * height * img.channels.size(), 0.0f);
    return img;
}

static void write_buffer(const ImageBuf& buf, const std::string& path) {
    fs::path parent = fs::path(path).parent_path();
    std::error_code ec;
    if (!parent.empty()) fs::create_directories(parent, ec);
    if (ec) fail(path, "cannot create folder '" + parent.string() + "': " + ec.message());
    write_through_temporary(path, "image", [&](const std::string& tmp) {
        if (buf.write(tmp)) return std::string();
        std::string error = buf.geterror();
        return error.empty() ? std::string("OpenImageIO could not write it") : error;
    });
}

void write_exr(const Image& img, const std::string& path, const ImageAttributes& attrs) {
    ImageSpec spec(img.width, img.height, int(img.channels.size()), TypeDesc::FLOAT);
    spec.channelnames = img.channels;
    spec.alpha_channel = -1;
    for (size_t c = 0; c < img.channels.size(); ++c)
        if (img.channels[c] == "A") spec.alpha_channel = int(c);
    spec.attribute("compression", attrs.compression);
    for (auto& [k, v] : attrs.strings) spec.attribute(k, v);
    for (auto& [k, v] : attrs.floats) spec.attribute(k, v);
    ImageBuf buf(spec, const_cast<float*>(img.pixels.data()));
    write_buffer(buf, path);
}

static float to_srgb(float x) {
    x = std::clamp(x, 0.0f, 1.0f);
    return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}

void write_png_preview(const Image& img, const std::string& path, float background) {
    ImageSpec spec(img.width, img.height, 3, TypeDesc::UINT8);
    std::vector<float> rgb(size_t(img.width) * img.height * 3);
    bool xray = img.channels.size() >= 2 && img.channels[0] == "L";
    for (int y = 0; y < img.height; ++y)
        for (int x = 0; x < img.width; ++x) {
            float* o = &rgb[(size_t(y) * img.width + x) * 3];
            if (xray) {
                o[0] = o[1] = o[2] = to_srgb(img.at(x, y, 1));
            } else {
                float a = img.at(x, y, 3);
                for (int c = 0; c < 3; ++c) o[c] = to_srgb(img.at(x, y, c) + (1 - a) * background);
            }
        }
    ImageBuf src(ImageSpec(img.width, img.height, 3, TypeDesc::FLOAT), rgb.data());
    ImageBuf out(spec);
    ImageBufAlgo::copy(out, src, TypeDesc::UINT8);
    write_buffer(out, path);
}

Image read_exr(const std::string& path) {
    if (!fs::exists(path)) fail(path, "no such file");
    ImageBuf buf(path);
    if (!buf.read(0, 0, true, TypeDesc::FLOAT)) fail(path, "cannot read image: " + buf.geterror());
    const ImageSpec& spec = buf.spec();
    Image file = make_image(spec.width, spec.height, spec.channelnames);
    buf.get_pixels(ROI::All(), TypeDesc::FLOAT, file.pixels.data());
    // OpenEXR keeps channels sorted by name (I before L); give them back in slicecast's order.
    for (const std::vector<std::string>& order : {output_channels(Mode::Composite), output_channels(Mode::Xray)}) {
        std::vector<std::string> sorted_order = order, sorted_file = file.channels;
        std::sort(sorted_order.begin(), sorted_order.end());
        std::sort(sorted_file.begin(), sorted_file.end());
        if (sorted_order != sorted_file || order == file.channels) continue;
        Image img = make_image(file.width, file.height, order);
        for (size_t c = 0; c < order.size(); ++c) {
            size_t from = size_t(std::find(file.channels.begin(), file.channels.end(), order[c]) - file.channels.begin());
            for (size_t p = 0; p < size_t(img.width) * img.height; ++p)
                img.pixels[p * order.size() + c] = file.pixels[p * order.size() + from];
        }
        return img;
    }
    return file;
}

static ImageBuf wrap(const Image& img) {
    ImageSpec spec(img.width, img.height, int(img.channels.size()), TypeDesc::FLOAT);
    spec.channelnames = img.channels;
    return ImageBuf(spec, const_cast<float*>(img.pixels.data()));
}

DiffResult diff_images(const Image& a, const Image& b, double over_threshold) {
    if (a.width != b.width || a.height != b.height)
        fail("diff", "image sizes differ: " + std::to_string(a.width) + "x" + std::to_string(a.height) + " and " +
                         std::to_string(b.width) + "x" + std::to_string(b.height));
    if (a.channels != b.channels) fail("diff", "channels differ");
    ImageBuf A = wrap(a), B = wrap(b);
    // failthresh counts the pixels over it (nfail); the statistics do not depend on it.
    float thresh = std::isfinite(over_threshold) ? float(over_threshold) : FLT_MAX;
    auto r = ImageBufAlgo::compare(A, B, thresh, thresh);
    DiffResult d;
    d.rmse = r.rms_error;
    d.max_abs = r.maxerror;
    d.psnr = r.PSNR;
    d.mean_abs = r.meanerror;
    d.worst_x = r.maxx;
    d.worst_y = r.maxy;
    d.worst_channel = r.maxc;
    d.over = std::isfinite(over_threshold) ? size_t(r.nfail) : 0;
    return d;
}

Image difference_image(const Image& a, const Image& b) {
    Image d = make_image(a.width, a.height, a.channels);
    for (size_t i = 0; i < d.pixels.size() && i < b.pixels.size(); ++i) d.pixels[i] = std::abs(a.pixels[i] - b.pixels[i]);
    return d;
}

}  // namespace sc
