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

    static const FamilyInfo& info();
    static Params parse(const ConfigNode& root) { return parse_look(root); }
    static void set_method(Params& p, const std::string& method);
    static std::string label(const Params& p);
    static std::vector<Params> comparison(const Params& p);
    static void validate(const Params& p) { filmic::validate(p); }
    // An EXR with RGB + depth (+ motion), any image for colour only (with depth
    // of field off), or the built-in scene ray cast with depth.
    static Content load(const ContentRequest& request, const Params& p);

    static Signals generate(const Content& content, const Params& p);
    static Perceived simulate(const Signals& s, const Params& p);
    // fast: PSNR of the depth of field against the accumulation reference
    // (48 lens samples), overall and per CoC size; full: 128 lens samples and
    // FLIP. Without a scene (file input) only the energy ratio of the stack.
    static Metrics evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode);

    static std::vector<Figure> write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files);
    static Json details(const Signals& s, const Params& p);
    static void report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section);
    static std::vector<DemoCase> demo_cases(bool quick);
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
