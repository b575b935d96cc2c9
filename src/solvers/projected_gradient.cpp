#include "solvers/projected_gradient.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "solvers/loops.h"

namespace compdisp::solvers {

namespace {
constexpr std::int64_t kGrain = 1 << 16;

double dot(std::span<const float> a, std::span<const float> b) {
    return parallel_sum(a.size(), [&](std::size_t i) { return double(a[i]) * double(b[i]); });
}
}  // namespace

double ProjectedGradient::estimate_step() {
    // Power iteration on Aᵀ W A from a fixed start (deterministic).
    std::vector<float> x(op_.cols(), 1.0f), y(op_.rows()), z(op_.cols());
    double lambda = 0;
    for (int it = 0; it < std::max(1, power_iterations_); ++it) {
        const double norm = std::sqrt(dot(x, x));
        if (norm == 0) break;
        for (auto& v : x) v = float(double(v) / norm);
        op_.apply(x, y);
        for (std::size_t i = 0; i < y.size(); ++i) y[i] *= w_[i];
        op_.apply_adjoint(y, z);
        lambda = dot(x, z);
        std::swap(x, z);
    }
    // A little margin: power iteration approaches L from below.
    return lambda > 0 ? 1.0 / (1.05 * lambda) : 1.0;
}

SolveStatus ProjectedGradient::solve(std::span<const float> b, std::span<float> x) {
    CD_ASSERT(b.size() == op_.rows() && x.size() == op_.cols(), "projected gradient sizes");
    if (w_.size() != op_.rows()) w_.assign(op_.rows(), 1.0f);
    if (step_ <= 0) step_ = estimate_step();
    begin();
    const float lo = lower_, hi = upper_;
    const std::int64_t n = std::int64_t(x.size());
    for (std::int64_t i = 0; i < n; ++i) x[i] = std::clamp(x[i], lo, hi);
    std::vector<float> residual(op_.rows()), grad(op_.cols());
    std::vector<float> previous(x.begin(), x.end()), point(x.begin(), x.end());
    const bool own_metric = !settings_.error_metric;
    auto score = [&](const ResidualNorm& r) {
        return own_metric ? residual_psnr(r.sum_squares, r.rows, settings_.error_peak) : settings_.error_metric(x);
    };
    ResidualNorm norm = op_.weighted_residual(x, b, w_, residual);
    if (record(0, score(norm))) return status_;
    double t = 1.0, last_objective = norm.sum_squares;
    const float step = float(step_);
    for (int k = 1;; ++k) {
        // Gradient step from the extrapolated point (x itself without momentum).
        if (momentum_) op_.weighted_residual(point, b, w_, residual);
        op_.apply_adjoint(residual, grad);
        std::copy(x.begin(), x.end(), previous.begin());
        const float* base = momentum_ ? point.data() : x.data();
        float* xs = x.data();
        const float* g = grad.data();
        for_chunks(0, n, kGrain, [&](std::int64_t s, std::int64_t e) {
            for (std::int64_t i = s; i < e; ++i) xs[i] = std::clamp(base[i] + step * g[i], lo, hi);
        });
        norm = op_.weighted_residual(x, b, w_, residual);
        if (momentum_) {
            double t_next = 0.5 * (1.0 + std::sqrt(1.0 + 4.0 * t * t));
            if (norm.sum_squares > last_objective) t_next = 1.0, t = 1.0;  // restart
            const float beta = float((t - 1.0) / t_next);
            for (std::int64_t i = 0; i < n; ++i) point[i] = std::clamp(xs[i] + beta * (xs[i] - previous[i]), lo, hi);
            t = t_next;
        }
        last_objective = norm.sum_squares;
        if (record(k, score(norm))) break;
    }
    return status_;
}

}  // namespace compdisp::solvers
