// Each solver against a brute-force dense implementation on a tiny layered
// display: the dense matrix is built in the test from the same geometry, the
// iterates must agree within float tolerance.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "dense_reference.h"
#include "displays/lightfield/operators.h"
#include "solvers/ntf.h"
#include "solvers/projected_gradient.h"
#include "solvers/sart.h"

using namespace compdisp;
using namespace compdisp::test_util;
using lightfield::LayerStackOperator;

namespace {

double max_abs_diff(std::span<const float> a, const std::vector<double>& b) {
    double m = 0;
    for (std::size_t i = 0; i < a.size(); ++i) m = std::max(m, std::abs(double(a[i]) - b[i]));
    return m;
}

std::vector<double> to_double(std::span<const float> v) { return {v.begin(), v.end()}; }

}  // namespace

TEST(LayerStackOperator, MatchesDenseMatrixAndIsAdjoint) {
    const auto g = tiny_geometry();
    const Dense A = dense_layer_matrix(g);
    LayerStackOperator op(g);
    ASSERT_EQ(op.rows(), A.rows);
    ASSERT_EQ(op.cols(), A.cols);
    const auto x = random_vector(op.cols(), 1, -1, 1);
    const auto y = random_vector(op.rows(), 2, -1, 1);
    std::vector<float> ax(op.rows()), aty(op.cols());
    op.apply(x, ax);
    op.apply_adjoint(y, aty);
    EXPECT_LT(max_abs_diff(ax, A.mul(to_double(x))), 1e-5);
    EXPECT_LT(max_abs_diff(aty, A.mul_t(to_double(y))), 1e-5);
    // <Ax, y> = <x, Aᵀy>
    double lhs = 0, rhs = 0;
    for (std::size_t i = 0; i < ax.size(); ++i) lhs += double(ax[i]) * y[i];
    for (std::size_t i = 0; i < aty.size(); ++i) rhs += double(x[i]) * aty[i];
    EXPECT_NEAR(lhs, rhs, 1e-5 * std::max(1.0, std::abs(lhs)));
    // Some rays are invalid (zero rows) and every valid row sums to K.
    std::vector<float> sums(op.rows());
    ASSERT_TRUE(op.row_sums(sums));
    const auto dense_sums = A.mul(std::vector<double>(A.cols, 1.0));
    EXPECT_LT(max_abs_diff(sums, dense_sums), 1e-6);
    EXPECT_GT(std::count(sums.begin(), sums.end(), 0.0f), 0);
}

TEST(LayerStackOperator, AdjointHoldsForManyGeometries) {
    for (int layers : {1, 2, 5})
        for (int views : {1, 2, 4}) {
            const auto g = tiny_geometry(layers, views);
            LayerStackOperator op(g);
            const auto x = random_vector(op.cols(), 3, 0, 1);
            const auto y = random_vector(op.rows(), 4, 0, 1);
            std::vector<float> ax(op.rows()), aty(op.cols());
            op.apply(x, ax);
            op.apply_adjoint(y, aty);
            double lhs = 0, rhs = 0;
            for (std::size_t i = 0; i < ax.size(); ++i) lhs += double(ax[i]) * y[i];
            for (std::size_t i = 0; i < aty.size(); ++i) rhs += double(x[i]) * aty[i];
            EXPECT_NEAR(lhs, rhs, 1e-5 * std::abs(lhs)) << layers << " layers, " << views << " views";
        }
}

