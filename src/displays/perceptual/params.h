// The `perceptual` display description ("type": "perceptual",
// docs/perceptual.md "Description"): the panel, the viewer, the method and
// each method's parameters, read field by field with ranges.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "tonemap/countershading.h"
#include "tonemap/display.h"
#include "tonemap/operators.h"

namespace compdisp::perceptual {

enum class Method {
    apparent_resolution,  // Didyk et al. 2010: sub-frames for a tracking eye
    glare,                // Yoshida et al. 2008 / Ritschel et al. 2009: glare around clipped highlights
    countershading,       // Krawczyk et al. 2007: Cornsweet profiles restore contrast tone mapping removed
};
// The methods that tone map an HDR scene (MappingParams) and differ in what they add.
inline bool maps_hdr(Method m) { return m == Method::glare || m == Method::countershading; }
std::string method_name(Method m);
Method method_from_name(const std::string& name, const std::string& file, const std::string& field);
std::vector<std::string> method_names();

// A hold-type panel with a gain-gamma-offset response:
// L = black + (peak - black) (code / (2^bits - 1))^gamma.
struct PanelSpec {
    int width = 192, height = 108;  // panel pixels (built-in content; an INPUT sets them)
    int bits = 8;
    double peak_nits = 200.0, black_nits = 0.2, gamma = 2.2;
    double refresh_hz = 120.0;
};

struct ViewerSpec {
    // Panel pixels per degree. 60: one pixel per arcminute (the observer's default).
    double pixels_per_degree = 60.0;
    double psf_sigma_arcmin = 0.555;  // the eye's line-spread Gaussian (observer.h)
    bool pursuit = true;              // the eye tracks the content (false: it fixates)
};

enum class ResolutionVariant { subframes, lanczos, sharpened };
std::string variant_name(ResolutionVariant v);

struct ApparentResolutionParams {
    ResolutionVariant variant = ResolutionVariant::subframes;
    double content_hz = 40.0;             // content frames per second (K = refresh / content)
    double vx = 10.0, vy = 10.0;          // panel pixels per content frame
    int factor = 2;                       // target pixels per panel pixel
    std::string builtin = "text";         // built-in target: "text" or "texture"
    int iterations = 40;                  // projected-gradient iterations
    double sharpen_amount = 1.0, sharpen_sigma_px = 1.0;  // the sharpened baseline
    int subframes(const PanelSpec& p) const;  // refresh / content rate (validate checks it is whole)
};

// The HDR methods' content mapping: a tone-mapping display and operator
// (src/tonemap), as the tonemap family reads them.
struct MappingParams {
    tonemap::TonemapDisplay display;
    tonemap::OperatorParams op;
    std::optional<double> content_scale;  // cd/m² per unit of an INPUT file
    int width = 480, height = 270;        // the built-in HDR scene's size
};

// glare: "glare" (the operator with the glare illusion) or "tonemapped" (the same operator without).
enum class GlareVariant { glare, tonemapped };
// countershading: "countershading" (adaptive, Krawczyk 2007), "unsharp" (unsharp
// masking of log luminance, the baseline) or "tonemapped" (neither).
enum class CountershadingVariant { countershading, unsharp, tonemapped };
std::string variant_name(CountershadingVariant v);

struct PerceptualJob {
    Method method = Method::apparent_resolution;
    PanelSpec panel;
    ViewerSpec viewer;
    ApparentResolutionParams resolution;
    MappingParams mapping;
    tonemap::GlareParams glare;  // enabled by the glare method's "glare" variant
    GlareVariant glare_variant = GlareVariant::glare;
    tonemap::CountershadingParams countershading;  // both of its modes; the variant picks one
    CountershadingVariant countershading_variant = CountershadingVariant::countershading;
    std::string source;
};

PerceptualJob parse_job(const ConfigNode& root);
// Throws UserError naming the field for inconsistent settings (refresh below
// the content rate, a velocity beyond the panel, ...).
void validate_job(const PerceptualJob& job);
Json to_json(const PerceptualJob& job);

}  // namespace compdisp::perceptual
