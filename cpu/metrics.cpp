#include "cpu/metrics.h"
#include <cmath>

namespace sc {

std::vector<double> luminance(const Image& img) {
    std::vector<double> y(size_t(img.width) * img.height);
    bool xray = !img.channels.empty() && img.channels[0] == "L";
    for (int v = 0; v < img.height; ++v)
        for (int u = 0; u < img.width; ++u) {
            size_t i = size_t(v) * img.width + u;
            y[i] = xray ? img.at(u, v, 1) : 0.2126 * img.at(u, v, 0) + 0.7152 * img.at(u, v, 1) + 0.0722 * img.at(u, v, 2);
        }
    return y;
}

double ssim(const std::vector<double>& a, const std::vector<double>& b, int w, int h) {
    constexpr int r = 5;
    constexpr double sigma = 1.5, c1 = 0.01 * 0.01, c2 = 0.03 * 0.03;
    double g[2 * r + 1];
    for (int k = -r; k <= r; ++k) g[k + r] = std::exp(-k * k / (2 * sigma * sigma));
    double total = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            double sw = 0, ma = 0, mb = 0, aa = 0, bb = 0, ab = 0;
            for (int dy = -r; dy <= r; ++dy)
                for (int dx = -r; dx <= r; ++dx) {
                    int xx = x + dx, yy = y + dy;
                    if (xx < 0 || yy < 0 || xx >= w || yy >= h) continue;
                    double wt = g[dx + r] * g[dy + r], pa = a[size_t(yy) * w + xx], pb = b[size_t(yy) * w + xx];
                    sw += wt, ma += wt * pa, mb += wt * pb, aa += wt * pa * pa, bb += wt * pb * pb, ab += wt * pa * pb;
                }
            ma /= sw, mb /= sw;
            double va = aa / sw - ma * ma, vb = bb / sw - mb * mb, cov = ab / sw - ma * mb;
            total += ((2 * ma * mb + c1) * (2 * cov + c2)) / ((ma * ma + mb * mb + c1) * (va + vb + c2));
        }
    return total / (double(w) * h);
}

ErrorMetrics compare_images(const Image& img, const Image& ref) {
    DiffResult d = diff_images(img, ref);
    ErrorMetrics m{d.rmse, d.max_abs, d.psnr, 1.0};
    m.ssim = ssim(luminance(img), luminance(ref), img.width, img.height);
    return m;
}

}  // namespace sc
