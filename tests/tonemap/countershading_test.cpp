// Countershading (src/tonemap/countershading.h): the correction of a step
// edge is a Cornsweet profile (two lobes of opposite sign, nearly balanced,
// fading with distance), the visual detection model bounds it where nothing masks it, it
// restores the contrast a global operator removed (contrast distortion), and
// it keeps the display's range.
#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

#include "core/config.h"
#include "core/error.h"
#include "core/hdr_scenes.h"
#include "tonemap/countershading.h"
#include "tonemap/display_adaptive.h"
#include "tonemap/tonemap.h"

using namespace compdisp;
using namespace compdisp::tonemap;

namespace {

// A vertical step edge at x = width/2: `dark` | `bright` cd/m².
Image step_edge(int w, int h, float dark, float bright) {
    Image y(w, h, 1);
    for (int r = 0; r < h; ++r)
        for (int x = 0; x < w; ++x) y.at(x, r, 0) = x < w / 2 ? dark : bright;
    return y;
}

// The step's log contrast compressed by `factor` around its geometric mean.
Image compressed(const Image& y, double factor, double mean_log) {
    Image out(y.width(), y.height(), 1);
    for (std::size_t i = 0; i < y.pixel_count(); ++i)
        out.data()[i] = float(std::pow(10.0, mean_log + factor * (std::log10(y.data()[i]) - mean_log)));
    return out;
}

TonemapDisplay lcd() { return preset_display("lcd"); }

}  // namespace

TEST(Countershading, AStepEdgeGetsACornsweetProfile) {
    const int w = 256, h = 8;
    const Image scene = step_edge(w, h, 10.0f, 1000.0f);  // 2 log10 units
    const Image shown = compressed(scene, 0.25, 2.0);       // 0.5 log10 units left
    CountershadingParams p;
    p.enabled = true;
    p.halo_limit_jnd = 20.0;  // let the profile show its shape
    CountershadingStats st;
    const Image c = countershading_correction(scene, shown, lcd(), p, &st);
    EXPECT_GE(st.bands, 4);
    const int row = h / 2, edge = w / 2;
    // Brighter on the bright side, darker on the dark side, largest at the edge
    // and fading with distance on both sides.
    EXPECT_GT(c.at(edge, row, 0), 0.05f);
    EXPECT_LT(c.at(edge - 1, row, 0), -0.05f);
    for (int d = 1; d < 60; ++d) {
        EXPECT_GE(c.at(edge + d, row, 0), -1e-6f) << d;
        EXPECT_LE(c.at(edge - 1 - d, row, 0), 1e-6f) << d;
        EXPECT_LE(c.at(edge + d, row, 0), c.at(edge + d - 1, row, 0) + 1e-6f) << d;
        EXPECT_GE(c.at(edge - 1 - d, row, 0), c.at(edge - d, row, 0) - 1e-6f) << d;
    }
    // Beyond the coarsest band's reach nothing is added.
    EXPECT_NEAR(c.at(edge + 100, row, 0), 0.0f, 1e-4f);
    EXPECT_NEAR(c.at(edge - 101, row, 0), 0.0f, 1e-4f);
    // Balanced: the two lobes nearly cancel (the band-pass profile keeps the
    // mean level; they differ because the two sides' CSF sensitivities differ).
    double sum = 0, peak = 0;
    for (int x = 0; x < w; ++x) {
        sum += c.at(x, row, 0);
        peak = std::max(peak, double(std::abs(c.at(x, row, 0))));
    }
    EXPECT_LT(std::abs(sum / w), 0.1 * peak) << sum / w << " " << peak;
    // The edge as the viewer sees it again: the shown step plus the profile is
    // closer to the scene's 2 log10 units than the shown 0.5.
    const double restored = 0.5 + c.at(edge, row, 0) - c.at(edge - 1, row, 0);
    EXPECT_GT(restored, 1.0);
    EXPECT_LT(restored, 2.5);
}

