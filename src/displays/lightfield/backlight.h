// The directional backlight of a tensor display (Wetzstein et al. 2012, §4):
// a low-resolution light field emitter behind the layer stack, one more factor
// of the rank-M tensor. Modelled as a lenslet array on a plane at depth z_b
// (the rear layer's depth minus a gap): lens cells of n x n layer pixels, each
// cell emitting n x n directions spread evenly over the field of view
// (tan θ = -tan(fov/2) + tan(fov/2)·2d/(n-1)), so the backlight has as many
// values as one layer.
//
// A ray (x, v) leaves the cell its backlight-plane position x + z_b·v falls in
// (cells clamp at the plane's edges: the last cell takes a remainder of fewer
// than n pixels) and takes the two nearest direction samples per axis with
// linear weights. Bilinear in angle rather than nearest: a defocused lens
// spreads each backlight pixel over a hat-shaped angular footprint, and with
// it the brightness of a view changes continuously with its angle instead of
// jumping where a view crosses a direction boundary; directions beyond the
// field of view clamp to the outermost sample.
//
// The factor (and signals/backlight_frame{m}.png) is an image of n x n tiles of
// cells_x x cells_y cells: tile (dx, dy) at (dx·cells_x, dy·cells_y) is what
// every cell emits towards direction (dx, dy), dx from -tan(fovx/2) (left of
// the tile grid) and dy as the view grid's rows (row 0 of the views = dy 0).
#pragma once

#include <span>
#include <vector>

#include "displays/lightfield/geometry.h"
#include "displays/lightfield/operators.h"
#include "solvers/linear_operator.h"
#include "solvers/ntf.h"

namespace compdisp::lightfield {

struct BacklightLayout {
    int n = 4;                    // angular samples per axis = layer pixels per cell per axis
    int cells_x = 1, cells_y = 1;
    double depth_mm = 0;          // depth of the backlight plane (positive towards the viewer)
    double fov_x_deg = 10, fov_y_deg = 10;
    int image_width() const { return n * cells_x; }
    int image_height() const { return n * cells_y; }
    std::size_t size() const { return std::size_t(image_width()) * std::size_t(image_height()); }
};
// The layout on layers of width x height pixels (n <= min(width, height)).
BacklightLayout make_backlight_layout(int n, int width, int height, double depth_mm, double fov_x_deg,
                                      double fov_y_deg);

// The backlight's sampling of every ray of a RayGeometry: per view the four
// direction taps (constant over the view) and the cell of each ray column and row.
class BacklightGeometry {
public:
    BacklightGeometry(const RayGeometry& g, const BacklightLayout& layout);
    const BacklightLayout& layout() const { return layout_; }
    const RayGeometry& rays() const { return g_; }
    std::size_t size() const { return layout_.size(); }

    struct Taps {
        int dx0 = 0, dx1 = 0, dy0 = 0, dy1 = 0;
        float wx0 = 1, wx1 = 0, wy0 = 1, wy1 = 0;
    };
    const Taps& taps(int v) const { return taps_[std::size_t(v)]; }
    int cell_x(int v, int i) const { return cell_x_[std::size_t(v) * std::size_t(g_.width()) + std::size_t(i)]; }
    const int* cells_x(int v) const { return cell_x_.data() + std::size_t(v) * std::size_t(g_.width()); }
    int cell_y(int v, int j) const { return cell_y_[std::size_t(v) * std::size_t(g_.height()) + std::size_t(j)]; }

    // row[i] = the backlight's emission along ray (v, i, j), i in [c0, c1).
    void sample_row(const float* backlight, int v, int j, int c0, int c1, float* row) const;
    // row[i] *= the same.
    void multiply_row(const float* backlight, int v, int j, int c0, int c1, float* row) const;

private:
    const RayGeometry& g_;
    BacklightLayout layout_;
    std::vector<Taps> taps_;
    std::vector<int> cell_x_, cell_y_;
};

// B: the backlight's emission on the valid rays of the geometry (0 elsewhere),
// rays view-major, the backlight as its tile image. The adjoint sums every
// valid ray's value into the (cell, direction) samples it reads.
class BacklightOperator : public solvers::LinearOperator {
public:
    explicit BacklightOperator(const BacklightGeometry& b) : b_(b) {}
    std::size_t rows() const override { return std::size_t(b_.rays().view_count()) * b_.rays().plane_size(); }
    std::size_t cols() const override { return b_.size(); }
    void apply(std::span<const float> x, std::span<float> y) const override;
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override;

private:
    const BacklightGeometry& b_;
};

// The tensor display with a directional backlight:
//   L̃ = (1/M) Σ_m (B b^m) ∘ Π_k P_k f_k^m
// factors 0..K-1 the layers, factor K the backlight b^m; weight 1 on the
// valid rays. update_terms(k) forms W∘b∘Q_m and W∘L̃∘Q_m row by row (every
// factor sampled on the fly), keeps them as two ray planes per frame and
// applies the adjoint of factor k (a layer's gather, or the backlight's sum
// over the rays of each (cell, direction)). The uniform mode keeps the fused
// LayerFactorModel; this unfused one writes and re-reads 2M ray planes per
// factor pass (about 7.5x the uniform time per iteration, docs/lightfield.md).
class BacklitFactorModel : public solvers::FactorModel {
public:
    BacklitFactorModel(const BacklightGeometry& b, int frames, std::span<const float> target);
    int factor_count() const override { return b_.rays().layer_count() + 1; }
    int frame_count() const override { return frames_; }
    std::size_t factor_size(int k) const override {
        return k == b_.rays().layer_count() ? b_.size() : b_.rays().plane_size();
    }
    solvers::ResidualNorm update_terms(int k, const solvers::Factors& f, float target_scale,
                                       std::vector<std::vector<float>>& numerator,
                                       std::vector<std::vector<float>>& denominator) const override;
    solvers::ResidualNorm error(const solvers::Factors& f, float target_scale) const override;

private:
    // Ray rows [b, e) (view-major): L̃ and, for k >= 0, the weighted terms of factor k.
    double rows_pass(const solvers::Factors& f, float scale, int k) const;
    const BacklightGeometry& b_;
    int frames_;
    std::span<const float> target_;
    std::vector<SingleLayerOperator> layer_ops_;
    BacklightOperator backlight_op_;
    mutable std::vector<std::vector<float>> yn_, yd_;  // [m]: W∘b∘Q_m and W∘L̃∘Q_m
};

}  // namespace compdisp::lightfield
