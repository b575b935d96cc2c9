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
#include "displays/lightfield/geometry.h"
#include "displays/lightfield/methods.h"
#include "displays/lightfield/synth.h"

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

// Until the directional backlight mode exists it is refused for every method
// (it used to be accepted for tensor displays and solved as a uniform one).
TEST(Params, DirectionalBacklightIsRefused) {
    for (const char* method : {"tensor", "hr3d"}) {
        const std::string text = std::string(R"({"type": "lightfield", "method": ")") + method +
                                 R"(", "backlight": {"type": "directional", "angular_samples": 4}})";
        const Config c = Config::parse(text, "d.json");
        try {
            (void)parse_display(c.root());
            ADD_FAILURE() << method << ": accepted";
        } catch (const UserError& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("d.json"), std::string::npos) << what;
            EXPECT_NE(what.find("/backlight/type"), std::string::npos) << what;
            EXPECT_NE(what.find("found: directional"), std::string::npos) << what;
        }
    }
    const Config ok = Config::parse(R"({"type": "lightfield", "method": "tensor", "backlight": {"type": "uniform"}})",
                                    "u.json");
    EXPECT_FALSE(parse_display(ok.root()).directional_backlight);
}