TEST(Sart, SameIteratesAsDenseListing) {
    const auto g = tiny_geometry();
    const Dense A = dense_layer_matrix(g);
    LayerStackOperator op(g);
    // A consistent target from known layers, so SART has something to find.
    const auto truth = random_vector(op.cols(), 5, -2.0f, 0.0f);
    std::vector<float> b(op.rows());
    op.apply(truth, b);
    const float lo = -2.5f, hi = 0.0f;
    // The listing: W = 1/(A·1), V = 1/(Aᵀ·1), x ← clamp(x + V ∘ Aᵀ(W ∘ (b − Ax))).
    auto W = A.mul(std::vector<double>(A.cols, 1.0));
    for (auto& w : W) w = w != 0 ? 1 / w : 0;
    auto V = A.mul_t(std::vector<double>(A.rows, 1.0));
    for (auto& v : V) v = v != 0 ? 1 / v : 0;
    std::vector<double> xd(A.cols, 0.0);
    for (int iterations : {1, 3, 8}) {
        std::fill(xd.begin(), xd.end(), 0.0);
        for (int k = 0; k < iterations; ++k) {
            auto r = A.mul(xd);
            for (std::size_t i = 0; i < r.size(); ++i) r[i] = W[i] * (b[i] - r[i]);
            const auto u = A.mul_t(r);
            for (std::size_t i = 0; i < xd.size(); ++i) xd[i] = std::clamp(xd[i] + V[i] * u[i], double(lo), double(hi));
        }
        // The layer stack applies W itself (fused pass); the dense operator
        // goes through the generic stored-residual path with a stored W.
        const DenseOperator dense_op(A);
        for (const solvers::LinearOperator* o : {static_cast<const solvers::LinearOperator*>(&op),
                                                 static_cast<const solvers::LinearOperator*>(&dense_op)}) {
            solvers::Sart sart(*o);
            sart.set_bounds(lo, hi);
            solvers::SolveSettings s;
            s.max_iterations = iterations;
            sart.set_settings(s);
            std::vector<float> x(op.cols(), 0.0f);
            EXPECT_EQ(sart.solve(b, x), solvers::SolveStatus::max_iterations);
            EXPECT_EQ(sart.iterations(), iterations);
            EXPECT_EQ(sart.error().size(), std::size_t(iterations) + 1);
            EXPECT_EQ(sart.row_weights().empty(), o == &op);
            EXPECT_LT(max_abs_diff(x, xd), 2e-5) << iterations << " iterations";
        }
    }
}

TEST(Sart, ErrorRisesAndToleranceStops) {
    const auto g = tiny_geometry();
    LayerStackOperator op(g);
    const auto truth = random_vector(op.cols(), 6, -1.0f, 0.0f);
    std::vector<float> b(op.rows());
    op.apply(truth, b);
    solvers::Sart sart(op);
    sart.set_bounds(-1.0f, 0.0f);
    solvers::SolveSettings s;
    s.max_iterations = 100;
    s.tolerance_db = 0.5;
    int calls = 0;
    s.progress = [&](std::string_view, double f) {
        ++calls;
        EXPECT_GT(f, 0.0);
        EXPECT_LE(f, 1.0);
    };
    sart.set_settings(s);
    std::vector<float> x(op.cols(), 0.0f);
    EXPECT_EQ(sart.solve(b, x), solvers::SolveStatus::converged);
    EXPECT_LT(sart.iterations(), 100);
    EXPECT_EQ(calls, sart.iterations());
    const auto& e = sart.error();
    EXPECT_GT(e.back(), e.front() + 5.0);  // consistent system: the residual PSNR climbs far
    for (std::size_t i = 1; i < e.size(); ++i) EXPECT_GE(e[i], e[i - 1] - 1e-6);
}

