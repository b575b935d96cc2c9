// Photometric methods of the `projector` family (docs/projector.md):
// measurement of every projector's light through the camera, feathered
// multi-projector blending with a Majumder & Stevens luminance attenuation
// map, and radiometric compensation (Bimber et al. 2007; Grossberg et al.
// 2004) with a clipping-aware global adaptation of the content.
//
// Everything is computed on the canvas: camera captures are resampled onto it
// through the camera's calibration, projectors are reached through their
// *estimated* homographies (structured light), never the true ones.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "core/image.h"
#include "displays/projector/model.h"

namespace compdisp::projector {

struct BlendParams {
    bool feather = true;        // α_i = d_i / Σ d_j; off: every projector at full weight
    bool uniformity = true;     // the Majumder & Stevens attenuation map; off: feathering only
    double smoothness = 0.0005; // λ: the largest relative change of the target luminance per canvas pixel
    double measure_blur = 2.0;  // Gaussian sigma (canvas pixels) smoothing the measured maps against camera noise
    int repeats = 4;            // exposures averaged per measurement capture (noise / √repeats: the envelope is a minimum, noise dips show)
};

struct CompensationParams {
    bool global_adaptation = true;  // false: scale = mean white, offset 0 (clips where the surface is dark)
    double clip_weight = 1.0;       // weight of clipped light against the contrast loss
    double floor = 0.02;            // error floor per pixel (noise, quantization), as a fraction of the mean white
    int repeats = 4;                // exposures averaged per measurement capture (camera noise / √repeats)
    double measure_blur = 0.0;      // Gaussian sigma (canvas pixels) on the measured maps: 0 keeps the surface's texture sharp
};

// What the camera measured of every projector, on the canvas (radiance, cd/m²).
struct Measurement {
    Image ambient;  // E: every projector black (ambient and black levels)
    std::vector<std::array<Image, 3>> channel;  // [i][k]: projector i, channel k at full drive, minus E (RGB)
    std::vector<double> gamma;  // fitted per projector from grey levels
    std::vector<Image> footprint;  // estimated, per projector (1 / 0)
    Image seen;  // 1 where the camera sees the canvas
    int captures = 0;
};
// 1 + 7 captures per projector (black; each channel, three greys and white),
// each averaged over `repeats` exposures; maps smoothed by `blur_sigma` within
// each projector's estimated footprint.
Measurement measure(const Setup& s, const std::vector<Mat3>& to_canvas, double blur_sigma, int repeats,
                    std::uint64_t& counter);

// α_i per canvas pixel (1 channel each): the distance to projector i's frame
// edge over the sum of those distances (0 outside every frame).
std::vector<Image> feather_weights(const Setup& s, const std::vector<Mat3>& to_canvas);
// Every projector at weight 1 inside its frame.
std::vector<Image> full_weights(const Setup& s, const std::vector<Mat3>& to_canvas);

// The largest L_d <= L with L_d(x) <= L_d(y)·(1 + λ)^|x - y| for neighbours
// (Majumder & Stevens' constrained gradient), over the pixels where mask > 0;
// two chamfer sweeps in the log domain.
Image smooth_envelope(const Image& luminance, const Image& mask, double lambda);

// The attenuation A = L_d / L_total of the blended white, L_total = Σ α_i W_i.
Image attenuation_map(const Measurement& m, const std::vector<Image>& alpha, double lambda, Image* target = nullptr);

// Projector drive images (projector size, RGB in [0, 1], quantized to the
// projector's bits) that emit the linear fraction f_i (canvas size, RGB) of
// each channel, through the estimated homography and the measured gamma.
std::vector<Image> drives_from_fractions(const Setup& s, const std::vector<Mat3>& to_canvas,
                                         const std::vector<Image>& fractions, const std::vector<double>& gamma);
// Its two steps: the fractions in each projector's pixels (unquantized), and
// those fractions through the inverse response, quantized.
std::vector<Image> fractions_in_projectors(const Setup& s, const std::vector<Mat3>& to_canvas,
                                           const std::vector<Image>& fractions);
std::vector<Image> encode_drives(const Setup& s, const std::vector<Image>& fractions, const std::vector<double>& gamma);
// The same canvas image for every projector, through its estimated homography
// (no response applied: `canvas` holds drive values), quantized.
std::vector<Image> warp_to_projectors(const Setup& s, const std::vector<Mat3>& to_canvas, const Image& canvas);
// The same with a homography per colour channel (colour convergence: each
// channel pre-warped by where it lands).
std::vector<Image> warp_channels_to_projectors(const Setup& s, const std::vector<std::array<Mat3, 3>>& to_canvas,
                                               const Image& canvas);

// The global adaptation T = scale·c + offset (radiance, all channels).
struct Adaptation {
    double scale = 0, offset = 0;
    double clipped = 0;  // fraction of the content's values outside the reachable range
};
// Minimises mean(w·clip²)/scale² + (floor·W̄/scale)² over scale and offset:
// the error of clipping, in the content's units, against the contrast lost by
// scaling down (W̄: mean reachable white).
Adaptation adapt_content(const Image& content, const Image& lower, const Image& upper, const Image& mask,
                         const CompensationParams& p);

// Per canvas pixel, the fraction g with Σ α_i V_i g = T - E (the 3x3 colour
// mixing matrix of Grossberg et al., inverted), clamped to [0, 1]; the
// projector fractions are α_i·g.
struct Compensation {
    std::vector<Image> fractions;
    Adaptation adaptation;
};
// `fixed`: use this adaptation instead of choosing one (the flat field shown
// with the content's adaptation: a constant image alone would leave the
// choice of its level open).
Compensation compensate(const Image& content, const Measurement& m, const std::vector<Image>& alpha,
                        const CompensationParams& p, const Adaptation* fixed = nullptr);

}  // namespace compdisp::projector
