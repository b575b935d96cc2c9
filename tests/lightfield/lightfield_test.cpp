// The lightfield family's library: the blend kernel, the synthesizer (occlusion,
// parallax), closed-form reconstructions, quantization, and PSNR rising with
// layers and frames as the papers report.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/color.h"
#include "core/config.h"
#include "core/error.h"
#include "displays/lightfield/backlight.h"
#include "displays/lightfield/geometry.h"
#include "displays/lightfield/operators.h"
#include "displays/lightfield/methods.h"
#include "displays/lightfield/synth.h"
#include "solvers/ntf.h"

using namespace compdisp;
using namespace compdisp::lightfield;

namespace {

// 5x5 views of 48x36 pixels at 0.5 mm: planes behind, inside and in front of a 16.7 mm stack.
Scene small_scene(int views = 5) {
    Scene s;
    s.rows = s.cols = views;
    s.width = 48, s.height = 36, s.pitch_mm = 0.5;
    s.supersample = 1;
    s.planes = {{-12.0, {-3, -1}, {14, 13}, Texture::noise, 1.5, {{{0.95, 0.75, 0.3}, {0.35, 0.1, 0.05}}}, 3},
                {0.0, {4, 2}, {10, 8}, Texture::checker, 1.2, {{{0.9, 0.9, 0.85}, {0.1, 0.25, 0.6}}}, 1},
                {9.0, {-1, 4}, {8, 5}, Texture::rings, 1.0, {{{0.2, 0.8, 0.3}, {0.95, 0.95, 0.95}}}, 1}};
    return s;
}

const LightField& small_lf() {
    static const LightField lf = render_scene(small_scene());
    return lf;
}

double psnr_of(const LightFieldDisplay& d, const LightField& lf) {
    const Solution s = generate(d, lf, {});
    const auto dirs = RayGeometry::grid_views(lf.rows(), lf.cols(), d.fov_x_deg, d.fov_y_deg);
    const Rendered r = simulate(d, s, lf.width(), lf.height(), dirs);
    double ss = 0, n = 0;
    for (int v = 0; v < lf.view_count(); ++v) {
        const Image& t = lf.views()[std::size_t(v)];
        const Rect& rc = r.valid[std::size_t(v)];
        for (int j = rc.y; j < rc.y + rc.height; ++j)
            for (int i = rc.x; i < rc.x + rc.width; ++i)
                for (int c = 0; c < 3; ++c) {
                    const double e = s.brightness * srgb_to_linear(t.at(i, j, c)) - r.views[std::size_t(v)].at(i, j, c);
                    ss += e * e, n += 1;
                }
    }
    return 10 * std::log10(n / ss);
}

LightFieldDisplay display(Method m, int layers, int frames, int iterations) {
    LightFieldDisplay d = default_display(m, layers, frames);
    d.pitch_mm = 0.5;
    d.solver.iterations = iterations;
    d.solver.track_psnr = false;
    return d;
}

}  // namespace

TEST(BlendKernel, MatchesNaiveWithZeroOutside) {
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> u(-1, 1);
    std::vector<float> src(40);
    for (auto& x : src) x = u(rng);
    for (int a = -45; a <= 45; a += 3)
        for (int lo : {0, 5})
            for (int hi : {40, 33, 6}) {
                std::vector<float> dst(37, 0.25f), ref = dst;
                blend_row_add(dst.data(), 2, 35, src.data(), lo, hi, a, 0.3f, 0.7f);
                auto tap = [&](int t) { return t >= lo && t < hi ? src[std::size_t(t)] : 0.0f; };
                for (int i = 2; i < 35; ++i) ref[std::size_t(i)] += 0.3f * tap(i + a) + 0.7f * tap(i + a + 1);
                for (std::size_t i = 0; i < dst.size(); ++i) EXPECT_NEAR(dst[i], ref[i], 1e-6) << a << " " << lo << " " << hi;
            }
}

