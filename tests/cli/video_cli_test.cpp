// Video in and out end to end (core/video.h, `compdisp video`): a 10-bit HEVC
// PQ clip written by the `ffmpeg` command goes through `compdisp hdr` and
// `compdisp tonemap` frame by frame; the hdr run's LCD signals written as
// FFV1 decode back to exactly the PNG signals' codes (read by compdisp and,
// independently, by the ffmpeg command as raw planes); --log-json lines parse.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <fmt/format.h>
#include <nlohmann/json.hpp>

#include "cli_util.h"
#include "core/color.h"
#include "core/image_io.h"
#include "core/video.h"

using namespace compdisp;
namespace fs = std::filesystem;

namespace {
using namespace compdisp::test_util::family_cli;

constexpr int kW = 160, kH = 96, kFrames = 3;

fs::path temp(const std::string& name) { return compdisp::test_util::fresh_temp_dir("video", name); }

int sh(const std::string& cmd) { return std::system((cmd + " >/dev/null 2>&1").c_str()); }

// 3 frames of FFmpeg's moving test pattern, 10-bit 4:2:0 HEVC, tagged PQ / BT.2020.
fs::path write_pq_clip(const fs::path& dir) {
    const fs::path clip = dir / "clip.mkv";
    const int rc = sh(fmt::format(
        "ffmpeg -nostdin -v error -y -f lavfi -i testsrc2=size={}x{}:rate=24 -frames:v {} -pix_fmt yuv420p10le "
        "-c:v libx265 -x265-params log-level=error -color_primaries bt2020 -color_trc smpte2084 -colorspace bt2020nc "
        "{}",
        kW, kH, kFrames, clip.string()));
    EXPECT_EQ(rc, 0) << "ffmpeg with libx265 (Debian's ffmpeg)";
    return clip;
}

std::string hdr_display(const fs::path& dir) {
    write_bytes(dir / "d.json", fmt::format(R"({{"type": "hdr", "lcd": {{"width": {}, "height": {}, "bits": 10}},
      "backlight": {{"peak_nits": 4000, "layout": {{"grid": "hex", "columns": 10, "rows": 6}}}}}})", kW, kH));
    return (dir / "d.json").string();
}

std::string read_all(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    std::stringstream s;
    s << in.rdbuf();
    return s.str();
}
}  // namespace

