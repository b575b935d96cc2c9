#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "displays/bitdepth/evaluate.h"
#include "bitdepth_test_util.h"
#include "displays/bitdepth/mixing.h"

using namespace compdisp;
using namespace compdisp::bitdepth;

namespace {
using test_util::display;

// Time-averaged luminance of every value over `count` sub-frames starting at `first`.
std::vector<double> time_average(const SubframeGenerator& gen, const CodeImage& content, int first, int count) {
    std::vector<double> avg(content.value_count(), 0.0);
    CodeImage sf(content.width(), content.height(), content.channels(), gen.display().panel_bits);
    for (int k = 0; k < count; ++k) {
        gen.generate(first + k, sf);
        for (std::size_t i = 0; i < avg.size(); ++i) avg[i] += gen.tables().panel[sf.data()[i]] / count;
    }
    return avg;
}

// Worst per-pixel time-averaged error, in units of the bound that `levels`
// equally spaced mixing levels allow: half a sub-step of the panel step,
// (Y(b+1) - Y(b)) / (2 levels). <= 1 means the method is as exact as its levels permit.
double worst_error_vs_bound(Method m, int panel, int content_bits, double refresh, int period, int levels) {
    const BitDepthDisplay d = display(m, panel, content_bits, refresh);
    SubframeGenerator gen(d);
    const Content ramp = full_ramp(content_bits, 2);
    gen.set_frame(ramp.frames[0]);
    const auto avg = time_average(gen, ramp.frames[0], 0, period);
    const auto& panel_y = gen.tables().panel;
    double worst = 0;
    for (std::size_t i = 0; i < avg.size(); ++i) {
        const double t = gen.tables().content[ramp.frames[0].data()[i]];
        const auto it = std::upper_bound(panel_y.begin(), panel_y.end(), t);
        const std::size_t b = std::min<std::size_t>(std::size_t(it - panel_y.begin()) - 1, panel_y.size() - 2);
        const double bound = (panel_y[b + 1] - panel_y[b]) / (2.0 * levels);
        worst = std::max(worst, std::abs(avg[i] - t) / bound);
    }
    return worst;
}

double max_pixel_error_lsb(Method m, int panel, int content_bits, double refresh, int period) {
    const BitDepthDisplay d = display(m, panel, content_bits, refresh);
    SubframeGenerator gen(d);
    const Content ramp = full_ramp(content_bits, 2);
    gen.set_frame(ramp.frames[0]);
    const auto avg = time_average(gen, ramp.frames[0], 0, period);
    double worst = 0;
    for (std::size_t i = 0; i < avg.size(); ++i) {
        const int v = ramp.frames[0].data()[i];
        worst = std::max(worst, std::abs(avg[i] - gen.tables().content[v]) / gen.tables().content_step(v));
    }
    return worst;
}
}  // namespace

TEST(Mixing, FractionIsComputedInLinearLight) {
    const BitDepthDisplay d = display(Method::temporal);
    SubframeGenerator gen(d);
    // Content code 2 of 1023 lies between panel codes 0 and 1; a quarter in code
    // space, but its light fraction is (Y(2/1023) - Y(0)) / (Y(1/255) - Y(0)).
    const auto& t = gen.tables();
    const double f = (t.content[2] - t.panel[0]) / (t.panel[1] - t.panel[0]);
    EXPECT_LT(f, 0.25);  // far from the code-space fraction 2 * 255 / 1023 - 0 = 0.4985
    CodeImage c(1, 1, 1, 10);
    c.at(0, 0, 0) = 2;
    gen.set_frame(c);
    CodeImage sf(1, 1, 1, 8);
    int ones = 0;
    for (int k = 0; k < 4; ++k) {
        gen.generate(k, sf);
        ones += sf.at(0, 0, 0);
    }
    EXPECT_EQ(ones, int(std::lround(4 * f)));
}

