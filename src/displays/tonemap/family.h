// The `tonemap` display family: HDR content (cd/m²) mapped onto a
// gain-gamma-offset display seen under ambient light (docs/tonemap.md).
// The smallest family, and the worked example of the contract in
// docs/architecture.md: the operators live in the tonemap library
// (src/tonemap), this folder only says what the four verbs are.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/content_options.h"
#include "core/image.h"
#include "core/quantize.h"
#include "framework/family.h"
#include "tonemap/display.h"
#include "tonemap/operators.h"
#include "tonemap/tonemap.h"

namespace compdisp::tonemap {

// A tone-mapping description: the display, the operator, how to read the content.
struct TonemapJob {
    TonemapDisplay display;
    OperatorParams op;
    std::optional<double> content_scale;  // cd/m² per unit of the input file ("content": {"scale"})
    std::string source;
};
TonemapJob parse_job(const ConfigNode& root);

struct Family {
    using Params = TonemapJob;
    struct Content {
        Image scene;  // RGB, cd/m²
        std::string label;
        HdrCleanReport cleaning;  // negatives clamped on loading
    };
    struct Signals {
        PreparedOperator op;  // the operator with what it derived from the scene
        CodeImage codes;      // what the display is driven with
        double analysis_ms = 0, mapping_ms = 0;
    };
    struct Perceived {
        Image appearance;  // emitted + reflected luminance, cd/m²
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   load: a floating-point HDR file in cd/m² (times "content"/"scale" or the
    //     file's own scale), or the built-in HDR scene.
    //   simulate: the display model: each code's luminance plus the reflected ambient light.
    //   evaluate: fast: PU21-PSNR and clipping; full: also PU21-SSIM and the visible
    //     contrast distortion (the slow ones).
    COMPDISP_FAMILY_VERBS;

    // One frame of a sequence (the production path, runner.h run_sequence):
    // the same rules as one file.
    static Content load_frame(const ContentRequest& frame, const Params& p) { return load(frame, p); }
};

// An HDR file as a scene in cd/m² (RGB): a float file, or an integer one read
// with `content.encoding` pq; `scale` (else the file's whiteLuminance, else 1)
// cd/m² per unit. NaN/Inf are refused; negatives per content.negative and
// content.negative_tolerance (clean_hdr_values), and `clean` says what was clamped.
struct LoadedScene {
    Image scene;
    std::string label;
    HdrCleanReport clean;
};
LoadedScene load_scene(const std::filesystem::path& path, std::optional<double> scale,
                       const ContentOptions& content = {});

// A procedural HDR scene in cd/m²: core's smooth scene stretched over
// 10^-2 .. 10^3 cd/m² with a sun and specular highlights up to 10^4 cd/m².
Image demo_scene(int width, int height);

}  // namespace compdisp::tonemap
