// The per-channel operators of a layered light field display over a RayGeometry.
// Vectors are planes of width x height floats: rays view-major ([view][row][col]),
// layers layer-major ([layer][row][col]); one colour channel at a time.
#pragma once

#include <span>
#include <vector>

#include "displays/lightfield/geometry.h"
#include "solvers/linear_operator.h"
#include "solvers/ntf.h"

namespace compdisp::lightfield {

// P: the sum over layers of each ray's bilinear layer samples, on the valid rays
// (other rays are 0). The log-transmittance of Layered 3D and the rotation
// angle of a polarization field are both P applied to the layers.
class LayerStackOperator : public solvers::LinearOperator {
public:
    explicit LayerStackOperator(const RayGeometry& g);
    std::size_t rows() const override { return std::size_t(g_.view_count()) * g_.plane_size(); }
    std::size_t cols() const override { return std::size_t(g_.layer_count()) * g_.plane_size(); }
    void apply(std::span<const float> x, std::span<float> y) const override;
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override;
    solvers::ResidualNorm weighted_residual(std::span<const float> x, std::span<const float> b,
                                            std::span<const float> w, std::span<float> r) const override;
    // Fused and separable: bands of layer rows compute the residual rows they
    // gather from (with a halo of a few rows), a row group of views at a time:
    // the layers are blended vertically once per group and horizontally per
    // view, the residual backprojected horizontally per view into a group sum
    // and vertically once per group. The light field streams once per call.
    solvers::ResidualNorm residual_adjoint(std::span<const float> x, std::span<const float> b,
                                           std::span<const float> w, std::span<float> u) const override;
    solvers::ResidualNorm residual_norm(std::span<const float> x, std::span<const float> b,
                                        std::span<const float> w) const override;
    // W = 1/K on the valid rays and 0 elsewhere: the fused passes take it
    // implicitly (an empty w), so SART reads one ray plane per pass, not two.
    bool implicit_inverse_row_sums() const override { return true; }
    // K on the valid rays (every layer's bilinear weights sum to 1 there), 0 elsewhere.
    bool row_sums(std::span<float> out) const override;
    const RayGeometry& geometry() const { return g_; }

private:
    const RayGeometry& g_;
    // Views whose vertical shifts agree on every layer (a row of a view grid):
    // the fused pass blends their layer rows vertically once for the group.
    std::vector<std::vector<int>> row_groups_;
};

// P_k: one layer's samples on the valid rays (the factor operators of a tensor
// display; used to check the fused model against the reference one).
class SingleLayerOperator : public solvers::LinearOperator {
public:
    SingleLayerOperator(const RayGeometry& g, int layer) : g_(g), k_(layer) {}
    std::size_t rows() const override { return std::size_t(g_.view_count()) * g_.plane_size(); }
    std::size_t cols() const override { return g_.plane_size(); }
    void apply(std::span<const float> x, std::span<float> y) const override;
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override;

private:
    const RayGeometry& g_;
    int k_;
};

// Views whose vertical shifts agree on every layer (the rows of a view grid),
// in order of first appearance.
std::vector<std::vector<int>> view_row_groups(const RayGeometry& g);

// 1 on the valid rays, 0 elsewhere (the ray weights of the factor models).
std::vector<float> valid_ray_weights(const RayGeometry& g);

// The tensor display (and HR3D, its two-layer case): L̃ = (1/M) Σ_m Π_k P_k f_k^m
// with weight 1 on the valid rays, the update terms computed in one fused pass
// per layer: bands of layer rows gather from the ray rows they need, which are
// computed on the fly, so no ray-sized vector besides the target exists. The
// pass is separable over row groups of views like LayerStackOperator's.
class LayerFactorModel : public solvers::FactorModel {
public:
    // target: the view planes of one channel (view_count() * plane_size()).
    LayerFactorModel(const RayGeometry& g, int frames, std::span<const float> target);
    int factor_count() const override { return g_.layer_count(); }
    int frame_count() const override { return frames_; }
    std::size_t factor_size(int) const override { return g_.plane_size(); }
    solvers::ResidualNorm update_terms(int k, const solvers::Factors& f, float target_scale,
                                       std::vector<std::vector<float>>& numerator,
                                       std::vector<std::vector<float>>& denominator) const override;
    solvers::ResidualNorm error(const solvers::Factors& f, float target_scale) const override;

private:
    const RayGeometry& g_;
    int frames_;
    std::span<const float> target_;
    std::vector<std::vector<int>> row_groups_;
};

// How layer values combine along a ray.
enum class Combine {
    product,       // attenuation: the product of transmittances, averaged over frames
    sin2_of_sum,   // polarization rotation between crossed polarizers: sin²(Σ θ)
};

// Renders every view of `g` from layer planes layers[m][k] (one channel):
// view-major planes, 0 outside each view's valid rays.
// With a directional backlight (`backlight` non-null, one tile image per
// frame in backlight_frames), each frame's product is also multiplied by the
// backlight's emission along the ray.
class BacklightGeometry;
std::vector<float> render_views(const RayGeometry& g, const std::vector<std::vector<const float*>>& layers,
                                Combine combine, const BacklightGeometry* backlight = nullptr,
                                const std::vector<const float*>& backlight_frames = {});

}  // namespace compdisp::lightfield
