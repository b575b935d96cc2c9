// The bitdepth family through the real binary: outputs, overrides, compare-all,
// the examples, and every bad input the issue names.
#include <gtest/gtest.h>

#include <cstdio>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "core/image_io.h"

using namespace compdisp;
namespace fs = std::filesystem;

namespace {
using namespace compdisp::test_util::family_cli;
const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/bitdepth/";

fs::path write_content(const fs::path& dir, const std::string& name, int w, int h) {
    CodeImage c(w, h, 3, 10);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int ch = 0; ch < 3; ++ch) c.at(x, y, ch) = std::uint16_t((x * 1023) / std::max(1, w - 1));
    write_png(dir / name, c);
    return dir / name;
}
}  // namespace

TEST(BitdepthCli, WritesSubframesPerceivedAndTiming) {
    const auto dir = fresh_temp_dir();
    const auto out = dir / "o";
    const Result r = run("bitdepth --display " + kExamples + "panel8_240hz.json -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (int k = 0; k < 4; ++k) {
        const auto f = out / "signals" / fmt::format("subframe_{:05}.png", k);
        ASSERT_TRUE(fs::exists(f)) << f;
        EXPECT_EQ(read_codes(f).bits(), 8);
    }
    EXPECT_FALSE(fs::exists(out / "signals" / "subframe_00004.png"));
    EXPECT_TRUE(fs::exists(out / "perceived" / "frame_00000.exr"));
    const auto doc = report(out);
    const auto& s = doc["sections"][0]["data"];
    EXPECT_EQ(s["timing"]["subframes_per_frame"], 4);
    EXPECT_DOUBLE_EQ(s["timing"]["subframe_ms"].get<double>(), 1000.0 / 240);
    EXPECT_EQ(s["method"]["name"], "spatio_temporal");
    EXPECT_LE(s["metrics"]["ramp_error_lsb"].get<double>(), 0.5);
}

