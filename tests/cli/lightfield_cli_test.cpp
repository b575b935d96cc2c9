// The lightfield family through the real binary: synth, every display example,
// compdisp run, --compare-all, and every bad input the issue names (exit code 2,
// a message naming file and field, no output directory).
#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "../core/test_util.h"
#include "cli_util.h"
#include "core/image_io.h"

using namespace compdisp;
using compdisp::test_util::contains;
using compdisp::test_util::fresh_temp_dir;
using compdisp::test_util::run_cli;
using compdisp::test_util::write_bytes;
namespace fs = std::filesystem;

namespace {
using Result = compdisp::test_util::CliResult;
Result run(const std::string& args) { return run_cli("-q " + args); }
nlohmann::json report(const fs::path& dir) { return nlohmann::json::parse(compdisp::test_util::read_bytes(dir / "report.json")); }
const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/lightfield/";

// A small scene (3x3 views of 40x30 pixels at the examples' 0.5 mm pitch).
fs::path small_lightfield(const fs::path& dir) {
    write_bytes(dir / "scene.json", R"({"type": "lightfield_scene", "views": [3, 3], "resolution": [40, 30],
      "pitch_mm": 0.5, "fov_deg": 10, "supersample": 1,
      "planes": [{"depth_mm": -6, "size_mm": [12, 10], "texture": "noise", "period_mm": 1.5},
                 {"depth_mm": 4, "center_mm": [3, 2], "size_mm": [6, 5], "texture": "checker", "period_mm": 1}]})");
    const Result r = run("lightfield synth " + (dir / "scene.json").string() + " -o " + (dir / "lf").string());
    EXPECT_EQ(r.code, 0) << r.out;
    return dir / "lf";
}

void expect_bad(const std::string& args, const fs::path& out, const std::vector<std::string>& parts) {
    const Result r = run(args + " -o " + out.string());
    EXPECT_EQ(r.code, 2) << args << "\n" << r.out;
    for (const auto& p : parts) EXPECT_TRUE(contains(r.out, p)) << "missing '" << p << "' in: " << r.out;
    EXPECT_FALSE(fs::exists(out)) << "partial output for " << args;
    // One line of error.
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
}

void write_view(const fs::path& dir, const std::string& name, int w, int h) {
    fs::create_directories(dir);
    write_png(dir / name, Image(w, h, 3, 0.5f), 8);
}
}  // namespace

