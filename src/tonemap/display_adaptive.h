// Display adaptive tone mapping (R. Mantiuk, S. Daly, L. Kerofsky, "Display
// adaptive tone mapping", ACM TOG 27(3), SIGGRAPH 2008), with the details of
// its reference implementation, pfstools' pfstmo_mantiuk08 (display_adaptive_tmo.cpp).
//
// 1. Contrast statistics: log10 luminance is split into frequency bands by a
//    non-decimated Gaussian pyramid (5-tap kernel [0.05 0.25 0.4 0.25 0.05],
//    spacing 2^k at level k) down to the first band at or below 3 cycles per
//    degree. For each band the histogram of (background log luminance x_i,
//    band-pass contrast g) estimates the conditional probability of seeing
//    log luminance x_j = x_i + g around x_i. Contrasts above the visibility
//    threshold (0.0043 log10) but smaller than half a bin count as one bin.
// 2. Visual model: Daly's CSF (VDP, 1993; 1 deg² field, peak gain 250) gives
//    the sensitivity of each band at an adapting luminance, and the contrast
//    transducer of Mantiuk et al. 2006 turns a log contrast G into a response
//    T(G, S) = sign(G)·A((1 + (S W)^3)^(1/3) − 1) / (k (B + S W)^0.8),
//    W = 10^|G| − 1, A = 3.291, B = 3.433, k = 0.2599 (about 1 unit per JND).
// 3. The tone curve is piecewise linear in log luminance with nodes every
//    `node_spacing` (0.1 log10); its unknowns are the rises d_l >= 0 of the
//    segments used by the image, Σ d_l <= log10(display max / min). It
//    minimizes Σ p(x_j|x_i, band) · (T(Σ_{l∈[i,j)} d_l, S_display) −
//    T(e·(x_j − x_i), S_scene))², the squared difference between the
//    displayed and the original contrast responses weighted by how often each
//    contrast occurs. The transducer is linearized at the current curve and
//    the quadratic program (qp.h) solved again until no rise changes by more
//    than a tenth of a node spacing.
// 4. The curve is anchored at the display's maximum; pixels are mapped
//    through it in luminance and colour follows Mantiuk et al.'s 2009 colour
//    correction: C_out = (C/L)^s · L_out with s = (1+k1)c^k2 / (1+k1 c^k2),
//    k1 = 1.48, k2 = 0.82, c the local slope of the curve.
#pragma once

#include <vector>

#include "core/image.h"
#include "tonemap/display.h"
#include "tonemap/operators.h"

namespace compdisp::tonemap {

// --- visual model ---
// Daly's CSF as used by pfstmo_mantiuk08: sensitivity (1/threshold contrast)
// at `cpd` cycles per degree and adapting luminance `nits`, for a 1 deg² image
// seen at `viewing_distance_m`; 0 at 0 cpd.
double daly_csf(double cpd, double nits, double viewing_distance_m = 0.5);
// Mantiuk et al. 2006 contrast transducer of a log10 contrast at sensitivity S.
double contrast_transducer(double log_contrast, double sensitivity);

// --- 1. contrast statistics ---
struct ContrastStatistics {
    double l_min = -8.0;    // log10 luminance of node 0
    double delta = 0.1;     // node spacing = contrast bin width
    int x_count = 0;        // nodes over [-8, 8]
    int g_count = 0;        // contrast bins over [-0.7, 0.7]
    std::vector<double> band_cpd;  // centre frequency of each band
    std::vector<double> counts;    // [band][g][x]
    double total = 0;       // all counted contrasts except the zero bin

    int bands() const { return int(band_cpd.size()); }
    double x(int i) const { return l_min + delta * i; }
    double& at(int xi, int gi, int band) { return counts[(std::size_t(band) * std::size_t(g_count) + std::size_t(gi)) * std::size_t(x_count) + std::size_t(xi)]; }
    double at(int xi, int gi, int band) const { return counts[(std::size_t(band) * std::size_t(g_count) + std::size_t(gi)) * std::size_t(x_count) + std::size_t(xi)]; }
};
// Number of bands for a viewer: down to the first at or below 3 cpd (at most 8).
std::vector<double> band_frequencies(double pixels_per_degree);
// From a luminance plane (cd/m², width·height values). `min_positive` is the
// smallest positive luminance when the caller knows it (< 0: found here); it
// stands in for zeros.
ContrastStatistics contrast_statistics(const float* luminance, int width, int height, double pixels_per_degree,
                                       double node_spacing = 0.1, float min_positive = -1.0f);

// One level of the non-decimated pyramid: `out` = `in` blurred with the 5-tap
// kernel at tap spacing `step`, mirrored at the borders. `tmp` is scratch.
void pyramid_blur(const float* in, float* out, float* tmp, int width, int height, int step);

// --- 3. the tone curve ---
struct ToneCurve {
    std::vector<double> x;  // log10 scene luminance of each node
    std::vector<double> y;  // log10 displayed luminance (emitted + reflected) at each node
    int iterations = 0;     // outer iterations
    int qp_iterations = 0;  // active-set steps, all outer iterations together
    int variables = 0;      // rises solved for
    int equations = 0;      // contrast terms of the objective
    bool converged = false;
    double objective = 0;   // the weighted squared response difference at the result

    // log10 displayed luminance for log10 scene luminance `lx` (linear between nodes, clamped at the ends).
    double map_log(double lx) const;
};
ToneCurve optimize_tone_curve(const ContrastStatistics& stats, const TonemapDisplay& display,
                              const DisplayAdaptiveParams& params);

// --- 4. application ---
// The curve as the per-pixel loop reads it: displayed luminance and
// colour-correction exponent at each node.
struct CurveLut {
    std::vector<float> out_nits, exponent;
    float x0 = 0, inv_dx = 1;
};
CurveLut curve_lut(const ToneCurve& curve, double saturation);
// Maps `pixels` interleaved linear RGB values (cd/m²) through the curve into
// display-relative linear light r in [0, 1] (single-threaded; callers split).
void apply_tone_curve(const CurveLut& lut, const TonemapDisplay& display, const float* rgb, float* relative,
                      std::size_t pixels);
// The same over whole images, in parallel.
void apply_tone_curve(const Image& scene, const ToneCurve& curve, const TonemapDisplay& display, double saturation,
                      Image& relative);

}  // namespace compdisp::tonemap
