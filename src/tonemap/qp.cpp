#include "tonemap/qp.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/error.h"

namespace compdisp::tonemap {

double qp_objective(const Eigen::MatrixXd& H, const Eigen::VectorXd& f, const Eigen::VectorXd& x) {
    return 0.5 * x.dot(H * x) + f.dot(x);
}

QpResult ToneCurveQp::solve(const Eigen::MatrixXd& H_in, const Eigen::VectorXd& f, double total,
                            const Eigen::VectorXd* start) const {
    const Eigen::Index n = f.size();
    CD_ASSERT(H_in.rows() == n && H_in.cols() == n, "QP: H is {}x{}, f has {} entries", H_in.rows(), H_in.cols(), n);
    CD_ASSERT(total >= 0.0, "QP: negative total {}", total);
    QpResult r;
    r.x = Eigen::VectorXd::Zero(n);
    if (n == 0) {
        r.converged = true;
        return r;
    }
    // A tiny ridge keeps the reduced Hessians positive definite when a
    // variable is barely constrained by the data.
    Eigen::MatrixXd H = H_in;
    const double ridge = 1e-12 * std::max(H.diagonal().maxCoeff(), 1e-300);
    H.diagonal().array() += ridge;

    Eigen::VectorXd x = start && start->size() == n ? Eigen::VectorXd(start->cwiseMax(0.0))
                                                    : Eigen::VectorXd::Constant(n, total / double(n));
    if (const double s = x.sum(); s > total) x *= (s > 0 ? total / s : 0.0);

    // Working set: bounds at zero, and the sum when it is at the total.
    std::vector<char> at_bound(std::size_t(n), 0);
    for (Eigen::Index i = 0; i < n; ++i) at_bound[std::size_t(i)] = x[i] <= 0.0;
    bool sum_active = x.sum() >= total * (1.0 - 1e-15);
    if (total == 0.0) {  // only x = 0 is feasible
        r.converged = true;
        r.objective = 0;
        return r;
    }

    const double scale = 1.0 + H.cwiseAbs().maxCoeff() + f.cwiseAbs().maxCoeff();
    const double tol = tolerance_ * scale;
    const int max_iter = max_iterations_ > 0 ? max_iterations_ : int(10 * n + 100);
    std::vector<Eigen::Index> free_idx;
    free_idx.reserve(std::size_t(n));
    Eigen::MatrixXd Hff;
    Eigen::VectorXd gf, u, v, p_full(n);

    for (int it = 0; it < max_iter; ++it) {
        r.iterations = it + 1;
        const Eigen::VectorXd g = H * x + f;
        free_idx.clear();
        for (Eigen::Index i = 0; i < n; ++i)
            if (!at_bound[std::size_t(i)]) free_idx.push_back(i);
        const Eigen::Index m = Eigen::Index(free_idx.size());

        // Step on the free variables (bound ones stay at zero).
        double mu = 0.0;  // multiplier of the sum constraint when it is active
        p_full.setZero();
        if (m > 0) {
            Hff.resize(m, m);
            gf.resize(m);
            for (Eigen::Index a = 0; a < m; ++a) {
                gf[a] = g[free_idx[std::size_t(a)]];
                for (Eigen::Index b = 0; b < m; ++b) Hff(a, b) = H(free_idx[std::size_t(a)], free_idx[std::size_t(b)]);
            }
            const Eigen::LLT<Eigen::MatrixXd> llt(Hff);
            CD_ASSERT(llt.info() == Eigen::Success, "QP: reduced Hessian not positive definite");
            u = llt.solve(-gf);
            if (sum_active) {
                v = llt.solve(Eigen::VectorXd::Ones(m));
                mu = u.sum() / v.sum();
                u -= mu * v;
            }
            for (Eigen::Index a = 0; a < m; ++a) p_full[free_idx[std::size_t(a)]] = u[a];
        } else if (sum_active) {
            sum_active = false;  // every variable at zero: the sum cannot be active
            continue;
        }

        const double step_norm = p_full.cwiseAbs().maxCoeff();
        if (step_norm <= 1e-13 * (1.0 + x.cwiseAbs().maxCoeff())) {
            // Stationary on the working set: check the multipliers' signs.
            // Lagrangian gradient: g = Σ λ_i e_i − λ_s 1, so λ_s = mu and λ_i = g_i + mu.
            double worst = -tol;
            Eigen::Index drop = -1;  // index of a bound to release, n for the sum
            for (Eigen::Index i = 0; i < n; ++i) {
                if (!at_bound[std::size_t(i)]) continue;
                const double lambda = g[i] + (sum_active ? mu : 0.0);
                if (lambda < worst) {
                    worst = lambda;
                    drop = i;
                }
            }
            if (sum_active && mu < worst) {
                worst = mu;
                drop = n;
            }
            if (drop < 0) {
                r.converged = true;
                break;
            }
            if (drop == n)
                sum_active = false;
            else
                at_bound[std::size_t(drop)] = 0;
            continue;
        }

        // Longest feasible step along p, up to 1.
        double alpha = 1.0;
        Eigen::Index block = -1;
        for (Eigen::Index i = 0; i < n; ++i) {
            if (at_bound[std::size_t(i)] || p_full[i] >= 0.0) continue;
            const double a = -x[i] / p_full[i];
            if (a < alpha) {
                alpha = a;
                block = i;
            }
        }
        const double rise = p_full.sum();
        if (!sum_active && rise > 0.0) {
            const double a = (total - x.sum()) / rise;
            if (a < alpha) {
                alpha = std::max(a, 0.0);
                block = n;
            }
        }
        x += alpha * p_full;
        if (block >= 0 && block < n) {
            x[block] = 0.0;
            at_bound[std::size_t(block)] = 1;
        } else if (block == n) {
            sum_active = true;
        }
        x = x.cwiseMax(0.0);
    }
    r.x = x;
    r.objective = qp_objective(H_in, f, x);
    return r;
}

}  // namespace compdisp::tonemap
