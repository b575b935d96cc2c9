// The tonemap family's verbs, called by name: generate gives the codes,
// simulate what the display shows for them, evaluate the metrics per mode.
#include <gtest/gtest.h>

#include <algorithm>

#include "displays/tonemap/family.h"

using namespace compdisp;
using tonemap::Family;

namespace {
Family::Params lcd_office() {
    Family::Params p;
    p.display = tonemap::preset_display("lcd_office");
    return p;
}
}  // namespace

TEST(TonemapFamily, GenerateSimulateEvaluate) {
    const Family::Params p = lcd_office();
    const Family::Content content{tonemap::demo_scene(96, 54), "demo", {}};
    const Family::Signals s = Family::generate(content, p);
    ASSERT_EQ(s.codes.width(), 96);
    EXPECT_EQ(s.codes.bits(), p.display.bits);
    const Family::Perceived q = Family::simulate(s, p);
    // What the viewer sees lies in the display's range: black + reflection .. peak + reflection.
    const auto [lo, hi] = std::minmax_element(q.appearance.data(), q.appearance.data() + q.appearance.value_count());
    EXPECT_GE(*lo, float(p.display.min_nits()) * 0.9999f);
    EXPECT_LE(*hi, float(p.display.max_nits()) * 1.0001f);
    // The darkest and brightest codes show exactly the display's extremes.
    const std::size_t n = q.appearance.value_count();
    for (std::size_t i = 0; i < n; ++i) {
        if (s.codes.data()[i] == 0) {
            EXPECT_FLOAT_EQ(q.appearance.data()[i], float(p.display.min_nits()));
        }
        if (s.codes.data()[i] == s.codes.max_code()) {
            EXPECT_FLOAT_EQ(q.appearance.data()[i], float(p.display.max_nits()));
        }
    }
    const Metrics full = Family::evaluate(q, content, p, EvalMode::full);
    const Metrics fast = Family::evaluate(q, content, p, EvalMode::fast);
    // 10^-2 .. 10^4 cd/m² on a 100 cd/m² display in a bright room: far from the scene, not nonsense.
    EXPECT_GT(full["pu21_psnr"].get<double>(), 8.0);
    EXPECT_LT(full["pu21_psnr"].get<double>(), 40.0);
    EXPECT_EQ(full["pu21_psnr"], fast["pu21_psnr"]);
    EXPECT_TRUE(full.contains("contrast_distortion"));
    EXPECT_FALSE(fast.contains("contrast_distortion"));  // fast skips the slow metrics
    EXPECT_FALSE(fast.contains("pu21_ssim"));
    // The scene's sun is far above the display's peak: some pixels clip to white.
    EXPECT_GT(full["clipped_white"].get<double>(), 0.0);
    EXPECT_LT(full["clipped_white"].get<double>(), 0.05);
}

// Evaluated against what the display itself shows, the appearance is perfect.
TEST(TonemapFamily, EvaluateAgainstItselfIsPerfect) {
    const Family::Params p = lcd_office();
    const Family::Content content{tonemap::demo_scene(64, 36), "demo", {}};
    const Family::Perceived q = Family::simulate(Family::generate(content, p), p);
    const Family::Content shown{q.appearance, "the appearance", {}};
    const Metrics m = Family::evaluate(q, shown, p, EvalMode::full);
    EXPECT_GT(m["pu21_psnr"].get<double>(), 100.0);  // identical: infinite (or huge)
    EXPECT_NEAR(m["contrast_distortion"].get<double>(), 0.0, 1e-9);
    EXPECT_NEAR(m["pu21_ssim"].get<double>(), 1.0, 1e-9);
}

// A scene the display can show as it is: the appearance is close to it.
TEST(TonemapFamily, DisplayableSceneIsShownCloseToItself) {
    const Family::Params p = lcd_office();
    Image scene(32, 16, 3, 30.0f);  // mid-grey, inside [min_nits, max_nits]
    scene.set_nits_per_unit(1.0f);
    const Family::Content content{scene, "grey", {}};
    Family::Params bt = p;
    Family::set_method(bt, "bt2390");
    const Family::Perceived q = Family::simulate(Family::generate(content, bt), bt);
    for (std::size_t i = 0; i < q.appearance.value_count(); ++i)
        EXPECT_NEAR(q.appearance.data()[i], 30.0f, 30.0f * 0.05f) << i;
}

TEST(TonemapFamily, ComparisonHoldsEveryOperatorOnce) {
    const auto set = Family::comparison(lcd_office());
    std::vector<std::string> labels;
    for (const auto& v : set) labels.push_back(Family::label(v));
    EXPECT_GE(labels.size(), 9u);
    std::sort(labels.begin(), labels.end());
    EXPECT_EQ(std::adjacent_find(labels.begin(), labels.end()), labels.end());  // no duplicates
    for (const auto& m : Family::info().methods)
        EXPECT_TRUE(std::any_of(labels.begin(), labels.end(), [&](const std::string& l) { return l.rfind(m.name, 0) == 0; }))
            << m.name;
}
