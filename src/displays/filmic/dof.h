// Depth of field on a pinhole image with depth (Farouk 2013, chapter 3), and
// the naive baseline it is measured against.
//
// gather (the thesis's technique, "scatter as you gather"): every pixel p
// gathers `samples` points q of the aperture polygon scaled to the largest CoC
// that can reach it (a tile maximum, dilated). A sample is kept only if q's own
// blur reaches p — the polygon through q of radius r_q covers p — and a sample
// behind p reaches no further than p's own blur (min(r_q, r_p)), so a blurred
// background never bleeds over a sharp foreground. A kept sample carries q's
// energy spread over q's bokeh: weight A_k / max(P r_q², 1), where P r² is the
// area of the polygon of radius r (pixels²) and A_k the area the sample stands
// for (1 pixel for the centre, equal shares of P R² − 1 for the others), an
// estimate of the scatter integral ∫ c_q / bokeh_q dq. Each sample is a
// bilinear footprint of the four texels around its point, every texel tested
// and weighted on its own (a smooth kernel for small CoCs, no averaging
// across depth edges). Samples in front of
// the focal plane form the near field, composited over the far field with the
// coverage α = min(1, Σ near weights), so a blurred foreground spreads over
// what is behind it.
//
// gaussian (the baseline): each pixel blurred by a Gaussian of σ = r_p / 2 (the
// per-axis deviation of a disk of radius r_p), no rejection: two separable
// passes over whole pixels within ±3σ, each weighted by the Gaussian's
// integral over it (erf_as). Dense, so it does not alias.
#pragma once

#include "core/image.h"
#include "displays/filmic/params.h"

namespace compdisp::filmic {

struct DofStats {
    double max_coc_px = 0;     // largest |CoC| radius in the frame (before the cap)
    double mean_coc_px = 0;    // mean |CoC| radius
    double capped_fraction = 0;  // pixels whose CoC exceeded max_coc_px
};

// The depth of field of `rgb` (scene-linear RGB) with `depth_m` (metres along
// the axis, 1 channel, same size) by dof.method; pinhole returns rgb as it is.
Image depth_of_field(const Image& rgb, const Image& depth_m, const CameraParams& cam, const DofParams& dof,
                     DofStats* stats = nullptr);
Image dof_gather(const Image& rgb, const Image& depth_m, const CameraParams& cam, const DofParams& dof);
Image dof_gaussian(const Image& rgb, const Image& depth_m, const CameraParams& cam, const DofParams& dof);

// Per-tile (tile x tile pixels) maximum |CoC| dilated by `reach` pixels: the
// largest blur that can reach any pixel of the tile. w_tiles x h_tiles values, row-major.
std::vector<float> dilated_tile_max(const Image& coc, int tile, float reach);

}  // namespace compdisp::filmic
