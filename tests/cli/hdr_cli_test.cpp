// The hdr family through the real binary: signals and their formats, the
// layout file, perceived EXR in cd/m², compare-all, sequences, run dispatch,
// the examples, and every bad input the issue names.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "core/image_io.h"

using namespace compdisp;
namespace fs = std::filesystem;

namespace {
using namespace compdisp::test_util::family_cli;
const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/hdr/";

// 160x96 panel, 10 x 6 hex LEDs: small enough for every metric, HDR-FLIP included.
std::string small_display(const std::string& lcd_extra = "", const std::string& extra = "") {
    return R"({"type": "hdr", "lcd": {"width": 160, "height": 96, "bits": 8, "leakage": 0.005)" + lcd_extra +
           R"(}, "backlight": {"peak_nits": 4000, "layout": {"grid": "hex", "columns": 10, "rows": 6}})" + extra + "}";
}

fs::path write_exr_content(const fs::path& path, int w, int h, float value, int bright_x = -1) {
    Image img(w, h, 3, value);
    img.set_nits_per_unit(1.0f);
    if (bright_x >= 0)
        for (int y = 20; y < 40; ++y)
            for (int x = bright_x; x < bright_x + 20; ++x)
                for (int c = 0; c < 3; ++c) img.at(x, y, c) = 3000.0f;
    write_exr(path, img, ExrPixelType::float32);
    return path;
}
}  // namespace

TEST(HdrCli, BuiltInSceneWritesSignalsLayoutAndPerceived) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "d.json", small_display(R"(, "bits": 10)"));
    const auto out = dir / "o";
    const Result r = run("hdr --display " + (dir / "d.json").string() + " --scene sunlit -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    const CodeImage led = read_codes(out / "signals" / "led.png");
    EXPECT_EQ(led.width(), 10);
    EXPECT_EQ(led.height(), 6);
    EXPECT_EQ(led.bits(), 8);
    const CodeImage lcd = read_codes(out / "signals" / "lcd.png");
    EXPECT_EQ(lcd.width(), 160);
    EXPECT_EQ(lcd.bits(), 10);  // a 10-bit panel: 16-bit container, 10 significant bits
    EXPECT_EQ(probe_image(out / "signals" / "lcd.png").bits_per_sample, 10);
    const auto layout = nlohmann::json::parse(compdisp::test_util::read_bytes(out / "signals" / "led_layout.json"));
    EXPECT_EQ(layout["count"], 60);
    EXPECT_EQ(layout["leds"].size(), 60u);
    EXPECT_DOUBLE_EQ(layout["leds"][0]["x"].get<double>(), 8.0);  // half a pitch in
    const Image shown = read_image(out / "perceived" / "perceived.exr");
    float mx = 0;
    for (float v : shown.values()) mx = std::max(mx, v);
    EXPECT_GT(mx, 1000.0f);   // cd/m², not normalized
    EXPECT_LE(mx, 4000.5f);   // never above the peak
    EXPECT_TRUE(fs::exists(out / "perceived" / "perceived.png"));
    EXPECT_TRUE(fs::exists(out / "perceived" / "backlight.exr"));
    const auto doc = report(out);
    const auto& m = doc["sections"][0]["data"]["metrics"];
    for (const char* k : {"pu21_psnr", "pu21_ssim", "hdr_flip", "clipped_fraction", "halo_energy", "power_watts", "ansi_contrast"})
        EXPECT_TRUE(m.contains(k)) << k;
    EXPECT_GT(m["hdr_flip"].get<double>(), 0.0);
    EXPECT_TRUE(m["sequential_contrast"].is_null());  // LEDs off for black: infinite
}

TEST(HdrCli, CompareAllRanksEveryMethodAndZermanBeatsSeetzen) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "d.json", small_display());
    for (const char* scene : {"night", "sunlit"}) {
        const auto out = dir / scene;
        const Result r = run("hdr --display " + (dir / "d.json").string() + " --scene " + scene + " --compare-all --no-flip -o " + out.string());
        ASSERT_EQ(r.code, 0) << r.out;
        const auto doc = report(out);
        const auto& methods = doc["sections"][0]["data"]["compare"]["methods"];
        for (const char* m : {"seetzen2004", "zerman2016", "global_dimming", "full_backlight"}) {
            EXPECT_TRUE(methods.contains(m)) << m;
            EXPECT_TRUE(fs::exists(out / "signals" / "compare" / m / "led.png")) << m;
        }
        EXPECT_GT(methods["zerman2016"]["metrics"]["pu21_psnr"].get<double>(), methods["seetzen2004"]["metrics"]["pu21_psnr"].get<double>())
            << scene;
        // Full backlight: sequential contrast is the LCD's own, 1 / leakage.
        EXPECT_NEAR(methods["full_backlight"]["metrics"]["sequential_contrast"].get<double>(), 200.0, 0.01);
    }
}

