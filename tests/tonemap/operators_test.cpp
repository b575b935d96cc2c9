// Closed-form tone curves against hand-computed values, BT.2390's knee and
// endpoints, the fast log2/exp2, and every operator's monotonicity and range.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/color.h"
#include "core/error.h"
#include "tonemap/fastmath.h"
#include "tonemap/operators.h"
#include "tonemap/tonemap.h"

using namespace compdisp;
using namespace compdisp::tonemap;

TEST(TonemapCurves, ReinhardGlobalAndExtended) {
    EXPECT_DOUBLE_EQ(curves::reinhard(0.0), 0.0);
    EXPECT_DOUBLE_EQ(curves::reinhard(1.0), 0.5);
    EXPECT_DOUBLE_EQ(curves::reinhard(3.0), 0.75);
    EXPECT_DOUBLE_EQ(curves::reinhard(9.0), 0.9);
    // The extended curve reaches 1 exactly at the white point, and tends to the global one for a huge white.
    EXPECT_DOUBLE_EQ(curves::reinhard_extended(4.0, 4.0), 1.0);
    EXPECT_DOUBLE_EQ(curves::reinhard_extended(1.0, 2.0), 1.0 * 1.25 / 2.0);
    EXPECT_NEAR(curves::reinhard_extended(3.0, 1e6), 0.75, 1e-9);
}

TEST(TonemapCurves, AcesNarkowiczValues) {
    EXPECT_DOUBLE_EQ(curves::aces_narkowicz(0.0), 0.0);
    EXPECT_NEAR(curves::aces_narkowicz(1.0), 2.54 / 3.16, 1e-12);  // 0.8038: "1 maps to ~0.8"
    EXPECT_NEAR(curves::aces_narkowicz(0.18), 0.0867240 / 0.3249320, 1e-6);
    EXPECT_DOUBLE_EQ(curves::aces_narkowicz(100.0), 1.0);  // 2.51/2.43 > 1: saturated
}

TEST(TonemapCurves, AcesHillKeepsGreyAndMatchesTheFit) {
    // Both matrices have unit row sums (to 1e-5), so grey stays grey through the fit:
    // (1·1.0245786 − 0.000090537) / (0.983729 + 0.4329510 + 0.238081) = 0.619112 for 1.0.
    const auto g = curves::aces_hill({1.0, 1.0, 1.0});
    for (double c : g) EXPECT_NEAR(c, 1.024488063 / 1.654761, 2e-5);
    const auto z = curves::aces_hill({0.0, 0.0, 0.0});
    for (double c : z) EXPECT_DOUBLE_EQ(c, 0.0);  // the fit is slightly negative at 0, clamped
    const auto red = curves::aces_hill({4.0, 0.0, 0.0});
    EXPECT_GT(red[0], red[1]);
    EXPECT_GT(red[1], 0.0);  // the input matrix mixes channels (desaturates highlights)
}

TEST(TonemapCurves, HableUncharted2) {
    EXPECT_NEAR(curves::hable_partial(0.0), 0.0, 1e-15);
    // f(11.2) = (11.2·1.73 + 0.004) / (11.2·2.18 + 0.06) − 0.02/0.3
    EXPECT_NEAR(curves::hable_partial(11.2), 19.380 / 24.476 - 0.02 / 0.3, 1e-9);
    EXPECT_NEAR(curves::hable(11.2, 1.0, 11.2), 1.0, 1e-12);  // the white point maps to 1
    EXPECT_NEAR(curves::hable(0.5, 2.0, 11.2), curves::hable_partial(1.0) / curves::hable_partial(11.2), 1e-12);
    EXPECT_DOUBLE_EQ(curves::hable(100.0, 2.0, 11.2), 1.0);
}

