// The bitdepth family's verbs, each called on its own: generate (sub-frames),
// simulate (the observer), evaluate (the metrics), and the contract's glue.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "bitdepth_test_util.h"
#include "displays/bitdepth/mixing.h"

using namespace compdisp;
using namespace compdisp::bitdepth;

namespace {
// A 6-bit panel by default: 16 content codes per panel step.
BitDepthDisplay display(Method m, int panel = 6, int content = 10, double refresh = 240) {
    return test_util::display(m, panel, content, refresh);
}
using test_util::run_verbs;
}  // namespace

TEST(Family, SatisfiesTheContract) {
    static_assert(DisplayFamily<Family>);
    EXPECT_EQ(Family::info().type, "bitdepth");
    EXPECT_TRUE(Family::info().eval_none);
    EXPECT_EQ(Family::info().methods.size(), method_names().size());
}

TEST(Family, GenerateGivesKPanelSubframesPerFrameInDisplayOrder) {
    const BitDepthDisplay d = display(Method::temporal);  // 240 / 60: K = 4
    Content c = full_ramp(10, 2);
    c.frames.push_back(c.frames[0]);  // two frames: the numbering goes on
    const Family::Signals s = Family::generate(c, d);
    ASSERT_EQ(s.subframes.size(), 8u);
    EXPECT_EQ(s.subframes_per_frame, 4);
    EXPECT_EQ(s.frames(), 2);
    EXPECT_DOUBLE_EQ(s.start_s(5), 5.0 / 240.0);
    EXPECT_TRUE(s.ramp);
    SubframeGenerator gen(d);
    gen.set_frame(c.frames[1]);
    CodeImage expect(1024, 2, 1, 6);
    for (int j = 0; j < 4; ++j) {
        const CodeImage& sf = s.subframes[std::size_t(4 + j)];
        ASSERT_EQ(sf.bits(), 6);
        ASSERT_EQ(sf.width(), 1024);
        gen.generate(4 + j, expect);
        EXPECT_TRUE(std::equal(sf.data(), sf.data() + sf.value_count(), expect.data())) << j;
    }
}

// The production path streams a sequence frame by frame (framework/runner.h):
// frame i through generate_next is sub-frames i*K .. i*K+K-1 of the whole
// sequence's generate, for a pattern whose phase runs on across frames.
TEST(Family, StreamedFramesEqualTheWholeSequence) {
    static_assert(HasStream<Family>);
    for (const Method m : {Method::spatio_temporal, Method::temporal_blue_noise}) {
        const BitDepthDisplay d = display(m);
        Content whole = full_ramp(10, 2);
        Content second = whole;
        CodeImage& inv = second.frames[0];
        for (std::size_t i = 0; i < inv.value_count(); ++i) inv.data()[i] = std::uint16_t(1023 - inv.data()[i]);  // another frame
        whole.frames.push_back(second.frames[0]);
        const Family::Signals all = Family::generate(whole, d);
        Family::Stream stream = Family::start_stream(d);
        const int k = all.subframes_per_frame;
        for (std::size_t i = 0; i < 2; ++i) {
            Content one = whole;
            one.frames = {whole.frames[i]};
            const Family::Signals s = Family::generate_next(one, d, stream, i);
            ASSERT_EQ(int(s.subframes.size()), k);
            for (int j = 0; j < k; ++j) {
                EXPECT_EQ(s.subframes[std::size_t(j)], all.subframes[i * std::size_t(k) + std::size_t(j)])
                    << method_name(m) << " frame " << i << " sub-frame " << j;
            }
        }
        // And not the same as restarting the phase: frame 1 as frame 0 differs
        // (spatio_temporal's pattern repeats every K sub-frames, so only for
        // the blue-noise sequence, whose period is longer than K).
        if (m != Method::temporal_blue_noise) continue;
        Content one = whole;
        one.frames = {whole.frames[1]};
        const Family::Signals restarted = Family::generate(one, d);
        EXPECT_NE(restarted.subframes[0], all.subframes[std::size_t(k)]) << method_name(m);
    }
}

