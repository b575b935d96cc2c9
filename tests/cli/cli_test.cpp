// Runs the real compdisp binary: every user-facing error must be one clear
// message (file, field, allowed range), exit code 2, and leave no output behind.
#include <gtest/gtest.h>

#include <cstdio>
#include <limits>

#include <nlohmann/json.hpp>

#include "../core/crafted_files.h"
#include "../core/test_util.h"
#include "cli_util.h"
#include "core/color.h"
#include "core/image_io.h"
#include "core/test_patterns.h"

using namespace compdisp;
using compdisp::test_util::count_files;
using compdisp::test_util::fresh_temp_dir;
using compdisp::test_util::write_bytes;
namespace fs = std::filesystem;

namespace {
using Result = compdisp::test_util::CliResult;
using compdisp::test_util::contains;
using compdisp::test_util::run_cli;
Result run(const std::string& args) { return run_cli(args); }

fs::path write_scene_png(const fs::path& dir, const std::string& name, float noise = 0.0f) {
    Image img = from_linear(smooth_scene_image(64, 48), Encoding::srgb);
    if (noise > 0) img = add_uniform_noise(img, noise, 5);
    write_png(dir / name, img, 8);
    return dir / name;
}
}  // namespace

TEST(Cli, VersionAndHelp) {
    const Result v = run("--version");
    EXPECT_EQ(v.code, 0);
    EXPECT_TRUE(contains(v.out, "compdisp 0.1.0")) << v.out;
    const Result h = run("--help");
    EXPECT_EQ(h.code, 0);
    for (const char* sub : {"info", "compare", "run", "demo"}) EXPECT_TRUE(contains(h.out, sub)) << sub;
    const Result ch = run("compare --help");
    EXPECT_EQ(ch.code, 0);
    EXPECT_TRUE(contains(ch.out, "--error-map"));
    EXPECT_TRUE(contains(ch.out, "--ppd"));
    EXPECT_NE(run("").code, 0);                      // a subcommand is required
    EXPECT_NE(run("no-such-command").code, 0);
}

// Issue 20: EXRs whose dataWindow claims gigapixels ended `compdisp info` with
// "internal error: std::bad_alloc" after allocating 1.7 GB. Now one line names
// the file and the claimed size, exit code 2; the limit moves with its variable.
TEST(Cli, InfoOnAnImageClaimingAHugeSizeGivesOneLineNotBadAlloc) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "huge.exr", compdisp::test_util::exr_claiming(dir, 1u << 16, 1u << 16));
    const Result r = run("info " + (dir / "huge.exr").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "huge.exr: size 65536x65536x3: size over the limit")) << r.out;
    EXPECT_TRUE(contains(r.out, "found: 12884901888 values")) << r.out;
    EXPECT_FALSE(contains(r.out, "bad_alloc")) << r.out;
    EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    const Result bad = run_cli("info " + (dir / "huge.exr").string(), "COMPDISP_MAX_IMAGE_VALUES=many ");
    EXPECT_EQ(bad.code, 2) << bad.out;
    EXPECT_TRUE(contains(bad.out, "COMPDISP_MAX_IMAGE_VALUES: bad limit in the environment")) << bad.out;
}

TEST(Cli, InfoDescribesImagesAndLightFields) {
    const auto dir = fresh_temp_dir();
    const auto png = write_scene_png(dir, "a.png");
    const Result r = run("info " + png.string());
    EXPECT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(contains(r.out, "64x48, 3 channels")) << r.out;
    EXPECT_TRUE(contains(r.out, "NaN 0")) << r.out;
    Image nan(4, 4, 1, 1.0f);
    nan.at(0, 0, 0) = std::numeric_limits<float>::quiet_NaN();
    write_exr(dir / "nan.exr", nan, ExrPixelType::float32);
    const Result j = run("info --json " + (dir / "nan.exr").string());
    ASSERT_EQ(j.code, 0) << j.out;
    const auto doc = nlohmann::json::parse(j.out);
    EXPECT_EQ(doc[0]["stats"]["nan"], 1);
    EXPECT_EQ(doc[0]["sample"], "float32");
    fs::create_directories(dir / "lf");
    for (int r2 = 0; r2 < 2; ++r2)
        for (int c = 0; c < 2; ++c) write_scene_png(dir / "lf", fmt::format("view_{:02}_{:02}.png", r2, c));
    const Result l = run("info " + (dir / "lf").string());
    EXPECT_EQ(l.code, 0) << l.out;
    EXPECT_TRUE(contains(l.out, "light field 2x2 views of 64x48")) << l.out;
}