TEST(LightfieldCli, SynthWritesAGridOfViewsAndManifest) {
    const auto dir = fresh_temp_dir();
    const Result r = run("lightfield synth " + kExamples + "scene_three_planes.json -o " + (dir / "lf").string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (int row = 0; row < 5; ++row)
        for (int col = 0; col < 5; ++col) {
            const auto f = dir / "lf" / fmt::format("view_{:02}_{:02}.png", row, col);
            ASSERT_TRUE(fs::exists(f)) << f;
        }
    EXPECT_EQ(probe_image(dir / "lf" / "view_02_02.png").width, 96);
    EXPECT_TRUE(fs::exists(dir / "lf" / "lightfield.json"));
    EXPECT_TRUE(fs::exists(dir / "lf" / "scene.json"));
    EXPECT_FALSE(fs::exists(dir / "lf" / "signals"));
    // The views differ (parallax) and the central one is not flat.
    EXPECT_NE(compdisp::test_util::read_bytes(dir / "lf" / "view_00_00.png"),
              compdisp::test_util::read_bytes(dir / "lf" / "view_04_04.png"));
}

TEST(LightfieldCli, EveryDisplayExampleRuns) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    struct Case { std::string file; int layers, frames; double min_psnr; };
    const std::vector<Case> cases = {{"layered3d.json", 5, 1, 17},      {"layered3d_projected_gradient.json", 4, 1, 17},
                                     {"polarization.json", 3, 1, 17},   {"hr3d.json", 2, 3, 17},
                                     {"tensor.json", 3, 3, 17},         {"tensor_directional.json", 3, 3, 17},
                                     {"parallax_barrier.json", 2, 1, 10},
                                     {"lenslet.json", 1, 1, 8}};
    for (const auto& c : cases) {
        const auto out = dir / ("o_" + c.file);
        const Result r = run("lightfield " + lf.string() + " --display " + kExamples + c.file + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << c.file << "\n" << r.out;
        for (int m = 0; m < c.frames; ++m)
            for (int k = 0; k < c.layers; ++k) {
                const auto f = out / "signals" / fmt::format("layer{}_frame{}.png", k, m);
                ASSERT_TRUE(fs::exists(f)) << f;
                const CodeImage codes = read_codes(f);
                EXPECT_EQ(codes.bits(), 8);
                EXPECT_EQ(codes.width(), 40);
            }
        EXPECT_FALSE(fs::exists(out / "signals" / fmt::format("layer{}_frame0.png", c.layers)));
        // The directional backlight: one tile image per frame, 4 x 4 tiles of 10 x 7 cells.
        const bool directional = c.file == "tensor_directional.json";
        for (int m = 0; m < c.frames; ++m) {
            const auto f = out / "signals" / fmt::format("backlight_frame{}.png", m);
            ASSERT_EQ(fs::exists(f), directional) << f;
            if (!directional) continue;
            const CodeImage codes = read_codes(f);
            EXPECT_EQ(codes.bits(), 8);
            EXPECT_EQ(codes.width(), 40);
            EXPECT_EQ(codes.height(), 28);
        }
        EXPECT_TRUE(fs::exists(out / "perceived" / "view_01_01.exr"));
        EXPECT_TRUE(fs::exists(out / "perceived" / "novel_beyond_right.png"));
        EXPECT_TRUE(fs::exists(out / "report.html"));
        const auto doc = report(out);
        const auto& data = doc["sections"][0]["data"];
        EXPECT_GT(data["metrics"]["psnr"].get<double>(), c.min_psnr) << c.file;
        EXPECT_EQ(data["view_psnr"].size(), 9u);
        EXPECT_EQ(data["signals"].size(), std::size_t(c.layers * c.frames + (directional ? c.frames : 0))) << c.file;
        if (directional) {
            EXPECT_EQ(data["signals"].back(), "signals/backlight_frame2.png");
        }
        // The scene beside the light field is the reference of the untrained views.
        EXPECT_EQ(data["novel_views"]["between"]["reference"], "scene rendered in this direction");
    }
    // The Layered 3D example measures the depth-of-field curve: stripes far from the
    // stack keep less resolution than stripes inside it.
    {
        const auto l3d = report(dir / "o_layered3d.json");
        const auto& dof = l3d["sections"][0]["data"]["dof_curve"];
        const auto& cut = dof["cutoff_cycles_per_mm"];
        ASSERT_EQ(cut.size(), 9u);
        EXPECT_GT(cut[4].get<double>(), cut[0].get<double>());
        EXPECT_GT(cut[4].get<double>(), cut[8].get<double>());
        EXPECT_GE(cut[3].get<double>(), cut[1].get<double>());
        EXPECT_GT(dof["transfer"][4][0].get<double>(), 0.9);  // coarse stripes on the display plane: kept
    }
    // The solver examples keep a PSNR history that rises.
    const auto doc = report(dir / "o_tensor.json");
    const auto& h = doc["sections"][0]["data"]["psnr_per_iteration"];
    ASSERT_EQ(h.size(), 51u);
    EXPECT_GT(h.back().get<double>(), h.front().get<double>() + 5);
}

TEST(LightfieldCli, RunDispatchesAndCompareAll) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    const Result r = run("run " + kExamples + "hr3d.json " + lf.string() + " -o " + (dir / "r").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir / "r" / "signals" / "layer1_frame2.png"));
    write_bytes(dir / "quick.json", R"({"type": "lightfield", "layers": {"pitch_mm": 0.5}, "solver": {"iterations": 3}})");
    const Result c = run("lightfield " + lf.string() + " --display " + (dir / "quick.json").string() + " --compare-all -o " +
                         (dir / "c").string());
    ASSERT_EQ(c.code, 0) << c.out;
    const auto doc = report(dir / "c");
    const auto& cmp = doc["sections"][0]["data"]["compare"];
    for (const char* k : {"layered3d_2", "layered3d_3", "layered3d_5", "polarization_3", "hr3d_rank3", "hr3d_rank6",
                          "hr3d_rank9", "tensor_3x3", "tensor_3x3_directional", "parallax_barrier_8", "lenslet_8"})
        EXPECT_TRUE(cmp.contains(k)) << k;
    EXPECT_NEAR(cmp["parallax_barrier_8"]["metrics"]["brightness_beta"].get<double>(), 0.125, 1e-12);
    EXPECT_TRUE(fs::exists(dir / "c" / "signals" / "compare" / "tensor_3x3" / "layer2_frame2.png"));
    EXPECT_TRUE(fs::exists(dir / "c" / "signals" / "compare" / "tensor_3x3_directional" / "backlight_frame2.png"));
}