TEST(HdrCli, ContentFilesSequencesAndRunDispatch) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "d.json", small_display("", R"(, "method": {"name": "seetzen2004", "iterations": 2}, "video": {"fall_ms": 100})"));
    // A sequence: a bright square moving right over a dim background.
    fs::create_directories(dir / "seq");
    for (int f = 0; f < 3; ++f) write_exr_content(dir / "seq" / fmt::format("f{}.exr", f), 160, 96, 5.0f, 20 + 30 * f);
    const Result r = run("hdr " + (dir / "seq").string() + " --display " + (dir / "d.json").string() + " --no-flip -o " + (dir / "s").string());
    ASSERT_EQ(r.code, 0) << r.out;
    // Streamed: signals/frame_NNNNN/ per frame, the temporal filter carried from frame to frame.
    for (int f = 0; f < 3; ++f) {
        EXPECT_TRUE(fs::exists(dir / "s" / "signals" / fmt::format("frame_{:05}", f) / "led.png"));
        EXPECT_TRUE(fs::exists(dir / "s" / "signals" / fmt::format("frame_{:05}", f) / "lcd.png"));
    }
    const auto doc = report(dir / "s");
    const auto& seq = doc["sections"][0]["data"];
    EXPECT_EQ(seq["generated"], 3);
    const auto manifest = nlohmann::json::parse(compdisp::test_util::read_bytes(dir / "s" / "signals" / "frames.json"));
    EXPECT_FALSE(manifest["frames"][0]["metrics"].contains("led_change_mean"));  // no frame before the first
    EXPECT_TRUE(manifest["frames"][1]["metrics"].contains("led_change_mean"));
    const auto& m = seq["mean_metrics"];
    // The filter slows the LEDs' fall: smaller frame-to-frame changes than the unfiltered solve.
    EXPECT_LT(m["led_change_mean"].get<double>(), m["led_change_unfiltered_mean"].get<double>());
    // --resume after frame 1 was lost: the stream is warmed on frame 0 first, so
    // frame 1's temporal filter starts where the uninterrupted run's did.
    const fs::path led1 = dir / "s" / "signals" / "frame_00001" / "led.png";
    const CodeImage led_before = read_codes(led1), lcd_before = read_codes(led1.parent_path() / "lcd.png");
    fs::remove_all(led1.parent_path());
    const Result resumed = run("hdr " + (dir / "seq").string() + " --display " + (dir / "d.json").string() +
                               " --no-flip --resume -o " + (dir / "s").string());
    ASSERT_EQ(resumed.code, 0) << resumed.out;
    EXPECT_EQ(read_codes(led1), led_before);
    EXPECT_EQ(read_codes(led1.parent_path() / "lcd.png"), lcd_before);
    // compdisp run dispatches on "type", with a content file and a measured PSF.
    Image psf(61, 61, 1);
    for (int y = 0; y < 61; ++y)
        for (int x = 0; x < 61; ++x) psf.at(x, y, 0) = std::exp(-float((x - 30) * (x - 30) + (y - 30) * (y - 30)) / (2 * 12.0f * 12.0f));
    write_exr(dir / "psf.exr", psf, ExrPixelType::float32);
    write_bytes(dir / "m.json", R"({"type": "hdr", "lcd": {"width": 160, "height": 96}, "backlight": {"layout": {"grid": "rect",
        "columns": 10, "rows": 6}, "psf": {"type": "measured", "file": "psf.exr"}}})");
    const auto content = write_exr_content(dir / "c.exr", 160, 96, 20.0f, 60);
    const Result d = run("run " + (dir / "m.json").string() + " " + content.string() + " -o " + (dir / "r").string());
    ASSERT_EQ(d.code, 0) << d.out;
    EXPECT_EQ(report(dir / "r")["sections"][0]["data"]["display"]["backlight"]["psf"]["type"], "measured");
}