TEST(Cli, CompareReportsMetricsAndWritesErrorMap) {
    const auto dir = fresh_temp_dir();
    const auto a = write_scene_png(dir, "a.png"), b = write_scene_png(dir, "b.png", 0.05f);
    const Result same = run("compare " + a.string() + " " + a.string() + " --metrics psnr,ssim");
    EXPECT_EQ(same.code, 0) << same.out;
    EXPECT_TRUE(contains(same.out, "inf (identical)")) << same.out;
    const Result r = run("compare " + a.string() + " " + b.string() +
                         " --metrics psnr,ssim,flip,pu21_psnr,pu21-ssim,jnd --ppd 40 --peak 300 --json --error-map " +
                         (dir / "err.png").string());
    ASSERT_EQ(r.code, 0) << r.out;
    const auto doc = nlohmann::json::parse(r.out);
    EXPECT_GT(doc["metrics"]["psnr"].get<double>(), 20);
    EXPECT_LT(doc["metrics"]["ssim"].get<double>(), 1.0);
    EXPECT_GT(doc["metrics"]["flip"].get<double>(), 0.0);
    EXPECT_GT(doc["metrics"]["jnd"].get<double>(), 0.0);
    EXPECT_EQ(doc["peak_nits"], 300.0);
    EXPECT_EQ(probe_image(dir / "err.png").width, 64);
}

TEST(Cli, BadInputsGiveOneClearErrorAndExitTwo) {
    const auto dir = fresh_temp_dir();
    const auto a = write_scene_png(dir, "a.png");
    write_bytes(dir / "corrupt.png", std::string("\x89PNG\r\n\x1a\n", 8) + std::string(100, 'x'));
    Image hdr = smooth_scene_image(64, 64);
    write_exr(dir / "full.exr", hdr, ExrPixelType::float32);
    const std::string exr = compdisp::test_util::read_bytes(dir / "full.exr");
    write_bytes(dir / "truncated.exr", exr.substr(0, exr.size() / 2));
    Image nan(64, 48, 3, 0.5f);
    nan.at(3, 4, 0) = std::numeric_limits<float>::quiet_NaN();
    write_exr(dir / "nan.exr", nan, ExrPixelType::float32);
    Image small(32, 32, 3, 0.5f, Encoding::srgb);
    write_png(dir / "small.png", small, 8);

    struct Case { std::string args, must_contain; };
    const std::vector<Case> cases = {
        {"compare " + a.string() + " " + (dir / "missing.png").string(), "missing.png: no such file"},
        {"compare " + a.string() + " " + (dir / "corrupt.png").string(), "corrupt.png: cannot read image"},
        {"info " + (dir / "truncated.exr").string(), "truncated.exr: cannot read image"},
        {"compare " + (dir / "nan.exr").string() + " " + (dir / "nan.exr").string(),
         "nan.exr: pixel (3, 4) channel 0: image contains a non-finite value; allowed: finite values; found: NaN"},
        {"compare " + a.string() + " " + (dir / "small.png").string(), "small.png: size: image size or channel count differs; allowed: 64x48x3"},
        {"compare " + a.string() + " " + a.string() + " --metrics bogus", "--metrics: unknown metric; allowed: psnr, ssim, flip"},
        {"compare " + a.string() + " " + a.string() + " --error-map " + (dir / "e.jpg").string(), "allowed: .png (colour map) or .exr"},
    };
    for (const auto& c : cases) {
        const Result r = run(c.args);
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.out;
        EXPECT_TRUE(contains(r.out, "compdisp: error: " )) << r.out;
        EXPECT_TRUE(contains(r.out, c.must_contain)) << "expected: " << c.must_contain << "\ngot: " << r.out;
        // One message: a single line.
        EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
    }
    EXPECT_FALSE(fs::exists(dir / "e.jpg"));
}

