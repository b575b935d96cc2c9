// lightfield::Family's verbs called by name on small synthetic light fields:
// generate gives the layer patterns the display needs, simulate renders what
// it shows, evaluate scores it (exact PSNR on a known error), and pad_px
// trains and scores the border rays.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/color.h"
#include "displays/lightfield/evaluate.h"
#include "displays/lightfield/family.h"

using namespace compdisp;
using namespace compdisp::lightfield;

namespace {

// 3x3 views of 32x24 pixels at 0.5 mm: a textured plane inside the stack over a gradient.
Scene tiny_scene(int views = 3, int width = 32, int height = 24) {
    Scene s;
    s.rows = s.cols = views;
    s.width = width, s.height = height, s.pitch_mm = 0.5;
    s.supersample = 1;
    s.planes = {{0.0, {0, 0}, {10, 8}, Texture::checker, 2.0, {{{0.9, 0.8, 0.7}, {0.2, 0.3, 0.4}}}, 1}};
    return s;
}

Family::Content content_of(const Scene& s) {
    Family::Content c;
    c.lf = std::make_shared<const LightField>(render_scene(s));
    c.scene = s;
    c.label = "test scene";
    return c;
}

Family::Params layered(int iterations = 10) {
    Family::Params p = default_display(Method::layered3d, 3, 1);
    p.pitch_mm = 0.5;
    p.solver.iterations = iterations;
    return p;
}

// A light field whose every view is the same uniform linear value.
Family::Content uniform_content(float value, int views, int width, int height) {
    std::vector<Image> v;
    for (int i = 0; i < views * views; ++i) v.emplace_back(width, height, 3, value);
    Family::Content c;
    c.lf = std::make_shared<const LightField>(LightField(views, views, std::move(v), LightFieldGeometry{}));
    c.label = "uniform";
    return c;
}

}  // namespace

TEST(LightfieldFamily, GenerateGivesOneQuantizedPatternPerLayerAndFrame) {
    const auto content = content_of(tiny_scene());
    Family::Params p = default_display(Method::tensor, 3, 2);
    p.pitch_mm = 0.5;
    p.solver.iterations = 5;
    const Family::Signals s = Family::generate(content, p);
    ASSERT_EQ(s.solution.codes.size(), 6u);  // 3 layers x 2 frames
    for (const auto& c : s.solution.codes) {
        EXPECT_EQ(c.width(), 32);
        EXPECT_EQ(c.height(), 24);
        EXPECT_EQ(c.bits(), 8);
    }
    for (const auto& q : s.solution.quantized)
        for (float v : q.values()) ASSERT_TRUE(v >= 0.0f && v <= 1.0f);
    EXPECT_EQ(s.solution.iterations, 5);
    // NTF's history is linear light: initial guess + every iteration, rising.
    ASSERT_EQ(s.solution.psnr_history.size(), 6u);
    EXPECT_TRUE(s.solution.history_linear);
    EXPECT_GT(s.solution.psnr_history.back(), s.solution.psnr_history.front());
    const Json d = Family::details(s, p);
    EXPECT_EQ(d["layers"], 3);
    EXPECT_EQ(d["frames"], 2);
    EXPECT_GT(d["memory"]["layers_bytes"].get<double>(), 0.0);
}

TEST(LightfieldFamily, TrackPsnrIsOptInForLayered3d) {
    const auto content = content_of(tiny_scene());
    Family::Params p = layered(6);
    const Family::Signals off = Family::generate(content, p);
    EXPECT_FALSE(off.solution.history_linear);  // the solver's own residual PSNR (log domain)
    EXPECT_EQ(off.solution.psnr_history.size(), 7u);
    EXPECT_TRUE(Family::details(off, p).contains("residual_psnr_per_iteration"));
    p.solver.track_psnr = true;
    const Family::Signals on = Family::generate(content, p);
    EXPECT_TRUE(on.solution.history_linear);
    EXPECT_TRUE(Family::details(on, p).contains("psnr_per_iteration"));
    // Tracking only observes: the layers are the same.
    ASSERT_EQ(on.solution.codes.size(), off.solution.codes.size());
    for (std::size_t i = 0; i < on.solution.codes.size(); ++i) {
        const CodeImage &a = on.solution.codes[i], &b = off.solution.codes[i];
        ASSERT_EQ(a.value_count(), b.value_count());
        EXPECT_TRUE(std::equal(a.data(), a.data() + a.value_count(), b.data()));
    }
}

