// The `lightfield` display family on the contract (framework/family.h):
//
//   content   a light field (views) and, when known, the scene it shows
//   generate  light field + LightFieldDisplay -> layer patterns per frame
//             (the solver run of methods.h: Layered 3D SART / projected
//             gradient, polarization fields, HR3D NMF, tensor NTF, or the
//             closed-form parallax barrier and lenslet baselines)
//   simulate  layers -> every trained view and three untrained ones
//   evaluate  PSNR per view and over all views, FLIP and PU21 of the central
//             view, brightness, untrained-view PSNR (evaluate.h)
//
// docs/lightfield.md documents the commands, --eval and the display description.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/lightfield.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "displays/lightfield/methods.h"
#include "displays/lightfield/params.h"
#include "displays/lightfield/synth.h"
#include "framework/family.h"
#include "report/report.h"

namespace compdisp::lightfield {

struct Family {
    using Params = LightFieldDisplay;
    struct Content {
        std::shared_ptr<const LightField> lf;
        std::optional<Scene> scene;  // the scene beside the light field (reference of the untrained views)
        std::string label;           // the content path, or "built-in scene"
        // The geometry the content's manifest gives, and its file (adopted by resolve()).
        std::optional<LightFieldGeometry> geometry;
        std::string file;
        std::string intro;  // a paragraph the report opens with (the demo's scene)
    };
    struct Signals {
        Solution solution;                   // layer (and backlight) images, codes, solver history
        LightFieldDisplay display;           // the display solved: params with the content's geometry
        std::shared_ptr<const LightField> target;  // what it was solved for (the report's target/reconstruction grid)
    };
    struct Perceived {
        Rendered views;    // every trained view, grid order, the views' size
        Rendered novel;    // the untrained views of untrained_views(), in order
        double brightness = 1.0;  // β of the solution
        std::shared_ptr<const LightField> target;
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   set_method: the method's defaults (layer count spread over the same stack thickness,
    //     frames, solver) on the same panel geometry (pitch, bits, gamma, field of
    //     view, views, peak luminance, padding for solved methods).
    //   comparison: every display type on the same stack thickness, pitch, field of view and
    //     bit depth (the table of docs/lightfield.md).
    //   load: a manifest, a folder with lightfield.json, a folder of views, or the
    //     built-in scene when none; checked against the display.
    //   evaluate: fast skips FLIP (the slowest metric: ~the central view's size in
    //     Gaussian filters) and the depth-of-field curve (extra solves, in report).
    //   write: layer PNGs always; with a simulation the views (all, or the central one
    //     in comparisons and the demo), the untrained views and the grid.
    //   details: iterations, status, solve time, PSNR history, layer/frame counts, memory.
    COMPDISP_FAMILY_VERBS;
};

// The display as solved on `content`: the content's geometry adopted
// (adopt_content_geometry) and where pitch and field of view came from.
LightFieldDisplay resolve(const LightFieldDisplay& p, const Family::Content& content);

// `compdisp lightfield synth SCENE.json -o LF_DIR`.
void synth(const Config& scene_file, OutputDir& out, const ProgressCallback& progress);

}  // namespace compdisp::lightfield