TEST(Cli, RunRejectsBadDisplayDescriptionsWithoutOutput) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "broken.json", "{ \"type\": \"bitdepth\", ");
    write_bytes(dir / "untyped.json", "{ \"panel\": {} }");
    write_bytes(dir / "alien.json", "// comment\n{ \"type\": \"hologram\" }");
    struct Case { std::string file, must_contain; };
    const std::vector<Case> cases = {
        {"broken.json", "broken.json: invalid JSON: parse error at line 1"},
        {"untyped.json", "untyped.json: /type: required key is missing"},
        {"alien.json", "alien.json: /type: unknown display type; allowed: "},
        {"nothere.json", "nothere.json: no such file"},
    };
    for (const auto& c : cases) {
        const Result r = run("run " + (dir / c.file).string() + " -o " + (dir / "out").string());
        EXPECT_EQ(r.code, 2) << r.out;
        EXPECT_TRUE(contains(r.out, c.must_contain)) << "expected: " << c.must_contain << "\ngot: " << r.out;
        EXPECT_FALSE(fs::exists(dir / "out"));
    }
}

TEST(Cli, OutputDirectoryRules) {
    const auto dir = fresh_temp_dir();
    write_bytes(dir / "a_file", "x");
    const Result under_file = run("demo --quick -o " + (dir / "a_file" / "out").string());
    EXPECT_EQ(under_file.code, 2) << under_file.out;
    EXPECT_TRUE(contains(under_file.out, "a_file is not a directory")) << under_file.out;
    const Result unwritable = run("demo --quick -o /proc/compdisp_cannot_write_here");
    EXPECT_EQ(unwritable.code, 2) << unwritable.out;
    EXPECT_TRUE(contains(unwritable.out, "cannot create output directory")) << unwritable.out;
    fs::create_directories(dir / "full");
    write_bytes(dir / "full" / "keep.txt", "mine");
    const Result full = run("demo --quick -o " + (dir / "full").string());
    EXPECT_EQ(full.code, 2);
    EXPECT_TRUE(contains(full.out, "refusing to write into a non-empty output directory")) << full.out;
    EXPECT_TRUE(fs::exists(dir / "full" / "keep.txt"));
    EXPECT_EQ(count_files(dir / "full"), 1);
    const Result bad_only = run("demo --quick --only nothing -o " + (dir / "x").string());
    EXPECT_EQ(bad_only.code, 2);
    EXPECT_TRUE(contains(bad_only.out, "--only: unknown demo section; allowed: metrics")) << bad_only.out;
    EXPECT_FALSE(fs::exists(dir / "x"));
}

TEST(Cli, DemoWritesTheOutputContract) {
    const auto dir = fresh_temp_dir();
    const fs::path out = dir / "demo";
    const Result r = run("--quiet demo --quick -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(r.out.empty()) << r.out;  // --quiet
    for (const char* f : {"report.json", "report.html", "signals/metrics/quantized_6bit.png",
                          "perceived/metrics/quantized_6bit.exr", "perceived/metrics/quantized_6bit.png"})
        EXPECT_TRUE(fs::exists(out / f)) << f;
    // The 6-bit signal holds 6-bit codes.
    EXPECT_EQ(read_codes(out / "signals/metrics/quantized_6bit.png").bits(), 6);
    const auto doc = nlohmann::json::parse(compdisp::test_util::read_bytes(out / "report.json"));
    EXPECT_EQ(doc["title"], "compdisp demo");
    ASSERT_FALSE(doc["sections"].empty());
    const auto& v = doc["sections"][0]["data"]["variants"];
    // More panel bits, better fidelity: a property the metrics must show.
    EXPECT_GT(v["quantized_8bit"]["psnr"].get<double>(), v["quantized_6bit"]["psnr"].get<double>());
    EXPECT_GT(v["quantized_6bit"]["pu21-psnr"].get<double>(), v["quantized_4bit"]["pu21-psnr"].get<double>());
    EXPECT_LT(v["quantized_8bit"]["flip"].get<double>(), v["quantized_4bit"]["flip"].get<double>());
    const std::string html = compdisp::test_util::read_bytes(out / "report.html");
    EXPECT_TRUE(contains(html, "data:image/png;base64,"));
    EXPECT_TRUE(contains(html, "<svg"));
    EXPECT_FALSE(contains(html, "http://"));
    // --force replaces it (one section is enough to show it: the whole demo
    // again cost 170 s under the sanitizers).
    EXPECT_EQ(run("-q demo --quick --only metrics --force -o " + out.string()).code, 0);
    const auto again = nlohmann::json::parse(compdisp::test_util::read_bytes(out / "report.json"));
    EXPECT_LT(again["sections"].size(), doc["sections"].size());
}
