// Display-adaptive tone mapping: the QP solver against a brute-force KKT
// enumeration, the pyramid and the contrast statistics on images with known
// answers, the visual model's basic properties, and the tone curve's
// invariants (monotone, inside the display, identity when the display covers
// the scene).
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "tonemap/display_adaptive.h"
#include "tonemap/qp.h"
#include "tonemap/tonemap.h"

using namespace compdisp;
using namespace compdisp::tonemap;

namespace {
// Brute force: every subset of active constraints (x_i = 0 and/or Σx = total),
// its equality-constrained minimum by a dense KKT solve, kept when feasible;
// the best feasible candidate is the global minimum of the convex problem.
Eigen::VectorXd brute_force_qp(const Eigen::MatrixXd& H, const Eigen::VectorXd& f, double total) {
    const int n = int(f.size());
    double best = INFINITY;
    Eigen::VectorXd best_x = Eigen::VectorXd::Zero(n);
    for (int mask = 0; mask < (1 << (n + 1)); ++mask) {
        std::vector<Eigen::VectorXd> rows;
        std::vector<double> rhs;
        for (int i = 0; i < n; ++i)
            if (mask & (1 << i)) {
                rows.push_back(Eigen::VectorXd::Unit(n, i));
                rhs.push_back(0.0);
            }
        if (mask & (1 << n)) {
            rows.push_back(Eigen::VectorXd::Ones(n));
            rhs.push_back(total);
        }
        const int m = int(rows.size());
        Eigen::MatrixXd K = Eigen::MatrixXd::Zero(n + m, n + m);
        Eigen::VectorXd b = Eigen::VectorXd::Zero(n + m);
        K.topLeftCorner(n, n) = H;
        b.head(n) = -f;
        for (int r = 0; r < m; ++r) {
            K.block(n + r, 0, 1, n) = rows[std::size_t(r)].transpose();
            K.block(0, n + r, n, 1) = rows[std::size_t(r)];
            b[n + r] = rhs[std::size_t(r)];
        }
        const Eigen::FullPivLU<Eigen::MatrixXd> lu(K);
        if (lu.rank() < n + m) continue;
        const Eigen::VectorXd sol = lu.solve(b);
        const Eigen::VectorXd x = sol.head(n);
        if (x.minCoeff() < -1e-10 || x.sum() > total + 1e-10) continue;
        const double obj = qp_objective(H, f, x);
        if (obj < best) {
            best = obj;
            best_x = x;
        }
    }
    return best_x;
}

Eigen::MatrixXd random_psd(int n, std::mt19937& rng) {
    std::normal_distribution<double> g(0.0, 1.0);
    Eigen::MatrixXd a(n + 2, n);
    for (int i = 0; i < a.rows(); ++i)
        for (int j = 0; j < n; ++j) a(i, j) = g(rng);
    return a.transpose() * a;
}

// A test scene in cd/m²: a horizontal log ramp from `lo` to `hi` with a fine texture.
Image log_ramp(int w, int h, double lo, double hi) {
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const double t = double(x) / double(w - 1);
            const double tex = 1.0 + 0.15 * std::sin(0.9 * x) * std::cos(0.7 * y);
            const double l = lo * std::pow(hi / lo, t) * tex;
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = float(l);
        }
    return img;
}
}  // namespace

TEST(TonemapQp, MatchesBruteForceOnTinyInstances) {
    std::mt19937 rng(11);
    std::normal_distribution<double> g(0.0, 2.0);
    int active_total = 0, sum_active = 0;
    for (int trial = 0; trial < 200; ++trial) {
        const int n = 2 + trial % 4;  // 2..5 variables
        const Eigen::MatrixXd H = random_psd(n, rng);
        Eigen::VectorXd f(n);
        for (int i = 0; i < n; ++i) f[i] = g(rng);
        const double total = 0.2 + std::abs(g(rng));
        const QpResult r = ToneCurveQp{}.solve(H, f, total);
        ASSERT_TRUE(r.converged) << trial;
        const Eigen::VectorXd ref = brute_force_qp(H, f, total);
        EXPECT_LT((r.x - ref).cwiseAbs().maxCoeff(), 1e-7) << "trial " << trial << "\n" << r.x.transpose() << "\n" << ref.transpose();
        EXPECT_GE(r.x.minCoeff(), 0.0);
        EXPECT_LE(r.x.sum(), total * (1 + 1e-12));
        active_total += int((r.x.array() == 0.0).count());
        sum_active += std::abs(r.x.sum() - total) < 1e-9;
    }
    // The instances exercise both kinds of constraint.
    EXPECT_GT(active_total, 50);
    EXPECT_GT(sum_active, 20);
}