TEST(LightfieldCli, ViewsOfDifferentSizes) {
    const auto dir = fresh_temp_dir();
    write_view(dir / "lf", "view_00_00.png", 16, 12);
    write_view(dir / "lf", "view_00_01.png", 17, 12);
    expect_bad("lightfield " + (dir / "lf").string() + " --display " + kExamples + "layered3d.json", dir / "o",
               {"view_00_01.png", "size"});
}

TEST(LightfieldCli, MissingViewInTheGrid) {
    const auto dir = fresh_temp_dir();
    for (const char* n : {"view_00_00.png", "view_00_01.png", "view_01_00.png"}) write_view(dir / "lf", n, 16, 12);
    expect_bad("lightfield " + (dir / "lf").string() + " --display " + kExamples + "layered3d.json", dir / "o",
               {"view (1, 1)", "missing", "2x2 grid"});
}

TEST(LightfieldCli, LayersDeeperThanTheFieldOfViewCanSample) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    write_bytes(dir / "deep.json", R"({"type": "lightfield", "layers": {"depths_mm": [-200, 0, 200], "pitch_mm": 0.5}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "deep.json").string(), dir / "o",
               {"deep.json", "/layers/depths_mm", "deeper than the field of view"});
}

TEST(LightfieldCli, ZeroLayersOrFrames) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    write_bytes(dir / "zero_layers.json", R"({"type": "lightfield", "layers": {"count": 0, "pitch_mm": 0.5}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "zero_layers.json").string(), dir / "o",
               {"zero_layers.json", "/layers/count", "[1, 16]"});
    write_bytes(dir / "no_depths.json", R"({"type": "lightfield", "layers": {"depths_mm": [], "pitch_mm": 0.5}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "no_depths.json").string(), dir / "o",
               {"no_depths.json", "/layers/depths_mm"});
    write_bytes(dir / "zero_frames.json", R"({"type": "lightfield", "method": "tensor", "frames": 0, "layers": {"pitch_mm": 0.5}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "zero_frames.json").string(), dir / "o",
               {"zero_frames.json", "/frames", "[1, 64]"});
}

TEST(LightfieldCli, NonPositivePitch) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    for (const char* pitch : {"0", "-0.5"}) {
        write_bytes(dir / "pitch.json", std::string(R"({"type": "lightfield", "layers": {"pitch_mm": )") + pitch + "}}");
        expect_bad("lightfield " + lf.string() + " --display " + (dir / "pitch.json").string(), dir / "o",
                   {"pitch.json", "/layers/pitch_mm", "(0, inf]"});
    }
    write_bytes(dir / "scene_pitch.json", R"({"type": "lightfield_scene", "pitch_mm": 0})");
    expect_bad("lightfield synth " + (dir / "scene_pitch.json").string(), dir / "o", {"scene_pitch.json", "/pitch_mm"});
}