TEST(RayGeometry, ShiftsAndValidRays) {
    const RayGeometry g(20, 10, 0.5, RayGeometry::grid_views(3, 3, 10, 10), {-4.0, 0.0, 4.0});
    // The corner view (tan 5° ≈ 0.0875) shifts the front layer by 4·0.0875/0.5 = 0.7 pixels.
    EXPECT_NEAR(g.offset_x(8, 2), 4.0 * std::tan(5.0 * std::numbers::pi / 180) / 0.5, 1e-12);
    EXPECT_NEAR(g.offset_x(0, 0), 0.7, 0.01);
    const Shift s = g.shift(8, 2);
    EXPECT_EQ(s.ax, 0);
    EXPECT_NEAR(s.wx1, 0.7, 0.01);
    // The central view sees every ray; outer views lose one column per side.
    EXPECT_EQ(g.valid(4).width, 20);
    EXPECT_EQ(g.valid(8).width, 18);
    const Shift o = opposite(s);
    EXPECT_EQ(o.ax, -1);
    EXPECT_FLOAT_EQ(o.wx0, s.wx1);
}

TEST(Synth, OcclusionAndParallax) {
    Scene s = small_scene(3);
    s.planes = {{-10.0, {0, 0}, {20, 16}, Texture::checker, 100.0, {{{1, 0, 0}, {1, 0, 0}}}, 1},
                {5.0, {0, 0}, {4, 4}, Texture::checker, 100.0, {{{0, 0, 1}, {0, 0, 1}}}, 1}};
    const Image centre = render_scene_view(s, {0, 0});
    // The front (blue) square occludes the back (red) plane at the centre.
    EXPECT_NEAR(centre.at(24, 18, 2), 1.0f, 1e-3);
    EXPECT_NEAR(centre.at(24, 18, 0), 0.0f, 1e-3);
    EXPECT_NEAR(centre.at(15, 18, 0), 1.0f, 1e-3);  // red around it
    // Seen in direction v, the plane at depth z moves by -z·v/p pixels.
    const double v = 0.1;
    const Image right = render_scene_view(s, {v, 0});
    auto left_edge = [&](const Image& img) {
        for (int i = 10; i < img.width(); ++i)
            if (img.at(i, 18, 2) > 0.5f) return i;
        return -1;
    };
    const int shift = left_edge(right) - left_edge(centre);
    EXPECT_EQ(shift, -int(std::lround(5.0 * v / 0.5)));
    // The background gradient: top is bluer than bottom.
    EXPECT_GT(centre.at(1, 0, 2), centre.at(1, 35, 2));
}

TEST(Simulate, ClosedFormProductAndSinSquared) {
    Solution s;
    s.layers = 2;
    s.quantized = {Image(8, 6, 3, 0.5f), Image(8, 6, 3, 0.8f)};
    LightFieldDisplay d = display(Method::layered3d, 2, 1, 1);
    d.depths_mm = {-1, 1};
    const auto dirs = RayGeometry::grid_views(3, 3, 10, 10);
    const Rendered r = simulate(d, s, 8, 6, dirs);
    for (std::size_t v = 0; v < dirs.size(); ++v) {
        const Rect& rc = r.valid[v];
        ASSERT_GT(rc.width, 0);
        EXPECT_NEAR(r.views[v].at(rc.x, rc.y, 1), 0.4f, 1e-6);
    }
    d.method = Method::polarization;
    const Rendered p = simulate(d, s, 8, 6, dirs);
    const double theta = (0.5 + 0.8) * std::numbers::pi / 2;
    EXPECT_NEAR(p.views[4].at(3, 3, 0), std::sin(theta) * std::sin(theta), 1e-5);
}

TEST(Quantize, CodesAtLayerBitsThroughTheResponse) {
    LightFieldDisplay d = display(Method::layered3d, 1, 1, 1);
    d.layer_bits = 4;
    d.layer_gamma = 2.0;
    Solution s;
    s.layers = 1;
    s.values = {Image(2, 1, 1, 0.25f)};
    quantize_solution(d, s);
    EXPECT_EQ(s.codes[0].bits(), 4);
    // 0.25 = (code/15)^2 -> code = 7.5 -> 8 (round half up), shown (8/15)^2.
    EXPECT_EQ(s.codes[0].at(0, 0, 0), 8);
    EXPECT_NEAR(s.quantized[0].at(0, 0, 0), (8.0 / 15) * (8.0 / 15), 1e-6);
}

