// `compdisp view` in a window (under xvfb-run with window_tests): the first
// presented frame read back from the window equals the image's codes, the
// present statistics are printed, and bad input is exit code 2.
#include <gtest/gtest.h>

#include <filesystem>

#include "core/image_io.h"
#include "render/window_context.h"
#include "tests/cli/cli_util.h"

namespace fs = std::filesystem;
using namespace compdisp;
using compdisp::test_util::contains;
using compdisp::test_util::run_cli;

namespace {
fs::path temp_dir(const std::string& name) { return compdisp::test_util::fresh_temp_dir("view", name); }
CodeImage gradient(int w, int h, int phase) {
    CodeImage c(w, h, 3, 8);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            c.at(x, y, 0) = std::uint16_t((x * 7 + phase) % 256);
            c.at(x, y, 1) = std::uint16_t((y * 11) % 256);
            c.at(x, y, 2) = std::uint16_t((x ^ y) % 256);
        }
    return c;
}
}  // namespace

TEST(ViewCli, ShowsASequenceAtVsyncAndTheWindowHoldsTheCodes) {
    std::string why;
    if (!render::window_system_available(&why)) GTEST_SKIP() << "no X display: " << why;
    const fs::path dir = temp_dir("seq");
    fs::create_directories(dir / "signals");
    for (int i = 0; i < 3; ++i) write_png(dir / "signals" / ("frame" + std::to_string(i) + ".png"), gradient(37, 23, i * 50));
    const auto r = run_cli("view " + (dir / "signals").string() + " --hold 2 --capture " + (dir / "shown.png").string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(contains(r.out, "6 presents of 3 images")) << r.out;
    EXPECT_TRUE(contains(r.out, "present interval: mean")) << r.out;
    const CodeImage shown = read_codes(dir / "shown.png");
    const CodeImage want = gradient(37, 23, 0);
    ASSERT_EQ(shown.width(), 37);
    ASSERT_EQ(shown.height(), 23);
    int wrong = 0;
    for (int y = 0; y < 23; ++y)
        for (int x = 0; x < 37; ++x)
            for (int c = 0; c < 3; ++c) wrong += shown.at(x, y, c) != want.at(x, y, c);
    EXPECT_EQ(wrong, 0);
    fs::remove_all(dir);
}

TEST(ViewCli, BadInputIsExitCode2) {
    const fs::path dir = temp_dir("bad");
    auto r = run_cli("view " + (dir / "missing.png").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "missing.png")) << r.out;
    fs::create_directories(dir / "empty");
    r = run_cli("view " + (dir / "empty").string());
    EXPECT_EQ(r.code, 2) << r.out;
    EXPECT_TRUE(contains(r.out, "nothing to show")) << r.out;
    fs::remove_all(dir);
}

// Without any X display the window cannot open: a UserError naming the context.
TEST(ViewCli, NoDisplayIsAClearError) {
    const fs::path dir = temp_dir("nodisplay");
    write_png(dir / "a.png", gradient(8, 8, 0));
    const std::string cmd = std::string("env -u DISPLAY -u WAYLAND_DISPLAY ") + COMPDISP_BIN + " view " + (dir / "a.png").string() + " 2>&1";
    std::FILE* p = popen(cmd.c_str(), "r");
    ASSERT_TRUE(p);
    std::string out;
    char buf[512];
    std::size_t n;
    while ((n = std::fread(buf, 1, sizeof buf, p)) > 0) out.append(buf, n);
    const int status = pclose(p);
    EXPECT_EQ(WEXITSTATUS(status), 2) << out;
    EXPECT_TRUE(contains(out, "OpenGL context")) << out;
    EXPECT_TRUE(contains(out, "DISPLAY is not set")) << out;
    fs::remove_all(dir);
}

TEST(ViewCli, SyncShowsOneWindowPerPathWithPresentStatistics) {
    std::string why;
    if (!render::window_system_available(&why)) GTEST_SKIP() << "no X display: " << why;
    const fs::path dir = temp_dir("sync");
    std::string paths;
    for (int w = 0; w < 3; ++w) {
        const fs::path d = dir / ("facet" + std::to_string(w));
        fs::create_directories(d);
        for (int i = 0; i < 4; ++i) write_png(d / ("f" + std::to_string(i) + ".png"), gradient(24, 16, 30 * i + w));
        paths += " " + d.string();
    }
    const auto r = run_cli("view --sync" + paths + " --hold 2");
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_TRUE(contains(r.out, "3 windows, 8 presents each")) << r.out;
    EXPECT_TRUE(contains(r.out, "window 2 (")) << r.out;
    EXPECT_TRUE(contains(r.out, "present spread between windows: mean")) << r.out;
    fs::remove_all(dir);
}
