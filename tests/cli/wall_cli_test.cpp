// The wall CLI end to end: every example runs (shrunk), --compare-all runs
// every method, and each bad input is one line, exit 2, no output directory.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using namespace compdisp::test_util::family_cli;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("wall", name); }

// An example with small tiles, few objects and two frames (the geometry kept).
nlohmann::json shrunk(const fs::path& file) {
    std::ifstream in(file);
    auto j = nlohmann::json::parse(in, nullptr, true, true);
    auto& g = j["grid"];
    const double k = 48.0 / g["tile_height"].get<int>();
    g["tile_width"] = std::max(8, int(g["tile_width"].get<int>() * k));
    g["tile_height"] = 48;
    j["camera_path"]["frames"] = 2;
    if (j["scene"].contains("objects")) j["scene"]["objects"] = std::min(300, j["scene"]["objects"].get<int>());
    j["scene"]["triangles_per_object"] = 12;
    return j;
}
}  // namespace

TEST(WallCli, EveryExampleRunsAndWritesItsOutputs) {
    const fs::path dir = temp_dir("examples");
    int n = 0;
    for (const auto& entry : fs::directory_iterator(fs::path(COMPDISP_SOURCE_DIR) / "examples/wall")) {
        if (entry.path().extension() != ".json") continue;
        const fs::path small = write_text(dir, entry.path().filename().string(), shrunk(entry.path()).dump());
        const fs::path out = dir / ("out_" + entry.path().stem().string());
        const auto r = run_cli_gl("-q run " + small.string() + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << entry.path() << ": " << r.out;
        EXPECT_TRUE(fs::exists(out / "signals/frame_001/tile_c0_r0.png")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "signals/session.json")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "perceived/wall_frame_001.png")) << entry.path();
        EXPECT_TRUE(fs::exists(out / "report.html")) << entry.path();
        const auto m = first_section_data(out)["metrics"];
        EXPECT_EQ(m["frames_completed"].get<int>(), 2) << entry.path();
        // Loose: the curved row is resampled onto the canvas plane at 32 px per tile here (flat walls: WallFamily).
        EXPECT_GT(m["psnr_db_min"].get<double>(), 15.0) << entry.path();
        EXPECT_EQ(first_section_data(out)["details"]["transport"], "in-process");
        ++n;
    }
    EXPECT_GE(n, 3);
    fs::remove_all(dir);
}

TEST(WallCli, CompareAllRunsEveryMethod) {
    const fs::path dir = temp_dir("compare");
    const fs::path d = write_text(dir, "m.json", shrunk(fs::path(COMPDISP_SOURCE_DIR) / "examples/wall/monitors_2x2.json").dump());
    const auto r = run_cli_gl("-q wall -d " + d.string() + " --compare-all --eval fast -o " + (dir / "out").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto cmp = first_section_data(dir / "out")["comparison"];
    for (const char* m : {"garuda", "garuda_no_cache", "replicate", "primitive_stream"}) EXPECT_TRUE(cmp.contains(m)) << m;
    EXPECT_LT(cmp["garuda"]["metrics"]["bytes_per_frame_after_first"].get<double>(),
              cmp["garuda_no_cache"]["metrics"]["bytes_per_frame_after_first"].get<double>());
    fs::remove_all(dir);
}

TEST(WallCli, BadInputIsOneClearLine) {
    const fs::path dir = temp_dir("bad");
    const fs::path out = dir / "out";
    const std::string grid = R"({"type": "wall", "grid": {"columns": 2, "rows": 2, "tile_width": 64, "tile_height": 48, "width_m": 0.4, "height_m": 0.3)";
    const fs::path overlap = write_text(dir, "overlap.json", grid + R"(, "bezel": {"all": 0.005}}, "tiles": [{"column": 0, "row": 0, "rotate_deg": 90}]})");
    const fs::path zero = write_text(dir, "zero.json", grid + R"(, "bezel": {"all": 0.005}, "tile_width": 0}})");
    const fs::path zero_m = write_text(dir, "zero_m.json", R"({"type": "wall", "grid": {"height_m": 0}})");
    const fs::path bezel = write_text(dir, "bezel.json", grid + R"(, "bezel": {"left": 0.3, "right": 0.2}}})");
    const fs::path ranks = write_text(dir, "ranks.json", grid + R"(}, "network": {"ranks": 3}})");
    const fs::path mpi = write_text(dir, "mpi.json", grid + R"(}, "network": {"transport": "mpi"}})");
    const std::vector<BadInputCase> cases = {
        {"run " + overlap.string(), "/tiles: two tiles overlap"},
        {"run " + zero.string(), "/grid/tile_width: value out of range"},
        {"run " + zero_m.string(), "/grid/height_m: value out of range"},
        {"run " + bezel.string(), "/grid/bezel: the bezels are wider than the tile"},
        {"run " + ranks.string(), "/network/ranks: more tiles than ranks"},
        {"run " + mpi.string(), "/network/transport: mpirun missing"},
    };
    expect_bad_inputs(cases, out);
    fs::remove_all(dir);
}
