// FLIP (Andersson, Nilsson, Akenine-Möller, Oskarsson, Åström, Fairchild,
// "FLIP: A Difference Evaluator for Alternating Images", HPG 2020): the LDR
// variant. Per-pixel perceived difference in [0, 1] between a reference and a
// test image, as seen by a viewer at `pixels_per_degree`.
#pragma once

#include <optional>
#include <utility>

#include "core/image.h"

namespace compdisp {

struct FlipParams {
    // Pixels per degree of visual angle. The paper's default, 67.02, is a 0.7 m
    // wide 3840-pixel monitor viewed from 0.7 m.
    double pixels_per_degree = 67.02;
};

struct FlipResult {
    Image error_map;  // 1 channel, values in [0, 1]
    double mean = 0;  // mean of error_map: the single-number FLIP score
};

// Both images: same size, 1 or 3 channels (alpha is dropped). sRGB-encoded
// images are used as they are; linear images are sRGB-encoded first (values
// clamped to [0, 1]). Grey images are expanded to RGB.
FlipResult flip(const Image& reference, const Image& test, const FlipParams& params = {});

// HDR-FLIP (Andersson, Nilsson, Shirley, Akenine-Möller, "Visualizing Errors
// in Rendered High Dynamic Range Images", Eurographics 2021): LDR-FLIP of the
// pair after exposure compensation 2^e and a tone curve, for exposures e evenly
// spaced from a start to a stop exposure, and the per-pixel maximum over them.
// The tone curve is part of the metric (the paper's ACES fit with the 0.6
// pre-exposure folded in, Hable's filmic curve, or Reinhard), not a content
// mapping. The default exposure range follows the paper: the start exposure
// maps the reference's largest luminance to t = 0.85 of the tone curve, the
// stop exposure its median luminance; the count is max(2, ceil(stop - start)).
enum class HdrFlipToneCurve { aces, hable, reinhard };

struct HdrFlipParams {
    double pixels_per_degree = 67.02;
    HdrFlipToneCurve tone_curve = HdrFlipToneCurve::aces;
    // Both set: this exposure range (log2 units) instead of the automatic one.
    std::optional<double> start_exposure, stop_exposure;
    int exposures = 0;  // 0: automatic (max(2, ceil(stop - start)))
};

struct HdrFlipResult {
    Image error_map;  // 1 channel, per-pixel maximum over the exposures, in [0, 1]
    double mean = 0;  // mean of error_map
    double start_exposure = 0, stop_exposure = 0;
    int exposures = 0;
};

// Both images linear, non-negative, same size, 1 or 3 channels (alpha is
// dropped); any absolute scale (the exposure range adapts to the reference).
HdrFlipResult hdr_flip(const Image& reference, const Image& test, const HdrFlipParams& params = {});

// The tone curve of HDR-FLIP: (k0 x² + k1 x + k2) / (k3 x² + k4 x + k5) clamped
// to [0, 1] (Reinhard: x / (1 + Y) of the pixel's luminance Y, per channel).
double hdr_flip_tone_curve(HdrFlipToneCurve curve, double x);
// The automatic exposure range for a reference image (see above).
std::pair<double, double> hdr_flip_exposure_range(const Image& reference, HdrFlipToneCurve curve);

// The FLIP pixels-per-degree of a viewer `distance_m` from a display `width_m`
// wide showing `width_px` pixels.
double pixels_per_degree(double distance_m, double width_m, int width_px);

}  // namespace compdisp