TEST(Countershading, TheDetectionModelBoundsTheProfileWhereNothingMasksIt) {
    // All of the scene's texture lost: the shown image is flat, so every band
    // is unmasked and the correction per band is at most the contrast whose
    // transducer response is halo_limit_jnd units: T(c, S) = 1 for 1 JND.
    const int w = 128, h = 128;
    Image scene(w, h, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) scene.at(x, y, 0) = ((x / 4 + y / 4) % 2) ? 400.0f : 25.0f;
    Image shown(w, h, 1);
    for (auto& v : shown.values()) v = 50.0f;
    const TonemapDisplay d = lcd();
    CountershadingParams p;
    p.enabled = true;
    p.halo_limit_jnd = 1.0;
    CountershadingStats st;
    const Image c = countershading_correction(scene, shown, d, p, &st);
    // The bound from the textbook pieces: Daly's CSF at 50 cd/m², and per band
    // the log contrast whose transducer response is `units` (by bisection).
    const auto bands = countershading_bands(d.pixels_per_degree, p.lowest_cpd);
    auto bound = [&](double units, double* finest) {
        double sum = 0;
        for (std::size_t k = 0; k < bands.size(); ++k) {
            const double s = daly_csf(bands[k], 50.0, d.viewing_distance_m);
            double lo = 0, hi = 2;
            for (int i = 0; i < 60; ++i) (contrast_transducer(0.5 * (lo + hi), s) < units ? lo : hi) = 0.5 * (lo + hi);
            sum += lo;
            if (k == 0 && finest) *finest = lo;
        }
        return sum;
    };
    double finest = 0;
    EXPECT_LE(st.max_abs_log10, bound(1.0, &finest) * 1.01);  // 1 %: the response table's interpolation
    EXPECT_GE(st.max_abs_log10, 0.5 * finest);                // it does use the room it has
    EXPECT_GT(st.limited_fraction, 0.3);                      // and the limit is what holds it back
    // Half a JND: a smaller bound, and the correction within it.
    p.halo_limit_jnd = 0.5;
    CountershadingStats half;
    countershading_correction(scene, shown, d, p, &half);
    EXPECT_LT(half.max_abs_log10, st.max_abs_log10);
    EXPECT_LE(half.max_abs_log10, bound(0.5, nullptr) * 1.01);
    // No strength, no change.
    p.strength = 0.0;
    const Image zero = countershading_correction(scene, shown, d, p);
    for (float v : zero.values()) ASSERT_EQ(v, 0.0f);
}

TEST(Countershading, RestoresContrastAGlobalOperatorRemoved) {
    // The built-in sunlit scene through Reinhard's global curve onto pfstmo's lcd:
    // countershading lowers the visible contrast distortion against the scene,
    // keeps every code in range and changes the mean displayed level little.
    const Image scene = hdr_sunlit_scene(320, 180);
    const TonemapDisplay d = lcd();
    OperatorParams plain;
    plain.op = Operator::reinhard;
    const TonemapResult a = tonemap::tonemap(scene, plain, d);
    OperatorParams cs = plain;
    cs.countershading.enabled = true;
    const TonemapResult b = tonemap::tonemap(scene, cs, d);
    OperatorParams usm = plain;
    usm.countershading.enabled = true;
    usm.countershading.mode = CountershadingMode::unsharp;
    const TonemapResult u = tonemap::tonemap(scene, usm, d);
    const double da = contrast_distortion(scene, a.appearance, d);
    const double db = contrast_distortion(scene, b.appearance, d);
    const double du = contrast_distortion(scene, u.appearance, d);
    EXPECT_LT(db, 0.97 * da) << "plain " << da << ", countershading " << db << ", unsharp " << du;
    EXPECT_GT(b.countershading.mean_abs_log10, 0.0);
    EXPECT_LT(b.countershading.clipped_fraction, 0.05);
    auto mean = [](const Image& im) {
        return std::accumulate(im.values().begin(), im.values().end(), 0.0) / double(im.values().size());
    };
    EXPECT_NEAR(mean(b.appearance) / mean(a.appearance), 1.0, 0.05);
    EXPECT_EQ(b.op.params.label(), "reinhard (global) + countershading");
    EXPECT_EQ(u.op.params.label(), "reinhard (global) + unsharp mask");
}

TEST(Countershading, BadParametersNameTheField) {
    auto parse = [](const std::string& text) {
        const Config cfg = Config::parse(text, "cs.json");
        return parse_countershading(cfg.root().child("countershading"));
    };
    const auto p = parse(R"({"countershading": {"enabled": true, "mode": "unsharp", "unsharp_sigma_px": 3}})");
    EXPECT_TRUE(p.enabled);
    EXPECT_EQ(p.mode, CountershadingMode::unsharp);
    EXPECT_EQ(p.unsharp_sigma_px, 3.0);
    for (const auto& [text, field] :
         std::vector<std::pair<std::string, std::string>>{{R"({"countershading": {"halo_limit_jnd": 0}})", "/countershading/halo_limit_jnd"},
                                                          {R"({"countershading": {"mode": "local"}})", "/countershading/mode"},
                                                          {R"({"countershading": {"strength": 3}})", "/countershading/strength"},
                                                          {R"({"countershading": {"lowest_cpd": 0}})", "/countershading/lowest_cpd"}}) {
        try {
            parse(text);
            ADD_FAILURE() << text;
        } catch (const UserError& e) {
            const std::string what = e.what();
            EXPECT_NE(what.find("cs.json"), std::string::npos) << what;
            EXPECT_NE(what.find(field), std::string::npos) << what;
        }
    }
}
