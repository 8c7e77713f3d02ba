#pragma once
// Error of an image against a reference: RMSE, max abs and PSNR over every channel (through
// OpenImageIO, diff_images), and SSIM on luminance (Wang, Bovik, Sheikh & Simoncelli, "Image
// quality assessment: from error visibility to structural similarity", IEEE TIP 2004).
#include "cpu/image.h"

namespace sc {

struct ErrorMetrics {
    double rmse = 0, max_abs = 0, psnr = 0, ssim = 1;
};

// Luminance for SSIM: Rec. 709 weights of the RGB stored (associated, so over black), or for an
// X-ray image its display image I = exp(-L); both in [0, 1] for the images slicecast makes.
std::vector<double> luminance(const Image& img);

// SSIM with the paper's parameters: an 11 x 11 Gaussian window of sigma 1.5, K1 = 0.01,
// K2 = 0.03, dynamic range 1; the mean over the image (borders: the window cut to the image).
double ssim(const std::vector<double>& a, const std::vector<double>& b, int width, int height);

ErrorMetrics compare_images(const Image& img, const Image& reference);

}  // namespace sc