TEST(ProjectedGradient, SameIteratesAsDenseLoop) {
    const auto g = tiny_geometry();
    const Dense A = dense_layer_matrix(g);
    LayerStackOperator op(g);
    const auto truth = random_vector(op.cols(), 7, -2.0f, 0.0f);
    std::vector<float> b(op.rows());
    op.apply(truth, b);
    const float lo = -2.5f, hi = 0.0f;
    const double step = 0.05;
    for (bool momentum : {false, true}) {
        std::vector<double> x(A.cols, 0.0), prev = x, point = x;
        double t = 1, last = 0;
        {
            auto r = A.mul(x);
            for (std::size_t i = 0; i < r.size(); ++i) last += (b[i] - r[i]) * (b[i] - r[i]);
        }
        for (int k = 0; k < 6; ++k) {
            const auto& base = momentum ? point : x;
            auto r = A.mul(base);
            for (std::size_t i = 0; i < r.size(); ++i) r[i] = b[i] - r[i];
            const auto gr = A.mul_t(r);
            prev = x;
            for (std::size_t i = 0; i < x.size(); ++i) x[i] = std::clamp(base[i] + step * gr[i], double(lo), double(hi));
            auto r2 = A.mul(x);
            double obj = 0;
            for (std::size_t i = 0; i < r2.size(); ++i) obj += (b[i] - r2[i]) * (b[i] - r2[i]);
            if (momentum) {
                double tn = 0.5 * (1 + std::sqrt(1 + 4 * t * t));
                if (obj > last) tn = 1, t = 1;
                const double beta = (t - 1) / tn;
                for (std::size_t i = 0; i < x.size(); ++i)
                    point[i] = std::clamp(x[i] + beta * (x[i] - prev[i]), double(lo), double(hi));
                t = tn;
            }
            last = obj;
        }
        solvers::ProjectedGradient pg(op);
        pg.set_bounds(lo, hi);
        pg.set_step(step);
        pg.set_momentum(momentum);
        solvers::SolveSettings s;
        s.max_iterations = 6;
        pg.set_settings(s);
        std::vector<float> xf(op.cols(), 0.0f);
        pg.solve(b, xf);
        EXPECT_LT(max_abs_diff(xf, x), 5e-5) << "momentum " << momentum;
        EXPECT_GT(pg.error().back(), pg.error().front());
    }
}

TEST(ProjectedGradient, EstimatedStepIsBelowTwoOverL) {
    const auto g = tiny_geometry();
    const Dense A = dense_layer_matrix(g);
    LayerStackOperator op(g);
    // L = largest eigenvalue of AᵀA by many power iterations on the dense matrix.
    std::vector<double> x(A.cols, 1.0);
    double lambda = 0;
    for (int it = 0; it < 500; ++it) {
        double n = 0;
        for (double v : x) n += v * v;
        n = std::sqrt(n);
        for (double& v : x) v /= n;
        const auto z = A.mul_t(A.mul(x));
        lambda = 0;
        for (std::size_t i = 0; i < x.size(); ++i) lambda += x[i] * z[i];
        x = z;
    }
    solvers::ProjectedGradient pg(op);
    std::vector<float> b(op.rows(), -0.5f), xf(op.cols(), 0.0f);
    pg.set_bounds(-3, 0);
    solvers::SolveSettings s;
    s.max_iterations = 1;
    pg.set_settings(s);
    pg.solve(b, xf);
    EXPECT_GT(pg.step(), 0.5 / lambda);
    EXPECT_LT(pg.step(), 2.0 / lambda);
}

namespace {

// Dense weighted multiplicative NTF, written out: the same update order as the
// solver (factors in turn, all frames of a factor at once).
void dense_ntf(const std::vector<Dense>& P, const std::vector<double>& b, const std::vector<double>& w, int M,
               float beta, int iterations, std::vector<std::vector<double>>& f /* [m*K+k] */) {
    const int K = int(P.size());
    const std::size_t R = b.size();
    for (int it = 0; it < iterations; ++it)
        for (int k = 0; k < K; ++k) {
            std::vector<std::vector<double>> s(std::size_t(M * K));
            for (int m = 0; m < M; ++m)
                for (int j = 0; j < K; ++j) s[std::size_t(m * K + j)] = P[std::size_t(j)].mul(f[std::size_t(m * K + j)]);
            std::vector<double> l(R, 0.0);
            for (std::size_t r = 0; r < R; ++r) {
                for (int m = 0; m < M; ++m) {
                    double p = 1;
                    for (int j = 0; j < K; ++j) p *= s[std::size_t(m * K + j)][r];
                    l[r] += p / M;
                }
            }
            for (int m = 0; m < M; ++m) {
                std::vector<double> yn(R), yd(R);
                for (std::size_t r = 0; r < R; ++r) {
                    double q = 1;
                    for (int j = 0; j < K; ++j)
                        if (j != k) q *= s[std::size_t(m * K + j)][r];
                    yn[r] = w[r] * b[r] * q;
                    yd[r] = w[r] * l[r] * q;
                }
                const auto num = P[std::size_t(k)].mul_t(yn), den = P[std::size_t(k)].mul_t(yd);
                auto& x = f[std::size_t(m * K + k)];
                for (std::size_t i = 0; i < x.size(); ++i)
                    x[i] = std::clamp(x[i] * (beta * num[i]) / (den[i] + 1e-9), 0.0, 1.0);
            }
        }
}

}  // namespace