TEST(Layered3D, PsnrRisesWithLayers) {
    // Near convergence (more layers converge more slowly: at 15 iterations five
    // layers trail three), with 16-bit layers so quantization does not decide.
    auto run = [](int layers) {
        LightFieldDisplay d = display(Method::layered3d, layers, 1, 150);
        d.layer_bits = 16;
        return psnr_of(d, small_lf());
    };
    const double p2 = run(2), p3 = run(3), p5 = run(5);
    std::printf("Layered 3D PSNR: 2 layers %.2f, 3 layers %.2f, 5 layers %.2f dB\n", p2, p3, p5);
    EXPECT_GT(p3, p2 + 0.5);
    EXPECT_GT(p5, p3);
    EXPECT_GT(p5, 18.0);
}

TEST(Hr3dAndTensor, PsnrRisesWithFrames) {
    const double h1 = psnr_of(display(Method::hr3d, 2, 1, 25), small_lf());
    const double h3 = psnr_of(display(Method::hr3d, 2, 3, 25), small_lf());
    const double t1 = psnr_of(display(Method::tensor, 3, 1, 25), small_lf());
    const double t3 = psnr_of(display(Method::tensor, 3, 3, 25), small_lf());
    EXPECT_GT(h3, h1 + 0.5);
    EXPECT_GT(t3, t1 + 0.5);
    // Three layers do better than two at the same number of frames.
    EXPECT_GT(t3, h3);
}

TEST(Methods, CompressiveBeatsConventionalBaselines) {
    const double tensor = psnr_of(display(Method::tensor, 3, 3, 25), small_lf());
    LightFieldDisplay barrier = display(Method::parallax_barrier, 2, 1, 1);
    barrier.barrier_views = 4;
    LightFieldDisplay lens = display(Method::lenslet, 1, 1, 1);
    lens.barrier_views = 4;
    EXPECT_GT(tensor, psnr_of(barrier, small_lf()));
    EXPECT_GT(tensor, psnr_of(lens, small_lf()));
    // The barrier passes one column in N: an N-th of the light.
    const Solution s = generate(barrier, small_lf(), {});
    EXPECT_DOUBLE_EQ(s.brightness, 0.25);
}

TEST(Methods, PolarizationFieldReconstructs) {
    const double p = psnr_of(display(Method::polarization, 3, 1, 15), small_lf());
    EXPECT_GT(p, 18.0);
}

TEST(Methods, DeterministicSignals) {
    const auto d = display(Method::hr3d, 2, 2, 5);
    const Solution a = generate(d, small_lf(), {});
    const Solution b = generate(d, small_lf(), {});
    ASSERT_EQ(a.codes.size(), 4u);
    for (std::size_t i = 0; i < a.codes.size(); ++i) EXPECT_TRUE(a.codes[i] == b.codes[i]);
    EXPECT_EQ(a.psnr_history, b.psnr_history);
    EXPECT_EQ(a.psnr_history.size(), 6u);
}

// ---- The tensor display's directional backlight (backlight.h) ----

namespace {

std::vector<float> random_values(std::size_t n, unsigned seed, float lo = 0.0f, float hi = 1.0f) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(lo, hi);
    std::vector<float> x(n);
    for (auto& v : x) v = u(rng);
    return x;
}