TEST(TonemapQp, WarmStartAndUnconstrainedOptimum) {
    // An interior optimum: H = I, f = −(0.1, 0.2, 0.3), total 10 -> x = (0.1, 0.2, 0.3).
    const Eigen::MatrixXd H = Eigen::MatrixXd::Identity(3, 3);
    const Eigen::VectorXd f = -Eigen::Vector3d(0.1, 0.2, 0.3);
    const QpResult a = ToneCurveQp{}.solve(H, f, 10.0);
    EXPECT_NEAR((a.x - Eigen::Vector3d(0.1, 0.2, 0.3)).norm(), 0.0, 1e-10);
    // The same with the sum capped at 0.3: projection onto the simplex face, (0.0, 0.1, 0.2).
    const QpResult b = ToneCurveQp{}.solve(H, f, 0.3);
    EXPECT_NEAR((b.x - Eigen::Vector3d(0.0, 0.1, 0.2)).norm(), 0.0, 1e-10);
    const Eigen::VectorXd start = Eigen::Vector3d(5, 5, 5);  // infeasible start, made feasible
    const QpResult c = ToneCurveQp{}.solve(H, f, 0.3, &start);
    EXPECT_NEAR((c.x - b.x).norm(), 0.0, 1e-10);
}

TEST(TonemapVisualModel, CsfAndTransducer) {
    EXPECT_EQ(daly_csf(0.0, 100.0), 0.0);
    // Band-pass in frequency, more sensitive at higher luminance.
    EXPECT_GT(daly_csf(4.0, 100.0), daly_csf(0.5, 100.0));
    EXPECT_GT(daly_csf(4.0, 100.0), daly_csf(30.0, 100.0));
    EXPECT_GT(daly_csf(8.0, 100.0), daly_csf(8.0, 1.0));
    EXPECT_GT(daly_csf(4.0, 100.0), 50.0);
    EXPECT_LT(daly_csf(4.0, 100.0), 1000.0);
    EXPECT_EQ(contrast_transducer(0.0, 100.0), 0.0);
    for (double gc : {0.001, 0.01, 0.1, 0.5}) {
        EXPECT_DOUBLE_EQ(contrast_transducer(-gc, 100.0), -contrast_transducer(gc, 100.0));
        EXPECT_GT(contrast_transducer(gc * 1.1, 100.0), contrast_transducer(gc, 100.0));
        EXPECT_GT(contrast_transducer(gc, 200.0), contrast_transducer(gc, 100.0));
    }
}

TEST(TonemapStatistics, PyramidBlurKeepsConstantsAndSpreadsADelta) {
    const int w = 37, h = 29;
    std::vector<float> in(std::size_t(w * h), 2.5f), out(in.size()), tmp(in.size());
    pyramid_blur(in.data(), out.data(), tmp.data(), w, h, 4);
    for (float v : out) EXPECT_NEAR(v, 2.5f, 1e-5f);
    std::fill(in.begin(), in.end(), 0.0f);
    in[std::size_t(14 * w + 18)] = 1.0f;
    pyramid_blur(in.data(), out.data(), tmp.data(), w, h, 2);
    const float k[5] = {0.05f, 0.25f, 0.4f, 0.25f, 0.05f};
    for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx)
            EXPECT_NEAR(out[std::size_t((14 + 2 * dy) * w + 18 + 2 * dx)], k[dy + 2] * k[dx + 2], 1e-7f);
    EXPECT_NEAR(out[std::size_t(14 * w + 19)], 0.0f, 1e-7f);  // taps only at spacing 2
}

TEST(TonemapStatistics, BandsAndKnownContrasts) {
    EXPECT_EQ(band_frequencies(30.0), (std::vector<double>{15.0, 7.5, 3.75, 1.875}));
    EXPECT_EQ(band_frequencies(6.0), (std::vector<double>{3.0}));
    // A constant image: no contrast anywhere, so only the token pair at its level.
    std::vector<float> flat(64 * 48, 10.0f);
    const ContrastStatistics a = contrast_statistics(flat.data(), 64, 48, 30.0);
    const int xi = int(std::lround((1.0 - a.l_min) / a.delta)), half = (a.g_count - 1) / 2;
    for (int b = 0; b < a.bands(); ++b) {
        EXPECT_EQ(a.at(xi, half, b), 64.0 * 48.0);
        EXPECT_EQ(a.at(xi, half + 1, b), 1.0);
        EXPECT_EQ(a.at(xi, half - 1, b), 1.0);
    }
    EXPECT_EQ(a.total, 2.0 * a.bands());
    // A 2-pixel checkerboard of 10 and 20 cd/m² (0.301 log10 apart): at the finest
    // band every pixel sits near the mean of log luminance ±0.15, i.e. contrast bins ±1..2.
    std::vector<float> check(64 * 48);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) check[std::size_t(y * 64 + x)] = ((x / 2 + y / 2) % 2) ? 20.0f : 10.0f;
    const ContrastStatistics c = contrast_statistics(check.data(), 64, 48, 30.0);
    double pos = 0, neg = 0, zero = 0;
    for (int x = 0; x < c.x_count; ++x) {
        for (int g = half + 1; g < c.g_count; ++g) pos += c.at(x, g, 0);
        for (int g = 0; g < half; ++g) neg += c.at(x, g, 0);
        zero += c.at(x, half, 0);
    }
    EXPECT_NEAR(pos, neg, 0.1 * pos);  // symmetric
    EXPECT_LT(zero, 0.05 * (pos + neg));
}

