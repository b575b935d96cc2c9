// Tone-mapping operators, selectable by name, and their closed-form curves.
// Every operator takes absolute scene-referred linear RGB (cd/m²) and gives
// display-relative linear light r in [0, 1] per channel, where the display
// shows L = min_nits + (peak - black) · r (display.h); the display's inverse
// EOTF, r^(1/gamma), then gives its code values (tonemap.h). References and
// parameters: docs/tonemap.md.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "core/config.h"
#include "tonemap/display.h"
#include "tonemap/countershading.h"
#include "tonemap/glare.h"

namespace compdisp::tonemap {

enum class Operator { display_adaptive, bt2390, reinhard, aces, hable, agx, khronos_pbr_neutral };
std::vector<std::string> operator_names();
std::string operator_name(Operator op);
Operator operator_from_name(const std::string& name, const std::string& file, const std::string& field);

// How the relative operators (reinhard, aces, hable, agx, khronos_pbr_neutral)
// turn cd/m² into their scene-linear input, where 1.0 is about diffuse white.
struct Exposure {
    enum class Mode { automatic, fixed };
    Mode mode = Mode::automatic;
    double key = 0.18;    // automatic: the log-average luminance becomes `key` (Reinhard et al. 2002)
    double nits = 100.0;  // fixed: this scene luminance (cd/m²) becomes 1.0
};

// Mantiuk, Daly, Kerofsky 2008 (display_adaptive.h).
struct DisplayAdaptiveParams {
    double contrast_enhancement = 1.0;     // e: scales the scene's contrasts before matching, (0, 10]
    double saturation = 1.0;               // colour-correction factor after tone mapping, [0, 2]
    double white_nits = 0.0;               // > 0: anchor this scene luminance to the display's peak
    double scene_adaptation_nits = 1000.0; // luminance the scene's contrasts are judged at; 0: each background's own
    double node_spacing = 0.1;             // tone-curve node spacing and contrast bin width, log10 units, [0.02, 0.5]
    int max_iterations = 200;              // outer (transducer re-linearisation) iterations, [1, 1000]
};

struct OperatorParams {
    Operator op = Operator::display_adaptive;
    Exposure exposure;
    // reinhard: "global" L/(1+L), or "extended" L(1+L/Lw²)/(1+L) on luminance
    std::string reinhard_variant = "global";
    double reinhard_white = 0.0;  // Lw in exposed units; 0: the scene's maximum (Reinhard et al.'s choice)
    // aces: "narkowicz" (per channel rational fit) or "hill" (with its input/output matrices)
    std::string aces_fit = "hill";
    // hable: Uncharted 2 filmic, f(bias·x)/f(W)
    double hable_exposure_bias = 2.0;
    double hable_white = 11.2;
    // bt2390: source (mastering) range mapped into the display's [min_nits, max_nits]
    double bt2390_source_peak_nits = 0.0;   // 0: the scene's maximum luminance
    double bt2390_source_black_nits = 0.0;
    std::string bt2390_apply = "rgb";       // "rgb": each PQ-encoded channel; "luminance": Y, colour ratios kept
    DisplayAdaptiveParams adaptive;
    // The glare illusion around highlights above the display's peak (glare.h);
    // off by default, and then nothing changes.
    GlareParams glare;
    // Countershading of the contrast the operator removed (countershading.h);
    // off by default.
    CountershadingParams countershading;

    std::string label() const;  // "reinhard (extended)", "aces (hill)", "display_adaptive", ...
};

// Reads the "operator" object (name plus its parameters); unknown names and
// out-of-range values are UserErrors naming the JSON path.
OperatorParams parse_operator(const ConfigNode& node);
Json to_json(const OperatorParams& p);

// The operators compared side by side in reports: every operator and variant
// with default parameters, plus `chosen` in place of its own default row.
std::vector<OperatorParams> comparison_set(const OperatorParams& chosen);

// --- closed-form curves (scene-linear exposed input -> display-relative output) ---
namespace curves {
double reinhard(double l);                                   // l / (1 + l)
double reinhard_extended(double l, double white);            // l (1 + l/w²) / (1 + l)
double aces_narkowicz(double x);                              // x(2.51x+0.03)/(x(2.43x+0.59)+0.14), clamped to [0, 1]
std::array<double, 3> aces_hill(const std::array<double, 3>& rgb);
double hable_partial(double x);                               // ((x(Ax+CB)+DE)/(x(Ax+B)+DF)) − E/F
double hable(double x, double exposure_bias, double white);   // hable_partial(bias·x) / hable_partial(W), clamped
std::array<double, 3> agx(const std::array<double, 3>& rgb);
std::array<double, 3> khronos_pbr_neutral(const std::array<double, 3>& rgb);

// ITU-R BT.2390 EETF on absolute luminance: maps the source range
// [source_black, source_peak] into [target_min, target_max] in the PQ domain
// (hermite knee at KS = 1.5·maxLum − 0.5, black lift b·(1 − E)^4).
struct Bt2390 {
    Bt2390(double source_black, double source_peak, double target_min, double target_max);
    double operator()(double nits) const;  // cd/m² -> cd/m²
    double knee_start() const { return ks_; }  // KS, in normalized source PQ
    double max_lum() const { return max_lum_; }
    double min_lum() const { return min_lum_; }

private:
    double pq_black_, pq_range_, min_lum_, max_lum_, ks_;
};
}  // namespace curves

}  // namespace compdisp::tonemap
