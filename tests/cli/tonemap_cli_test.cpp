#include <algorithm>
// The tonemap family through the real binary: outputs, overrides, the
// examples through `compdisp run`, the demo section, and every bad input the
// issue names (exit code 2, one message naming file and field, no output).
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "core/image_io.h"

using namespace compdisp;
namespace fs = std::filesystem;

namespace {
using namespace compdisp::test_util::family_cli;
const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/tonemap/";

// A small HDR scene in cd/m²: a log ramp 0.01 .. 5000 with a coloured band and a highlight.
fs::path write_scene(const fs::path& dir, const std::string& name, float scale = 1.0f, float poison = 0.0f,
                     bool use_poison = false) {
    Image img(48, 27, 3);
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x) {
            const float l = 0.01f * std::pow(5e5f, float(x) / float(img.width() - 1));
            img.at(x, y, 0) = l * (y < 9 ? 1.2f : 1.0f) * scale;
            img.at(x, y, 1) = l * scale;
            img.at(x, y, 2) = l * (y >= 18 ? 1.3f : 0.9f) * scale;
        }
    img.at(40, 4, 1) = 9000.0f * scale;
    if (use_poison) img.at(5, 7, 2) = poison;
    write_exr(dir / name, img, ExrPixelType::float32);
    return dir / name;
}
}  // namespace