// --eval none: the signals only, no simulation, no metrics; --scene is
// --set /content/scene, and --no-flip is --eval fast.
TEST(HdrCli, EvalNoneWritesSignalsOnlyAndSceneIsAContentField) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "d.json", small_display());
    const std::string d = " --display " + (dir / "d.json").string();
    const Result none = run("hdr" + d + " --scene night --eval none -o " + (dir / "none").string());
    ASSERT_EQ(none.code, 0) << none.out;
    EXPECT_TRUE(fs::exists(dir / "none" / "signals" / "led.png"));
    EXPECT_TRUE(fs::exists(dir / "none" / "signals" / "lcd.png"));
    EXPECT_TRUE(fs::exists(dir / "none" / "signals" / "led_layout.json"));
    EXPECT_FALSE(fs::exists(dir / "none" / "perceived" / "perceived.exr"));
    const auto doc = report(dir / "none");
    const auto& data = doc["sections"][0]["data"];
    EXPECT_TRUE(data["metrics"].empty());
    EXPECT_EQ(data["eval"], "none");
    EXPECT_EQ(data["content"]["label"], "built-in night scene");
    // The same scene through --set, the LED signal unchanged; --no-flip skips HDR-FLIP.
    const Result set = run("hdr" + d + " --set /content/scene=night --no-flip -o " + (dir / "set").string());
    ASSERT_EQ(set.code, 0) << set.out;
    const CodeImage a = read_codes(dir / "set" / "signals" / "led.png"), b = read_codes(dir / "none" / "signals" / "led.png");
    ASSERT_EQ(a.value_count(), b.value_count());
    EXPECT_TRUE(std::equal(a.data(), a.data() + a.value_count(), b.data()));
    const auto set_doc = report(dir / "set");
    const auto& m = set_doc["sections"][0]["data"];
    EXPECT_EQ(m["eval"], "fast");
    EXPECT_FALSE(m["metrics"].contains("hdr_flip"));
    EXPECT_TRUE(m["metrics"].contains("pu21_psnr"));
}

TEST(HdrCli, ExamplesRun) {
    const auto dir = fresh_temp_dir();
    // The full-HD examples end to end (the 4K mini-LED example is run by hdr_tests at full size).
    for (const char* e : {"brightside_dr37p.json", "sim2_hdr47.json"}) {
        const auto out = dir / e;
        const Result r = run("hdr --display " + kExamples + e + " --no-flip -o " + out.string());
        EXPECT_EQ(r.code, 0) << e << "\n" << r.out;
        EXPECT_TRUE(fs::exists(out / "report.html")) << e;
    }
}