TEST(LightfieldFamily, SimulateReproducesAUniformLightField) {
    // Every view 0.25: Layered 3D reaches it exactly up to 8-bit quantization
    // of the layers (t = 0.25^(1/3) per layer), on every trained view.
    const auto content = uniform_content(0.25f, 3, 24, 16);
    const Family::Signals s = Family::generate(content, layered(20));
    const Family::Perceived q = Family::simulate(s, layered(20));
    ASSERT_EQ(q.views.views.size(), 9u);
    ASSERT_EQ(q.novel.views.size(), 3u);
    for (std::size_t v = 0; v < 9; ++v) {
        const Image& img = q.views.views[v];
        ASSERT_EQ(img.width(), 24);
        ASSERT_EQ(img.height(), 16);
        const Rect& r = q.views.valid[v];
        ASSERT_GT(r.width * r.height, 0);
        for (int j = r.y; j < r.y + r.height; ++j)
            for (int i = r.x; i < r.x + r.width; ++i) EXPECT_NEAR(img.at(i, j, 1), 0.25f, 0.01f) << v;
    }
    const Metrics m = Family::evaluate(q, content, layered(20), EvalMode::full);
    EXPECT_GT(m["psnr"].get<double>(), 40.0);
}

TEST(LightfieldFamily, EvaluateScoresAKnownErrorExactly) {
    // A reconstruction that is the target plus 0.1 everywhere: MSE 0.01, 20 dB
    // on every view; the relative brightness is (mean target + 0.1) / mean target.
    const auto content = uniform_content(0.4f, 3, 16, 12);
    Family::Perceived q;
    q.brightness = 1.0;
    for (int v = 0; v < 9; ++v) {
        q.views.views.emplace_back(16, 12, 3, 0.5f);
        q.views.valid.push_back({0, 0, 16, 12});
    }
    for (int v = 0; v < 3; ++v) {
        q.novel.views.emplace_back(16, 12, 3, 0.4f);  // the untrained views: exact
        q.novel.valid.push_back({0, 0, 16, 12});
    }
    const Family::Params p = layered();
    const Metrics full = Family::evaluate(q, content, p, EvalMode::full);
    EXPECT_NEAR(full["psnr"].get<double>(), 20.0, 1e-4);
    EXPECT_NEAR(full["psnr_min_view"].get<double>(), 20.0, 1e-4);
    EXPECT_NEAR(full["psnr_view_02_02"].get<double>(), 20.0, 1e-4);
    EXPECT_NEAR(full["relative_brightness"].get<double>(), 0.5 / 0.4, 1e-6);
    EXPECT_NEAR(full["mean_transmittance"].get<double>(), 0.5, 1e-6);
    EXPECT_GT(full["psnr_novel_between"].get<double>(), 100.0);  // interpolated uniform views: identical
    EXPECT_GT(full["flip_central"].get<double>(), 0.0);
    // fast: the same numbers without FLIP.
    const Metrics fast = Family::evaluate(q, content, p, EvalMode::fast);
    EXPECT_FALSE(fast.contains("flip_central"));
    EXPECT_EQ(fast["psnr"], full["psnr"]);
    // β scales the target: with β = 0.5 the error is 0.5 - 0.2 = 0.3 (10.46 dB).
    q.brightness = 0.5;
    const Metrics dim = Family::evaluate(q, content, p, EvalMode::fast);
    EXPECT_NEAR(dim["psnr"].get<double>(), -10.0 * std::log10(0.09), 1e-4);
}