TEST(TonemapCli, WritesCodesAppearanceAndComparison) {
    const auto dir = fresh_temp_dir();
    const auto scene = write_scene(dir, "scene.exr");
    const auto out = dir / "o";
    const Result r = run("tonemap " + scene.string() + " --preset lcd_office --compare-all -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    // --compare-all: every operator in signals/compare/<operator>/, the chosen one too.
    const CodeImage codes = read_codes(out / "signals" / "compare" / "display_adaptive" / "tonemapped.png");
    EXPECT_EQ(codes.width(), 48);
    EXPECT_EQ(codes.bits(), 8);
    EXPECT_TRUE(fs::exists(out / "perceived" / "compare" / "display_adaptive" / "appearance.png"));
    const Image app = read_image(out / "perceived" / "compare" / "display_adaptive" / "appearance.exr");
    // What the viewer sees stays inside lcd_office's range: 0.8 + 4/π .. 100 + 4/π cd/m² (half-float file).
    const auto stats = compute_stats(app);
    EXPECT_GE(stats.min, (0.8 + 4.0 / M_PI) * 0.999);
    EXPECT_LE(stats.max, (100.0 + 4.0 / M_PI) * 1.001);
    const auto doc = report(out);
    const auto& s = doc["sections"][0]["data"];
    EXPECT_EQ(s["operator"]["name"], "display_adaptive");
    EXPECT_EQ(s["display"]["preset"], "lcd_office");
    EXPECT_TRUE(s["derived"]["tone_curve"]["converged"].get<bool>());
    EXPECT_EQ(s["comparison"].size(), 9u);
    for (const auto& [name, v] : s["comparison"].items()) {
        EXPECT_GT(v["metrics"]["pu21_ssim"].get<double>(), 0.0) << name;
        EXPECT_TRUE(fs::exists(out / "perceived" / "compare" / "agx" / "appearance.png"));
    }
    EXPECT_TRUE(contains(compdisp::test_util::read_bytes(out / "report.html"), "<svg"));  // the tone-curve plot
}

TEST(TonemapCli, OperatorOverrideScaleAndRunDispatch) {
    const auto dir = fresh_temp_dir();
    // A relative file: values in units of 100 cd/m², told by --scale.
    const auto scene = write_scene(dir, "relative.exr", 0.01f);
    const Result r = run("tonemap " + scene.string() + " -m hable --scale 100 -o " + (dir / "o").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto s = report(dir / "o")["sections"][0]["data"];
    EXPECT_EQ(s["operator"]["name"], "hable");
    EXPECT_FALSE(s.contains("comparison"));
    EXPECT_TRUE(fs::exists(dir / "o" / "signals" / "tonemapped.png"));
    for (const char* stage : {"generate", "simulate", "write", "evaluate"})  // the runner times every stage
        EXPECT_GE(s["timing_ms"]["hable"][stage].get<double>(), 0.0) << stage;
    EXPECT_GT(s["metrics"]["contrast_distortion"].get<double>(), 0.0);  // --eval full by default
    EXPECT_NEAR(s["derived"]["scene"]["max_nits"].get<double>(), 9000.0 * 0.7152 + 0.0, 3000.0);  // the highlight, in cd/m²
    // Without a content file, `run` tone-maps the built-in HDR scene.
    write_bytes(dir / "d.json", R"({"type": "tonemap", "display": {"preset": "crt", "bits": 6}, "operator": {"name": "agx"}, "compare": false})");
    const Result d = run("run " + (dir / "d.json").string() + " " + scene.string() + " -o " + (dir / "r").string());
    ASSERT_EQ(d.code, 0) << d.out;
    EXPECT_EQ(read_codes(dir / "r" / "signals" / "tonemapped.png").bits(), 6);
}

// One grammar: --set reaches any field, --eval picks the metrics, none writes only the signals.
TEST(TonemapCli, SetOverridesAndEvalModes) {
    const auto dir = fresh_temp_dir();
    const auto scene = write_scene(dir, "scene.exr");
    const Result fast = run("tonemap " + scene.string() + " --set /display/bits=10 --set /operator/name=agx --eval fast -o " +
                            (dir / "f").string());
    ASSERT_EQ(fast.code, 0) << fast.out;
    EXPECT_EQ(read_codes(dir / "f" / "signals" / "tonemapped.png").bits(), 10);
    const auto f = report(dir / "f")["sections"][0]["data"];
    EXPECT_EQ(f["operator"]["name"], "agx");
    EXPECT_TRUE(f["metrics"].contains("pu21_psnr"));
    EXPECT_FALSE(f["metrics"].contains("contrast_distortion"));  // the slow ones are skipped
    const Result none = run("tonemap " + scene.string() + " --eval none -o " + (dir / "n").string());
    ASSERT_EQ(none.code, 0) << none.out;
    EXPECT_TRUE(fs::exists(dir / "n" / "signals" / "tonemapped.png"));
    EXPECT_FALSE(fs::exists(dir / "n" / "perceived" / "appearance.exr"));  // no simulation
    EXPECT_TRUE(report(dir / "n")["sections"][0]["data"]["metrics"].empty());
    // The same codes whatever the evaluation.
    const Result full = run("tonemap " + scene.string() + " -o " + (dir / "full").string());
    ASSERT_EQ(full.code, 0) << full.out;
    const CodeImage a = read_codes(dir / "n" / "signals" / "tonemapped.png");
    const CodeImage b = read_codes(dir / "full" / "signals" / "tonemapped.png");
    ASSERT_EQ(a.width() * a.height(), b.width() * b.height());
    EXPECT_TRUE(std::equal(a.data(), a.data() + std::size_t(a.width() * a.height() * 3), b.data()));
}

TEST(TonemapCli, ExamplesRunThroughRun) {
    const auto dir = fresh_temp_dir();
    const auto scene = write_scene(dir, "scene.exr");
    int i = 0;
    for (const auto& e : fs::directory_iterator(kExamples)) {
        const auto out = dir / fmt::format("e{}", i++);
        const Result r = run("run " + e.path().string() + " " + scene.string() + " -o " + out.string());
        EXPECT_EQ(r.code, 0) << e.path() << "\n" << r.out;
        EXPECT_TRUE(fs::exists(out / "signals" / "tonemapped.png")) << e.path();
        EXPECT_TRUE(fs::exists(out / "perceived" / "appearance.exr")) << e.path();
    }
    EXPECT_GE(i, 5);
}

TEST(TonemapCli, DemoSection) {
    const auto dir = fresh_temp_dir();
    const Result r = run("demo --quick --only tonemap -o " + (dir / "d").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto doc = report(dir / "d");
    ASSERT_EQ(doc["sections"].size(), 2u);  // the quick demo: lcd_office and lcd_bright
    EXPECT_TRUE(contains(doc["sections"][0]["title"].get<std::string>(), "lcd_office"));
    EXPECT_TRUE(fs::exists(dir / "d" / "signals" / "tonemap" / "lcd_bright" / "display_adaptive" / "tonemapped.png"));
}

TEST(TonemapCli, BadInputIsOneErrorAndNoOutput) {
    const auto dir = fresh_temp_dir();
    const auto good = write_scene(dir, "good.exr");
    const auto negative = write_scene(dir, "negative.exr", 1.0f, -100.0f, true);  // beyond 1e-3 x the 9000 cd/m² peak
    const auto nan = write_scene(dir, "nan.exr", 1.0f, std::nanf(""), true);
    const auto inf = write_scene(dir, "inf.exr", 1.0f, INFINITY, true);
    write_bytes(dir / "op.json", R"({"type": "tonemap", "operator": {"name": "drago03"}})");
    write_bytes(dir / "preset.json", R"({"type": "tonemap", "display": {"preset": "oled_tv"}})");
    write_bytes(dir / "black.json", R"({"type": "tonemap", "display": {"peak_nits": 100, "black_nits": 100}})");
    write_bytes(dir / "black2.json", R"({"type": "tonemap", "display": {"preset": "crt", "black_nits": 120}})");
    write_bytes(dir / "peak0.json", R"({"type": "tonemap", "display": {"peak_nits": 0}})");
    write_bytes(dir / "peakneg.json", R"({"type": "tonemap", "display": {"peak_nits": -5}})");
    write_bytes(dir / "typo.json", R"({"type": "tonemap", "operator": {"name": "hable", "contrast_enhancement": 2}})");
    CodeImage png(8, 8, 3, 8);
    write_png(dir / "ldr.png", png);
    const std::string g = good.string() + " ";
    const std::vector<BadInputCase> cases = {
        {"tonemap " + negative.string(), "negative.exr: pixel (5, 7) channel 2: negative luminance; allowed: values >= -9 "},
        {"tonemap " + nan.string(), "nan.exr"},
        {"tonemap " + inf.string(), "inf.exr"},
        {"tonemap " + g + "-m drago03", "-m/--method: unknown tonemap method; allowed: display_adaptive, bt2390"},
        {"tonemap " + g + "--operator hable", "usage: The following argument"},
        {"tonemap " + g + "--eval slow", "--eval: unknown evaluation mode; allowed: one of full, fast, none"},
        {"tonemap " + g + "--set /display/bits=17", "(--set /display/bits): /display/bits: value out of range"},
        {"tonemap " + g + "--display " + (dir / "op.json").string(), "op.json: /operator/name: unknown tone-mapping operator"},
        {"tonemap " + g + "--preset oled", "/display/preset: unknown display preset; allowed: lcd_office, lcd, lcd_bright, crt"},
        {"tonemap " + g + "--display " + (dir / "preset.json").string(), "preset.json: /display/preset: unknown display preset"},
        {"tonemap " + g + "--display " + (dir / "black.json").string(), "black.json: /display/black_nits: the black level must be below the peak; allowed: below peak_nits (100 cd/m²)"},
        {"tonemap " + g + "--display " + (dir / "black2.json").string(), "/display/black_nits: the black level must be below the peak"},
        {"tonemap " + g + "--display " + (dir / "peak0.json").string(), "peak0.json: /display/peak_nits: value out of range"},
        {"tonemap " + g + "--display " + (dir / "peakneg.json").string(), "peakneg.json: /display/peak_nits: value out of range"},
        {"tonemap " + g + "--display " + (dir / "typo.json").string(), "typo.json: /operator/contrast_enhancement: unknown key"},
        {"tonemap " + g + "--scale 0", "(--set /content/scale): /content/scale: value out of range; allowed: (0, 1000000000]"},
        {"tonemap " + (dir / "ldr.png").string(), "ldr.png: pixel format: tone mapping needs scene-referred linear light"},
        {"run " + (dir / "black.json").string() + " " + good.string(), "/display/black_nits: the black level must be below the peak"},
        {"run " + (dir / "op.json").string(), "/operator/name: unknown tone-mapping operator"},
    };
    expect_bad_inputs(cases, dir / "out");
}

// The production path: a sequence INPUT is streamed into signals/frame_NNNNN/.
namespace {
fs::path write_sequence(const fs::path& dir, int frames) {
    const fs::path seq = dir / "seq";
    fs::create_directories(seq);
    for (int i = 0; i < frames; ++i) write_scene(seq, fmt::format("f_{:03d}.exr", i), 1.0f + 0.5f * float(i));
    return seq;
}
fs::file_time_type mtime(const fs::path& p) { return fs::last_write_time(p); }
}  // namespace

TEST(TonemapCli, SequenceStreamsFramesAndResumes) {
    const auto dir = fresh_temp_dir();
    const auto seq = write_sequence(dir, 3);
    const auto out = dir / "o";
    Result r = run_cli("tonemap " + seq.string() + " --eval none -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (int i = 0; i < 3; ++i) {
        const fs::path png = out / "signals" / fmt::format("frame_{:05d}", i) / "tonemapped.png";
        ASSERT_TRUE(fs::exists(png)) << png;
        EXPECT_EQ(read_codes(png).width(), 48);
        EXPECT_TRUE(contains(r.out, fmt::format("tonemap frame {} of 3", i + 1))) << r.out;  // a progress line per frame
    }
    const auto manifest = nlohmann::json::parse(read_text_file(out / "signals" / "frames.json"));
    EXPECT_EQ(manifest["count"], 3);
    EXPECT_EQ(manifest["frames"][2]["name"], "frame_00002");
    const auto doc = report(out);
    const auto& s = doc["sections"][0]["data"];
    EXPECT_EQ(s["generated"], 3);
    EXPECT_GT(s["frames_per_second"].get<double>(), 0.0);
    for (const char* stage : {"read", "generate", "write", "wall"}) EXPECT_TRUE(s["timing_ms"].contains(stage)) << stage;

    // A non-empty output without --resume is refused; --resume regenerates only the missing frame.
    r = run("tonemap " + seq.string() + " --eval none -o " + out.string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "--resume")) << r.out;
    const fs::path f0 = out / "signals" / "frame_00000" / "tonemapped.png";
    const fs::path f2 = out / "signals" / "frame_00002" / "tonemapped.png";
    const auto t0 = mtime(f0), t2 = mtime(f2);
    fs::remove_all(out / "signals" / "frame_00001");
    fs::create_directories(out / "signals" / ".frame_00001.partial");  // left by an interrupted run
    r = run("tonemap " + seq.string() + " --eval none --resume -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(out / "signals" / "frame_00001" / "tonemapped.png"));
    EXPECT_FALSE(fs::exists(out / "signals" / ".frame_00001.partial"));
    EXPECT_EQ(mtime(f0), t0);
    EXPECT_EQ(mtime(f2), t2);
    const auto doc2 = report(out);
    const auto& s2 = doc2["sections"][0]["data"];
    EXPECT_EQ(s2["generated"], 1);
    EXPECT_EQ(s2["resumed"], 2);

    // --eval fast streams too, with mean metrics; a %0Nd pattern is a sequence.
    const auto out2 = dir / "o2";
    r = run("tonemap " + (seq / "f_%03d.exr").string() + " --eval fast -o " + out2.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(out2 / "perceived" / "frame_00002" / "appearance.exr"));
    EXPECT_GT(report(out2)["sections"][0]["data"]["mean_metrics"]["pu21_psnr"].get<double>(), 0.0);
    fs::remove_all(dir);
}

TEST(TonemapCli, SequenceBadFrameIsOneErrorAndLeavesCompleteFrames) {
    const auto dir = fresh_temp_dir();
    for (const bool png : {true, false}) {
        const auto seq = write_sequence(dir / (png ? "a" : "b"), 3);
        fs::remove(seq / "f_001.exr");
        fs::path bad;
        if (png) {
            bad = seq / "f_001.png";
            write_png(bad, CodeImage(48, 27, 3, 8));
        } else {
            bad = seq / "f_001.exr";
            Image small(32, 27, 3);
            for (float& v : small.values()) v = 1.0f;
            write_exr(bad, small, ExrPixelType::float32);
        }
        const auto out = dir / (png ? "oa" : "ob");
        const Result r = run("tonemap " + seq.string() + " --eval none -o " + out.string());
        EXPECT_EQ(r.code, 2) << r.out;
        EXPECT_TRUE(contains(r.out, bad.string())) << r.out;
        EXPECT_TRUE(contains(r.out, png ? "floating-point" : "same size")) << r.out;
        EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
        if (!png) {  // every frame's header is checked first: nothing was written
            EXPECT_FALSE(fs::exists(out)) << out;
            continue;
        }
        // Only complete frames: frame 0, nothing partial, nothing of frames 1 and 2.
        EXPECT_TRUE(fs::exists(out / "signals" / "frame_00000" / "tonemapped.png"));
        std::vector<std::string> names;
        for (const auto& e : fs::directory_iterator(out / "signals")) names.push_back(e.path().filename().string());
        EXPECT_EQ(names, std::vector<std::string>{"frame_00000"});
    }
    fs::remove_all(dir);
}
