// The multiplanar CLI end to end: outputs, the agreement and seam criteria on
// small displays, every example, and each bad input (exit 2, one line naming
// file and field, no output directory).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using namespace compdisp::test_util::family_cli;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("mp", name); }
const std::string kCube = R"({"type": "multiplanar", "preset": "cube", "size": 0.3, "facet_pixels": 48,
  "simulate": {"image_size": 64}, "viewer": {"eye": [0.12, 0.25, 0.9]}})";
}  // namespace

TEST(MultiplanarCli, CubeWritesFacetsQuiltAndMeetsTheCriteria) {
    const fs::path dir = temp_dir("cube");
    const fs::path display = write_text(dir, "cube.json", kCube);
    const auto r = run_cli_gl("-q multiplanar builtin:depths --display " + display.string() + " -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (int f = 0; f < 5; ++f) EXPECT_TRUE(fs::exists(dir / "out/signals" / ("facet0" + std::to_string(f) + ".png")));
    EXPECT_TRUE(fs::exists(dir / "out/signals/quilt0.png"));
    EXPECT_TRUE(fs::exists(dir / "out/perceived/viewer.exr"));
    EXPECT_TRUE(fs::exists(dir / "out/perceived/third_person.png"));
    const auto data = first_section_data(dir / "out");
    EXPECT_GE(data["agreement"]["fraction_within_1_code"].get<double>(), 0.999);
    const auto& e = data["errors"]["single_pass"];
    EXPECT_LT(e["seam_error_max_px"].get<double>(), 0.5);
    EXPECT_GT(e["seam_windows"].get<int>(), 5);
    EXPECT_GT(e["facet_psnr_mean_db"].get<double>(), 40.0);
    // The projective-texture baseline resamples: worse than the direct method.
    EXPECT_LT(data["errors"]["projective_texture"]["facet_psnr_mean_db"].get<double>(), e["facet_psnr_mean_db"].get<double>());
    // ... and its resampling shows in the seam measure too (which can therefore fail).
    EXPECT_GT(data["errors"]["projective_texture"]["seam_error_max_px"].get<double>(), 3 * e["seam_error_max_px"].get<double>());
    fs::remove_all(dir);
}

TEST(MultiplanarCli, EyeOverrideAndTrackGiveFramesAndMultiPassSignals) {
    const fs::path dir = temp_dir("track");
    const fs::path display = write_text(dir, "cube.json", kCube);
    const fs::path track = write_text(dir, "track.csv", "t,x,y,z\n0,0.1,0.2,0.9\n0.1,0.12,0.2,0.9\n");
    auto r = run_cli_gl("-q multiplanar --display " + display.string() + " --track " + track.string() +
                     " --method multi_pass -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir / "out/signals/frame0000/facet00.png"));
    EXPECT_TRUE(fs::exists(dir / "out/signals/frame0001/facet04.png"));
    r = run_cli_gl("-q multiplanar --display " + display.string() + " --eye -0.4,0.3,0.7 -o " + (dir / "out2").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto data = first_section_data(dir / "out2");
    EXPECT_DOUBLE_EQ(data["frames"][0]["eye"][0].get<double>(), -0.4);
    EXPECT_EQ(data["frames"][0]["lit_facets"].get<int>(), 3);  // front, -x, top
    fs::remove_all(dir);
}

TEST(MultiplanarCli, EveryExampleRuns) {
    const fs::path dir = temp_dir("examples");
    for (const auto& entry : fs::directory_iterator(fs::path(COMPDISP_SOURCE_DIR) / "examples/multiplanar")) {
        if (entry.path().extension() != ".json") continue;
        // Small panels keep the test fast: the example is rewritten with facet_pixels 16 / resolution /4.
        std::ifstream in(entry.path());
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        auto j = nlohmann::json::parse(text, nullptr, true, true);
        if (j.contains("facet_pixels")) j["facet_pixels"] = 16;
        if (j.contains("facets"))
            for (auto& f : j["facets"])
                if (f.contains("resolution")) f["resolution"] = {48, 27};
        j["simulate"] = {{"image_size", 48}, {"supersample", 1}};
        j["evaluate"] = {{"raskar", false}};
        if (j["viewer"].contains("track")) j["viewer"]["track"] = (entry.path().parent_path() / j["viewer"]["track"].get<std::string>()).string();
        const fs::path small = write_text(dir, entry.path().filename().string(), j.dump());
        const fs::path out = dir / ("out_" + entry.path().stem().string());
        const auto r = run_cli_gl("-q run " + small.string() + " -o " + out.string());
        EXPECT_EQ(r.code, 0) << entry.path() << ": " << r.out;
        EXPECT_TRUE(fs::exists(out / "report.html")) << entry.path();
    }
    fs::remove_all(dir);
}

TEST(MultiplanarCli, BadInputIsOneClearLine) {
    const fs::path dir = temp_dir("bad");
    const fs::path out = dir / "out";
    auto display = [&](const std::string& name, const std::string& text) { return write_text(dir, name, text).string(); };
    const std::string d1 = display("collinear.json", R"({"type": "multiplanar", "facets": [
        {"corners": [[0,0,0], [1,0,0], [2,0,0], [3,0,0]], "pixels": 16}]})");
    expect_bad_input("multiplanar --display " + d1 + " -o " + out.string(), out, {"collinear.json", "/facets/0/corners", "degenerate"});
    const std::string d2 = display("bent.json", R"({"type": "multiplanar", "facets": [
        {"corners": [[0,0,0], [1,0,0], [1,1,0.05], [0,1,0]], "pixels": 16}]})");
    expect_bad_input("multiplanar --display " + d2 + " -o " + out.string(), out, {"bent.json", "/facets/0/corners", "non-planar"});
    const std::string d3 = display("behind.json", R"({"type": "multiplanar", "facets": [
        {"corners": [[-0.2,-0.1,0], [0.2,-0.1,0], [-0.2,0.1,0]], "resolution": [32, 16]}], "viewer": {"eye": [0, 0, -1]}})");
    expect_bad_input("multiplanar --display " + d3 + " -o " + out.string(), out, {"behind.json", "/viewer/eye", "behind every facet"});
    const std::string cube = display("cube.json", kCube);
    expect_bad_input("multiplanar --display " + cube + " --eye 0.05,0.05,0.15 -o " + out.string(), out, {"--eye", "on the surface"});
    expect_bad_input("multiplanar " + (dir / "missing.obj").string() + " --display " + cube + " -o " + out.string(), out,
                     {"missing.obj", "mesh does not load"});
    const fs::path broken = write_text(dir, "broken.obj", "v 0 0 0\nv 1 0 0\nf 1 2 7\n");
    expect_bad_input("multiplanar " + broken.string() + " --display " + cube + " -o " + out.string(), out, {"broken.obj", "mesh"});
    const std::string d4 = display("rect.json", R"({"type": "multiplanar", "facets": [
        {"corners": [[0,0,0], [1,0,0], [0.2,1,0]], "resolution": [32, 16]}]})");
    expect_bad_input("multiplanar --display " + d4 + " -o " + out.string(), out, {"rect.json", "/facets/0/corners", "rectangle"});
    expect_bad_input("multiplanar --display " + cube + " --eye 1,2 -o " + out.string(), out, {"--eye", "X,Y,Z"});
    const std::string d5 = display("preset.json", R"({"type": "multiplanar", "preset": "torus"})");
    expect_bad_input("run " + d5 + " -o " + out.string(), out, {"preset.json", "/preset", "cube"});
    // An eye offset needs the tracker's orientation: not with a fixed eye, nor a track without orientations.
    const std::string d6 = display("offset.json", R"({"type": "multiplanar", "preset": "cube", "size": 0.3, "facet_pixels": 16,
        "viewer": {"eye": [0.12, 0.25, 0.9], "eye_offset": [0.03, 0, -0.08]}})");
    expect_bad_input("multiplanar --display " + d6 + " -o " + out.string(), out, {"offset.json", "/viewer/eye_offset", "[0, 0, 0]"});
    const fs::path positions = write_text(dir, "positions.csv", "0,0.12,0.25,0.9\n0.1,0.13,0.25,0.9\n");
    expect_bad_input("multiplanar --display " + d6 + " --track " + positions.string() + " -o " + out.string(), out,
                     {"offset.json", "/viewer/eye_offset", "positions.csv (sample 0"});
    fs::remove_all(dir);
}
