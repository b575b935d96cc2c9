// The small convex quadratic program behind the display-adaptive tone curve
// (Mantiuk, Daly, Kerofsky 2008): the curve's segments x (log-luminance
// rises) minimize a weighted least-squares contrast distortion, may not fall
// (x >= 0) and may not together exceed the display's dynamic range.
//
//   minimize  ½ xᵀ H x + fᵀ x   subject to  x_i >= 0,  Σ x_i <= total
//
// Solved by a primal active-set method (Nocedal & Wright, "Numerical
// Optimization", 2nd ed., algorithm 16.3) specialised to these constraints:
// an active bound fixes x_i = 0 and drops the variable, an active sum adds one
// equality handled by a Schur complement, so each step is one Cholesky solve
// on the free variables. H must be symmetric positive semi-definite; a ridge
// of 1e-12 · max diag(H) keeps it definite.
#pragma once

#include <Eigen/Dense>

namespace compdisp::tonemap {

struct QpResult {
    Eigen::VectorXd x;
    double objective = 0;  // ½ xᵀHx + fᵀx at x
    int iterations = 0;    // active-set steps
    bool converged = false;
};

class ToneCurveQp {
public:
    ToneCurveQp& set_max_iterations(int n) { max_iterations_ = n; return *this; }
    ToneCurveQp& set_tolerance(double t) { tolerance_ = t; return *this; }

    // `start` (optional, size n) is made feasible (negatives to 0, scaled down
    // when its sum exceeds `total`) and used as the first iterate: warm starts from the previous outer
    // iteration need few active-set changes.
    QpResult solve(const Eigen::MatrixXd& H, const Eigen::VectorXd& f, double total,
                   const Eigen::VectorXd* start = nullptr) const;

private:
    int max_iterations_ = 0;  // 0: 10·n + 100
    double tolerance_ = 1e-11;
};

// ½ xᵀHx + fᵀx.
double qp_objective(const Eigen::MatrixXd& H, const Eigen::VectorXd& f, const Eigen::VectorXd& x);

}  // namespace compdisp::tonemap
