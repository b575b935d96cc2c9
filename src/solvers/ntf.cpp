#include "solvers/ntf.h"

#include <algorithm>
#include <random>

#include "core/error.h"
#include "core/parallel.h"
#include "solvers/loops.h"

namespace compdisp::solvers {

Factors::Factors(int m, int k, const std::vector<std::size_t>& sizes, float fill) : frames(m), factors(k) {
    CD_ASSERT(int(sizes.size()) == k, "factor sizes");
    data.resize(std::size_t(m) * k);
    for (int f = 0; f < m; ++f)
        for (int j = 0; j < k; ++j) at(f, j).assign(sizes[j], fill);
}

Factors MultiplicativeNtf::random_start(const FactorModel& model, std::uint64_t seed, float lo, float hi) {
    std::vector<std::size_t> sizes;
    for (int k = 0; k < model.factor_count(); ++k) sizes.push_back(model.factor_size(k));
    Factors f(model.frame_count(), model.factor_count(), sizes, 0.0f);
    std::mt19937_64 rng(seed);
    // Uniform in [lo, hi] from the top 24 bits: the same on every platform.
    for (auto& v : f.data)
        for (auto& x : v) x = lo + (hi - lo) * float(double(rng() >> 40) / double(1 << 24));
    return f;
}

double MultiplicativeNtf::score(const Factors& f, const ResidualNorm& r) {
    if (!settings_.error_metric) return residual_psnr(r.sum_squares, r.rows, settings_.error_peak);
    std::vector<float> all;
    for (const auto& v : f.data) all.insert(all.end(), v.begin(), v.end());
    return settings_.error_metric(all);
}

SolveStatus MultiplicativeNtf::solve(Factors& f) {
    const int K = model_.factor_count(), M = model_.frame_count();
    CD_ASSERT(f.factors == K && f.frames == M, "factors {}x{} for a model of {}x{}", f.frames, f.factors, M, K);
    begin();
    for (auto& v : f.data)
        for (auto& x : v) x = std::clamp(x, lower_, upper_);
    std::vector<std::vector<float>> num(M), den(M);
    ResidualNorm norm{};
    for (int it = 0;; ++it) {
        for (int k = 0; k < K; ++k) {
            for (int m = 0; m < M; ++m) {
                num[m].assign(model_.factor_size(k), 0.0f);
                den[m].assign(model_.factor_size(k), 0.0f);
            }
            const ResidualNorm r = model_.update_terms(k, f, beta_, num, den);
            if (k == 0) {
                // The error of the factors at the start of this sweep.
                norm = r;
                if (record(it, score(f, norm))) return status_;
            }
            const float beta = beta_, eps = epsilon_, lo = lower_, hi = upper_;
            for (int m = 0; m < M; ++m) {
                float* x = f.at(m, k).data();
                const float* nu = num[m].data();
                const float* de = den[m].data();
                for_chunks(0, std::int64_t(f.at(m, k).size()), 1 << 15, [&](std::int64_t s, std::int64_t e) {
                    for (std::int64_t i = s; i < e; ++i) x[i] = std::clamp(x[i] * (beta * nu[i]) / (de[i] + eps), lo, hi);
                });
            }
        }
        if (it + 1 >= settings_.max_iterations) {
            norm = model_.error(f, beta_);
            record(it + 1, score(f, norm));
            return status_;
        }
    }
}

OperatorFactorModel::OperatorFactorModel(std::vector<const LinearOperator*> ops, int frames,
                                         std::span<const float> target, std::span<const float> weights)
    : ops_(std::move(ops)), frames_(frames), target_(target.begin(), target.end()),
      weights_(weights.begin(), weights.end()) {
    CD_ASSERT(!ops_.empty() && frames_ > 0, "factor model needs operators and frames");
    for (const auto* op : ops_) CD_ASSERT(op->rows() == target_.size(), "operator rows differ from the target");
    CD_ASSERT(weights_.size() == target_.size(), "weights and target differ in size");
}

std::vector<std::vector<float>> OperatorFactorModel::samples(const Factors& f) const {
    const int K = factor_count();
    std::vector<std::vector<float>> s(std::size_t(frames_) * K, std::vector<float>(target_.size()));
    for (int m = 0; m < frames_; ++m)
        for (int k = 0; k < K; ++k) ops_[k]->apply(f.at(m, k), s[std::size_t(m) * K + k]);
    return s;
}

std::vector<float> OperatorFactorModel::reconstruct(const Factors& f) const {
    const int K = factor_count();
    const auto s = samples(f);
    std::vector<float> l(target_.size(), 0.0f);
    for (std::size_t r = 0; r < l.size(); ++r) {
        float sum = 0;
        for (int m = 0; m < frames_; ++m) {
            float p = 1;
            for (int k = 0; k < K; ++k) p *= s[std::size_t(m) * K + k][r];
            sum += p;
        }
        l[r] = sum / float(frames_);
    }
    return l;
}

ResidualNorm OperatorFactorModel::residual(const std::vector<float>& l, float target_scale) const {
    ResidualNorm n;
    for (std::size_t r = 0; r < l.size(); ++r) {
        const double d = double(target_scale) * target_[r] - l[r];
        n.sum_squares += weights_[r] * d * d;
        n.rows += weights_[r];
    }
    return n;
}

ResidualNorm OperatorFactorModel::error(const Factors& f, float target_scale) const {
    return residual(reconstruct(f), target_scale);
}

ResidualNorm OperatorFactorModel::update_terms(int k, const Factors& f, float target_scale,
                                               std::vector<std::vector<float>>& numerator,
                                               std::vector<std::vector<float>>& denominator) const {
    const int K = factor_count();
    const auto s = samples(f);
    const auto l = reconstruct(f);
    std::vector<float> yn(target_.size()), yd(target_.size());
    for (int m = 0; m < frames_; ++m) {
        for (std::size_t r = 0; r < l.size(); ++r) {
            float q = 1;
            for (int j = 0; j < K; ++j)
                if (j != k) q *= s[std::size_t(m) * K + j][r];
            yn[r] = weights_[r] * target_[r] * q;
            yd[r] = weights_[r] * l[r] * q;
        }
        ops_[k]->apply_adjoint(yn, numerator[m]);
        ops_[k]->apply_adjoint(yd, denominator[m]);
    }
    return residual(l, target_scale);
}

}  // namespace compdisp::solvers
