// Generate and simulate for every display method of the family, one colour
// channel at a time (channels are independent in every model, and solving them
// in turn keeps one channel's ray-sized buffers in memory, not three).
#pragma once

#include <memory>
#include <span>
#include <vector>

#include "core/image.h"
#include "core/lightfield.h"
#include "core/progress.h"
#include "core/quantize.h"
#include "displays/lightfield/backlight.h"
#include "displays/lightfield/geometry.h"
#include "displays/lightfield/params.h"
#include "solvers/solver.h"

namespace compdisp::lightfield {

// The ray geometry of display d for a light field of rows x cols views of
// width x height pixels (the display's field of view and layer depths): layers
// of (width + 2 pad_px) x (height + 2 pad_px), rays in the views' window.
RayGeometry make_geometry(const LightFieldDisplay& d, int width, int height, int rows, int cols);
// The layers' size of d for views of width x height (the views plus pad_px per side).
int layer_width(const LightFieldDisplay& d, int width);
int layer_height(const LightFieldDisplay& d, int height);

// Channel c of every view as linear light, view-major planes; with pad > 0
// each plane is (W + 2 pad) x (H + 2 pad) with the view at (pad, pad) and 0
// around it (rays that do not exist, outside every valid rect).
std::vector<float> channel_planes(const LightField& lf, int c, int pad = 0);

struct ChannelResult {
    std::vector<std::vector<float>> layers;  // [m * K + k]: planes in [0, 1] (transmittance, or angle / (π/2))
    std::vector<std::vector<float>> backlight;  // [m]: the directional backlight's tile image (tensor), in [0, 1]
    std::vector<double> psnr;                // linear-light PSNR of the initial guess and every iterate
    int iterations = 0;
    solvers::SolveStatus status = solvers::SolveStatus::not_run;
};

// Buffers that the channels of one geometry share: the operator, SART's row and
// column weights (computed once) and the right-hand side.
struct SolveWorkspace {
    SolveWorkspace();
    ~SolveWorkspace();
    struct State;
    std::unique_ptr<State> state;
};

// Solves one channel: `target` is the channel's view planes in linear light.
ChannelResult solve_channel(const LightFieldDisplay& d, const RayGeometry& g, std::span<const float> target,
                            const ProgressCallback& progress, const std::string& stage,
                            SolveWorkspace* workspace = nullptr);

// The layer images of a display ([m][k], linear values in [0, 1] per channel)
// and the drive signals quantized at the layer bit depth through the response.
struct Solution {
    int frames = 1, layers = 0;
    std::vector<Image> values;       // [m * K + k]
    std::vector<CodeImage> codes;    // the same, as drive codes
    std::vector<Image> quantized;    // codes back to values: what the display shows
    // The directional backlight (tensor displays), one tile image per frame
    // (backlight.h: n x n tiles of cells), quantized like the layers; empty
    // for a uniform backlight.
    std::vector<Image> backlight, backlight_quantized;
    std::vector<CodeImage> backlight_codes;
    int backlight_tiles = 0, backlight_cells_x = 0, backlight_cells_y = 0;  // its layout: n x n tiles of cells
    std::vector<double> psnr_history;  // over channels, per iteration
    // psnr_history is linear-light PSNR (track_psnr, or NTF) rather than the
    // solver's residual PSNR in its own domain (log transmittance, angle).
    bool history_linear = true;
    int iterations = 0;
    std::string status;
    double solve_seconds = 0;
    double brightness = 1.0;  // β: the light field the display aims at is β·L
};

Solution generate(const LightFieldDisplay& d, const LightField& lf, const ProgressCallback& progress);

// The directional backlight of d on layers of width x height pixels.
BacklightLayout backlight_layout(const LightFieldDisplay& d, int width, int height);

// Codes = round(value^(1/γ) · max), shown values = (code / max)^γ.
void quantize_solution(const LightFieldDisplay& d, Solution& s);

// What the display shows in the given directions: one linear image per
// direction (width x height, the views' size: padded layers are cropped), and
// the rays of each image that the display covers (1/0).
struct Rendered {
    std::vector<Image> views;
    std::vector<Rect> valid;
};
Rendered simulate(const LightFieldDisplay& d, const Solution& s, int width, int height,
                  const std::vector<ViewDirection>& directions);

// The target light field sampled at an arbitrary direction (views interpolated
// linearly between the grid's neighbours, clamped at its edges).
Image interpolate_view(const LightField& lf, const LightFieldDisplay& d, ViewDirection dir);

}  // namespace compdisp::lightfield
