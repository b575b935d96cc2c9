// Weighted multiplicative non-negative tensor factorization (Tensor Displays,
// Wetzstein et al. 2012; with two factors it is the weighted NMF of HR3D,
// Lanman et al. 2010). The model has K factors (layers) and M frames:
//   L̃ = (1/M) Σ_m Π_k (P_k f_k^m)
// and minimises Σ W ∘ (β b − L̃)² over f in [lower, upper] by the multiplicative
// update of each factor, frames updated together, factors in turn:
//   f_k^m ← clamp(f_k^m ∘ β P_kᵀ(W∘b∘Q_m) ⊘ (P_kᵀ(W∘L̃∘Q_m) + ε)),  Q_m = Π_{j≠k} P_j f_j^m.
// The operators P_k and the weighted products are a FactorModel, so a light
// field display can fuse the passes and never store a per-ray product.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "solvers/linear_operator.h"
#include "solvers/solver.h"

namespace compdisp::solvers {

// f[m][k]: factor k of frame m.
struct Factors {
    int frames = 0, factors = 0;
    std::vector<std::vector<float>> data;  // frames * factors vectors, frame-major
    Factors() = default;
    Factors(int m, int k, const std::vector<std::size_t>& sizes, float fill);
    std::vector<float>& at(int m, int k) { return data[std::size_t(m) * factors + k]; }
    const std::vector<float>& at(int m, int k) const { return data[std::size_t(m) * factors + k]; }
};

class FactorModel {
public:
    virtual ~FactorModel() = default;
    virtual int factor_count() const = 0;
    virtual int frame_count() const = 0;
    virtual std::size_t factor_size(int k) const = 0;
    // For factor k and every frame m: numerator[m] = P_kᵀ(W∘b∘Q_m) and
    // denominator[m] = P_kᵀ(W∘L̃∘Q_m) at the given factors (b the model's target).
    // Returns Σ W(b·scale − L̃)² and Σ W over the rays (the error of `f`).
    virtual ResidualNorm update_terms(int k, const Factors& f, float target_scale,
                                      std::vector<std::vector<float>>& numerator,
                                      std::vector<std::vector<float>>& denominator) const = 0;
    // The error of `f` alone (Σ W(b·scale − L̃)², Σ W).
    virtual ResidualNorm error(const Factors& f, float target_scale) const = 0;
};

class MultiplicativeNtf : public IterativeSolver {
public:
    explicit MultiplicativeNtf(const FactorModel& model) : model_(model) {}
    void set_bounds(float lower, float upper) { lower_ = lower, upper_ = upper; }
    void set_brightness(float beta) { beta_ = beta; }  // β: the model fits β·b
    void set_epsilon(float eps) { epsilon_ = eps; }
    float brightness() const { return beta_; }

    // Deterministic start: uniform values in [lo, hi] from a seeded generator.
    static Factors random_start(const FactorModel& model, std::uint64_t seed, float lo, float hi);

    // Iterates from f. The error metric, when set in the settings, receives the
    // factors concatenated frame-major; otherwise the PSNR of the weighted residual.
    SolveStatus solve(Factors& f);

private:
    double score(const Factors& f, const ResidualNorm& r);
    const FactorModel& model_;
    float lower_ = 0.0f, upper_ = 1.0f, beta_ = 1.0f, epsilon_ = 1e-9f;
};

// The reference FactorModel over explicit linear operators P_k (rays x layer),
// with per-ray weights and a target: plain element-wise passes over stored ray
// vectors. It defines what the fused light field model must compute.
class OperatorFactorModel : public FactorModel {
public:
    OperatorFactorModel(std::vector<const LinearOperator*> ops, int frames, std::span<const float> target,
                        std::span<const float> weights);
    int factor_count() const override { return int(ops_.size()); }
    int frame_count() const override { return frames_; }
    std::size_t factor_size(int k) const override { return ops_[k]->cols(); }
    ResidualNorm update_terms(int k, const Factors& f, float target_scale, std::vector<std::vector<float>>& numerator,
                              std::vector<std::vector<float>>& denominator) const override;
    ResidualNorm error(const Factors& f, float target_scale) const override;
    // L̃ for the given factors.
    std::vector<float> reconstruct(const Factors& f) const;

private:
    std::vector<std::vector<float>> samples(const Factors& f) const;  // P_k f_k^m, [m*K + k]
    // The weighted squared error of a reconstruction against the scaled target.
    ResidualNorm residual(const std::vector<float>& l, float target_scale) const;
    std::vector<const LinearOperator*> ops_;
    int frames_;
    std::vector<float> target_, weights_;
};

}  // namespace compdisp::solvers