// The backlight matrix written out from its definition, ray by ray: the cell
// the ray's backlight-plane position falls in, the two nearest direction
// samples per axis with linear weights, clamped at the edges.
std::vector<double> dense_backlight(const RayGeometry& g, const BacklightLayout& l) {
    const std::size_t rays = std::size_t(g.view_count()) * g.plane_size();
    std::vector<double> A(rays * l.size(), 0.0);
    auto taps = [&](double slope, double fov, int& d0, double& f) {
        const double T = std::tan(fov * std::numbers::pi / 360.0);
        const double u = std::clamp((slope + T) / (2 * T) * (l.n - 1), 0.0, double(l.n - 1));
        d0 = std::min(int(u), l.n - 2);
        f = u - d0;
    };
    for (int v = 0; v < g.view_count(); ++v) {
        const Rect& r = g.valid(v);
        int dx, dy;
        double fx, fy;
        taps(g.view(v).vx, l.fov_x_deg, dx, fx);
        taps(g.view(v).vy, l.fov_y_deg, dy, fy);
        for (int j = r.y; j < r.y + r.height; ++j)
            for (int i = r.x; i < r.x + r.width; ++i) {
                const double xb = i + l.depth_mm * g.view(v).vx / g.pitch_mm();
                const double yb = j + l.depth_mm * g.view(v).vy / g.pitch_mm();
                const int cx = std::clamp(int(std::floor((xb + 0.5) / l.n)), 0, l.cells_x - 1);
                const int cy = std::clamp(int(std::floor((yb + 0.5) / l.n)), 0, l.cells_y - 1);
                const std::size_t ray = std::size_t(v) * g.plane_size() + std::size_t(j) * g.width() + i;
                for (int a = 0; a < 2; ++a)
                    for (int b = 0; b < 2; ++b) {
                        const double w = (a ? fy : 1 - fy) * (b ? fx : 1 - fx);
                        const std::size_t col = std::size_t((dy + a) * l.cells_y + cy) * l.image_width() +
                                                std::size_t((dx + b) * l.cells_x + cx);
                        A[ray * l.size() + col] += w;
                    }
            }
    }
    return A;
}

struct BacklightCase {
    int width, height, views, n;
    double gap_mm;
    bool off_grid;  // views between and beyond the direction samples
};

RayGeometry backlight_rays(const BacklightCase& c) {
    auto views = RayGeometry::grid_views(c.views, c.views, 10.0, 8.0);
    if (c.off_grid)
        for (std::size_t v = 0; v < views.size(); ++v) views[v].vx *= 1.35, views[v].vy += 0.003 * double(v);
    return RayGeometry(c.width, c.height, 0.5, views, {-3.0, 0.5, 4.0});
}

const BacklightCase kBacklightCases[] = {{10, 8, 3, 3, 0.0, false}, {13, 9, 4, 2, 6.0, true}, {16, 12, 5, 4, 2.5, true}};

}  // namespace

TEST(Backlight, OperatorMatchesDenseDefinition) {
    for (const BacklightCase& c : kBacklightCases) {
        const RayGeometry g = backlight_rays(c);
        const BacklightLayout l = make_backlight_layout(c.n, c.width, c.height, -3.0 - c.gap_mm, 10.0, 8.0);
        EXPECT_EQ(l.cells_x, c.width / c.n);
        EXPECT_EQ(l.size(), std::size_t(c.n * (c.width / c.n) * c.n * (c.height / c.n)));
        const BacklightGeometry bg(g, l);
        const BacklightOperator op(bg);
        const auto A = dense_backlight(g, l);
        const std::size_t R = op.rows(), C = op.cols();
        const auto x = random_values(C, 3);
        const auto y = random_values(R, 4, -1.0f, 1.0f);
        std::vector<float> ax(R), aty(C);
        op.apply(x, ax);
        op.apply_adjoint(y, aty);
        double max_fwd = 0, max_adj = 0;
        for (std::size_t r = 0; r < R; ++r) {
            double s = 0, row_sum = 0;
            for (std::size_t k = 0; k < C; ++k) s += A[r * C + k] * x[k], row_sum += A[r * C + k];
            max_fwd = std::max(max_fwd, std::abs(s - ax[r]));
            // Every valid ray reads a partition of unity of the backlight; the others nothing.
            EXPECT_TRUE(std::abs(row_sum - 1.0) < 1e-6 || row_sum == 0.0) << r;
        }
        for (std::size_t k = 0; k < C; ++k) {
            double s = 0;
            for (std::size_t r = 0; r < R; ++r) s += A[r * C + k] * y[r];
            max_adj = std::max(max_adj, std::abs(s - aty[k]));
        }
        EXPECT_LT(max_fwd, 1e-5) << c.width << "x" << c.height << " n " << c.n;
        EXPECT_LT(max_adj, 1e-4) << c.width << "x" << c.height << " n " << c.n;
    }
}

