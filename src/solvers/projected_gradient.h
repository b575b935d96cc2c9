// Projected gradient descent for  min ½‖W^½ (A x − b)‖²  subject to
// lower ≤ x ≤ upper, the alternative to SART for Layered 3D:
//   x ← clamp(x + α Aᵀ(W ∘ (b − A x)))
// with step α = 1 / L, L the largest eigenvalue of Aᵀ W A (estimated by power
// iteration unless set), and optional Nesterov momentum (FISTA's schedule,
// restarted when the objective rises).
#pragma once

#include <span>
#include <vector>

#include "solvers/linear_operator.h"
#include "solvers/solver.h"

namespace compdisp::solvers {

class ProjectedGradient : public IterativeSolver {
public:
    explicit ProjectedGradient(const LinearOperator& op) : op_(op) {}
    void set_bounds(float lower, float upper) { lower_ = lower, upper_ = upper; }
    // Row weights (rows() entries, >= 0); all ones when not set.
    void set_weights(std::vector<float> w) { w_ = std::move(w); }
    // 0: estimate 1/L with `power_iterations` steps of power iteration.
    void set_step(double step) { step_ = step; }
    void set_power_iterations(int n) { power_iterations_ = n; }
    void set_momentum(bool on) { momentum_ = on; }
    double step() const { return step_; }

    SolveStatus solve(std::span<const float> b, std::span<float> x);

private:
    double estimate_step();
    const LinearOperator& op_;
    float lower_ = -1e30f, upper_ = 1e30f;
    std::vector<float> w_;
    double step_ = 0;
    int power_iterations_ = 20;
    bool momentum_ = true;
};

}  // namespace compdisp::solvers