TEST(LightfieldFamily, PaddedLayersTrainAndScoreTheBorderRays) {
    // Noise up to the border of every view, layers 16.7 mm apart at ±8.35 mm:
    // the outer views shift the outer layers by ~1.5 px, so without padding
    // their border rays miss a layer and are neither trained nor scored.
    Scene s = tiny_scene(5, 40, 30);
    s.planes = {{-4.0, {0, 0}, {1e3, 1e3}, Texture::noise, 1.5, {{{0.85, 0.7, 0.4}, {0.15, 0.2, 0.35}}}, 5}};
    const auto content = content_of(s);
    Family::Params p0 = layered(15);
    Family::Params p4 = p0;
    p4.pad_px = 4;
    const Family::Signals s0 = Family::generate(content, p0), s4 = Family::generate(content, p4);
    EXPECT_EQ(s0.solution.codes.front().width(), 40);
    EXPECT_EQ(s4.solution.codes.front().width(), 48);  // 40 + 2 x 4
    EXPECT_EQ(s4.solution.codes.front().height(), 38);
    const Family::Perceived q0 = Family::simulate(s0, p0), q4 = Family::simulate(s4, p4);
    const Metrics m0 = Family::evaluate(q0, content, p0, EvalMode::fast);
    const Metrics m4 = Family::evaluate(q4, content, p4, EvalMode::fast);
    // Padded, every ray of every view is covered (scored), unpadded the corner views lose their borders.
    const Rect& c0 = q0.views.valid.front();
    const Rect& c4 = q4.views.valid.front();
    EXPECT_LT(c0.width * c0.height, 40 * 30);
    EXPECT_EQ(c4.x, 0);
    EXPECT_EQ(c4.y, 0);
    EXPECT_EQ(c4.width * c4.height, 40 * 30);
    // The border views keep (at least) their PSNR although they are now scored on
    // every ray, the border ones included (tolerance 0.25 dB).
    for (const char* view : {"psnr_view_00_00", "psnr_view_00_04", "psnr_view_04_00", "psnr_view_04_04", "psnr_view_00_02"})
        EXPECT_GE(m4[view].get<double>(), m0[view].get<double>() - 0.25) << view;
    EXPECT_GE(m4["psnr"].get<double>(), m0["psnr"].get<double>() - 0.25);
    // Over the whole corner view (what a viewer there sees: unpadded, the rays
    // that miss a layer are dark), padding wins clearly.
    auto full_view_psnr = [&](const Family::Perceived& q) {
        const Image target = linear_view(content.lf->views().front());
        const Image& recon = q.views.views.front();
        double ss = 0;
        for (std::size_t i = 0; i < target.value_count(); ++i) {
            const double e = double(target.data()[i]) - double(recon.data()[i]);
            ss += e * e;
        }
        return 10.0 * std::log10(double(target.value_count()) / ss);
    };
    EXPECT_GT(full_view_psnr(q4), full_view_psnr(q0) + 1.0);
}

TEST(LightfieldFamily, ComparisonNamesEveryDisplayType) {
    const auto set = Family::comparison(layered());
    ASSERT_EQ(set.size(), 11u);
    EXPECT_EQ(Family::label(set.front()), "layered3d_2");
    EXPECT_EQ(Family::label(set[8]), "tensor_3x3_directional");
    for (const auto& p : set) EXPECT_FALSE(p.write_all_views);
}

TEST(LightfieldFamily, SetMethodKeepsThePanelAndResetsTheMethod) {
    Family::Params p = layered(7);
    p.pitch_mm = 0.3, p.layer_bits = 6;
    Family::set_method(p, "tensor");
    EXPECT_EQ(p.method, Method::tensor);
    EXPECT_EQ(p.layer_count(), 3);
    EXPECT_EQ(p.frames, 3);
    EXPECT_EQ(p.solver.iterations, 50);
    EXPECT_EQ(p.solver.name, "ntf");
    EXPECT_DOUBLE_EQ(p.pitch_mm, 0.3);
    EXPECT_EQ(p.layer_bits, 6);
    EXPECT_NEAR(p.thickness_mm(), 16.7, 1e-12);
}
