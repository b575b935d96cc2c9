// The `filmic` display family (docs/filmic.md): a real-time filmic
// post-processing stack (Farouk 2013) on the family contract.
//
//   generate   the stack (pipeline.h) on scene-linear RGB + depth -> output codes
//   simulate   the display: codes -> cd/m² through its transfer, peak and black
//   evaluate   the depth of field against the accumulation-buffer ground truth
//              (the built-in scene rendered through the aperture), in PSNR and
//              FLIP, overall and per CoC size
//   methods    the depth-of-field technique: gather (the thesis's rejection),
//              gaussian (the naive baseline), pinhole (none)
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "core/quantize.h"
#include "displays/filmic/content.h"
#include "displays/filmic/params.h"
#include "displays/filmic/pipeline.h"
#include "framework/family.h"

namespace compdisp::filmic {

struct Family {
    using Params = FilmicParams;
    using Content = FilmicContent;
    struct Signals {
        PipelineResult result;  // codes, the optical image, per-stage buffers and timings
    };
    struct Perceived {
        Image appearance;  // what the display emits, cd/m²
        Image optical;     // the lens's image (scene-linear, after depth of field) that is measured
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   load: an EXR with RGB + depth (+ motion), any image for colour only (with depth
    //     of field off), or the built-in scene ray cast with depth.
    //   evaluate: fast: PSNR of the depth of field against the accumulation reference
    //     (48 lens samples), overall and per CoC size; full: 128 lens samples and
    //     FLIP. Without a scene (file input) only the energy ratio of the stack.
    COMPDISP_FAMILY_VERBS;
};

// The view of a scene-linear image that the depth-of-field metrics compare:
// x / (1 + x) per channel, sRGB-encoded — bounded, so a lamp's bokeh does not
// swamp the rest, and roughly perceptual.
Image metric_view(const Image& scene_linear);

// The CoC bins of the per-size metrics: |CoC| radius in pixels.
struct CocBin {
    const char* key;  // metric suffix
    double lo, hi;
};
const std::vector<CocBin>& coc_bins();

}  // namespace compdisp::filmic
