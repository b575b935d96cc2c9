// The hdr family on the contract: its verbs called by name on small content.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/hdr_scenes.h"
#include "displays/hdr/family.h"

namespace compdisp::hdr {
namespace {

// 64x36 panel, 8x5 rectangular LEDs (8 x 7.2 px pitch), 1000 cd/m².
const char* kSmall = R"({"type": "hdr", "lcd": {"width": 64, "height": 36, "bits": 8, "leakage": 0.005},
    "backlight": {"peak_nits": 1000, "bits": 8, "layout": {"grid": "rect", "columns": 8, "rows": 5},
                  "psf": {"type": "gaussian", "sigma_px": 6}}, "video": {"fall_ms": 100}})";

Family::Params params_from(const std::string& json, const std::vector<std::string>& set = {}) {
    Config c = Config::parse(json, "test.json");
    for (const auto& s : set) c.apply_override(s);
    Family::Params p = Family::parse(c.root());
    c.require_all_keys_known();
    Family::validate(p);
    return p;
}

Family::Content frames_content(std::vector<Image> frames) {
    Family::Content c;
    c.label = "test frames";
    c.frames = std::make_shared<const std::vector<Image>>(std::move(frames));
    c.mapping = Json{{"applied", false}};
    return c;
}

TEST(HdrFamily, SimulateOfGenerateStaysInTheDisplaysRange) {
    for (const char* scene : {"sunlit", "night"}) {
        const Family::Params p = params_from(kSmall, {std::string("/content/scene=") + scene});
        EXPECT_EQ(p.scene, scene);
        const Family::Content content = Family::load(ContentRequest{}, p);
        ASSERT_EQ(content.frame_count(), 1u);
        EXPECT_EQ(content.frame(0).width(), 64);
        const Family::Signals s = Family::generate(content, p);
        ASSERT_EQ(s.frame_count(), 1u);
        const auto& sf = s.frame(0);
        EXPECT_EQ(sf.leds.leds, 40);
        EXPECT_EQ(sf.leds.codes.size(), 40u);
        for (const auto c : sf.leds.codes) EXPECT_LE(c, 255);
        EXPECT_EQ(sf.fused.lcd.width(), 64);
        EXPECT_EQ(sf.fused.lcd.height(), 36);
        EXPECT_EQ(sf.fused.lcd.bits(), 8);
        const Family::Perceived q = Family::simulate(s, p);
        const Image& y = q.luminance(0);
        float lo = 1e30f, hi = 0;
        for (const float v : y.values()) lo = std::min(lo, v), hi = std::max(hi, v);
        EXPECT_GE(lo, 0.0f) << scene;
        EXPECT_LE(hi, 1000.0f * 1.0001f) << scene;  // never above the peak
        EXPECT_GT(hi, 1.0f) << scene;
        // The simulation is a function of the signals alone: the forward model
        // from the LED and LCD codes gives the same bits.
        const Image again = s.model->simulate(sf.leds, sf.fused.lcd);
        EXPECT_TRUE(std::equal(again.values().begin(), again.values().end(), y.values().begin())) << scene;
    }
}

// The production path streams a sequence frame by frame (framework/runner.h):
// the stream carries the temporal LED filter, so frame by frame gives the
// same bits as the whole sequence at once, and the same LED-change metrics.
TEST(HdrFamily, StreamedFramesEqualTheWholeSequence) {
    static_assert(HasStream<Family>);
    const Family::Params p = params_from(kSmall);
    std::vector<Image> frames;
    for (int f = 0; f < 3; ++f) {  // a bright square moving over a dim background
        Image im(64, 36, 1);
        for (int y = 0; y < 36; ++y)
            for (int x = 0; x < 64; ++x) im.at(x, y, 0) = (x >= 8 + 16 * f && x < 24 + 16 * f && y >= 10 && y < 26) ? 800.0f : 2.0f;
        frames.push_back(std::move(im));
    }
    const Family::Content whole = frames_content(frames);
    const Family::Signals all = Family::generate(whole, p);
    const Metrics all_m = Family::evaluate(Family::simulate(all, p), whole, p, EvalMode::fast);
    Family::Stream stream = Family::start_stream(p);
    double change = 0;
    for (std::size_t f = 0; f < 3; ++f) {
        const Family::Content one = frames_content({frames[f]});
        const Family::Signals s = Family::generate_next(one, p, stream, f);
        ASSERT_EQ(s.frame_count(), 1u);
        EXPECT_EQ(s.frame(0).leds.codes, all.frame(f).leds.codes) << f;
        EXPECT_EQ(s.frame(0).fused.lcd, all.frame(f).fused.lcd) << f;
        const Metrics m = Family::evaluate(Family::simulate(s, p), one, p, EvalMode::fast);
        EXPECT_EQ(m.contains("led_change_mean"), f > 0) << f;
        if (f > 0) change += m["led_change_mean"].get<double>();
    }
    EXPECT_NEAR(change / 2, all_m["led_change_mean"].get<double>(), 1e-12);
    // The filter changed something: without the stream, frame 1 alone differs.
    const Family::Signals alone = Family::generate(frames_content({frames[1]}), p);
    EXPECT_NE(alone.frame(0).leds.codes, all.frame(1).leds.codes);
}

