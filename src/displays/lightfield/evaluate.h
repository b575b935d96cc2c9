// How well a light field display reproduces its light field (docs/lightfield.md,
// "Metrics"): PSNR per trained view and over all views, the central view's FLIP
// and PU21-PSNR, brightness, and the PSNR of views it was not trained on.
// Library functions, so that lightfield::Family::evaluate is a thin wrapper
// and every number can be checked by a unit test.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/lightfield.h"
#include "displays/lightfield/geometry.h"
#include "displays/lightfield/methods.h"
#include "displays/lightfield/params.h"
#include "displays/lightfield/synth.h"
#include "framework/family.h"

namespace compdisp::lightfield {

// A view as linear light in [0, 1] (sRGB views decoded, others clamped).
Image linear_view(const Image& view);
// Linear light in [0, 1] as sRGB (for PNGs and FLIP).
Image to_srgb(const Image& linear);

// The views a display is scored on without having been trained on them:
// half-way between the central views, and beyond the field of view.
struct UntrainedView {
    std::string name;  // "between", "beyond_right", "beyond_corner"
    ViewDirection dir;
};
std::vector<UntrainedView> untrained_views(const LightFieldDisplay& d, int rows, int cols);

// The metric key of view (row, col): "psnr_view_RR_CC".
std::string view_metric(int row, int col);
// The metric key of an untrained view: "psnr_novel_NAME".
std::string novel_metric(const std::string& name);

// Every trained view (grid order, from simulate) compared with β·target on the
// rays the display covers, in linear light, and the untrained views (in the
// order of untrained_views) against the scene rendered in their direction when
// `scene` is given and has the light field's size, otherwise against the light
// field interpolated between its views. Keys (all numbers):
//   psnr, psnr_min_view, psnr_central, psnr_view_RR_CC (each view),
//   mean_transmittance, relative_brightness, brightness_beta,
//   psnr_novel_between / _beyond_right / _beyond_corner,
//   flip_central (EvalMode::full only: FLIP is the slowest metric here),
//   pu21_psnr_central (with backlight.peak_nits).
Metrics evaluate(const LightFieldDisplay& d, const LightField& lf, const std::optional<Scene>& scene,
                 const Rendered& trained, const Rendered& untrained, double brightness, EvalMode mode);

// The untrained views' references: true when the scene is rendered exactly.
bool exact_reference(const LightField& lf, const std::optional<Scene>& scene);

}  // namespace compdisp::lightfield
