// Tone mapping as one call: absolute scene-referred linear RGB (cd/m²) in,
// display code values and what the viewer then sees out (docs/tonemap.md).
//
//   scene (cd/m²) --operator--> display-relative linear r in [0, 1]
//     --inverse EOTF r^(1/gamma), quantized to the display's bits--> codes
//     --display model (peak − black)·(code/max)^gamma + black + reflected--> appearance (cd/m²)
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/image.h"
#include "core/quantize.h"
#include "tonemap/display.h"
#include "tonemap/display_adaptive.h"
#include "tonemap/operators.h"

namespace compdisp::tonemap {

// Throws UserError naming `source` and the first pixel that is negative, NaN
// or infinite; and for an image with no channels 1, 3 or 4 or no pixels.
void require_valid_scene(const Image& scene_nits, const std::string& source);

// Grey -> RGB, RGBA -> RGB (alpha dropped), RGB as it is.
Image to_rgb(const Image& img);

struct SceneStats {
    double min_positive_nits = 0, max_nits = 0, log_average_nits = 0;
};
SceneStats scene_stats(const Image& scene_rgb_nits);
// One pass over an RGB scene: its luminance into `y`, the statistics, and
// (when `valid` is given) whether every value is finite and >= 0.
SceneStats scan_scene(const Image& scene_rgb_nits, Image& y, bool* valid);

// A curve of luminance tabulated over log2 cd/m² (2^-24 .. 2^16, 64 samples
// per stop), for per-channel curves that are costly to evaluate per pixel.
struct LogCurveTable {
    std::vector<float> values;
    float at_zero = 0;
    template <class F>
    static LogCurveTable build(F&& curve) {
        LogCurveTable t;
        t.values.resize(kCount);
        for (int i = 0; i < kCount; ++i) t.values[std::size_t(i)] = float(curve(std::exp2(kLo + double(i) / kPerStop)));
        t.at_zero = float(curve(0.0));
        return t;
    }
    float operator()(float nits) const;
    static constexpr int kLo = -24, kPerStop = 64, kCount = (16 - kLo) * kPerStop + 1;
};

// An operator with everything it derives from the scene: exposure, resolved
// white points, the BT.2390 source range, the display-adaptive tone curve.
struct PreparedOperator {
    OperatorParams params;
    TonemapDisplay display;
    SceneStats stats;
    double exposure_scale = 1.0;  // relative operators: cd/m² -> exposed scene-linear
    double reinhard_white = 0;    // resolved Lw (exposed units)
    double bt2390_source_peak = 0, bt2390_source_black = 0;
    ToneCurve curve;              // display_adaptive
    CurveLut curve_lut;           // display_adaptive, as the pixel loop reads it
    LogCurveTable eetf_relative;  // bt2390: nits -> display-relative light
    LogCurveTable eetf_nits;      // bt2390: nits -> displayed nits
    Json info = Json::object();   // what was derived, for reports
};
PreparedOperator prepare_operator(const Image& scene_rgb_nits, const OperatorParams& params, const TonemapDisplay& display);
// Display-relative linear light r in [0, 1] (3 channels) for each pixel.
void map_to_relative(const PreparedOperator& op, const Image& scene_rgb_nits, Image& relative);
// The same for `pixels` interleaved RGB values, single-threaded (callers split).
void map_pixels(const PreparedOperator& op, const float* rgb, float* relative, std::size_t pixels);

// Inverse EOTF and quantization: codes (3 channels at display.bits) and the
// luminance the display then shows, reflection included (cd/m²).
std::vector<float> displayed_luminance_table(const TonemapDisplay& display);  // shown[code], cd/m²
void encode_for_display(const Image& relative, const TonemapDisplay& display, CodeImage& codes, Image& appearance);

struct ToneCurveSample {
    double scene_nits, display_nits;
};

struct TonemapResult {
    PreparedOperator op;
    CodeImage codes;   // signals: display code values
    Image appearance;  // perceived: displayed luminance + ambient reflection, cd/m²
    double analysis_ms = 0;  // scene scan, statistics, tone curve
    double mapping_ms = 0;   // mapping, inverse EOTF, quantization and appearance (one pass)
    GlareStats glare;        // what the glare illusion added (params.glare.enabled)
    CountershadingStats countershading;  // what countershading changed (params.countershading.enabled)
    double total_ms() const { return analysis_ms + mapping_ms; }
};
TonemapResult tonemap(const Image& scene_nits, const OperatorParams& params, const TonemapDisplay& display);

// The operator's luminance curve for grey inputs: `count` scene luminances
// log-spaced over [lo, hi] cd/m² and the displayed luminance each maps to
// (before quantization).
std::vector<ToneCurveSample> tone_curve_samples(const PreparedOperator& op, double lo, double hi, int count = 97);

// --- evaluation: the scene against what the viewer sees ---
// Visible contrast distortion under the display-adaptive operator's visual
// model: the RMS difference, over all pixels and the frequency bands of
// `display`'s viewer, between the contrast responses T(G, S) of the scene and
// of the appearance (G the band-pass log luminance, S the CSF of the band at
// each image's own local background; or, for the scene, at
// `scene_adaptation_nits` when that is > 0, as the operator's objective can).
// In transducer units (about 1 per just-noticeable difference); 0 for an
// appearance equal to the scene.
double contrast_distortion(const Image& scene_nits, const Image& appearance_nits, const TonemapDisplay& display,
                           double scene_adaptation_nits = 0.0);

struct Evaluation {
    double pu21_psnr = 0, pu21_ssim = 0, contrast_distortion = 0;
    double clipped_white = 0, clipped_black = 0;  // fractions of pixels at the top / bottom code in every channel
};
Evaluation evaluate(const Image& scene_nits, const TonemapResult& result);
Json to_json(const Evaluation& e);

}  // namespace compdisp::tonemap