TEST(HdrFamily, EvaluateFastSkipsHdrFlipAndAPerfectResultIsLossless) {
    const Family::Params p = params_from(kSmall);
    const Family::Content content = Family::load(ContentRequest{}, p);
    const Family::Perceived q = Family::simulate(Family::generate(content, p), p);
    const Metrics full = Family::evaluate(q, content, p, EvalMode::full);
    const Metrics fast = Family::evaluate(q, content, p, EvalMode::fast);
    ASSERT_TRUE(full.contains("hdr_flip"));
    EXPECT_GT(full["hdr_flip"].get<double>(), 0.0);
    EXPECT_FALSE(fast.contains("hdr_flip"));
    for (const char* k : {"pu21_psnr", "pu21_ssim", "clipped_fraction", "halo_energy", "power_watts", "ansi_contrast"}) {
        EXPECT_TRUE(fast.contains(k)) << k;
        EXPECT_EQ(fast[k], full[k]) << k;
    }
    EXPECT_GT(full["pu21_psnr"].get<double>(), 20.0);
    // Against the display's own output as the intent: a perfect reproduction.
    const Family::Content perfect = frames_content({q.luminance(0)});
    const Metrics m = Family::evaluate(q, perfect, p, EvalMode::full);
    EXPECT_TRUE(m["pu21_psnr"].is_null());  // infinite
    EXPECT_NEAR(m["pu21_ssim"].get<double>(), 1.0, 1e-6);
    EXPECT_NEAR(m["hdr_flip"].get<double>(), 0.0, 1e-6);
}

TEST(HdrFamily, SequencesRunTheTemporalFilterAcrossFrames) {
    const Family::Params p = params_from(kSmall, {"/content/scene=sunlit"});
    // The sunlit scene, then black, then the scene again: the filter slows the fall.
    const Image scene = Family::load(ContentRequest{}, p).frame(0);
    Image black(scene.width(), scene.height(), scene.channels());
    black.set_nits_per_unit(1.0f);
    const Family::Content video = frames_content({scene, black, scene});
    const Family::Signals s = Family::generate(video, p);
    ASSERT_EQ(s.frame_count(), 3u);
    // The first frame is the single-frame result.
    const Family::Signals one = Family::generate(frames_content({scene}), p);
    EXPECT_EQ(s.frame(0).leds.codes, one.frame(0).leds.codes);
    // Black frame: the solve turns the LEDs off, the filter keeps them on.
    const auto& dark = s.frame(1);
    EXPECT_GT(*std::max_element(dark.leds.drive.begin(), dark.leds.drive.end()), 0.1f);
    EXPECT_LT(*std::max_element(dark.unfiltered.begin(), dark.unfiltered.end()), 1e-3f);
    const Metrics m = Family::evaluate(Family::simulate(s, p), video, p, EvalMode::fast);
    EXPECT_EQ(m["frames"].size(), 3u);
    EXPECT_LT(m["led_change_mean"].get<double>(), m["led_change_unfiltered_mean"].get<double>());
}

TEST(HdrFamily, ContentOptionsMethodsAndDemo) {
    EXPECT_EQ(params_from(kSmall).scene, "sunlit");
    const Family::Params night = params_from(kSmall, {"/content/scene=night", "/content/nits=200"});
    EXPECT_EQ(night.scene, "night");
    EXPECT_DOUBLE_EQ(*night.content_nits, 200.0);
    EXPECT_THROW(params_from(kSmall, {"/content/scene=noon"}), UserError);
    EXPECT_THROW(params_from(kSmall, {"/content/nits=0"}), UserError);

    Family::Params p = params_from(kSmall);
    EXPECT_EQ(Family::label(p), "zerman2016");
    Family::set_method(p, "seetzen2004");
    EXPECT_EQ(Family::label(p), "seetzen2004");
    std::vector<std::string> labels;
    for (const auto& v : Family::comparison(p)) labels.push_back(Family::label(v));
    EXPECT_EQ(labels, (std::vector<std::string>{"seetzen2004", "zerman2016", "global_dimming", "full_backlight"}));
    EXPECT_TRUE(Family::info().eval_none);

    const auto cases = Family::demo_cases(true);
    ASSERT_EQ(cases.size(), 2u);
    EXPECT_EQ(cases[1].params.scene, "night");
    EXPECT_EQ(cases[0].content.frame(0).width(), 240);
    EXPECT_TRUE(cases[0].compare_all);
    EXPECT_EQ(cases[0].eval, EvalMode::fast);  // the quick demo skips HDR-FLIP
}

}  // namespace
}  // namespace compdisp::hdr
