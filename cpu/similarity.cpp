#include "cpu/similarity.h"
#include <cmath>

namespace sc {

double normalized_cross_correlation(std::span<const float> a, std::span<const float> b, const std::vector<uint8_t>& valid) {
    // Two passes: the means first, so the sums of squares do not cancel (Chan, Golub and LeVeque).
    double sa = 0, sb = 0;
    size_t n = 0;
    for (size_t i = 0; i < a.size(); ++i)
        if (valid.empty() || valid[i]) sa += a[i], sb += b[i], ++n;
    if (n == 0) return 0;
    const double ma = sa / double(n), mb = sb / double(n);
    double ab = 0, aa = 0, bb = 0;
    for (size_t i = 0; i < a.size(); ++i)
        if (valid.empty() || valid[i]) {
            const double x = a[i] - ma, y = b[i] - mb;
            ab += x * y, aa += x * x, bb += y * y;
        }
    return aa > 0 && bb > 0 ? ab / std::sqrt(aa * bb) : 0;
}

std::vector<uint8_t> gradient_mask(int w, int h, const std::vector<uint8_t>& valid) {
    std::vector<uint8_t> m(size_t(w) * size_t(h), 0);
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            bool all = true;
            for (int dy = -1; dy <= 1 && all; ++dy)
                for (int dx = -1; dx <= 1; ++dx) all = all && (valid.empty() || valid[size_t(y + dy) * w + size_t(x + dx)]);
            m[size_t(y) * w + x] = all;
        }
    return m;
}

std::vector<float> sobel(std::span<const float> img, int w, int h, bool vertical) {
    // Sx = [1 0 -1; 2 0 -2; 1 0 -1] mirrored (right minus left), Sy its transpose (down minus up).
    std::vector<float> g(img.size(), 0.0f);
    for (int y = 1; y + 1 < h; ++y)
        for (int x = 1; x + 1 < w; ++x) {
            auto at = [&](int dx, int dy) { return double(img[size_t(y + dy) * w + size_t(x + dx)]); };
            const double d = vertical ? (at(-1, 1) + 2 * at(0, 1) + at(1, 1)) - (at(-1, -1) + 2 * at(0, -1) + at(1, -1))
                                      : (at(1, -1) + 2 * at(1, 0) + at(1, 1)) - (at(-1, -1) + 2 * at(-1, 0) + at(-1, 1));
            g[size_t(y) * w + x] = float(d);
        }
    return g;
}

double gradient_correlation(std::span<const float> a, std::span<const float> b, int w, int h, const std::vector<uint8_t>& valid) {
    const std::vector<uint8_t> m = gradient_mask(w, h, valid);
    const std::vector<float> ax = sobel(a, w, h, false), bx = sobel(b, w, h, false), ay = sobel(a, w, h, true), by = sobel(b, w, h, true);
    return 0.5 * (normalized_cross_correlation(ax, bx, m) + normalized_cross_correlation(ay, by, m));
}

double correlation(const CorrelationSums& s) {
    if (s.n <= 0) return 0;
    const double cab = s.ab - s.a * s.b / s.n, caa = s.aa - s.a * s.a / s.n, cbb = s.bb - s.b * s.b / s.n;
    return caa > 0 && cbb > 0 ? cab / std::sqrt(caa * cbb) : 0;
}

}  // namespace sc