TEST(LightfieldCli, DisplayAndLightFieldMismatch) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    write_bytes(dir / "views.json", R"({"type": "lightfield", "views": [7, 7], "layers": {"pitch_mm": 0.5}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "views.json").string(), dir / "o",
               {"views.json", "/views", "[3, 3]"});
    write_bytes(dir / "res.json", R"({"type": "lightfield", "layers": {"pitch_mm": 0.5, "resolution": [64, 48]}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "res.json").string(), dir / "o",
               {"res.json", "/layers/resolution", "[40, 30]"});
    write_bytes(dir / "typo.json", R"({"type": "lightfield", "layers": {"pitch_mm": 0.5, "bitz": 8}})");
    expect_bad("lightfield " + lf.string() + " --display " + (dir / "typo.json").string(), dir / "o",
               {"typo.json", "/layers/bitz", "unknown key"});
}

// The directional backlight is solved, not ignored: a pattern per frame that is
// not the uniform one, and a different result from the uniform display.
TEST(LightfieldCli, DirectionalBacklightIsSolvedNotIgnored) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    const std::string stack = R"("type": "lightfield", "method": "tensor", "frames": 2, "solver": {"iterations": 20},
      "layers": {"count": 3, "thickness_mm": 6, "pitch_mm": 0.5})";
    write_bytes(dir / "dir.json", "{" + stack + R"(, "backlight": {"type": "directional", "angular_samples": 3}})");
    write_bytes(dir / "uni.json", "{" + stack + "}");
    const Result r = run("lightfield " + lf.string() + " --display " + (dir / "dir.json").string() + " -o " +
                         (dir / "d").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const Result u = run("lightfield " + lf.string() + " --display " + (dir / "uni.json").string() + " -o " +
                         (dir / "u").string());
    ASSERT_EQ(u.code, 0) << u.out;
    for (int m = 0; m < 2; ++m) {
        const CodeImage codes = read_codes(dir / "d" / "signals" / fmt::format("backlight_frame{}.png", m));
        EXPECT_EQ(codes.width(), 39);  // 3 tiles of 13 cells over 40 pixels
        EXPECT_EQ(codes.height(), 30);
        int lo = 1 << 16, hi = -1;
        for (int y = 0; y < codes.height(); ++y)
            for (int x = 0; x < codes.width(); ++x) lo = std::min(lo, int(codes.at(x, y, 1))), hi = std::max(hi, int(codes.at(x, y, 1)));
        EXPECT_GT(hi - lo, 20) << "frame " << m;
    }
    EXPECT_FALSE(fs::exists(dir / "u" / "signals" / "backlight_frame0.png"));
    const double pd = report(dir / "d")["sections"][0]["data"]["metrics"]["psnr"].get<double>();
    const double pu = report(dir / "u")["sections"][0]["data"]["metrics"]["psnr"].get<double>();
    EXPECT_NE(pd, pu);
    EXPECT_GT(pd, pu - 0.5);
}

TEST(LightfieldCli, DirectionalBacklightCellsLargerThanTheLayers) {
    const auto dir = fresh_temp_dir();
    for (const char* n : {"view_00_00.png", "view_00_01.png", "view_01_00.png", "view_01_01.png"})
        write_view(dir / "lf", n, 12, 10);
    write_bytes(dir / "dir.json", R"({"type": "lightfield", "method": "tensor", "layers": {"pitch_mm": 0.5},
      "backlight": {"type": "directional", "angular_samples": 12}})");
    expect_bad("lightfield " + (dir / "lf").string() + " --display " + (dir / "dir.json").string(), dir / "o",
               {"dir.json", "/backlight/angular_samples", "2 to 10", "found: 12"});
    write_bytes(dir / "dir20.json", R"({"type": "lightfield", "method": "tensor", "layers": {"pitch_mm": 0.5},
      "backlight": {"type": "directional", "angular_samples": 20}})");
    expect_bad("lightfield " + (dir / "lf").string() + " --display " + (dir / "dir20.json").string(), dir / "o",
               {"dir20.json", "/backlight/angular_samples", "16"});
    write_bytes(dir / "hr.json", R"({"type": "lightfield", "method": "hr3d", "layers": {"pitch_mm": 0.5},
      "backlight": {"type": "directional", "angular_samples": 4}})");
    expect_bad("lightfield " + (dir / "lf").string() + " --display " + (dir / "hr.json").string(), dir / "o",
               {"hr.json", "/backlight/type", "tensor display mode"});
}