TEST(MultiplicativeNtf, FusedLightFieldModelMatchesDenseNtf) {
    for (int layers : {2, 3}) {
        const auto g = tiny_geometry(layers);
        const int M = 2;
        std::vector<Dense> P;
        for (int k = 0; k < layers; ++k) P.push_back(dense_layer_matrix(g, k));
        const std::size_t R = P[0].rows;
        const auto target = random_vector(R, 11, 0.05f, 0.9f);
        const auto wf = lightfield::valid_ray_weights(g);
        lightfield::LayerFactorModel model(g, M, target);
        solvers::MultiplicativeNtf ntf(model);
        ntf.set_brightness(0.9f);
        solvers::SolveSettings s;
        s.max_iterations = 4;
        ntf.set_settings(s);
        solvers::Factors f = solvers::MultiplicativeNtf::random_start(model, 5, 0.2f, 1.0f);
        std::vector<std::vector<double>> fd;
        for (const auto& v : f.data) fd.emplace_back(v.begin(), v.end());
        ntf.solve(f);
        dense_ntf(P, to_double(target), to_double(wf), M, 0.9f, 4, fd);
        for (std::size_t i = 0; i < f.data.size(); ++i)
            EXPECT_LT(max_abs_diff(f.data[i], fd[i]), 2e-4) << layers << " layers, factor " << i;
        // The error history rises (multiplicative updates do not increase the objective).
        const auto& e = ntf.error();
        ASSERT_EQ(e.size(), 5u);
        for (std::size_t i = 1; i < e.size(); ++i) EXPECT_GE(e[i], e[i - 1] - 1e-4);

        // The reference model over explicit operators agrees with the fused one.
        std::vector<DenseOperator> ops;
        for (const auto& p : P) ops.emplace_back(p);
        std::vector<const solvers::LinearOperator*> ptrs;
        for (const auto& o : ops) ptrs.push_back(&o);
        solvers::OperatorFactorModel ref(ptrs, M, target, wf);
        const solvers::Factors start = solvers::MultiplicativeNtf::random_start(model, 9, 0.2f, 1.0f);
        for (int k = 0; k < layers; ++k) {
            std::vector<std::vector<float>> n1(M, std::vector<float>(g.plane_size())), d1 = n1, n2 = n1, d2 = n1;
            const auto e1 = model.update_terms(k, start, 0.9f, n1, d1);
            const auto e2 = ref.update_terms(k, start, 0.9f, n2, d2);
            EXPECT_NEAR(e1.sum_squares, e2.sum_squares, 1e-4 * e2.sum_squares);
            EXPECT_DOUBLE_EQ(e1.rows, e2.rows);
            for (int m = 0; m < M; ++m) {
                EXPECT_LT(max_abs_diff(n1[std::size_t(m)], to_double(n2[std::size_t(m)])), 1e-4);
                EXPECT_LT(max_abs_diff(d1[std::size_t(m)], to_double(d2[std::size_t(m)])), 1e-4);
            }
        }
        const auto err_fused = model.error(start, 0.9f), err_ref = ref.error(start, 0.9f);
        EXPECT_NEAR(err_fused.sum_squares, err_ref.sum_squares, 1e-4 * err_ref.sum_squares);
    }
}

