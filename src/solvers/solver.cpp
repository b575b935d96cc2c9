#include "solvers/solver.h"

#include <cmath>
#include <limits>
#include <vector>

#include "core/error.h"
#include "solvers/linear_operator.h"

namespace compdisp::solvers {

std::string to_string(SolveStatus s) {
    switch (s) {
        case SolveStatus::not_run: return "not run";
        case SolveStatus::converged: return "converged";
        case SolveStatus::max_iterations: return "max iterations";
    }
    return "?";
}

double residual_psnr(double sum_squares, double rows, double peak) {
    if (rows <= 0) return 0.0;
    if (sum_squares <= 0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(peak * peak * rows / sum_squares);
}

bool IterativeSolver::record(int iteration, double psnr_db) {
    error_.push_back(psnr_db);
    iterations_ = iteration;
    if (iteration > 0 && settings_.progress)
        settings_.progress(settings_.stage, double(iteration) / double(std::max(1, settings_.max_iterations)));
    if (iteration >= settings_.max_iterations) {
        status_ = SolveStatus::max_iterations;
        return true;
    }
    if (iteration > 0 && settings_.tolerance_db > 0 && error_.size() >= 2 &&
        error_[error_.size() - 1] - error_[error_.size() - 2] < settings_.tolerance_db) {
        status_ = SolveStatus::converged;
        return true;
    }
    return false;
}

ResidualNorm LinearOperator::weighted_residual(std::span<const float> x, std::span<const float> b,
                                               std::span<const float> w, std::span<float> r) const {
    apply(x, r);
    ResidualNorm n;
    for (std::size_t i = 0; i < r.size(); ++i) {
        const double d = double(b[i]) - double(r[i]);
        if (w[i] > 0) {
            n.sum_squares += d * d;
            n.rows += 1;
        }
        r[i] = float(double(w[i]) * d);
    }
    return n;
}

ResidualNorm LinearOperator::residual_adjoint(std::span<const float> x, std::span<const float> b,
                                              std::span<const float> w, std::span<float> u) const {
    CD_ASSERT(w.size() == rows(), "residual_adjoint: {} weights for {} rows", w.size(), rows());
    std::vector<float> r(rows());
    const ResidualNorm n = weighted_residual(x, b, w, r);
    apply_adjoint(r, u);
    return n;
}

ResidualNorm LinearOperator::residual_norm(std::span<const float> x, std::span<const float> b,
                                           std::span<const float> w) const {
    CD_ASSERT(w.size() == rows(), "residual_norm: {} weights for {} rows", w.size(), rows());
    std::vector<float> r(rows());
    return weighted_residual(x, b, w, r);
}

}  // namespace compdisp::solvers
