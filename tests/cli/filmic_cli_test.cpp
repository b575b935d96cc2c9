// The filmic family through the real binary: a file input with a separate
// depth file, the examples through `compdisp run`, the comparison of the
// depth-of-field methods, and the bad inputs the issue names (exit code 2,
// one line naming file and field, no output directory).
#include <gtest/gtest.h>

#include <fstream>

#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "core/image_io.h"

using namespace compdisp;
namespace fs = std::filesystem;

namespace {
using namespace compdisp::test_util::family_cli;
const std::string kExamples = std::string(COMPDISP_SOURCE_DIR) + "/examples/filmic/";
// Small built-in content and a cheap reference, so evaluated runs stay fast.
const std::string kSmall = " --set /content/width=96 --set /content/height=54 --set /content/reference_samples=16";

// An RGB EXR (no depth channel) of w x h: a ramp with a bright spot.
fs::path write_rgb(const fs::path& dir, const std::string& name, int w = 48, int h = 32) {
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.02f * float(x + c);
    img.at(w / 2, h / 2, 0) = 50.0f;
    write_exr(dir / name, img, ExrPixelType::float32);
    return dir / name;
}

// A one-channel depth EXR: 1 m on the left half, 10 m on the right.
fs::path write_depth(const fs::path& dir, const std::string& name, int w = 48, int h = 32) {
    Image z(w, h, 1);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) z.at(x, y, 0) = x < w / 2 ? 1.0f : 10.0f;
    write_exr(dir / name, z, ExrPixelType::float32);
    return dir / name;
}
}  // namespace

