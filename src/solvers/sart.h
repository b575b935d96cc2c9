// SART (simultaneous algebraic reconstruction technique) with box constraints,
// as in the Layered 3D listing (Wetzstein et al. 2011):
//   W = 1 / (A·1),  V = 1 / (Aᵀ·1)   (0 where the sum is 0)
//   x ← clamp(x + V ∘ Aᵀ(W ∘ (b − A x)), lower, upper)
#pragma once

#include <span>
#include <vector>

#include "solvers/linear_operator.h"
#include "solvers/solver.h"

namespace compdisp::solvers {

class Sart : public IterativeSolver {
public:
    explicit Sart(const LinearOperator& op) : op_(op) {}
    void set_bounds(float lower, float upper) { lower_ = lower, upper_ = upper; }
    float lower() const { return lower_; }
    float upper() const { return upper_; }

    // Computes W and V (two operator applications); solve() calls it when needed,
    // so several right-hand sides on the same operator pay for it once.
    void prepare();
    // Runs from the initial guess in x (cols() entries, clamped first) towards A x = b.
    SolveStatus solve(std::span<const float> b, std::span<float> x);

    // W; empty when the operator applies it itself (implicit_inverse_row_sums).
    const std::vector<float>& row_weights() const { return w_; }
    const std::vector<float>& column_weights() const { return v_; }

private:
    const LinearOperator& op_;
    float lower_ = -1e30f, upper_ = 1e30f;
    std::vector<float> w_, v_, update_;
    bool prepared_ = false;
};

}  // namespace compdisp::solvers
