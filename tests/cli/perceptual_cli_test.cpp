// The perceptual CLI end to end: every example runs, the outputs are where
// docs/perceptual.md says, --compare-all runs the baselines, and each bad
// input is one line, exit 2, no output directory.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using namespace compdisp::test_util::family_cli;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("perceptual", name); }

// An example with a smaller panel (the tests' time budget).
nlohmann::json small(const fs::path& file) {
    std::ifstream in(file);
    auto j = nlohmann::json::parse(in, nullptr, true, true);
    j["panel"]["width"] = 64;
    j["panel"]["height"] = 48;
    if (j.contains("apparent_resolution")) j["apparent_resolution"]["iterations"] = 15;
    if (j.contains("tonemap")) j["tonemap"]["width"] = 96, j["tonemap"]["height"] = 64;
    return j;
}
}  // namespace

TEST(PerceptualCli, EveryExampleRunsAndWritesItsOutputs) {
    const fs::path dir = temp_dir("examples");
    int n = 0;
    for (const auto& entry : fs::directory_iterator(fs::path(COMPDISP_SOURCE_DIR) / "examples/perceptual")) {
        if (entry.path().extension() != ".json") continue;
        const auto j = small(entry.path());
        const fs::path file = write_text(dir, entry.path().filename().string(), j.dump());
        const fs::path out = dir / ("out_" + entry.path().stem().string());
        const auto r = run("run " + file.string() + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << entry.path() << ": " << r.out;
        EXPECT_TRUE(fs::exists(out / "report.html")) << entry.path();
        const auto m = first_section_data(out)["metrics"];
        if (j["method"] == "apparent_resolution") {
            for (int k = 0; k < 3; ++k) EXPECT_TRUE(fs::exists(out / ("signals/subframe_" + std::to_string(k) + ".png")));
            EXPECT_TRUE(fs::exists(out / "perceived/tracking.exr"));
            EXPECT_TRUE(fs::exists(out / "perceived/fixation.png"));
            EXPECT_GT(m["tracking_psnr_db"].get<double>(), 15.0) << entry.path();
        }
        if (j["method"] == "glare") {
            EXPECT_TRUE(fs::exists(out / "signals/tonemapped.png"));
            EXPECT_TRUE(fs::exists(out / "perceived/appearance.exr"));
            EXPECT_GT(m["brightness_gain"].get<double>(), 0.0) << entry.path();
        }
        if (j["method"] == "countershading") {
            EXPECT_TRUE(fs::exists(out / "signals/tonemapped.png"));
            EXPECT_TRUE(fs::exists(out / "perceived/appearance.exr"));
            EXPECT_LT(m["contrast_distortion"].get<double>(), m["contrast_distortion_tonemapped"].get<double>())
                << entry.path();
        }
        ++n;
    }
    EXPECT_GE(n, 4);
    fs::remove_all(dir);
}

TEST(PerceptualCli, CompareAllRunsTheBaselines) {
    const fs::path dir = temp_dir("compare");
    const fs::path setup = write_text(dir, "text.json", small(fs::path(COMPDISP_SOURCE_DIR) / "examples/perceptual/apparent_resolution_text.json").dump());
    const auto r = run("perceptual -d " + setup.string() + " --compare-all --eval fast -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto cmp = first_section_data(dir / "out")["comparison"];
    for (const char* m : {"apparent_resolution", "lanczos", "sharpened"}) EXPECT_TRUE(cmp.contains(m)) << m;
    EXPECT_GT(cmp["apparent_resolution"]["metrics"]["tracking_psnr_db"].get<double>(),
              cmp["lanczos"]["metrics"]["tracking_psnr_db"].get<double>() + 1.5);
    EXPECT_TRUE(fs::exists(dir / "out/signals/compare/lanczos/subframe_2.png"));
    fs::remove_all(dir);
}

// Countershading beside its baselines on the built-in HDR scene: it lowers the
// visible contrast distortion of the tone mapping, unsharp masking raises it
// (its halos are contrast the scene does not have).
TEST(PerceptualCli, CountershadingBeatsUnsharpMasking) {
    const fs::path dir = temp_dir("countershading");
    const fs::path setup = write_text(dir, "cs.json", small(fs::path(COMPDISP_SOURCE_DIR) / "examples/perceptual/countershading.json").dump());
    const auto r = run("perceptual -d " + setup.string() + " --compare-all --eval fast -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto cmp = first_section_data(dir / "out")["comparison"];
    auto distortion = [&](const char* m) { return cmp[m]["metrics"]["contrast_distortion"].get<double>(); };
    EXPECT_LT(distortion("countershading"), distortion("tonemapped"));
    EXPECT_GT(distortion("unsharp"), distortion("tonemapped"));
    EXPECT_TRUE(fs::exists(dir / "out/signals/compare/unsharp/tonemapped.png"));
    fs::remove_all(dir);
}

TEST(PerceptualCli, AnImageIsTheTarget) {
    const fs::path dir = temp_dir("image");
    // An 8-bit PGM target of 64x48: a 32x24 panel.
    std::string pgm = "P2\n64 48\n255\n";
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) pgm += std::to_string(((x / 3 + y / 5) % 2) ? 230 : 20) + "\n";
    write_bytes(dir / "target.pgm", pgm);
    const auto r = run("perceptual " + (dir / "target.pgm").string() + " --velocity [5,5] -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto data = first_section_data(dir / "out");
    EXPECT_EQ(data["content"]["width"].get<int>(), 64);
    EXPECT_TRUE(fs::exists(dir / "out/signals/subframe_0.png"));
    fs::remove_all(dir);
}

// -m glare on the default description: the method's defaults (the glare on).
// (A --set into the glare blocks needs --set /method="glare": the description
// is read as its own method, and the other method's blocks are unknown keys.)
TEST(PerceptualCli, MethodFlagGivesTheMethodsDefaults) {
    const fs::path dir = temp_dir("method");
    const auto r = run("perceptual -m glare --eval fast -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto m = first_section_data(dir / "out")["metrics"];
    EXPECT_GT(m["brightness_gain"].get<double>(), 0.0);
    fs::remove_all(dir);
}

TEST(PerceptualCli, BadInputIsOneClearLine) {
    const fs::path dir = temp_dir("bad");
    const fs::path out = dir / "out";
    const fs::path slow = write_text(dir, "slow.json", R"({"type": "perceptual", "panel": {"refresh_hz": 30}})");
    const fs::path fast = write_text(dir, "fast.json", R"({"type": "perceptual", "panel": {"width": 64, "height": 48},
        "apparent_resolution": {"velocity_px_per_frame": [80, 0]}})");
    const fs::path ratio = write_text(dir, "ratio.json", R"({"type": "perceptual", "panel": {"refresh_hz": 100}})");
    std::string pgm = "P2\n33 48\n255\n";
    for (int i = 0; i < 33 * 48; ++i) pgm += "128\n";
    write_bytes(dir / "odd.pgm", pgm);
    const std::vector<BadInputCase> cases = {
        {"run " + slow.string(), "/panel/refresh_hz: refresh rate below the content rate"},
        {"run " + fast.string(), "/apparent_resolution/velocity_px_per_frame: velocity moves more than the panel per frame"},
        {"run " + ratio.string(), "/panel/refresh_hz: sub-frames do not divide the frame"},
        {"perceptual " + (dir / "odd.pgm").string(), "target size does not fit the panel"},
        {"perceptual -m glaring", "unknown perceptual method"},
        {"run " + write_text(dir, "mode.json", R"({"type": "perceptual", "method": "countershading",
            "countershading": {"mode": "unsharp"}})").string(), "/countershading/mode: unknown key"},
        {"run " + write_text(dir, "halo.json", R"({"type": "perceptual", "method": "countershading",
            "countershading": {"halo_limit_jnd": 0}})").string(), "/countershading/halo_limit_jnd: value out of range"},
    };
    expect_bad_inputs(cases, out);
    fs::remove_all(dir);
}