// Content brighter than the panel is mapped into its range first (BT.2390 by
// default, or any tonemap operator); "never" leaves it to clip.
TEST(HdrCli, ContentAboveThePeakIsMappedFirst) {
    const auto dir = fresh_temp_dir();
    write_exr_content(dir / "hot.exr", 160, 96, 200.0f, 40);  // a 3000 cd/m² patch
    struct Case {
        std::string extra;
        bool applied;
    };
    // The panel peaks at 1500 cd/m²; the content at 3000.
    const std::vector<Case> cases = {{"", true},
                                     {R"(, "content_mapping": {"apply": "never"})", false},
                                     {R"(, "content_mapping": {"operator": {"name": "reinhard", "variant": "extended"}})", true}};
    for (const Case& c : cases) {
        const std::string display = small_display("", "") ;
        std::string json = display.substr(0, display.size() - 1) + c.extra + "}";
        json.replace(json.find("\"peak_nits\": 4000"), 17, "\"peak_nits\": 1500");
        write_bytes(dir / "d.json", json);
        const auto out = dir / ("o" + std::to_string(&c - cases.data()));
        const Result r = run("hdr " + (dir / "hot.exr").string() + " --display " + (dir / "d.json").string() + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << r.out;
        const auto rep = report(out);
        const auto& data = rep["sections"][0]["data"];
        EXPECT_EQ(data["content_mapping"]["applied"].get<bool>(), c.applied) << c.extra;
        EXPECT_NEAR(data["content_mapping"]["content_max_nits"].get<double>(), 3000.0, 1e-3);
        const double above = data["metrics"]["above_peak_fraction"].get<double>();
        if (c.applied)
            EXPECT_EQ(above, 0.0) << "mapped content stays within the peak: " << c.extra;
        else
            EXPECT_NEAR(above, 20.0 * 20.0 / (160.0 * 96.0), 1e-6) << "the patch is above the peak";
    }
}

TEST(HdrCli, BadInputIsOneErrorAndNoOutput) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "d.json", small_display());
    {
        Image img(160, 96, 3, 1.0f);
        img.set_nits_per_unit(1.0f);
        img.at(7, 3, 1) = -0.5f;
        write_exr(dir / "negative.exr", img, ExrPixelType::float32);
        img.at(7, 3, 1) = std::numeric_limits<float>::quiet_NaN();
        write_exr(dir / "nan.exr", img, ExrPixelType::float32);
        img.at(7, 3, 1) = std::numeric_limits<float>::infinity();
        write_exr(dir / "inf.exr", img, ExrPixelType::float32);
    }
    write_exr_content(dir / "small.exr", 80, 48, 1.0f);
    write_bytes(dir / "gap.json", R"({"type": "hdr", "lcd": {"width": 160, "height": 96},
        "backlight": {"layout": {"grid": "rect", "columns": 10, "rows": 6, "pitch_px": [14, 16]}}})");
    CodeImage even(60, 61, 1, 8);
    even.at(30, 30, 0) = 255;
    write_png(dir / "psf_even.png", even);
    write_bytes(dir / "psf.json", R"({"type": "hdr", "lcd": {"width": 160, "height": 96},
        "backlight": {"layout": {"grid": "rect", "columns": 10, "rows": 6}, "psf": {"type": "measured", "file": "psf_even.png"}}})");
    write_bytes(dir / "power.json", small_display("", R"(, "power": {"static_watts": 40, "led_watts": 1, "min_led_drive": 0.05, "max_total_watts": 42})"));
    write_bytes(dir / "cm_op.json", small_display("", R"(, "content_mapping": {"operator": {"name": "drago"}})"));
    write_bytes(dir / "cm_apply.json", small_display("", R"(, "content_mapping": {"apply": "sometimes"})"));
    write_bytes(dir / "cm_black.json", small_display("", R"(, "content_mapping": {"apply": "always", "black_nits": 5000})"));
    const std::string d = " --display " + (dir / "d.json").string();
    const std::vector<BadInputCase> cases = {
        {"hdr " + (dir / "negative.exr").string() + d, "negative.exr: pixel (7, 3) channel 1: negative luminance; allowed: values >= -0.001 (0.001 x the peak 1;"},
        {"hdr " + (dir / "nan.exr").string() + d, "nan.exr"},
        {"hdr " + (dir / "nan.exr").string() + d, "NaN"},
        {"hdr " + (dir / "inf.exr").string() + d, "Inf"},
        {"hdr " + (dir / "small.exr").string() + d, "content size differs from the display; allowed: 160x96 (the LCD resolution, /lcd/width x /lcd/height), or --fit scale|crop|pad"},
        {"hdr --display " + (dir / "gap.json").string(), "gap.json: /backlight/layout: the LED grid does not cover the panel"},
        {"hdr --display " + (dir / "psf.json").string(), "psf_even.png: size: PSF image has the wrong size; allowed: odd width and height"},
        {"hdr --display " + (dir / "power.json").string(), "power.json: /power/max_total_watts: power cap below what black needs; allowed: >= 43 W"},
        {"hdr" + d + " --method magic", "-m/--method: unknown hdr method; allowed: seetzen2004, zerman2016, global_dimming, full_backlight"},
        {"hdr" + d + " --scene noon", "(--set /content/scene): /content/scene: unknown built-in scene; allowed: sunlit, night"},
        {"run " + (dir / "gap.json").string(), "the LED grid does not cover the panel"},
        {"hdr --display " + (dir / "cm_op.json").string(), "/content_mapping/operator/name"},
        {"hdr --display " + (dir / "cm_apply.json").string(), "/content_mapping/apply"},
        {"hdr --display " + (dir / "cm_black.json").string(), "cm_black.json: /content_mapping/black_nits: content mapping range is empty"},
    };
    expect_bad_inputs(cases, dir / "out");
}
