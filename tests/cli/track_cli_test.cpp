// `compdisp track-send` and `compdisp multiplanar --track udp://...` end to end
// on loopback, and their bad input (exit 2, one line naming the flag and the
// allowed range, no output directory).
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <thread>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using compdisp::test_util::contains;
using compdisp::test_util::run_cli;
using compdisp::test_util::run_cli_gl;
using compdisp::test_util::write_text;
using compdisp::test_util::expect_bad_input;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("track", name); }
// A UDP port that was free a moment ago.
int free_udp_port() {
    const int s = ::socket(AF_INET, SOCK_DGRAM, 0);
    sockaddr_in a{};
    a.sin_family = AF_INET;
    a.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
    ::bind(s, reinterpret_cast<sockaddr*>(&a), sizeof a);
    socklen_t len = sizeof a;
    ::getsockname(s, reinterpret_cast<sockaddr*>(&a), &len);
    ::close(s);
    return ntohs(a.sin_port);
}
const std::string kCube = R"({"type": "multiplanar", "preset": "cube", "size": 0.3, "facet_pixels": 24,
  "simulate": {"image_size": 32}, "evaluate": {"raskar": false}, "viewer": {"eye": [0.12, 0.25, 0.9]}})";
std::string track_csv() {
    std::string s = "t,x,y,z\n";
    // 45 ms apart: a span of 6 samples (0.225 s) is far from a multiple of the 1/30 s frame step.
    for (int i = 0; i < 10; ++i) {
        const double t = i * 0.045;
        s += std::to_string(t) + "," + std::to_string(0.12 + 0.3 * t) + ",0.25,0.9\n";
    }
    return s;
}
}  // namespace

TEST(TrackCli, MultiplanarRendersAlongAUdpStreamFromTrackSend) {
    const fs::path dir = temp_dir("stream");
    const fs::path display = write_text(dir, "cube.json", kCube);
    const fs::path track = write_text(dir, "track.csv", track_csv());
    const int port = free_udp_port();
    // The sender loops the track (2 s in all), so the receiver sees it whenever it comes up.
    compdisp::test_util::CliResult sent;
    std::thread sender([&] { sent = run_cli("-q track-send " + track.string() + " --port " + std::to_string(port) + " --loops 6"); });
    const auto r = run_cli_gl("-q multiplanar builtin:depths --display " + display.string() + " --track udp://127.0.0.1:" +
                           std::to_string(port) + " --track-samples 6 --track-timeout 20 -o " + (dir / "out").string());
    sender.join();
    ASSERT_EQ(r.code, 0) << r.out;
    ASSERT_EQ(sent.code, 0) << sent.out;
    std::ifstream in(dir / "out/report.json");
    const auto data = nlohmann::json::parse(in)["sections"][0]["data"];
    const auto& frames = data["frames"];
    // 6 samples over 0.225 s: 7 frames at the default 30 fps, eyes on the track's line
    // (x moves; where the receiver caught a loop's restart, the prediction may
    // extrapolate across the jump back, so x is only bounded loosely).
    ASSERT_EQ(frames.size(), 7u);
    for (const auto& f : frames) {
        EXPECT_NEAR(f["eye"][1].get<double>(), 0.25, 1e-9);
        EXPECT_NEAR(f["eye"][2].get<double>(), 0.9, 1e-9);
        EXPECT_GE(f["eye"][0].get<double>(), -0.01);
        EXPECT_LE(f["eye"][0].get<double>(), 0.12 + 0.3 * 0.405 + 0.01);
    }
    EXPECT_TRUE(fs::exists(dir / "out/signals/frame0006/facet00.png"));
    fs::remove_all(dir);
}

TEST(TrackCli, BadInputIsExitCode2WithTheFieldAndRange) {
    const fs::path dir = temp_dir("bad");
    const fs::path display = write_text(dir, "cube.json", kCube);
    const fs::path track = write_text(dir, "track.csv", track_csv());
    const fs::path out = dir / "out";
    const std::string mp = "multiplanar builtin:depths --display " + display.string() + " -o " + out.string();
    expect_bad_input(mp + " --track udp://127.0.0.1:99999 --track-samples 3", out, {"--track", "1..65535", "bad UDP port"});
    expect_bad_input(mp + " --track udp://127.0.0.1 --track-samples 3", out, {"--track", "no port"});
    expect_bad_input(mp + " --track udp://example.org:5005 --track-samples 3", out, {"--track", "IPv4"});
    expect_bad_input(mp + " --track udp://127.0.0.1:5005", out, {"--track-samples", "needs an end"});
    expect_bad_input(mp + " --track udp://127.0.0.1:" + std::to_string(free_udp_port()) +
                         " --track-samples 3 --track-timeout 0.2",
                     out, {"--track", "no head-tracking packet arrived within 0.2 s"});
    expect_bad_input("track-send " + track.string() + " --port 0", out, {"--port", "1..65535"});
    expect_bad_input("track-send " + track.string() + " --port 70000", out, {"--port", "1..65535"});
    expect_bad_input("track-send " + track.string() + " --port 5005 --host 1.2.3", out, {"--host", "IPv4"});
    expect_bad_input("track-send " + track.string() + " --port 5005 --speed 0", out, {"--speed", "(0, 1000]"});
    expect_bad_input("track-send " + (dir / "missing.csv").string() + " --port 5005", out, {"missing.csv"});
    const fs::path bad = write_text(dir, "bad.csv", "0,0,0,1\n0.1,0,0\n");
    expect_bad_input("track-send " + bad.string() + " --port 5005", out, {"bad.csv", "line 2"});
    fs::remove_all(dir);
}