TEST(Family, TemporalMixingAveragesToTheTargetWithinItsBound) {
    // A 10-bit ramp on a 6-bit panel at 960 Hz: K = 16 sub-frames, 16 levels
    // between two panel codes. The time average of generate's sub-frames lies
    // within half a sixteenth of the panel step of the target (docs/bitdepth.md).
    const BitDepthDisplay d = display(Method::temporal, 6, 10, 960);
    const Content c = full_ramp(10, 1);
    const Family::Signals s = Family::generate(c, d);
    ASSERT_EQ(s.subframes.size(), 16u);
    const LuminanceTables t = LuminanceTables::make(d);
    for (int x = 0; x < 1024; ++x) {
        double avg = 0;
        for (const auto& sf : s.subframes) avg += t.panel[sf.at(x, 0, 0)] / 16.0;
        const double target = t.content[std::size_t(x)];
        const auto it = std::upper_bound(t.panel.begin(), t.panel.end(), target);
        const std::size_t b = std::min<std::size_t>(std::size_t(it - t.panel.begin()) - 1, t.panel.size() - 2);
        EXPECT_LE(std::abs(avg - target), (t.panel[b + 1] - t.panel[b]) / (2.0 * 16) * (1 + 1e-9)) << x;
    }
}

TEST(Family, SimulateIntegratesTheSubframesPerContentFrame) {
    const BitDepthDisplay d = display(Method::spatio_temporal);
    Content c = full_ramp(10, 4);
    c.frames.push_back(c.frames[0]);
    const Family::Signals s = Family::generate(c, d);
    const Family::Perceived q = Family::simulate(s, d);
    ASSERT_EQ(q.frames.size(), 2u);
    const LuminanceTables t = LuminanceTables::make(d);
    for (const auto& f : q.frames) {
        ASSERT_EQ(f.light.size(), 4u);
        EXPECT_EQ(f.percept.width(), 1024);
        EXPECT_EQ(f.pursuit.height(), 4);
        // The time average is the plain mean of the sub-frames' light.
        for (std::size_t i = 0; i < f.time_average.value_count(); i += 97) {
            double mean = 0;
            for (const auto& l : f.light) mean += l.data()[i] / 4.0;
            EXPECT_NEAR(f.time_average.data()[i], mean, 1e-4 * std::max(1.0, mean)) << i;
        }
    }
    // Sub-frame light is the panel's EOTF of the codes.
    EXPECT_FLOAT_EQ(q.frames[1].light[2].data()[700], float(t.panel[s.subframes[6].data()[700]]));
    // The eye's blur preserves the mean light of the frame (edges repeated).
    double a = 0, b = 0;
    for (std::size_t i = 0; i < q.frames[0].percept.value_count(); ++i) {
        a += q.frames[0].percept.data()[i];
        b += q.frames[0].time_average.data()[i];
    }
    EXPECT_NEAR(a / b, 1.0, 1e-3);
}