TEST(Backlight, AdjointIsTheTranspose) {
    for (const BacklightCase& c : kBacklightCases) {
        const RayGeometry g = backlight_rays(c);
        const BacklightGeometry bg(g, make_backlight_layout(c.n, c.width, c.height, -3.0 - c.gap_mm, 10.0, 8.0));
        const BacklightOperator op(bg);
        for (unsigned seed = 0; seed < 3; ++seed) {
            const auto x = random_values(op.cols(), 10 + seed);
            const auto y = random_values(op.rows(), 20 + seed, -1.0f, 1.0f);
            std::vector<float> ax(op.rows()), aty(op.cols());
            op.apply(x, ax);
            op.apply_adjoint(y, aty);
            double lhs = 0, rhs = 0, scale = 0;
            for (std::size_t r = 0; r < ax.size(); ++r) lhs += double(ax[r]) * y[r], scale += std::abs(double(ax[r]) * y[r]);
            for (std::size_t k = 0; k < x.size(); ++k) rhs += double(x[k]) * aty[k];
            EXPECT_NEAR(lhs, rhs, 1e-5 * scale) << "n " << c.n << " seed " << seed;
        }
    }
}

// The backlit tensor model against the reference factor model over explicit
// operators (P_0..P_{K-1} and the backlight B, stored ray vectors): the same
// update terms for every factor, and the same iterates of the NTF.
TEST(Backlight, FactorModelMatchesReferenceNtf) {
    const BacklightCase c{16, 12, 3, 4, 1.0, true};
    const RayGeometry g = backlight_rays(c);
    const BacklightGeometry bg(g, make_backlight_layout(c.n, c.width, c.height, -4.0, 10.0, 8.0));
    const int M = 2, K = g.layer_count();
    const auto target = random_values(std::size_t(g.view_count()) * g.plane_size(), 5, 0.05f, 0.95f);
    const auto weights = valid_ray_weights(g);
    const BacklitFactorModel model(bg, M, target);
    std::vector<SingleLayerOperator> layers;
    for (int k = 0; k < K; ++k) layers.emplace_back(g, k);
    const BacklightOperator bop(bg);
    std::vector<const solvers::LinearOperator*> ops;
    for (const auto& o : layers) ops.push_back(&o);
    ops.push_back(&bop);
    const solvers::OperatorFactorModel ref(ops, M, target, weights);
    ASSERT_EQ(model.factor_count(), K + 1);
    ASSERT_EQ(model.factor_size(K), bg.size());
    const solvers::Factors start = solvers::MultiplicativeNtf::random_start(model, 9, 0.2f, 1.0f);
    for (int k = 0; k <= K; ++k) {
        std::vector<std::vector<float>> n1(M), d1(M), n2(M, std::vector<float>(model.factor_size(k))), d2 = n2;
        const auto e1 = model.update_terms(k, start, 0.7f, n1, d1);
        const auto e2 = ref.update_terms(k, start, 0.7f, n2, d2);
        EXPECT_NEAR(e1.sum_squares, e2.sum_squares, 1e-5 * e2.sum_squares) << "factor " << k;
        EXPECT_DOUBLE_EQ(e1.rows, e2.rows);
        for (int m = 0; m < M; ++m)
            for (std::size_t i = 0; i < n2[std::size_t(m)].size(); ++i) {
                ASSERT_NEAR(n1[std::size_t(m)][i], n2[std::size_t(m)][i], 1e-4 * (1 + std::abs(n2[std::size_t(m)][i])));
                ASSERT_NEAR(d1[std::size_t(m)][i], d2[std::size_t(m)][i], 1e-4 * (1 + std::abs(d2[std::size_t(m)][i])));
            }
    }
    solvers::Factors a = start, b = start;
    solvers::SolveSettings st;
    st.max_iterations = 4;
    solvers::MultiplicativeNtf na(model), nb(ref);
    na.set_settings(st), nb.set_settings(st);
    na.set_brightness(0.9f), nb.set_brightness(0.9f);
    na.solve(a);
    nb.solve(b);
    for (std::size_t f = 0; f < a.data.size(); ++f)
        for (std::size_t i = 0; i < a.data[f].size(); ++i) ASSERT_NEAR(a.data[f][i], b.data[f][i], 2e-4) << f << " " << i;
    ASSERT_EQ(na.error().size(), nb.error().size());
    EXPECT_NEAR(na.error().back(), nb.error().back(), 1e-3);
    EXPECT_GT(na.error().back(), na.error().front());
}