TEST(FilmicCli, FileWithSeparateDepthWritesCodesAndLensImage) {
    const auto dir = fresh_temp_dir();
    const auto rgb = write_rgb(dir, "shot.exr");
    write_depth(dir, "shot_depth.exr");
    const auto out = dir / "o";
    const Result r = run("filmic " + rgb.string() + " --set /content/depth_file=\"" + (dir / "shot_depth.exr").string() +
                         "\" --f-number 2 --focus 1 --set /motion/enabled=false --set /output/stage_images=true -o " +
                         out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    const CodeImage codes = read_codes(out / "signals" / "filmic.png");
    EXPECT_EQ(codes.width(), 48);
    EXPECT_TRUE(fs::exists(out / "signals" / "stages" / "01_depth_of_field.png"));
    EXPECT_TRUE(fs::exists(out / "perceived" / "optical.exr"));
    const auto data = first_section_data(out);
    EXPECT_TRUE(data["metrics"].contains("dof_energy_ratio"));
    EXPECT_FALSE(data["metrics"].contains("dof_psnr_db"));  // no ground truth for a file
    EXPECT_TRUE(data["content"]["has_depth"].get<bool>());
}

TEST(FilmicCli, FileMotionVectorsDriveTheMotionBlur) {
    // A bright vertical bar moving 16 px per frame (motion.u) at 24 fps, 360°:
    // the stage smears it along x over about 16 px, and not along y.
    const auto dir = fresh_temp_dir();
    const fs::path bar = dir / "bar.exr";
    ChannelImage f;
    f.width = 64, f.height = 32;
    f.names = {"R", "G", "B", "Z", "motion.u", "motion.v"};
    f.values.assign(std::size_t(64 * 32) * 6, 0.0f);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) {
            float* v = &f.values[(std::size_t(y) * 64 + std::size_t(x)) * 6];
            const bool bar = x >= 30 && x < 34;
            v[0] = v[1] = v[2] = bar ? 1.0f : 0.05f;
            v[3] = bar ? 2.0f : 10.0f;
            v[4] = bar ? 16.0f : 0.0f;
        }
    write_channels(bar, f);
    const auto out = dir / "o";
    const Result r = run("filmic " + bar.string() + " --look none --set /motion/enabled=true "
                         "--set /motion/shutter_angle_deg=360 --set /output/stage_images=true -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_TRUE(fs::exists(out / "signals" / "stages" / "01_motion_blur.png"));
    const CodeImage codes = read_codes(out / "signals" / "filmic.png");
    // Input codes: the background 0.05 -> sRGB 63; the bar 255. Blurred: the bar's
    // light spreads over ±8 px, so 6 px beside it is brighter than the background
    // and the bar's centre darker than before; far away nothing changes.
    EXPECT_GT(codes.at(26, 16, 1), 70);
    EXPECT_GT(codes.at(38, 16, 1), 70);
    EXPECT_LT(codes.at(31, 16, 1), 250);
    EXPECT_EQ(codes.at(2, 16, 1), 63);
    EXPECT_EQ(codes.at(26, 4, 1), codes.at(26, 28, 1));  // the same along y
    EXPECT_NEAR(first_section_data(out)["details"]["motion"]["exposure_s"].get<double>(), 1.0 / 24.0, 1e-12);
}

TEST(FilmicCli, CompareAllRanksRejectionAboveTheNaiveBlur) {
    const auto dir = fresh_temp_dir();
    const auto out = dir / "o";
    const Result r = run("filmic --compare-all --eval fast --set /camera/focal_length_mm=85 --f-number 1.4" + kSmall +
                         " -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    for (const char* m : {"gather", "gaussian", "pinhole"})
        EXPECT_TRUE(fs::exists(out / "signals" / "compare" / m / "filmic.png")) << m;
    const auto cmp = report(out)["sections"][0]["data"]["comparison"];
    const double gather = cmp["gather"]["metrics"]["dof_psnr_db"], gauss = cmp["gaussian"]["metrics"]["dof_psnr_db"],
                 pinhole = cmp["pinhole"]["metrics"]["dof_psnr_db"];
    EXPECT_GT(gather, gauss);
    EXPECT_GT(gauss, pinhole);
}

TEST(FilmicCli, ExamplesRunThroughRun) {
    const auto dir = fresh_temp_dir();
    for (const char* name : {"film_35mm_24fps", "game_default", "portrait_shallow_focus", "night_flares", "motion_24fps"}) {
        const auto out = dir / name;
        const Result r = run("run " + kExamples + name + ".json --eval fast" + kSmall + " -o " + out.string());
        ASSERT_EQ(r.code, 0) << name << ": " << r.out;
        EXPECT_TRUE(fs::exists(out / "signals" / "filmic.png")) << name;
        const auto metrics = first_section_data(out)["metrics"];
        EXPECT_GT(metrics["dof_psnr_db"].get<double>(), 10.0) << name;
        // Every example has motion blur on against the built-in camera truck.
        EXPECT_GE(metrics["motion_psnr_db"].get<double>(), metrics["motion_psnr_db_none"].get<double>()) << name;
    }
}

TEST(FilmicCli, BadInputsAreOneClearLine) {
    const auto dir = fresh_temp_dir();
    const auto rgb = write_rgb(dir, "rgb.exr");
    write_depth(dir, "depth.exr");
    write_rgb(dir, "motion_small.exr", 24, 16);
    write_text(dir, "bad.cube", "TITLE \"broken\"\nLUT_3D_SIZE 2\n0 0 0\n1 0 0\n0 1 zero\n");
    write_text(dir, "lut_look.json", R"({"type": "filmic", "grade": {"lut": "bad.cube"}})");
    const auto out = dir / "o";
    const std::string depth = " --set /content/depth_file=\"" + (dir / "depth.exr").string() + "\"";
    // Depth of field on, and no depth in the file.
    expect_bad_input("-q filmic " + rgb.string() + " -o " + out.string(), out,
                     {"rgb.exr: depth channel: depth of field needs depth; allowed: a depth channel (Z, depth.Z, "
                      "ViewLayer.Depth.Z) or /content/depth_file",
                      "found: channels R, G, B"});
    // Motion vectors of another size than the colour.
    expect_bad_input("-q filmic " + rgb.string() + depth + " --set /content/motion_file=\"" +
                         (dir / "motion_small.exr").string() + "\" -o " + out.string(),
                     out, {"motion_small.exr: size: motion vectors of another size; allowed: 48x32 (the colour's); found: 24x16"});
    // Motion blur on (film_35mm) with depth but no motion vectors in the file.
    expect_bad_input("-q filmic " + rgb.string() + depth + " -o " + out.string(), out,
                     {"rgb.exr: motion vectors: motion blur needs motion vectors; allowed: two motion channels "
                      "(motion.u/v, forward.u/v, ViewLayer.Vector.X/Y) or /content/motion_file; or /motion/enabled false",
                      "found: channels R, G, B"});
    // A shutter angle outside (0, 360], a frame rate that is no camera cadence, an even sample count.
    expect_bad_input("-q filmic --set /motion/shutter_angle_deg=0 -o " + out.string(), out,
                     {"/motion/shutter_angle_deg: value out of range; allowed: (0, 360]; found: 0"});
    expect_bad_input("-q filmic --set /motion/shutter_angle_deg=361 -o " + out.string(), out,
                     {"/motion/shutter_angle_deg: value out of range; allowed: (0, 360]; found: 361"});
    expect_bad_input("-q filmic --set /motion/fps=23 -o " + out.string(), out,
                     {"/motion/fps: not a camera cadence; allowed: one of 24, 25, 30, 48, 60; found: 23"});
    expect_bad_input("-q filmic --set /motion/samples=16 -o " + out.string(), out,
                     {"/motion/samples: the centre sample needs an odd count; allowed: an odd number in [3, 255]; found: 16"});
    // An f-number of zero or below, through the flag and through --set.
    expect_bad_input("-q filmic --f-number 0 -o " + out.string(), out,
                     {"(--set /camera/f_number): /camera/f_number: value out of range; allowed: (0, 256]; found: 0"});
    expect_bad_input("-q filmic --set /camera/f_number=-1.4 -o " + out.string(), out,
                     {"/camera/f_number: value out of range; allowed: (0, 256]; found: -1.4"});
    // A malformed .cube LUT: the file and the line.
    expect_bad_input("-q run " + (dir / "lut_look.json").string() + " -o " + out.string(), out,
                     {"bad.cube: line 5: bad triple; allowed: three finite numbers; found: \"0 1 zero\""});
    // A look preset that does not exist.
    expect_bad_input("-q filmic --look vhs -o " + out.string(), out, {"/look: unknown value; allowed: one of film_35mm"});
}