TEST(Family, EvaluateRanksSpatioTemporalAboveRounding) {
    const Content ramp = full_ramp(10, 4);  // a 10-bit ramp on a 6-bit panel
    const Metrics rounding = run_verbs(display(Method::rounding), ramp);
    const Metrics st = run_verbs(display(Method::spatio_temporal), ramp);
    EXPECT_EQ(rounding["ideal_levels"].get<int>(), 1024);
    EXPECT_LE(rounding["levels"].get<int>(), 64);
    // A 2x2 window: 4 mixing levels per panel step (16 content codes), so about
    // 4 x 63 + 1 levels, and plateaus on average within half a level (2 LSB)
    // of their target (one-column plateaus split the 2x2 window, so single ones may exceed it).
    EXPECT_GT(st["levels"].get<int>(), 3 * rounding["levels"].get<int>());
    EXPECT_LE(st["levels"].get<int>(), 4 * 63 + 1);
    EXPECT_LE(st["ramp_error_lsb"].get<double>(), 2.0);
    EXPECT_GT(rounding["ramp_error_lsb"].get<double>(), 2.0 * st["ramp_error_lsb"].get<double>());
    EXPECT_LT(st["pixel_error_lsb"].get<double>(), rounding["pixel_error_lsb"].get<double>());
    EXPECT_LT(st["jnd_error"].get<double>(), rounding["jnd_error"].get<double>());
    EXPECT_EQ(rounding["flicker"].get<double>(), 0.0);  // static: nothing flickers
    EXPECT_GT(st["flicker"].get<double>(), 0.0);
    EXPECT_EQ(st["subframes_per_frame"].get<int>(), 4);
    EXPECT_FALSE(st.contains("ms_per_subframe"));  // generate's speed: details()
}

TEST(Family, FastEvaluationSkipsTheSlowMetricsOnly) {
    const BitDepthDisplay d = display(Method::blue_noise);
    const Content c = dark_ramp(10, 4, 32, 8);
    const Family::Perceived q = Family::simulate(Family::generate(c, d), d);
    const Metrics full = Family::evaluate(q, c, d, EvalMode::full);
    const Metrics fast = Family::evaluate(q, c, d, EvalMode::fast);
    for (const char* k : {"csf_noise", "flicker", "pursuit_error_lsb"}) {
        EXPECT_TRUE(full.contains(k)) << k;
        EXPECT_FALSE(fast.contains(k)) << k;
    }
    for (const auto& [key, value] : fast.items()) EXPECT_EQ(value, full[key]) << key;
}

TEST(Family, ComparisonAndSetMethodKeepTheDescriptionsOwnParameters) {
    BitDepthDisplay d = display(Method::spatial);
    d.method.window = 4;
    const auto set = Family::comparison(d);
    ASSERT_EQ(set.size(), method_names().size());
    for (std::size_t i = 0; i < set.size(); ++i) {
        EXPECT_EQ(Family::label(set[i]), method_names()[i]);
        EXPECT_EQ(set[i].method.window, set[i].method.method == Method::spatial ? 4 : 2) << i;
    }
    Family::set_method(d, "spatial");
    EXPECT_EQ(d.method.window, 4);
    Family::set_method(d, "spatio-temporal");
    EXPECT_EQ(d.method.method, Method::spatio_temporal);
    EXPECT_EQ(d.method.window, 2);
}

TEST(Family, DetailsGiveTheRampProfileAndTheSpeed) {
    const BitDepthDisplay d = display(Method::rounding);
    const Content ramp = full_ramp(10, 2);
    const Json det = Family::details(Family::generate(ramp, d), d);
    EXPECT_EQ(det["subframes_per_frame"], 4);
    EXPECT_GE(det["ms_per_subframe"].get<double>(), 0.0);
    EXPECT_EQ(det["params"]["name"], "rounding");
    const auto profile = det["ramp_profile"].get<std::vector<double>>();
    ASSERT_EQ(profile.size(), 1024u);
    // Rounding: a staircase, never more than half a panel step (8 content codes) off.
    for (std::size_t x = 0; x < profile.size(); ++x) EXPECT_LE(std::abs(profile[x] - double(x)), 16.0) << x;
}

TEST(Family, DemoCasesCoverBothPanelsAndEveryContent) {
    const auto cases = Family::demo_cases(true);
    ASSERT_EQ(cases.size(), 8u);
    EXPECT_EQ(cases[0].subdir, "bitdepth/panel8/ramp10");
    EXPECT_EQ(cases[4].params.panel_bits, 6);
    for (const auto& c : cases) {
        EXPECT_TRUE(c.compare_all);
        EXPECT_NO_THROW(Family::validate(c.params)) << c.title;
    }
}