// --eval none: the layer patterns only (no simulation, no views, no metrics),
// and a report with what the solve did.
TEST(LightfieldCli, EvalNoneWritesTheLayersOnly) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    const auto out = dir / "none";
    const Result r = run("lightfield " + lf.string() + " -d " + kExamples + "layered3d.json --eval none -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (int k = 0; k < 5; ++k) EXPECT_TRUE(fs::exists(out / "signals" / fmt::format("layer{}_frame0.png", k)));
    EXPECT_TRUE(fs::is_empty(out / "perceived"));
    const auto doc = report(out);
    const auto& data = doc["sections"][0]["data"];
    EXPECT_EQ(data["eval"], "none");
    EXPECT_FALSE(data.contains("metrics"));
    EXPECT_FALSE(data.contains("dof_curve"));  // extra solves: --eval full only
    EXPECT_EQ(data["iterations"], 15);
    EXPECT_EQ(data["signals"].size(), 5u);
    EXPECT_GT(data["memory"]["solver_buffers_bytes"].get<double>(), 0.0);
    EXPECT_EQ(data["timing_ms"]["layered3d"]["simulate"], 0.0);
}

// -m swaps the method for its defaults on the description's panel; fast skips FLIP.
TEST(LightfieldCli, MethodFlagAndFastEval) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    const Result r = run("lightfield " + lf.string() + " -d " + kExamples + "layered3d.json -m hr3d --eval fast -o " +
                         (dir / "m").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(fs::exists(dir / "m" / "signals" / "layer1_frame2.png"));  // 2 layers x 3 frames
    EXPECT_FALSE(fs::exists(dir / "m" / "signals" / "layer2_frame0.png"));
    const auto doc = report(dir / "m");
    const auto& m = doc["sections"][0]["data"]["metrics"];
    EXPECT_TRUE(m.contains("psnr"));
    EXPECT_FALSE(m.contains("flip_central"));
    EXPECT_EQ(doc["sections"][0]["data"]["display"]["method"], "hr3d");
}

// layers.pad_px: layer PNGs of the padded size, every ray of every view scored.
TEST(LightfieldCli, PaddedLayers) {
    const auto dir = fresh_temp_dir();
    const auto lf = small_lightfield(dir);
    write_bytes(dir / "pad.json", R"({"type": "lightfield", "layers": {"count": 3, "pitch_mm": 0.5, "pad_px": 4}})");
    const Result r = run("lightfield " + lf.string() + " -d " + (dir / "pad.json").string() + " -o " + (dir / "p").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const CodeImage codes = read_codes(dir / "p" / "signals" / "layer0_frame0.png");
    EXPECT_EQ(codes.width(), 48);
    EXPECT_EQ(codes.height(), 38);
    EXPECT_EQ(probe_image(dir / "p" / "perceived" / "view_00_00.png").width, 40);
    write_bytes(dir / "pad_barrier.json",
                R"({"type": "lightfield", "method": "parallax_barrier", "layers": {"pitch_mm": 0.5, "pad_px": 2}})");
    expect_bad("lightfield " + lf.string() + " -d " + (dir / "pad_barrier.json").string(), dir / "o",
               {"pad_barrier.json", "/layers/pad_px"});
}