TEST(VideoCli, PqHevcClipThroughHdrAndTonemapFrameByFrame) {
    const fs::path dir = temp("pq");
    const fs::path clip = write_pq_clip(dir);
    ASSERT_TRUE(fs::exists(clip));

    // The stream as compdisp sees it: 3 frames, 10 bits, the PQ tag.
    const Result probe = run("video probe " + clip.string());
    ASSERT_EQ(probe.code, 0) << probe.out;
    const auto info = nlohmann::json::parse(probe.out);
    EXPECT_EQ(info["frames"], kFrames);
    EXPECT_EQ(info["bits"], 10);
    EXPECT_EQ(info["codec"], "hevc");
    EXPECT_EQ(info["transfer"], "pq");
    EXPECT_EQ(info["primaries"], "bt2020");
    EXPECT_NEAR(info["rate_hz"].get<double>(), 24.0, 1e-9);

    // Frame 1 read by compdisp (PQ honoured: the Image is PQ-encoded) against the
    // ffmpeg command's own decode to 16-bit RGB, an independent reference.
    const Image f1 = read_image(video_frame_path(clip, 1));
    EXPECT_EQ(f1.encoding(), Encoding::pq);
    ASSERT_EQ(f1.width(), kW);
    ASSERT_EQ(f1.channels(), 3);
    const fs::path raw = dir / "f1.rgb48";
    ASSERT_EQ(sh(fmt::format("ffmpeg -nostdin -v error -y -i {} -vf 'select=eq(n\\,1)' -frames:v 1 -pix_fmt rgb48le -f rawvideo {}",
                             clip.string(), raw.string())), 0);
    const std::string bytes = read_all(raw);
    ASSERT_EQ(bytes.size(), std::size_t(kW) * kH * 3 * 2);
    double worst = 0, sum = 0;
    for (std::size_t i = 0; i < f1.value_count(); ++i) {
        const auto lo = static_cast<unsigned char>(bytes[2 * i]), hi = static_cast<unsigned char>(bytes[2 * i + 1]);
        const double ref = double(lo | hi << 8) / 65535.0;
        const double d = std::abs(ref - double(f1.data()[i]));
        worst = std::max(worst, d);
        sum += d;
    }
    // Both convert BT.2020 limited-range YUV with libswscale's bicubic chroma
    // (the ffmpeg command's default): within one 10-bit code everywhere.
    EXPECT_LT(sum / double(f1.value_count()), 0.05 / 1023) << "mean difference";
    EXPECT_LT(worst, 1.0 / 1023) << "largest difference";

    // hdr: streamed frame by frame, LED + LCD signals per frame.
    const std::string d = hdr_display(dir);
    const Result h = run("hdr " + clip.string() + " -d " + d + " --eval fast -o " + (dir / "h").string());
    ASSERT_EQ(h.code, 0) << h.out;
    for (int f = 0; f < kFrames; ++f) {
        const fs::path fd = dir / "h" / "signals" / fmt::format("frame_{:05}", f);
        EXPECT_TRUE(fs::exists(fd / "led.png")) << fd;
        EXPECT_TRUE(fs::exists(fd / "lcd.png")) << fd;
    }
    const auto hs = report(dir / "h")["sections"][0]["data"];
    EXPECT_EQ(hs["generated"], kFrames);
    // (The test pattern's full codes are 10000 cd/m², mapped onto a 4000 cd/m² display: PU21-PSNR is low, ~10 dB.)
    EXPECT_TRUE(hs["mean_metrics"].contains("pu21_psnr"));
    EXPECT_GT(hs["mean_metrics"]["pu21_ssim"].get<double>(), 0.8);

    // tonemap: PQ frames are absolute light, so an integer video needs no --encoding.
    const Result t = run("tonemap " + clip.string() + " --eval fast -o " + (dir / "t").string());
    ASSERT_EQ(t.code, 0) << t.out;
    EXPECT_EQ(report(dir / "t")["sections"][0]["data"]["generated"], kFrames);
    EXPECT_TRUE(fs::exists(dir / "t" / "signals" / "frame_00002"));

    // A frame range: frames 1..2 only; outside the clip, a clear error and no output.
    const Result r = run("tonemap " + clip.string() + "#1-2 --eval none -o " + (dir / "r").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(report(dir / "r")["sections"][0]["data"]["generated"], 2);
    expect_bad_input("-q tonemap " + clip.string() + "#2-5 --eval none -o " + (dir / "bad").string(), dir / "bad",
                     {"clip.mkv", "frame range", "0..2", "2-5"});
    expect_bad_input("-q tonemap " + clip.string() + "#x --eval none -o " + (dir / "bad").string(), dir / "bad",
                     {"clip.mkv#x", "frame range", "VIDEO#FIRST-LAST"});
    expect_bad_input("-q tonemap " + (dir / "none.mkv").string() + " --eval none -o " + (dir / "bad").string(), dir / "bad",
                     {"none.mkv", "no such file"});

    // The LCD signals as FFV1: every code back exactly, through compdisp and through the ffmpeg command.
    const std::string pattern = (dir / "h" / "signals" / "frame_%05d" / "lcd.png").string();
    const fs::path lcd = dir / "lcd.mkv";
    const Result e = run("video encode " + pattern + " -o " + lcd.string());
    ASSERT_EQ(e.code, 0) << e.out;
    const auto li = nlohmann::json::parse(run("video probe " + lcd.string()).out);
    EXPECT_EQ(li["codec"], "ffv1");
    EXPECT_EQ(li["frames"], kFrames);
    for (int f = 0; f < kFrames; ++f) {
        const CodeImage png = read_codes(dir / "h" / "signals" / fmt::format("frame_{:05}", f) / "lcd.png");
        const CodeImage back = read_codes(video_frame_path(lcd, f));
        EXPECT_EQ(back.bits(), png.bits());
        EXPECT_TRUE(back == png) << "frame " << f;
    }
    const CodeImage png0 = read_codes(dir / "h" / "signals" / "frame_00000" / "lcd.png");
    ASSERT_EQ(png0.bits(), 10);
    const bool grey = png0.channels() == 1;
    const fs::path planes = dir / "lcd0.raw";
    ASSERT_EQ(sh(fmt::format("ffmpeg -nostdin -v error -y -i {} -frames:v 1 -f rawvideo -pix_fmt {} {}", lcd.string(),
                             grey ? "gray10le" : "gbrp10le", planes.string())), 0);
    const std::string pb = read_all(planes);
    ASSERT_EQ(pb.size(), std::size_t(kW) * kH * png0.channels() * 2);
    const int plane_of[3] = {2, 0, 1};  // gbrp: planes G, B, R; R G B = planes 2, 0, 1
    std::size_t mismatches = 0;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            for (int c = 0; c < png0.channels(); ++c) {
                const std::size_t at = (std::size_t(grey ? 0 : plane_of[c]) * kH * kW + std::size_t(y) * kW + x) * 2;
                const int v = static_cast<unsigned char>(pb[at]) | static_cast<unsigned char>(pb[at + 1]) << 8;
                mismatches += v != png0.at(x, y, c);
            }
    EXPECT_EQ(mismatches, 0u);

    // An H.264 preview of the same signals: tagged, lossy but close to the codes / 4.
    const fs::path mp4 = dir / "lcd.mp4";
    ASSERT_EQ(run("video encode " + pattern + " --codec h264 -o " + mp4.string()).code, 0);
    const auto pi = nlohmann::json::parse(run("video probe " + mp4.string()).out);
    EXPECT_EQ(pi["codec"], "h264");
    EXPECT_EQ(pi["transfer"], "srgb");
    EXPECT_EQ(pi["frames"], kFrames);
    const CodeImage preview = read_codes(video_frame_path(mp4, 0));
    std::vector<double> err;
    for (int y = 0; y < kH; ++y)
        for (int x = 0; x < kW; ++x)
            for (int c = 0; c < 3; ++c) err.push_back(std::abs(double(preview.at(x, y, c)) - png0.at(x, y, grey ? 0 : c) / 4.0));
    std::nth_element(err.begin(), err.begin() + long(err.size() / 2), err.end());
    // 4:2:0 at CRF 18 blurs saturated colour edges; most values stay within a code.
    EXPECT_LE(err[err.size() / 2], 1.5) << "median |preview - codes/4| in 8-bit codes";

    // Bad output requests: one line, exit 2, nothing written.
    expect_bad_input("-q video encode " + pattern + " -o " + (dir / "x.mp4").string(), dir / "x.mp4", {"x.mp4", ".mkv"});
    expect_bad_input("-q video encode " + pattern + " --codec vp9 -o " + (dir / "y.mkv").string(), dir / "y.mkv",
                     {"codec", "ffv1", "vp9"});
    expect_bad_input("-q video encode " + pattern + " --rate 0 -o " + (dir / "z.mkv").string(), dir / "z.mkv",
                     {"rate", "(0, 1000]"});
    fs::remove_all(dir);
}

TEST(VideoCli, LogJsonGivesOneParsableLinePerProgressEvent) {
    const fs::path dir = temp("log");
    const fs::path clip = write_pq_clip(dir);
    const Result r = run_cli("--log-json tonemap " + clip.string() + " --eval none -o " + (dir / "t").string());
    ASSERT_EQ(r.code, 0) << r.out;
    std::istringstream lines(r.out);
    std::string line;
    int events = 0;
    double last_elapsed = 0;
    std::vector<int> frames;
    while (std::getline(lines, line)) {
        if (line.empty() || line[0] != '{') continue;  // "wrote ..." goes to stdout
        const auto j = nlohmann::json::parse(line);
        ++events;
        EXPECT_EQ(j["event"], "progress");
        EXPECT_TRUE(j["stage"].is_string());
        EXPECT_GE(j["fraction"].get<double>(), 0.0);
        EXPECT_LE(j["fraction"].get<double>(), 1.0);
        EXPECT_GE(j["elapsed_s"].get<double>(), last_elapsed);
        last_elapsed = j["elapsed_s"].get<double>();
        if (j.contains("frame")) {
            EXPECT_EQ(j["frames"], kFrames);
            frames.push_back(j["frame"].get<int>());
        }
    }
    EXPECT_GE(events, kFrames);
    EXPECT_EQ(frames, (std::vector<int>{1, 2, 3}));
    fs::remove_all(dir);
}