TEST(TonemapCurve, MonotoneInsideTheDisplayAndWithinItsRange) {
    const Image scene = log_ramp(160, 48, 1e-2, 1e4);  // 6 orders of magnitude
    for (const char* preset : {"lcd_office", "lcd", "lcd_bright", "crt"}) {
        const TonemapDisplay d = preset_display(preset);
        const Image y = luminance(scene);
        const ContrastStatistics st = contrast_statistics(y.data(), y.width(), y.height(), d.pixels_per_degree);
        const ToneCurve c = optimize_tone_curve(st, d, {});
        EXPECT_TRUE(c.converged) << preset;
        EXPECT_GT(c.variables, 40);  // about 60 segments over 6 log units at 0.1
        const double lo = std::log10(d.min_nits()), hi = std::log10(d.max_nits());
        for (std::size_t i = 0; i < c.y.size(); ++i) {
            EXPECT_GE(c.y[i], lo - 1e-9) << preset;
            EXPECT_LE(c.y[i], hi + 1e-9) << preset;
            if (i) {
                EXPECT_GE(c.y[i], c.y[i - 1] - 1e-12) << preset;
            }
        }
        EXPECT_NEAR(c.y.back(), hi, 1e-9);  // anchored at the display's maximum
        // The scene does not fit: the curve compresses (mean slope over the scene < 1).
        EXPECT_LT(c.map_log(4.0) - c.map_log(-2.0), 6.0 * 0.6) << preset;
    }
}

TEST(TonemapCurve, NearIdentityWhenTheDisplayCoversTheScene) {
    // Scene 1..100 cd/m² on a display of 0.001..100 cd/m² in the dark: every
    // contrast fits, so with the scene judged at its own levels the optimal
    // curve reproduces it (slope 1 in the log domain).
    const Image scene = log_ramp(200, 40, 1.0, 87.0);
    TonemapDisplay d;
    d.model = {100.0 / 0.87 * 1.15, 0.001, 2.2, 0.0, 0.0};  // peak just above the textured maximum
    DisplayAdaptiveParams p;
    p.scene_adaptation_nits = 0;  // local adaptation on both sides
    const Image y = luminance(scene);
    const ContrastStatistics st = contrast_statistics(y.data(), y.width(), y.height(), d.pixels_per_degree);
    const ToneCurve c = optimize_tone_curve(st, d, p);
    ASSERT_TRUE(c.converged);
    const double slope = (c.map_log(1.8) - c.map_log(0.2)) / 1.6;
    EXPECT_NEAR(slope, 1.0, 0.03);
    for (double x = 0.2; x < 1.8; x += 0.1) {
        const double s = (c.map_log(x + 0.1) - c.map_log(x)) / 0.1;
        EXPECT_NEAR(s, 1.0, 0.15) << "segment at " << x;
    }
    // With the scene judged at pfstmo's fixed 1000 cd/m² the curve differs but stays monotone and in range.
    const ToneCurve f = optimize_tone_curve(st, d, {});
    for (std::size_t i = 1; i < f.y.size(); ++i) EXPECT_GE(f.y[i], f.y[i - 1] - 1e-12);
}

TEST(TonemapCurve, AppliesThroughTheDisplayModel) {
    // A grey pixel lands on the curve: r = (10^y(x) − min) / (peak − black).
    const Image scene = log_ramp(64, 16, 0.05, 2000.0);
    const TonemapDisplay d = preset_display("lcd");
    const PreparedOperator op = prepare_operator(scene, {}, d);
    Image grey(1, 1, 3, 20.0f), rel;
    map_to_relative(op, grey, rel);
    const double expected = (std::pow(10.0, op.curve.map_log(std::log10(20.0))) - d.min_nits()) /
                            (d.model.peak_nits - d.model.black_nits);
    // pfstmo interpolates between nodes in linear luminance; map_log in log: close, not equal.
    EXPECT_NEAR(rel.at(0, 0, 0), expected, 0.01 * expected + 1e-4);
    for (int c = 1; c < 3; ++c) EXPECT_NEAR(rel.at(0, 0, c), rel.at(0, 0, 0), 1e-5);  // grey stays grey
    // Contrast distortion of an image against itself is zero; against a
    // flattened copy (half the log contrast) it is not, and grows with the flattening.
    EXPECT_NEAR(contrast_distortion(scene, scene, d), 0.0, 1e-9);
    auto flattened = [&](double k) {
        Image f = scene;
        for (float& v : f.values()) v = float(20.0 * std::pow(double(v) / 20.0, k));
        return f;
    };
    const double half = contrast_distortion(scene, flattened(0.5), d), quarter = contrast_distortion(scene, flattened(0.25), d);
    EXPECT_GT(half, 0.05);
    EXPECT_GT(quarter, half);
}