TEST(MultiplicativeNtf, SeededStartIsDeterministic) {
    const auto g = tiny_geometry(2);
    const auto target = random_vector(std::size_t(g.view_count()) * g.plane_size(), 1, 0, 1);
    lightfield::LayerFactorModel model(g, 3, target);
    const auto a = solvers::MultiplicativeNtf::random_start(model, 42, 0.0f, 1.0f);
    const auto b = solvers::MultiplicativeNtf::random_start(model, 42, 0.0f, 1.0f);
    const auto c = solvers::MultiplicativeNtf::random_start(model, 43, 0.0f, 1.0f);
    EXPECT_EQ(a.data, b.data);
    EXPECT_NE(a.data, c.data);
    for (const auto& v : a.data)
        for (float x : v) {
            EXPECT_GE(x, 0.0f);
            EXPECT_LE(x, 1.0f);
        }
}

// The fused pass (residual and backprojection per band of rows, separable over
// row groups of views) against the dense matrix: u = Aᵀ(w ∘ (b − A x)) and the
// residual norm, on grids with several row groups, more views and layers than
// one register block holds (4), views off the grid (singleton groups), large
// shifts, and weights that are positive on invalid rays too.
TEST(LayerStackOperator, FusedResidualAdjointMatchesDense) {
    struct Case {
        int layers, views;
        double fov;
        bool off_grid;
        int width, height;
    };
    // Heights over 48 rows span several bands of the pass.
    for (const Case c : {Case{3, 3, 6.0, false, 11, 37}, Case{5, 5, 8.0, false, 9, 20}, Case{6, 2, 20.0, false, 9, 30},
                         Case{4, 3, 6.0, true, 7, 30}, Case{1, 1, 0.0, false, 5, 9}, Case{2, 2, 10.0, false, 5, 130}}) {
        std::vector<double> depths;
        for (int k = 0; k < c.layers; ++k) depths.push_back(c.layers == 1 ? 0.0 : -3.0 + 6.0 * k / (c.layers - 1));
        auto views = lightfield::RayGeometry::grid_views(c.views, c.views, c.fov, c.fov * 0.8);
        if (c.off_grid)
            for (std::size_t v = 0; v < views.size(); ++v) views[v].vy += 0.003 * double(v);
        const lightfield::RayGeometry g(c.width, c.height, 0.2, views, depths);
        const Dense A = dense_layer_matrix(g);
        LayerStackOperator op(g);
        const auto x = random_vector(op.cols(), 21, -1.0f, 0.5f);
        const auto b = random_vector(op.rows(), 22, -2.0f, 0.0f);
        auto w = random_vector(op.rows(), 23, 0.0f, 1.0f);
        for (std::size_t i = 0; i < w.size(); i += 7) w[i] = 0.0f;  // some rays off
        std::vector<float> u(op.cols(), 99.0f);
        const auto norm = op.residual_adjoint(x, b, w, u);
        const auto ax = A.mul(to_double(x));
        std::vector<double> r(ax.size());
        double ss = 0, n = 0;
        for (std::size_t i = 0; i < r.size(); ++i) {
            const double d = double(b[i]) - ax[i];
            if (w[i] > 0) ss += d * d, n += 1;
            r[i] = double(w[i]) * d;
        }
        const auto ud = A.mul_t(r);
        const std::string what = std::to_string(c.layers) + " layers, " + std::to_string(c.views) + " views";
        EXPECT_LT(max_abs_diff(u, ud), 2e-5 * double(c.views * c.views)) << what;
        EXPECT_NEAR(norm.sum_squares, ss, 1e-5 * ss) << what;
        EXPECT_DOUBLE_EQ(norm.rows, n) << what;
        const auto only = op.residual_norm(x, b, w);
        EXPECT_NEAR(only.sum_squares, ss, 1e-5 * ss) << what;
        EXPECT_DOUBLE_EQ(only.rows, n) << what;
        // The implicit weights (an empty w): W = 1/(A·1), 0 where the sum is 0.
        const auto sums = A.mul(std::vector<double>(A.cols, 1.0));
        std::vector<double> ri(ax.size());
        double ssi = 0, ni = 0;
        for (std::size_t i = 0; i < ri.size(); ++i) {
            const double wi = sums[i] != 0 ? 1.0 / sums[i] : 0.0;
            const double d = double(b[i]) - ax[i];
            if (wi > 0) ssi += d * d, ni += 1;
            ri[i] = wi * d;
        }
        const auto normi = op.residual_adjoint(x, b, {}, u);
        EXPECT_LT(max_abs_diff(u, A.mul_t(ri)), 2e-5 * double(c.views * c.views)) << what;
        EXPECT_NEAR(normi.sum_squares, ssi, 1e-5 * ssi) << what;
        EXPECT_DOUBLE_EQ(normi.rows, ni) << what;
        const auto onlyi = op.residual_norm(x, b, {});
        EXPECT_NEAR(onlyi.sum_squares, ssi, 1e-5 * ssi) << what;
        EXPECT_DOUBLE_EQ(onlyi.rows, ni) << what;
    }
}

