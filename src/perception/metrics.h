// Image quality metrics between a reference and a test image.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/color.h"
#include "core/config.h"
#include "core/image.h"
#include "perception/flip.h"

namespace compdisp {

// Mean squared error over all values (channels included). Shapes must match.
double mse(const Image& reference, const Image& test);
// 10·log10(peak² / MSE); +inf for identical images.
double psnr(const Image& reference, const Image& test, double peak);

// SSIM (Wang, Bovik, Sheikh, Simoncelli 2004): Gaussian window of sigma 1.5
// truncated to 11x11, K1 = 0.01, K2 = 0.03, L = dynamic_range. The mean is over
// the windows that fit inside the image ('valid', as in the authors' MATLAB
// code); images smaller than the window use every pixel with edge clamping.
// Multi-channel images: channels are scored separately and averaged.
struct SsimParams {
    double dynamic_range = 1.0;
    double k1 = 0.01, k2 = 0.03;
    double sigma = 1.5;
    int radius = 5;  // 2·radius + 1 taps
};
struct SsimResult {
    double mean = 0;
    Image map;  // 1 channel, per-pixel SSIM averaged over channels (full size)
};
SsimResult ssim(const Image& reference, const Image& test, const SsimParams& params = {});

// PU21 metrics on absolute luminance (cd/m²), following the PU21 authors'
// pu21_metric: PSNR over all colour channels and SSIM on luminance, both with
// a peak / dynamic range of 256 PU units (≈ the code range of an SDR display).
constexpr double kPu21MetricPeak = 256.0;
// PSNR (peak 1) over the pixels where mask > 0.5, RGB, capped at 100 dB (identical
// pixels); 0 when the mask is empty.
double masked_psnr(const Image& reference, const Image& test, const Image& mask);
double pu21_psnr(const Image& reference_nits, const Image& test_nits, double peak = kPu21MetricPeak);
double pu21_ssim(const Image& reference_nits, const Image& test_nits);

// Mean absolute difference of DICOM GSDF JND indices of the luminances.
double mean_jnd_difference(const Image& reference_nits, const Image& test_nits);

// --- compare: the metric set behind `compdisp compare` ---
struct CompareOptions {
    std::vector<std::string> metrics = {"psnr", "ssim", "flip"};
    double pixels_per_degree = 67.02;
    // Peak luminance (cd/m²) used to turn images into absolute luminance for
    // PU21 and JND metrics. Display-encoded images go through a gain-gamma-offset
    // display (gamma 2.2, contrast 1000:1); linear images are scaled by it (or by
    // their nits_per_unit, else read as cd/m²).
    std::optional<double> peak_nits;
};
std::vector<std::string> known_metrics();

struct CompareResult {
    Json metrics = Json::object();  // name -> value (or object for several values)
    std::optional<Image> flip_map;  // when "flip" was computed
};
CompareResult compare_images(const Image& reference, const Image& test, const CompareOptions& options);

// Absolute luminance-domain RGB of an image per CompareOptions' rules.
Image to_absolute(const Image& img, std::optional<double> peak_nits);

}  // namespace compdisp