TEST(TonemapCurves, AgxMiddleGrey) {
    // log2(0.18) = −2.47393 sits at t = 10/16.5 of the AgX log range; the polynomial
    // gives 0.49674 there (display-encoded), 0.49674^2.2 = 0.2145 in linear light.
    const auto g = curves::agx({0.18, 0.18, 0.18});
    for (double c : g) EXPECT_NEAR(c, 0.2145, 3e-3);
    const auto black = curves::agx({0.0, 0.0, 0.0});
    for (double c : black) EXPECT_LT(c, 1e-4);
    const auto white = curves::agx({1e4, 1e4, 1e4});
    for (double c : white) EXPECT_GT(c, 0.95);
}

TEST(TonemapCurves, KhronosPbrNeutral) {
    // Below the compression start the colour only loses the Fresnel offset 0.04.
    auto c = curves::khronos_pbr_neutral({0.5, 0.3, 0.2});
    EXPECT_NEAR(c[0], 0.46, 1e-12);
    EXPECT_NEAR(c[1], 0.26, 1e-12);
    EXPECT_NEAR(c[2], 0.16, 1e-12);
    // Dark minimum: offset x − x²/(4·0.04) = 0.04 − 0.01.
    c = curves::khronos_pbr_neutral({0.5, 0.3, 0.04});
    EXPECT_NEAR(c[0], 0.47, 1e-12);
    EXPECT_NEAR(c[2], 0.01, 1e-12);
    // Bright grey 10: peak 9.96, new peak 1 − 0.24²/(9.96 + 0.24 − 0.76) = 0.993898; grey stays grey.
    c = curves::khronos_pbr_neutral({10.0, 10.0, 10.0});
    for (double v : c) EXPECT_NEAR(v, 1.0 - 0.0576 / 9.44, 1e-9);
    // Continuous where compression starts (peak 0.76 maps to 0.76).
    const auto below = curves::khronos_pbr_neutral({0.8 - 1e-9, 0.8 - 1e-9, 0.8 - 1e-9});
    const auto above = curves::khronos_pbr_neutral({0.8 + 1e-9, 0.8 + 1e-9, 0.8 + 1e-9});
    EXPECT_NEAR(below[0], above[0], 1e-8);
    // Saturated colours desaturate towards the new peak.
    c = curves::khronos_pbr_neutral({20.0, 0.5, 0.5});
    EXPECT_GT(c[1] / c[0], 0.46 / 19.96);
}

namespace {
// BT.2390 in its own normalized PQ domain: E1 -> E3 (for knee checks).
double eetf_pq(const curves::Bt2390& e, double black, double peak, double e1) {
    const double pb = pq_inverse_eotf(black), range = pq_inverse_eotf(peak) - pb;
    return (pq_inverse_eotf(e(pq_eotf(e1 * range + pb))) - pb) / range;
}
}  // namespace

TEST(TonemapCurves, Bt2390EndpointsAndKnee) {
    const double sb = 0.0, sp = 1000.0, tmin = 0.1, tmax = 200.0;
    const curves::Bt2390 e(sb, sp, tmin, tmax);
    EXPECT_NEAR(e(sb), tmin, 1e-9 * tmax);  // source black -> target black (the lift b·(1 − 0)^4)
    // Source peak -> target peak, plus the lift's tail b·(1 − maxLum)^4 (tiny).
    EXPECT_NEAR(e(sp), tmax, 0.01 * tmax);
    EXPECT_NEAR(e(5000.0), e(sp), 1e-9);  // beyond the source range: clipped to its peak
    // Knee: the hermite spline starts at KS with the identity's value and slope.
    const double ks = e.knee_start();
    ASSERT_GT(ks, 0.0);
    ASSERT_LT(ks, 1.0);
    EXPECT_NEAR(ks, 1.5 * e.max_lum() - 0.5, 1e-12);
    const double h = 1e-4;
    const double left = eetf_pq(e, sb, sp, ks - h), right = eetf_pq(e, sb, sp, ks + h);
    EXPECT_NEAR(left, right, 3 * h);
    const double slope_left = (eetf_pq(e, sb, sp, ks - h) - eetf_pq(e, sb, sp, ks - 2 * h)) / h;
    const double slope_right = (eetf_pq(e, sb, sp, ks + 2 * h) - eetf_pq(e, sb, sp, ks + h)) / h;
    EXPECT_NEAR(slope_left, slope_right, 2e-3);
    EXPECT_NEAR(slope_right, 1.0, 0.05);  // identity slope, less the small black lift
    // Below the knee and with no black lift, the EETF is the identity.
    const curves::Bt2390 flat(0.0, 1000.0, 0.0, 200.0);
    EXPECT_NEAR(flat(10.0), 10.0, 1e-6);
    EXPECT_NEAR(flat(0.5), 0.5, 1e-8);
    // A target that covers the source leaves everything as it is.
    const curves::Bt2390 wide(0.0, 500.0, 0.0, 1000.0);
    for (double l : {0.01, 1.0, 100.0, 499.0}) EXPECT_NEAR(wide(l), l, 1e-6 * l);
}

