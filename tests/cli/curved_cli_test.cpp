// The curved CLI end to end: outputs, the evaluation criteria on a small
// sphere, a tracked path, every example, and each bad input (exit 2, one line
// naming file, field and allowed range, no output directory).
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using namespace compdisp::test_util::family_cli;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("curved", name); }
const std::string kSphere = R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}, "texture": {"width": 192, "height": 96},
  "simulate": {"image_size": 48, "mesh_segments": 64, "supersample": 1}, "viewer": {"eye": [0.1, 0.15, 0.7]}})";
}  // namespace

TEST(CurvedCli, SphereWritesTheBaseTextureAndMeetsTheCriteria) {
    const fs::path dir = temp_dir("sphere");
    const fs::path display = write_text(dir, "sphere.json", kSphere);
    const auto r = run_cli_gl("-q curved builtin:depths --display " + display.string() + " -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir / "out/signals/base_texture.png"));
    EXPECT_TRUE(fs::exists(dir / "out/perceived/viewer.exr"));
    EXPECT_TRUE(fs::exists(dir / "out/perceived/third_person.png"));
    EXPECT_TRUE(fs::exists(dir / "out/report.html"));
    const auto e = first_section_data(dir / "out")["evaluation"];
    EXPECT_LE(e["edge_deviation_max_px"].get<double>(), 1.0);
    EXPECT_GT(e["base_texture_psnr_db"].get<double>(), 28.0);
    EXPECT_GT(e["base_texture_psnr_db"].get<double>(), e["base_texture_psnr_untessellated_db"].get<double>());
    EXPECT_GT(e["triangles_after_tessellation"].get<std::size_t>(), e["patches"].get<std::size_t>());
    fs::remove_all(dir);
}

TEST(CurvedCli, TrackGivesOneBaseTexturePerFrameAndRunDispatches) {
    const fs::path dir = temp_dir("track");
    const fs::path display = write_text(dir, "sphere.json", kSphere);
    const fs::path track = write_text(dir, "track.csv", "t,x,y,z\n0,0.1,0.15,0.7\n0.1,0.12,0.15,0.7\n");
    auto r = run_cli_gl("-q curved --display " + display.string() + " --track " + track.string() + " -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir / "out/signals/frame00000/base_texture.png"));
    EXPECT_TRUE(fs::exists(dir / "out/signals/frame00001/base_texture.png"));
    r = run_cli_gl("-q run " + display.string() + " -o " + (dir / "out2").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(first_section_data(dir / "out2")["surface"].get<std::string>(), "sphere");
    fs::remove_all(dir);
}

TEST(CurvedCli, EveryExampleRuns) {
    const fs::path dir = temp_dir("examples");
    int n = 0;
    for (const auto& entry : fs::directory_iterator(fs::path(COMPDISP_SOURCE_DIR) / "examples/curved")) {
        if (entry.path().extension() != ".json") continue;
        // Small textures keep the test fast: the example is rewritten at 1/8 of its base texture size.
        std::ifstream in(entry.path());
        std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
        auto j = nlohmann::json::parse(text, nullptr, true, true);
        const int w = j.contains("texture") ? j["texture"].value("width", 1024) : 1024;
        const int h = j.contains("texture") ? j["texture"].value("height", w / 2) : w / 2;
        j["texture"] = {{"width", std::max(16, w / 8)}, {"height", std::max(16, h / 8)}};
        j["simulate"] = {{"image_size", 32}, {"supersample", 1}, {"mesh_segments", 32}};
        if (j["viewer"].contains("track")) j["viewer"]["track"] = (entry.path().parent_path() / j["viewer"]["track"].get<std::string>()).string();
        const fs::path small = write_text(dir, entry.path().filename().string(), j.dump());
        const fs::path out = dir / ("out_" + entry.path().stem().string());
        const auto r = run_cli_gl("-q run " + small.string() + " -o " + out.string());
        EXPECT_EQ(r.code, 0) << entry.path() << ": " << r.out;
        EXPECT_TRUE(fs::exists(out / "report.html")) << entry.path();
        ++n;
    }
    EXPECT_GE(n, 5);
    fs::remove_all(dir);
}

TEST(CurvedCli, BadInputIsOneClearLine) {
    const fs::path dir = temp_dir("bad");
    const fs::path out = dir / "out";
    auto display = [&](const std::string& name, const std::string& text) { return write_text(dir, name, text).string(); };
    const std::string r0 = display("r0.json", R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0}})");
    expect_bad_input("curved --display " + r0 + " -o " + out.string(), out, {"r0.json", "/surface/radius", "(0, inf]"});
    const std::string h0 = display("h0.json", R"({"type": "curved", "surface": {"shape": "cylinder", "radius": 0.2, "height": -1}, "mapping": "cylindrical"})");
    expect_bad_input("curved --display " + h0 + " -o " + out.string(), out, {"h0.json", "/surface/height", "(0, inf]"});
    const std::string spindle = display("spindle.json", R"({"type": "curved", "surface": {"shape": "torus_patch", "ring_radius": 0.1, "tube_radius": 0.2}})");
    expect_bad_input("curved --display " + spindle + " -o " + out.string(), out, {"spindle.json", "/surface/tube_radius", "< ring_radius"});
    const std::string sphere = display("sphere.json", kSphere);
    expect_bad_input("curved --display " + sphere + " --eye 0,0,0.2 -o " + out.string(), out, {"--eye", "on the surface"});
    expect_bad_input("curved --display " + sphere + " --eye 0,0,0.05 -o " + out.string(), out, {"--eye", "wrong side", "outside"});
    const std::string dome = display("dome.json", R"({"type": "curved", "surface": {"shape": "sphere", "radius": 1, "latitude_range_deg": [0, 90]},
        "mapping": "fisheye", "view": "inside", "viewer": {"eye": [0, 0.5, 3]}})");
    expect_bad_input("curved --display " + dome + " -o " + out.string(), out, {"dome.json", "/viewer/eye", "wrong side", "inside"});
    const std::string thr = display("thr.json", R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}, "tessellation": {"threshold_px": 100}})");
    expect_bad_input("curved --display " + thr + " -o " + out.string(), out, {"thr.json", "/tessellation/threshold_px", "0.1"});
    const std::string map = display("map.json", R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}, "mapping": "mercator"})");
    expect_bad_input("run " + map + " -o " + out.string(), out, {"map.json", "/mapping", "equirectangular"});
    const std::string cylfish = display("cylfish.json", R"({"type": "curved", "surface": {"shape": "cylinder", "radius": 0.2, "height": 0.3}, "mapping": "fisheye"})");
    expect_bad_input("curved --display " + cylfish + " -o " + out.string(), out, {"cylfish.json", "/mapping", "cylindrical"});
    const std::string shape = display("shape.json", R"({"type": "curved", "surface": {"shape": "cube"}})");
    expect_bad_input("curved --display " + shape + " -o " + out.string(), out, {"shape.json", "/surface/shape", "sphere"});
    expect_bad_input("curved " + (dir / "missing.obj").string() + " --display " + sphere + " -o " + out.string(), out, {"missing.obj"});
    fs::remove_all(dir);
}