TEST(Mixing, TemporalAndSpatioTemporalAverageToTheTargetPerPixel) {
    // The source's methods promise the target's light per pixel over one period,
    // to within half of one of their K mixing levels, the best K levels can do.
    EXPECT_LE(worst_error_vs_bound(Method::temporal, 8, 10, 240, 4, 4), 1.0 + 1e-6);
    EXPECT_LE(worst_error_vs_bound(Method::spatio_temporal, 8, 10, 240, 4, 4), 1.0 + 1e-6);
    EXPECT_LE(worst_error_vs_bound(Method::temporal, 6, 10, 960, 16, 16), 1.0 + 1e-6);
    // In N-bit LSBs that is about half an LSB where the panel's step holds
    // 2^(N-M) equal content steps (0.503 measured for 10 on 8 bits at K = 4).
    EXPECT_LE(max_pixel_error_lsb(Method::temporal, 8, 10, 240, 4), 0.51);
    // Rounding cannot: up to two N-bit LSBs away on a 2-bit-coarser panel.
    EXPECT_GT(max_pixel_error_lsb(Method::rounding, 8, 10, 240, 4), 1.0);
}

TEST(Mixing, SpatioTemporalRotatesTheWindowEveryClock) {
    BitDepthDisplay d = display(Method::spatio_temporal);
    d.method.window = 2;
    SubframeGenerator gen(d);
    CodeImage c(8, 8, 1, 10);
    for (std::size_t i = 0; i < c.value_count(); ++i) c.data()[i] = 516;  // f ~ 0.6 between panel codes 128 and 129
    gen.set_frame(c);
    CodeImage a(8, 8, 1, 8), b(8, 8, 1, 8);
    gen.generate(0, a);
    gen.generate(1, b);
    EXPECT_NE(a, b);  // the pattern moves
    // Every 2x2 window holds the same number of b+1 sub-pixels at every clock.
    for (int k = 0; k < 4; ++k) {
        gen.generate(k, a);
        int base = a.at(0, 0, 0);
        for (int y = 0; y < 8; ++y)
            for (int x = 0; x < 8; ++x) base = std::min(base, int(a.at(x, y, 0)));
        int first = -1;
        for (int wy = 0; wy < 8; wy += 2)
            for (int wx = 0; wx < 8; wx += 2) {
                const int ones = a.at(wx, wy, 0) + a.at(wx + 1, wy, 0) + a.at(wx, wy + 1, 0) + a.at(wx + 1, wy + 1, 0) - 4 * base;
                if (first < 0) first = ones;
                EXPECT_EQ(ones, first);
            }
    }
}

TEST(Mixing, PhaseContinuesAcrossContentFrames) {
    BitDepthDisplay d = display(Method::temporal_blue_noise);
    d.method.mask_size = 16;
    SubframeGenerator gen(d);
    CodeImage c(16, 16, 1, 10);
    for (std::size_t i = 0; i < c.value_count(); ++i) c.data()[i] = 301;
    gen.set_frame(c);
    CodeImage s0(16, 16, 1, 8), s4(16, 16, 1, 8), s8(16, 16, 1, 8);
    gen.generate(0, s0);
    gen.generate(4, s4);  // first sub-frame of the second content frame: phase 4 of 8
    gen.generate(8, s8);  // first sub-frame of the third: phase 0 again
    EXPECT_NE(s0, s4);
    EXPECT_EQ(s0, s8);
}

TEST(Mixing, DeterministicForASeed) {
    for (Method m : {Method::white_noise, Method::blue_noise, Method::error_diffusion}) {
        BitDepthDisplay d = display(m);
        d.method.mask_size = 16;
        const Content g = smooth_gradient(10, 40, 24);
        SubframeGenerator a(d), b(d);
        a.set_frame(g.frames[0]);
        b.set_frame(g.frames[0]);
        CodeImage x(40, 24, 3, 8), y(40, 24, 3, 8);
        a.generate(3, x);
        b.generate(3, y);
        EXPECT_EQ(x, y) << method_name(m);
    }
}

TEST(Mixing, RoundingIsNearestCodeInCodeSpace) {
    SubframeGenerator gen(display(Method::rounding));
    CodeImage c(3, 1, 1, 10);
    c.at(0, 0, 0) = 2;     // 2 * 255/1023 = 0.499 -> 0
    c.at(1, 0, 0) = 3;     // 0.748 -> 1
    c.at(2, 0, 0) = 1023;  // 255
    gen.set_frame(c);
    CodeImage sf(3, 1, 1, 8);
    gen.generate(0, sf);
    EXPECT_EQ(sf.at(0, 0, 0), 0);
    EXPECT_EQ(sf.at(1, 0, 0), 1);
    EXPECT_EQ(sf.at(2, 0, 0), 255);
}

