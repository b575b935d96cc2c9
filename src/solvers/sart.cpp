#include "solvers/sart.h"

#include <algorithm>

#include "core/error.h"
#include "core/parallel.h"
#include "solvers/loops.h"

namespace compdisp::solvers {

namespace {
constexpr std::int64_t kGrain = 1 << 16;

void invert_nonzero(std::vector<float>& v) {
    for_chunks(0, std::int64_t(v.size()), kGrain, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) v[i] = v[i] != 0.0f ? 1.0f / v[i] : 0.0f;
    });
}
}  // namespace

void Sart::prepare() {
    if (op_.implicit_inverse_row_sums()) {
        w_.clear();
    } else {
        w_.resize(op_.rows());
        if (!op_.row_sums(w_)) {
            const std::vector<float> ones_x(op_.cols(), 1.0f);
            op_.apply(ones_x, w_);
        }
        invert_nonzero(w_);
    }
    v_.resize(op_.cols());
    {
        const std::vector<float> ones_y(op_.rows(), 1.0f);
        op_.apply_adjoint(ones_y, v_);
    }
    invert_nonzero(v_);
    prepared_ = true;
}

SolveStatus Sart::solve(std::span<const float> b, std::span<float> x) {
    CD_ASSERT(b.size() == op_.rows() && x.size() == op_.cols(), "SART sizes: b {} of {}, x {} of {}", b.size(),
              op_.rows(), x.size(), op_.cols());
    if (!prepared_ || v_.size() != op_.cols()) prepare();
    begin();
    update_.resize(op_.cols());
    const float lo = lower_, hi = upper_;
    const std::int64_t n = std::int64_t(x.size());
    for_chunks(0, n, kGrain, [&](std::int64_t s, std::int64_t e) {
        for (std::int64_t i = s; i < e; ++i) x[i] = std::clamp(x[i], lo, hi);
    });
    const bool own_metric = !settings_.error_metric;
    auto score = [&](const ResidualNorm& r) {
        return own_metric ? residual_psnr(r.sum_squares, r.rows, settings_.error_peak) : settings_.error_metric(x);
    };
    for (int k = 0;; ++k) {
        // One pass gives the residual norm of iterate k and the backprojection
        // Aᵀ(W ∘ (b − A x_k)) that makes iterate k + 1; the last iterate only
        // needs its norm.
        const bool last = k >= settings_.max_iterations;
        const ResidualNorm norm = last ? op_.residual_norm(x, b, w_) : op_.residual_adjoint(x, b, w_, update_);
        if (record(k, score(norm))) break;
        const float* v = v_.data();
        const float* u = update_.data();
        float* xs = x.data();
        for_chunks(0, n, kGrain, [&](std::int64_t s, std::int64_t e) {
            for (std::int64_t i = s; i < e; ++i) xs[i] = std::clamp(xs[i] + v[i] * u[i], lo, hi);
        });
    }
    return status_;
}

}  // namespace compdisp::solvers
