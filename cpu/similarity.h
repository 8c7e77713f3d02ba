#pragma once
// Image similarity for 2D/3D registration (issue 17): how well a DRR matches an X-ray image, over
// the target's valid pixels. The reference definitions, in double, that a device version is
// checked against. Both measures are those Penney et al. compare for 2D/3D registration ("A
// comparison of similarity measures for use in 2-D-3-D medical image registration", IEEE
// Transactions on Medical Imaging 17(4), 1998): normalised cross-correlation, and gradient
// correlation, the mean of the NCCs of the two images' horizontal and vertical Sobel gradients.
// Both lie in [-1, 1], 1 for images equal up to a positive gain and an offset.
#include <cstdint>
#include <span>
#include <vector>

namespace sc {

// NCC = sum (a - mean a)(b - mean b) / sqrt(sum (a - mean a)^2 sum (b - mean b)^2) over the
// pixels where valid is 1 (all, where valid is empty); 0 where either image is constant there.
double normalized_cross_correlation(std::span<const float> a, std::span<const float> b, const std::vector<uint8_t>& valid = {});

// Gradient correlation of two w x h images (row-major): (NCC(Sx a, Sx b) + NCC(Sy a, Sy b)) / 2,
// Sx and Sy the 3 x 3 Sobel derivatives, over the interior pixels whose 3 x 3 neighbourhood is
// valid throughout.
double gradient_correlation(std::span<const float> a, std::span<const float> b, int w, int h, const std::vector<uint8_t>& valid = {});

// The pixels gradient_correlation compares: interior, with the whole 3 x 3 neighbourhood valid.
std::vector<uint8_t> gradient_mask(int w, int h, const std::vector<uint8_t>& valid);

// The 3 x 3 Sobel derivative of a w x h image, right minus left (vertical: down minus up), 0 on
// the border.
std::vector<float> sobel(std::span<const float> img, int w, int h, bool vertical);

// A correlation from running sums over n pairs (a, b): sum a, sum a^2, sum b, sum b^2, sum a b,
// as the device reduces them (renderer/similarity_gpu.h). Exact arithmetic gives the NCC above;
// in floating point the sums cancel by (sum a^2) / (n var a), so the device shifts a by a guess at
// its mean first. 0 where either side is constant.
struct CorrelationSums {
    double n = 0, a = 0, aa = 0, b = 0, bb = 0, ab = 0;
};
double correlation(const CorrelationSums& s);

}  // namespace sc
