// A matrix-free linear operator A: R^cols -> R^rows. Solvers only ever apply A
// and its transpose; no matrix is stored (a light field display's rays x pixels
// matrix would need gigabytes).
#pragma once

#include <cstddef>
#include <span>

namespace compdisp::solvers {

// Squared residual of a weighted residual evaluation: sum of (b - Ax)^2 over the
// rows whose weight is positive, and how many such rows there are.
struct ResidualNorm {
    double sum_squares = 0;
    double rows = 0;
};

class LinearOperator {
public:
    virtual ~LinearOperator() = default;
    virtual std::size_t rows() const = 0;
    virtual std::size_t cols() const = 0;
    // y = A x (x has cols() entries, y rows()).
    virtual void apply(std::span<const float> x, std::span<float> y) const = 0;
    // x = A^T y.
    virtual void apply_adjoint(std::span<const float> y, std::span<float> x) const = 0;
    // A·1 (the row sums) when the operator knows them in closed form; returns
    // false when not (callers then apply A to a vector of ones).
    virtual bool row_sums(std::span<float> out) const {
        (void)out;
        return false;
    }
    // r = w * (b - A x) element-wise; returns the unweighted residual norm over
    // rows with w > 0. Operators override it to fuse the passes (the default
    // applies A, then combines).
    virtual ResidualNorm weighted_residual(std::span<const float> x, std::span<const float> b,
                                           std::span<const float> w, std::span<float> r) const;
    // True when the operator applies SART's row weights W = 1/(A·1) (0 where
    // the sum is 0) itself: residual_adjoint and residual_norm then take an
    // empty w to mean them, and no ray-sized weight vector is stored or read.
    virtual bool implicit_inverse_row_sums() const { return false; }
    // u = Aᵀ(w ∘ (b − A x)), returning the residual norm of weighted_residual.
    // Operators override it to stream the rays once and never store the
    // residual (the default stores it in a temporary rows()-sized vector).
    virtual ResidualNorm residual_adjoint(std::span<const float> x, std::span<const float> b,
                                          std::span<const float> w, std::span<float> u) const;
    // The residual norm of weighted_residual alone (nothing stored).
    virtual ResidualNorm residual_norm(std::span<const float> x, std::span<const float> b,
                                       std::span<const float> w) const;
};

}  // namespace compdisp::solvers
