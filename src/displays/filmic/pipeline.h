// The whole filmic stack on one frame, in production order (DESIGN §2.6):
//
//   input (scene-linear RGB + depth)
//     -> depth of field            scene-linear
//     -> motion blur               (McGuire 2012, by the shutter; needs depth + motion)
//     -> lens: chromatic aberration, vignette
//     -> lens flare: bright pass, bloom, streaks, ghosts, halo
//     -> tone curve and grading    -> display-linear [0, 1]
//     -> film grain
//     -> output encoding           -> integer codes
//
// With half_buffers the working buffer is rounded to IEEE half after every
// stage, as a real-time engine keeps it in RGBA16F targets: the blurs run on
// HDR values (a highlight keeps its energy when it spreads) at half precision.
#pragma once

#include <string>
#include <vector>

#include "core/config.h"
#include "core/image.h"
#include "core/quantize.h"
#include "displays/filmic/dof.h"
#include "displays/filmic/flare.h"
#include "displays/filmic/motion_blur.h"
#include "displays/filmic/params.h"

namespace compdisp::filmic {

// The buffer after one stage (for the demo's before/after figures).
struct StageImage {
    std::string name;
    Image image;
    bool display_referred = false;  // after the tone curve: display-linear [0, 1]
};

struct PipelineResult {
    Image optical;   // after depth of field, before motion blur: what the lens images (scene-linear)
    Image display;   // display-linear after grain, [0, 1]
    CodeImage codes; // the encoded output
    std::vector<StageImage> stages;  // with keep_stages: the input and the buffer after each enabled stage
    DofStats dof;
    MotionBlurStats motion;
    FlareStats flare;
    Json timing_ms = Json::object();  // per stage
};

// `depth_m` may be empty when depth of field and motion blur are off (or the
// method is pinhole), `motion` ((u, v, ·) pixels per content frame) when
// motion blur is off.
PipelineResult run_pipeline(const Image& color, const Image& depth_m, const Image& motion, const FilmicParams& p,
                            bool keep_stages);

// The integer codes of display-linear RGB through the output transfer.
CodeImage encode_codes(const Image& display_linear, const OutputParams& out);

}  // namespace compdisp::filmic