namespace {
// small_lf() with every view's linear light scaled by how far right and down it
// looks: 0.12 at the top-left view up to 1 at the bottom-right one.
const LightField& view_dependent_lf() {
    static const LightField lf = [] {
        const LightField& base = small_lf();
        std::vector<Image> views;
        for (int r = 0; r < base.rows(); ++r)
            for (int c = 0; c < base.cols(); ++c) {
                Image v = base.view(r, c);
                const float gain = 0.12f + 0.88f * float(r + c) / float(base.rows() + base.cols() - 2);
                for (auto& x : v.values()) x = linear_to_srgb(gain * srgb_to_linear(x));
                views.push_back(std::move(v));
            }
        return LightField(base.rows(), base.cols(), std::move(views), base.geometry());
    }();
    return lf;
}

LightFieldDisplay directional_display(int n, int iterations) {
    LightFieldDisplay d = display(Method::tensor, 3, 3, iterations);
    d.directional_backlight = true;
    d.backlight_angular = n;
    return d;
}
}  // namespace

// Views that differ strongly in brightness by angle: the directional backlight
// can dim whole directions, the uniform one only through the layers' parallax.
TEST(Backlight, DirectionalBeatsUniformOnViewDependentLight) {
    const double uniform = psnr_of(display(Method::tensor, 3, 3, 25), view_dependent_lf());
    const double directional = psnr_of(directional_display(4, 25), view_dependent_lf());
    // Measured: 23.5 dB uniform, 27.4 dB directional (n = 4, 25 iterations).
    EXPECT_GT(directional, uniform + 2.5) << "uniform " << uniform << " dB, directional " << directional;
}

// On the built-in scene (no strong angular brightness change) it starts at the
// uniform display and stays at least as good.
TEST(Backlight, StaysAsGoodAsUniformOnTheBuiltInScene) {
    const double uniform = psnr_of(display(Method::tensor, 3, 3, 25), small_lf());
    const double directional = psnr_of(directional_display(4, 25), small_lf());
    // Measured: 21.6 dB uniform, 22.3 dB directional.
    EXPECT_GT(directional, uniform - 0.1) << "uniform " << uniform << " dB, directional " << directional;
}

// Simulation at arbitrary angles reads the backlight: a clear layer over a
// backlight whose tiles are constant shows each direction sample's value on
// the sample, their average between, and the edge sample beyond the field of view.
TEST(Backlight, SimulatedViewsUseTheQuantizedBacklight) {
    LightFieldDisplay d = directional_display(2, 1);
    d.depths_mm = {0.0};
    d.fov_x_deg = d.fov_y_deg = 10.0;
    Solution s;
    s.layers = 1, s.frames = 1;
    s.values = {Image(8, 6, 3, 1.0f)};
    const BacklightLayout l = backlight_layout(d, 8, 6);
    ASSERT_EQ(l.image_width(), 8);
    ASSERT_EQ(l.image_height(), 6);
    Image bl(8, 6, 3);
    const float tile[2][2] = {{40.0f / 255, 100.0f / 255}, {160.0f / 255, 250.1f / 255}};  // [dy][dx]
    for (int y = 0; y < 6; ++y)
        for (int x = 0; x < 8; ++x)
            for (int c = 0; c < 3; ++c) bl.at(x, y, c) = tile[y / l.cells_y][x / l.cells_x];
    s.backlight = {bl};
    quantize_solution(d, s);
    ASSERT_EQ(s.backlight_codes.size(), 1u);
    EXPECT_EQ(s.backlight_codes[0].bits(), 8);
    const double T = std::tan(5.0 * std::numbers::pi / 180.0);
    const std::vector<ViewDirection> dirs = {{-T, -T}, {T, T}, {0, 0}, {2 * T, -3 * T}, {T, 0}};
    const Rendered r = simulate(d, s, 8, 6, dirs);
    const double q11 = 250.0 / 255;  // 250.1/255 quantizes to code 250
    const double expect[] = {tile[0][0], q11, 0.25 * (tile[0][0] + tile[0][1] + tile[1][0] + q11), tile[0][1],
                             0.5 * (tile[0][1] + q11)};
    for (std::size_t v = 0; v < dirs.size(); ++v)
        EXPECT_NEAR(r.views[v].at(3, 2, 1), expect[v], 1e-5) << "direction " << v;
}

