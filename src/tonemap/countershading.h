// Countershading: contrast that tone mapping removed, restored with
// Cornsweet profiles (Krawczyk, Myszkowski, Seidel, "Contrast Restoration by
// Adaptive Countershading", Eurographics 2007), docs/perceptual.md
// "Countershading".
//
// A Craik-O'Brien-Cornsweet profile (a step's band-pass part: brighter on one
// side of an edge, darker on the other, fading away from it) makes the edge
// look like a full step while the mean luminance on both sides stays put, so
// contrast appears without using more of the display's range. The adaptive
// method builds the profiles from the contrast tone mapping lost, band by
// band, in log10 luminance:
//
//   bands   a non-decimated pyramid (the display-adaptive operator's 5-tap
//           kernel, spacing 2^k, display_adaptive.h): band_k = G_k - G_{k+1},
//           at f_k = ppd / 2^(k+1) cycles per degree, down to lowest_cpd;
//   lost    the band's response the tone mapping removed, in Mantiuk's
//           transducer T(G, S) (about one unit per JND; S from Daly's CSF
//           at each image's own background G_{k+1}): strength x
//           (T(B_k(scene), S_scene) - T(B_k(shown), S_shown)) where that is
//           positive and the edge keeps its polarity, else 0;
//   limit   the visual detection model (Krawczyk's guard against halos): at
//           most halo_limit_jnd units per band and pixel. The band's
//           correction c_k is the log contrast that raises the shown
//           response by that much: T(|B_k(shown)| + |c_k|, S_shown) =
//           T(|B_k(shown)|, S_shown) + units. In flat regions (no masking)
//           one unit is the detection threshold; at edges the edge's own
//           contrast masks more, so the same units allow a larger profile;
//   restore log10 L' = log10 L_shown + sum_k sign(B_k(scene)) c_k, colour
//           ratios kept, clamped to the display's range.
//
// The baseline is unsharp masking of the shown log luminance:
// log10 L' = log10 L + amount (log10 L - Gaussian_sigma * log10 L).
#pragma once

#include <string>

#include "core/config.h"
#include "core/image.h"
#include "tonemap/display.h"

namespace compdisp::tonemap {

enum class CountershadingMode { adaptive, unsharp };

struct CountershadingParams {
    bool enabled = false;  // off: tone mapping is unchanged
    CountershadingMode mode = CountershadingMode::adaptive;
    double strength = 1.0;        // adaptive: fraction of each band's lost response restored, [0, 2]
    double halo_limit_jnd = 1.0;  // adaptive: response change allowed per band and pixel, in JND, (0, 20]
    double lowest_cpd = 0.5;      // adaptive: the coarsest band's frequency, cycles per degree, [0.05, 30]
    double unsharp_sigma_px = 8.0;  // unsharp: Gaussian sigma in display pixels, (0, 200]
    double unsharp_amount = 0.5;    // unsharp: gain of the high-pass log luminance, [0, 5]
};
CountershadingParams parse_countershading(const ConfigNode& node);  // the "countershading" object
Json to_json(const CountershadingParams& p);
std::string countershading_mode_name(CountershadingMode m);

// What add_countershading did, for reports.
struct CountershadingStats {
    int bands = 0;                  // adaptive: bands used
    double mean_abs_log10 = 0;      // mean |correction| over the image, log10 units
    double max_abs_log10 = 0;       // largest |correction|
    double limited_fraction = 0;    // adaptive: band samples where the halo limit cut the correction
    double clipped_fraction = 0;    // pixels whose corrected value left the display's range (clamped)
};

// The band frequencies the adaptive method uses for a viewer: ppd / 2^(k+1)
// while >= lowest_cpd (at least one band, at most 10).
std::vector<double> countershading_bands(double pixels_per_degree, double lowest_cpd);

// The correction in log10 luminance for scene luminance `scene_y` and shown
// luminance `shown_y` (1 channel each, cd/m², the same size).
Image countershading_correction(const Image& scene_y, const Image& shown_y, const TonemapDisplay& display,
                                const CountershadingParams& p, CountershadingStats* stats = nullptr);

// Applies the correction to `relative` (RGB display-relative light, as the
// operator gave it, [0, 1]) in place; `scene_nits` is the RGB scene in cd/m².
CountershadingStats add_countershading(const Image& scene_nits, Image& relative, const TonemapDisplay& display,
                                       const CountershadingParams& p);

}  // namespace compdisp::tonemap