TEST(TonemapFastMath, Log2Exp2PowAgreeWithTheLibrary) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<float> u(-30.0f, 30.0f);
    double worst_log = 0, worst_exp = 0, worst_pow = 0;
    for (int i = 0; i < 100000; ++i) {
        const float e = u(rng);
        const float x = std::exp2(e);
        worst_log = std::max(worst_log, std::abs(double(fast::log2(x)) - std::log2(double(x))));
        worst_exp = std::max(worst_exp, std::abs(double(fast::exp2(e)) / std::exp2(double(e)) - 1.0));
        const float v = std::ldexp(float(i % 1000 + 1), -10);  // (0, 1]
        worst_pow = std::max(worst_pow, std::abs(double(fast::pow(v, 1 / 2.2f)) / std::pow(double(v), 1 / 2.2) - 1.0));
    }
    EXPECT_LT(worst_log, 2e-6);  // absolute, in log2 units
    EXPECT_LT(worst_exp, 1e-6);  // relative
    EXPECT_LT(worst_pow, 1e-6);
    EXPECT_LT(fast::pow(0.0f, 1 / 2.2f), 1e-16f);
}

TEST(TonemapOperators, NamesParseAndUnknownNamesAreUserErrors) {
    for (const auto& n : operator_names()) EXPECT_EQ(operator_name(operator_from_name(n, "f.json", "/operator/name")), n);
    EXPECT_THROW(operator_from_name("drago", "f.json", "/operator/name"), UserError);
    EXPECT_EQ(comparison_set({}).size(), 9u);
    for (const auto& n : preset_names()) EXPECT_EQ(preset_display(n).preset, n);
    EXPECT_THROW(preset_display("oled"), UserError);
    // pfstmo's presets (display_function.cpp), as displays.
    const TonemapDisplay office = preset_display("lcd_office");
    EXPECT_DOUBLE_EQ(office.model.peak_nits, 100.0);
    EXPECT_DOUBLE_EQ(office.model.black_nits, 0.8);
    EXPECT_DOUBLE_EQ(office.model.ambient_lux, 400.0);
    EXPECT_DOUBLE_EQ(office.model.reflectivity, 0.01);
    EXPECT_NEAR(office.min_nits(), 0.8 + 4.0 / M_PI, 1e-12);
    EXPECT_EQ(pfstmo_display_function(preset_display("crt")), "g=2.2:l=80:b=1:k=0.02:a=60");
    EXPECT_DOUBLE_EQ(preset_display("lcd_bright").model.gamma, 2.6);
}