TEST(Params, DirectionalBacklightIsATensorMode) {
    const Config ok = Config::parse(R"({"type": "lightfield", "method": "tensor",
        "backlight": {"type": "directional", "angular_samples": 5, "gap_mm": 1.5}})", "t.json");
    const LightFieldDisplay d = parse_display(ok.root());
    EXPECT_TRUE(d.directional_backlight);
    EXPECT_EQ(d.backlight_angular, 5);
    EXPECT_DOUBLE_EQ(d.backlight_depth_mm(), d.depths_mm.front() - 1.5);
    EXPECT_EQ(to_json(d)["backlight"]["angular_samples"], 5);
    // Other methods keep the clear refusal.
    const Config hr = Config::parse(
        R"({"type": "lightfield", "method": "hr3d", "backlight": {"type": "directional"}})", "h.json");
    try {
        (void)parse_display(hr.root());
        ADD_FAILURE() << "hr3d accepted a directional backlight";
    } catch (const UserError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("h.json"), std::string::npos) << what;
        EXPECT_NE(what.find("/backlight/type"), std::string::npos) << what;
        EXPECT_NE(what.find("tensor display mode"), std::string::npos) << what;
    }
    // Cells of n x n pixels must fit the layers.
    LightFieldDisplay big = d;
    big.backlight_angular = 12;
    big.pitch_mm = 0.5;
    Scene sc = small_scene(3);
    sc.width = 16, sc.height = 10;
    const LightField lf = render_scene(sc);
    try {
        validate(big, lf);
        ADD_FAILURE() << "12x12 cells on 16x10 layers accepted";
    } catch (const UserError& e) {
        const std::string what = e.what();
        EXPECT_NE(what.find("/backlight/angular_samples"), std::string::npos) << what;
        EXPECT_NE(what.find("2 to 10"), std::string::npos) << what;
    }
}

// The display takes the content's geometry where it has none, refuses a
// contradiction naming both files, and says where each value came from.
TEST(ContentGeometry, AdoptedWhereAbsentRefusedWhereContradicted) {
    LightFieldGeometry content;
    content.pitch_mm = 0.5;
    content.fov_x_deg = 12, content.fov_y_deg = 8, content.fov_given = true;
    LightFieldDisplay d;
    d.source = "display.json";
    adopt_content_geometry(d, content, "lf.json");
    EXPECT_DOUBLE_EQ(d.pitch_mm, 0.5);
    EXPECT_DOUBLE_EQ(d.fov_y_deg, 8);
    EXPECT_EQ(d.pitch_from, "content");
    EXPECT_EQ(d.fov_from, "content");
    // Neither gives them: the documented defaults, recorded as such.
    LightFieldDisplay none;
    adopt_content_geometry(none, LightFieldGeometry{}, "views/");
    EXPECT_DOUBLE_EQ(none.pitch_mm, 0.25);
    EXPECT_EQ(none.pitch_from, "default");
    EXPECT_EQ(none.fov_from, "default");
    // Both agree (within 1 %): the display's value, from the display.
    LightFieldDisplay both;
    both.source = "display.json";
    both.pitch_mm = 0.502, both.pitch_given = true;
    both.fov_x_deg = 12, both.fov_y_deg = 8, both.fov_given = true;
    adopt_content_geometry(both, content, "lf.json");
    EXPECT_DOUBLE_EQ(both.pitch_mm, 0.502);
    EXPECT_EQ(both.pitch_from, "display");
    // Contradictions.
    LightFieldDisplay bad = both;
    bad.pitch_mm = 0.25;
    try {
        adopt_content_geometry(bad, content, "lf.json");
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, "display.json and lf.json");
        EXPECT_EQ(e.where().field, "/layers/pitch_mm");
        EXPECT_NE(e.where().allowed.find("0.5 mm"), std::string::npos) << e.what();
        EXPECT_EQ(e.where().found, "0.25 mm in display.json");
    }
    bad = both;
    bad.fov_x_deg = 20;
    try {
        adopt_content_geometry(bad, content, "lf.json");
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "/fov_deg");
        EXPECT_NE(e.where().allowed.find("[12, 8]"), std::string::npos) << e.what();
        EXPECT_EQ(e.where().found, "[20, 8]° in display.json");
    }
}
