// Apparent resolution enhancement for moving images (Didyk, Eisemann,
// Ritschel, Myszkowski, Seidel, SIGGRAPH 2010), docs/perceptual.md.
//
// Content moves at v panel pixels per content frame; the panel shows K =
// refresh / content rate sub-frames per content frame. An eye that tracks the
// motion sees sub-frame k displaced by -v k / K on the retina, so sub-frames
// land at different sub-pixel phases and their time average can carry detail
// finer than one panel pixel. On the retina's grid (the target's, `factor`
// times the panel's), the percept of sub-frames f_k is
//
//   R = G_eye * (1/K) sum_k S(v_hi k / K) U f_k
//
// with U the pixel's box (each panel pixel covers factor x factor target
// pixels), S(d) the pursuit shift (sample at x + d, linear interpolation,
// edges repeated: the observer's, perception/observer.h) and G_eye the eye's
// line-spread Gaussian at the viewer's pixels per degree. The method solves
//
//   min_f || W^½ (A f - G_eye * H) ||²   subject to 0 <= f <= 1
//
// (H the high-resolution target, W zero where moving content leaves the
// panel) by projected gradient (solvers/projected_gradient.h), starting from
// the Lanczos down-samples. A is a matrix-free solvers::LinearOperator.
#pragma once

#include <vector>

#include "core/image.h"
#include "solvers/linear_operator.h"

namespace compdisp::perceptual {

// The geometry of one content frame under pursuit.
struct PursuitSetup {
    int panel_width = 0, panel_height = 0;
    int factor = 2;                // target pixels per panel pixel, each axis
    int subframes = 3;             // K
    double vx = 0, vy = 0;         // panel pixels per content frame
    double eye_sigma_target_px = 0;  // the eye's Gaussian, in target pixels (0: no optics)
    int target_width() const { return panel_width * factor; }
    int target_height() const { return panel_height * factor; }
    // Target pixels that sub-frame k is displaced by: factor v k / K.
    double shift_x(int k) const { return double(factor) * vx * k / subframes; }
    double shift_y(int k) const { return double(factor) * vy * k / subframes; }
    // Target pixels at each border that the motion or the blur pulls in from
    // beyond the panel (repeated edges): excluded from the fit and the metrics.
    int margin() const;
};

// The forward model A (cols = K panel planes, rows = one target-sized plane)
// and its exact adjoint.
class RetinalOperator : public solvers::LinearOperator {
public:
    explicit RetinalOperator(PursuitSetup s);
    std::size_t rows() const override;
    std::size_t cols() const override;
    void apply(std::span<const float> x, std::span<float> y) const override;
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override;
    const PursuitSetup& setup() const { return s_; }

private:
    PursuitSetup s_;
    std::vector<float> kernel_;
};

// A weight plane (target size): 1 inside, 0 within `margin` of the border.
std::vector<float> interior_weights(int width, int height, int margin);

// Lanczos-3 resampling of a 1-channel target to the panel grid with the
// content displaced by (dx, dy) target pixels: panel pixel (i, j) is the
// target at ((i + ½) factor - dx, (j + ½) factor - dy), the kernel stretched by
// `factor` (an anti-aliasing low-pass), weights normalized, edges repeated.
Image lanczos_downsample(const Image& target, int factor, double dx, double dy);

// Unsharp masking: f + amount (f - G_sigma * f), clamped to [0, 1].
Image unsharp(const Image& img, double sigma_px, double amount);

// A 1-channel image sampled at (x + dx, y + dy): linear interpolation, edges
// repeated (the observer's pursuit shift).
Image shift_image(const Image& img, double dx, double dy);

// Each panel pixel as a factor x factor block (the pixel's box).
Image box_upsample(const Image& panel, int factor);

struct SolveReport {
    int iterations = 0;
    double initial_db = 0, final_db = 0;  // the solver's weighted residual PSNR (peak 1)
    double step = 0;
};

// The sub-frames (panel size, values in [0, 1]) whose tracked percept is
// closest to G_eye * target; `initial` are the starting sub-frames.
std::vector<Image> solve_subframes(const Image& target, const PursuitSetup& s, std::vector<Image> initial,
                                   int iterations, SolveReport* report = nullptr);

}  // namespace compdisp::perceptual