TEST(BitdepthCli, OverridesAndContentFiles) {
    const auto dir = fresh_temp_dir();
    const auto content = write_content(dir, "grad.png", 64, 8);
    const auto out = dir / "o";
    const Result r = run("bitdepth " + content.string() + " --display " + kExamples + "panel8_240hz.json --method temporal --refresh 120 --panel-bits 6 -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(out / "signals" / "subframe_00001.png"));
    EXPECT_FALSE(fs::exists(out / "signals" / "subframe_00002.png"));  // 120 / 60 = 2 sub-frames
    EXPECT_EQ(read_codes(out / "signals" / "subframe_00000.png").bits(), 6);
    const auto doc = report(out);
    EXPECT_EQ(doc["sections"][0]["data"]["method"]["name"], "temporal");
    // A sequence: a folder of frames, streamed (signals/frame_NNNNN/, 4 sub-frames each).
    fs::create_directories(dir / "seq");
    write_content(dir / "seq", "f0.png", 32, 4);
    write_content(dir / "seq", "f1.png", 32, 4);
    const Result s = run("bitdepth " + (dir / "seq").string() + " -o " + (dir / "s").string());
    ASSERT_EQ(s.code, 0) << s.out;
    EXPECT_TRUE(fs::exists(dir / "s" / "signals" / "frame_00001" / "subframe_00003.png"));
    EXPECT_FALSE(fs::exists(dir / "s" / "signals" / "frame_00001" / "subframe_00004.png"));
    EXPECT_TRUE(fs::exists(dir / "s" / "perceived" / "frame_00001" / "frame_00000.exr"));
    const auto seq_doc = report(dir / "s");
    EXPECT_EQ(seq_doc["sections"][0]["data"]["generated"], 2);
    EXPECT_TRUE(seq_doc["sections"][0]["data"]["mean_metrics"].contains("flicker"));
}

TEST(BitdepthCli, CompareAllRanksEveryMethod) {
    const auto dir = fresh_temp_dir();
    const auto content = write_content(dir, "grad.png", 48, 8);
    const Result r = run("bitdepth " + content.string() + " --compare-all -o " + (dir / "c").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto doc = report(dir / "c");
    const auto& data = doc["sections"][0]["data"]["compare"];
    for (const char* m : {"rounding", "temporal", "spatial", "spatio_temporal", "bayer", "blue_noise", "error_diffusion",
                          "white_noise", "frc", "temporal_blue_noise", "spatiotemporal_blue_noise"}) {
        EXPECT_TRUE(data["methods"].contains(m)) << m;
        EXPECT_TRUE(data["ranks"][m].contains("flicker")) << m;
        EXPECT_TRUE(fs::exists(dir / "c" / "signals" / "compare" / m / "subframe_00000.png")) << m;
    }
}

TEST(BitdepthCli, EvalNoneWritesSubframesOnlyAndFastSkipsTheSlowMetrics) {
    const auto dir = fresh_temp_dir();
    const Result r = run("bitdepth -m temporal --eval none --panel-bits 6 -o " + (dir / "n").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir / "n" / "signals" / "subframe_00003.png"));
    EXPECT_EQ(read_codes(dir / "n" / "signals" / "subframe_00000.png").bits(), 6);
    EXPECT_TRUE(fs::is_empty(dir / "n" / "perceived"));  // no simulation
    const auto doc = report(dir / "n");
    const auto& s = doc["sections"][0]["data"];
    EXPECT_EQ(s["eval"], "none");
    EXPECT_EQ(s["method"]["name"], "temporal");
    EXPECT_TRUE(s["metrics"].contains("ms_per_subframe"));
    EXPECT_FALSE(s["metrics"].contains("ramp_error_lsb"));
    EXPECT_TRUE(s["timing_ms"]["temporal"].contains("generate"));

    const auto content = write_content(dir, "grad.png", 48, 8);
    const Result f = run("bitdepth " + content.string() + " --compare-all --eval fast -o " + (dir / "f").string());
    ASSERT_EQ(f.code, 0) << f.out;
    const auto fdoc = report(dir / "f");
    const auto& cmp = fdoc["sections"][0]["data"]["compare"];
    for (const char* m : {"rounding", "spatio_temporal", "error_diffusion"}) {
        EXPECT_TRUE(cmp["ranks"][m].contains("pixel_error_lsb")) << m;
        EXPECT_FALSE(cmp["ranks"][m].contains("flicker")) << m;
        EXPECT_FALSE(cmp["methods"][m]["metrics"].contains("csf_noise")) << m;
        EXPECT_TRUE(fs::exists(dir / "f" / "perceived" / "compare" / m / "frame_00000.exr")) << m;
    }
}

TEST(BitdepthCli, RunDispatchesAndExamplesWork) {
    const auto dir = fresh_temp_dir();
    int i = 0;
    for (const auto& e : fs::directory_iterator(kExamples)) {
        const auto out = dir / fmt::format("e{}", i++);
        const Result r = run("run " + e.path().string() + " -o " + out.string());
        EXPECT_EQ(r.code, 0) << e.path() << "\n" << r.out;
        EXPECT_TRUE(fs::exists(out / "report.html")) << e.path();
    }
    EXPECT_GE(i, 3);
}

TEST(BitdepthCli, BadInputIsOneErrorAndNoOutput) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "window.json", R"({"type": "bitdepth", "method": {"name": "spatial", "window": 12}})");
    write_bytes(dir / "phases.json", R"({"type": "bitdepth", "method": {"name": "temporal-blue-noise", "phases": 9}})");
    write_bytes(dir / "slow.json", R"({"type": "bitdepth", "panel": {"refresh_hz": 30}})");
    write_bytes(dir / "typo.json", R"({"type": "bitdepth", "panel": {"bitz": 6}})");
    fs::create_directories(dir / "mixed");
    write_content(dir / "mixed", "a.png", 32, 4);
    write_content(dir / "mixed", "b.png", 16, 4);
    const std::vector<BadInputCase> cases = {
        {"bitdepth --panel-bits 10", "/content/bits: the content must have more bits than the panel; allowed: an integer in [11, 16]"},
        {"bitdepth --display " + (dir / "window.json").string(), "window.json: /method/window: value out of range; allowed: an integer in [1, 8]; found: 12"},
        {"bitdepth --display " + (dir / "phases.json").string(), "/method/phases: value out of range; allowed: an integer in [1, 8]; found: 9"},
        {"bitdepth --display " + (dir / "slow.json").string(), "/panel/refresh_hz: refresh rate lower than the content frame rate"},
        {"bitdepth --refresh 100", "/panel/refresh_hz: sub-frames per content frame must be a whole number"},
        {"bitdepth --display " + (dir / "typo.json").string(), "typo.json: /panel/bitz: unknown key"},
        {"bitdepth --method magic", "-m/--method: unknown bitdepth method; allowed: rounding, temporal"},
        {"bitdepth --set panel/bits=6", "--set: bad override; allowed: PATH=VALUE"},
        {"bitdepth --set /panel/bits=40", "(--set /panel/bits): /panel/bits: value out of range; allowed: an integer in [2, 12]"},
        {"bitdepth --set /panel/bitz=6", "(--set /panel/bitz): /panel/bitz: unknown key"},
        {"bitdepth --bogus-flag", "usage: The following argument was not expected: --bogus-flag"},
        {"bitdepth " + (dir / "mixed").string(), "b.png: frame size: every frame of a sequence must have the same size"},
    };
    expect_bad_inputs(cases, dir / "out");
}