TEST(Mixing, EightBitFastPathMatchesTheGenericPath) {
    for (Method m : {Method::spatio_temporal, Method::bayer, Method::white_noise, Method::frc}) {
        SubframeGenerator gen(display(m));
        const Content g = smooth_gradient(10, 70, 30);
        gen.set_frame(g.frames[0]);
        std::vector<std::uint8_t> b0(g.frames[0].value_count()), b1(b0.size());
        std::uint8_t* outs[2] = {b0.data(), b1.data()};
        gen.generate8(5, 2, outs);
        CodeImage s(70, 30, 3, 8);
        gen.generate(6, s);
        for (std::size_t i = 0; i < b1.size(); ++i) ASSERT_EQ(b1[i], s.data()[i]) << method_name(m) << " " << i;
    }
}

TEST(Evaluate, EveryMethodMeetsItsPromiseOnADarkRamp) {
    // 16 columns per code: the plateau average is what a viewer sees of each band.
    const Content ramp = dark_ramp(10, 16, 48, 64);
    for (const auto& name : method_names()) {
        BitDepthDisplay d = display(method_from_name(name, "", ""));
        d.method.mask_size = 32;
        const Metrics r = test_util::run_verbs(d, ramp);
        const double err = r["ramp_error_lsb"].get<double>();
        if (name == "rounding") {
            EXPECT_GT(err, 0.5) << name;
        } else if (name == "frc") {
            // Mixing code values, not light: right on average, wrong in the darks.
            EXPECT_GT(r["max_ramp_error_lsb"].get<double>(), 0.5) << name;
        } else {
            EXPECT_LE(err, 0.5) << name;
            EXPECT_LE(r["max_ramp_error_lsb"].get<double>(), 0.5) << name;
            // Near black K = 4 mixing levels can leave two neighbouring codes within half an LSB.
            EXPECT_GE(r["levels"].get<int>(), r["ideal_levels"].get<int>() - 2) << name;
            EXPECT_LE(r["levels"].get<int>(), r["ideal_levels"].get<int>()) << name;
        }
        EXPECT_TRUE(r.contains("flicker")) << name;
        EXPECT_GE(r["levels"].get<int>(), 2) << name;
    }
}

TEST(Evaluate, MixingRecoversLevelsThatRoundingLoses) {
    const Content ramp = full_ramp(10, 8);
    const Metrics rounding = test_util::run_verbs(display(Method::rounding), ramp);
    const Metrics st = test_util::run_verbs(display(Method::spatio_temporal), ramp);
    EXPECT_EQ(rounding["ideal_levels"].get<int>(), 1024);
    EXPECT_LE(rounding["levels"].get<int>(), 256);
    EXPECT_GT(st["levels"].get<int>(), 900);
    // The static methods do not flicker; temporal mixing at 60 Hz content does somewhat.
    EXPECT_EQ(rounding["flicker"].get<double>(), 0.0);
    EXPECT_GT(test_util::run_verbs(display(Method::temporal), ramp)["flicker"].get<double>(), 0.0);
}

TEST(Params, BadCombinationsAreUserErrors) {
    EXPECT_THROW(SubframeGenerator(display(Method::temporal, 8, 8)), UserError);     // content not above panel
    EXPECT_THROW(SubframeGenerator(display(Method::temporal, 8, 10, 30)), UserError); // refresh below content rate
    EXPECT_THROW(SubframeGenerator(display(Method::temporal, 8, 10, 100)), UserError); // 100/60 not whole
    const Config c = Config::parse(R"({"type": "bitdepth", "method": {"name": "spatial", "window": 9}})", "w.json");
    try {
        parse_display(c.root());
        FAIL();
    } catch (const UserError& e) {
        EXPECT_STREQ(e.what(), "w.json: /method/window: value out of range; allowed: an integer in [1, 8]; found: 9");
    }
    const Config m = Config::parse(R"({"method": {"name": "magic"}})", "m.json");
    EXPECT_THROW(parse_display(m.root()), UserError);
}