// Every operator: monotone on grey, and the displayed luminance inside the display's range.
TEST(TonemapOperators, EveryCurveIsMonotoneAndInsideTheDisplayRange) {
    Image scene(64, 48, 3);
    std::mt19937 rng(3);
    std::uniform_real_distribution<float> lg(-2.0f, 4.0f);
    for (int y = 0; y < scene.height(); ++y)
        for (int x = 0; x < scene.width(); ++x) {
            const float base = std::pow(10.0f, -2.0f + 6.0f * float(x) / float(scene.width() - 1));
            for (int c = 0; c < 3; ++c) scene.at(x, y, c) = (y % 4 == 0) ? std::pow(10.0f, lg(rng)) : base * (0.8f + 0.1f * float(c));
        }
    for (const char* preset : {"lcd_office", "lcd_bright", "crt"}) {
        const TonemapDisplay d = preset_display(preset);
        for (const auto& p : comparison_set({})) {
            const TonemapResult r = tonemap::tonemap(scene, p, d);
            const auto curve = tone_curve_samples(r.op, 1e-2, 1e4, 121);
            for (std::size_t i = 1; i < curve.size(); ++i)
                EXPECT_GE(curve[i].display_nits, curve[i - 1].display_nits - 1e-6 * d.max_nits())
                    << p.label() << " on " << preset << " at " << curve[i].scene_nits;
            EXPECT_GT(curve.back().display_nits, curve.front().display_nits) << p.label();
            for (float v : r.appearance.values()) {
                ASSERT_GE(v, float(d.min_nits()) * (1 - 1e-6f)) << p.label();
                ASSERT_LE(v, float(d.max_nits()) * (1 + 1e-6f)) << p.label();
            }
            // Codes and appearance agree through the display model.
            for (int k = 0; k < 50; ++k) {
                const int x = (k * 13) % scene.width(), y = (k * 7) % scene.height();
                const double shown = d.model.luminance(r.codes.at(x, y, 1) / double(d.max_code()));
                EXPECT_NEAR(r.appearance.at(x, y, 1), shown, 1e-4 * shown);
            }
        }
    }
}

TEST(TonemapOperators, ExposureModesAndBitDepth) {
    Image scene(8, 8, 3, 50.0f);
    TonemapDisplay d = preset_display("lcd");
    d.bits = 10;
    OperatorParams p;
    p.op = Operator::reinhard;
    p.exposure.mode = Exposure::Mode::fixed;
    p.exposure.nits = 50.0;  // 50 cd/m² becomes 1.0 -> Reinhard 0.5
    TonemapResult r = tonemap::tonemap(scene, p, d);
    EXPECT_EQ(r.codes.bits(), 10);
    const double expected_code = std::round(std::pow(0.5, 1 / 2.2) * 1023);
    EXPECT_EQ(r.codes.at(3, 3, 0), std::uint16_t(expected_code));
    // Automatic: the log average (50) becomes the key 0.18.
    p.exposure.mode = Exposure::Mode::automatic;
    r = tonemap::tonemap(scene, p, d);
    EXPECT_NEAR(r.op.exposure_scale * 50.0, 0.18, 1e-5);
}

TEST(TonemapOperators, BadScenesAreUserErrors) {
    const TonemapDisplay d = preset_display("lcd");
    Image neg(4, 4, 3, 1.0f);
    neg.at(2, 1, 1) = -0.5f;
    try {
        tonemap::tonemap(neg, {}, d);
        FAIL() << "negative luminance accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "pixel (2, 1) channel 1");
        EXPECT_NE(e.problem().find("negative"), std::string::npos);
    }
    Image nan(4, 4, 1, 1.0f);
    nan.at(3, 3, 0) = std::nanf("");
    EXPECT_THROW(tonemap::tonemap(nan, {}, d), UserError);
    Image inf(4, 4, 3, 1.0f);
    inf.at(0, 0, 2) = INFINITY;
    EXPECT_THROW(tonemap::tonemap(inf, {}, d), UserError);
    TonemapDisplay bad = d;
    bad.model.black_nits = bad.model.peak_nits;
    EXPECT_THROW(tonemap::tonemap(Image(4, 4, 3, 1.0f), {}, bad), UserError);
    bad.model.black_nits = 0;
    bad.model.peak_nits = 0;
    EXPECT_THROW(tonemap::tonemap(Image(4, 4, 3, 1.0f), {}, bad), UserError);
}