// The fused tensor pass against the reference factor model (explicit single
// layer operators and stored ray vectors) on geometries with several bands of
// rows, row groups of five views (more than one register block), views off the
// grid, one and four layers.
TEST(LayerFactorModel, FusedTermsMatchReferenceOnLargerGeometries) {
    struct Case {
        int layers, views, frames;
        bool off_grid;
    };
    for (const Case c : {Case{3, 5, 2, false}, Case{4, 3, 3, true}, Case{1, 2, 2, false}}) {
        std::vector<double> depths;
        for (int k = 0; k < c.layers; ++k) depths.push_back(c.layers == 1 ? 1.0 : -3.0 + 6.0 * k / (c.layers - 1));
        auto views = lightfield::RayGeometry::grid_views(c.views, c.views, 8.0, 6.0);
        if (c.off_grid)
            for (std::size_t v = 0; v < views.size(); ++v) views[v].vy += 0.004 * double(v);
        const lightfield::RayGeometry g(9, 66, 0.2, views, depths);
        const std::size_t R = std::size_t(g.view_count()) * g.plane_size();
        const auto target = random_vector(R, 31, 0.05f, 0.95f);
        const auto wf = lightfield::valid_ray_weights(g);
        lightfield::LayerFactorModel model(g, c.frames, target);
        std::vector<lightfield::SingleLayerOperator> ops;
        for (int k = 0; k < c.layers; ++k) ops.emplace_back(g, k);
        std::vector<const solvers::LinearOperator*> ptrs;
        for (const auto& o : ops) ptrs.push_back(&o);
        solvers::OperatorFactorModel ref(ptrs, c.frames, target, wf);
        const solvers::Factors start = solvers::MultiplicativeNtf::random_start(model, 17, 0.2f, 1.0f);
        for (int k = 0; k < c.layers; ++k) {
            std::vector<std::vector<float>> n1(std::size_t(c.frames), std::vector<float>(g.plane_size(), 7.0f));
            auto d1 = n1, n2 = n1, d2 = n1;
            const auto e1 = model.update_terms(k, start, 0.8f, n1, d1);
            const auto e2 = ref.update_terms(k, start, 0.8f, n2, d2);
            EXPECT_NEAR(e1.sum_squares, e2.sum_squares, 1e-4 * e2.sum_squares) << c.layers << " layers, k " << k;
            EXPECT_DOUBLE_EQ(e1.rows, e2.rows);
            for (int m = 0; m < c.frames; ++m) {
                EXPECT_LT(max_abs_diff(n1[std::size_t(m)], to_double(n2[std::size_t(m)])), 1e-4) << c.layers << " layers";
                EXPECT_LT(max_abs_diff(d1[std::size_t(m)], to_double(d2[std::size_t(m)])), 1e-4) << c.layers << " layers";
            }
        }
    }
}
