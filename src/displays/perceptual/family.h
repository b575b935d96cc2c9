// The `perceptual` family on the contract of src/framework/family.h
// (docs/perceptual.md): display tricks whose benefit the observer model
// measures. One method per trick (-m), each beside its baselines in
// --compare-all.
//
//   apparent_resolution (Didyk et al. 2010)
//     generate  K = refresh / content-rate sub-frames at panel resolution and
//               bit depth: solved for a tracking eye (apparent_resolution.h),
//               or the baselines: the Lanczos down-sample of the moving content
//               at each sub-frame time, and that down-sample sharpened
//     simulate  the observer (perception/observer.h) on the target's grid:
//               pursuit at the content velocity, temporal integration at the
//               refresh rate, the eye's optics at the viewer's ppd; also a
//               fixating eye (the failure case) and the flicker of the retinal
//               sub-frames
//     evaluate  PSNR (linear, peak = panel peak) and PU21-PSNR against the
//               target as the eye's optics pass it, inside the margin that the
//               motion pulls in from beyond the panel; the fixating eye's PSNR
//               against a continuous display's moving image; flicker energy
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "core/quantize.h"
#include "displays/perceptual/apparent_resolution.h"
#include "displays/perceptual/params.h"
#include "framework/family.h"
#include "tonemap/tonemap.h"

namespace compdisp::perceptual {

struct Family {
    using Params = PerceptualJob;
    struct Content {
        Image target;  // apparent resolution: 1 channel, linear [0, 1] relative to the panel's range, factor x panel
        Image scene;   // glare: RGB, cd/m²
        std::string label;
    };
    struct Signals {
        Method method = Method::apparent_resolution;
        std::string label;
        std::vector<CodeImage> subframes;  // panel codes, one per sub-frame
        SolveReport solve;
        tonemap::TonemapResult mapped;  // glare: the variant's tone mapping (with or without glare)
        tonemap::TonemapResult plain;   // glare: the same operator without glare (the reference of the cost)
        double generate_ms = 0;
    };
    struct Perceived {
        Image tracking;  // target grid, cd/m²: the eye follows the content
        Image fixation;  // target grid, cd/m²: the eye holds still
        double flicker_tracking = 0;  // flicker energy of the retinal sub-frames (1 ~ threshold)
        Image appearance, plain_appearance;  // glare: what the viewer sees with the variant / without glare, cd/m²
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   load: apparent_resolution: an image (grey or RGB, reduced to luminance; integer
    //     files are sRGB unless --encoding) whose size is factor x the panel's,
    //     or the built-in text chart / texture at factor x /panel/width x height.
    COMPDISP_FAMILY_VERBS;
};

// The pursuit geometry of a run: the panel from the content (target / factor).
PursuitSetup pursuit_setup(const PerceptualJob& p, int target_width, int target_height);

// Panel codes -> relative linear light (code / max)^gamma, and linear -> codes.
Image decode_panel(const CodeImage& codes, const PanelSpec& panel);
CodeImage encode_panel(const Image& linear, const PanelSpec& panel);

// The glare measures (docs/perceptual.md "Glare"): the highlights (scene
// luminance above threshold x the display's maximum), their surround (within
// the PSF's radius, not highlights), and there the eye's own scatter of the
// shown highlights against the painted glare.
struct GlareMeasures {
    std::size_t highlight_pixels = 0, surround_pixels = 0;
    double equivalent_ratio = 1;   // 1 + painted / own scattered light in the surround
    double brightness_gain = 0;    // equivalent_ratio^(1/3) - 1 (Stevens' brightness exponent)
    double surround_pu21_change = 0;     // mean |PU21(with) - PU21(without)| in the surround (~JND)
    double surround_changed_fraction = 0;  // surround pixels changed by more than 1 PU21 unit
};
GlareMeasures measure_glare(const Image& scene, const Image& appearance, const Image& plain_appearance,
                            const PerceptualJob& p);

// The built-in description of examples/perceptual/apparent_resolution_text.json
// (and _texture) at a panel of width x height.
std::string resolution_description(const std::string& builtin, int width, int height);
// The built-in description of examples/perceptual/glare.json with a scene of width x height.
std::string glare_description(int width, int height);
// The built-in description of examples/perceptual/countershading.json with a scene of width x height.
std::string countershading_description(int width, int height);

}  // namespace compdisp::perceptual
