// Fault paths of the real binary (issue 20). Interruption: SIGINT / SIGTERM
// in the middle of a run; a staged run leaves no staging folder and an earlier
// output untouched, a streamed sequence keeps only its complete frames and
// --resume finishes it; exit status 128 + the signal's number, as a shell's.
// Unreadable inputs (permission denied): one line naming the file and the
// reason, exit 2, no output.
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cstdlib>
#include <cmath>
#include <thread>

#include <fmt/format.h>

#include "cli_util.h"
#include "core/image_io.h"
#include "core/quantize.h"

using namespace compdisp;
using namespace compdisp::test_util::family_cli;
namespace fs = std::filesystem;

namespace {

// The binary with `args`, its output into `log`, started in the background.
pid_t start(const std::vector<std::string>& args, const fs::path& log) {
    const pid_t pid = ::fork();
    if (pid == 0) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 1);
        ::dup2(fd, 2);
        std::vector<char*> argv;
        std::string bin = COMPDISP_BIN;
        argv.push_back(bin.data());
        std::vector<std::string> copy = args;
        for (auto& a : copy) argv.push_back(a.data());
        argv.push_back(nullptr);
        ::execv(COMPDISP_BIN, argv.data());
        ::_exit(127);
    }
    return pid;
}

// Waits (at most `seconds`) until `ready` holds; false on timeout.
template <class Ready>
bool wait_until(Ready ready, double seconds) {
    const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
    while (std::chrono::steady_clock::now() < end) {
        if (ready()) return true;
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
    }
    return false;
}

// The exit status of `pid` (waited for at most `seconds`, then killed: -1).
int exit_status(pid_t pid, double seconds) {
    int status = 0;
    const bool done = wait_until([&] { return ::waitpid(pid, &status, WNOHANG) == pid; }, seconds);
    if (!done) {
        ::kill(pid, SIGKILL);
        ::waitpid(pid, &status, 0);
        return -1;
    }
    return WIFEXITED(status) ? WEXITSTATUS(status) : -2;
}

// Entries of `dir` whose name starts with `prefix`.
std::vector<fs::path> entries_starting(const fs::path& dir, const std::string& prefix) {
    std::vector<fs::path> found;
    std::error_code ec;
    for (const auto& e : fs::directory_iterator(dir, ec))
        if (e.path().filename().string().starts_with(prefix)) found.push_back(e.path());
    return found;
}

bool any_unfinished(const fs::path& root) {
    for (const auto& e : fs::recursive_directory_iterator(root)) {
        const std::string n = e.path().filename().string();
        if (n.find(".partial") != std::string::npos || n.find(".tmp-") != std::string::npos) return true;
    }
    return false;
}

}  // namespace

TEST(InterruptCli, SigintDuringASolveRemovesTheStagingAndKeepsTheEarlierOutput) {
    const auto dir = fresh_temp_dir("interrupt", "solve");
    const auto out = dir / "out";
    // The earlier output: a finished run into the same directory.
    Result r = run_cli("-q tonemap --eval fast -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    const std::string before = read_text_file(out / "report.json");

    for (int sig : {SIGINT, SIGTERM}) {
        // A Layered 3D solve far longer than the test waits: --force onto the
        // earlier output, which is replaced only at the commit.
        const pid_t pid = start({"-q", "lightfield", "--set", "/solver/iterations=10000", "-f", "-o", out.string()},
                                dir / "log.txt");
        ASSERT_TRUE(wait_until([&] { return !entries_starting(dir, ".out.partial-").empty(); }, 60))
            << "no staging folder appeared";
        std::this_thread::sleep_for(std::chrono::milliseconds(300));  // into load or the solve
        ASSERT_EQ(::kill(pid, sig), 0);
        EXPECT_EQ(exit_status(pid, 60), 128 + sig) << read_text_file(dir / "log.txt");
        const std::string log = read_text_file(dir / "log.txt");
        EXPECT_TRUE(contains(log, "compdisp: interrupted")) << log;
        EXPECT_TRUE(contains(log, "earlier output is untouched")) << log;
        EXPECT_TRUE(entries_starting(dir, ".out.partial-").empty()) << "staging folder left behind";
        EXPECT_EQ(read_text_file(out / "report.json"), before) << "the earlier output changed";
    }
    fs::remove_all(dir);
}

TEST(InterruptCli, SigtermDuringASequenceKeepsCompleteFramesAndResumes) {
    const auto dir = fresh_temp_dir("interrupt", "sequence");
    // 40 frames of 320x180 (one file, hard-linked): long enough to stop in the middle.
    const int frames = 40;
    Image img(320, 180, 3);
    for (int y = 0; y < img.height(); ++y)
        for (int x = 0; x < img.width(); ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.05f * std::pow(4e4f, float(x + y) / 500.0f) * (1.0f + 0.1f * float(c));
    const fs::path seq = dir / "seq";
    fs::create_directories(seq);
    write_exr(seq / "f_000.exr", img, ExrPixelType::float32);
    for (int i = 1; i < frames; ++i) fs::create_hard_link(seq / "f_000.exr", seq / fmt::format("f_{:03d}.exr", i));
    const fs::path out = dir / "out";

    const pid_t pid = start({"-q", "tonemap", seq.string(), "--eval", "fast", "-o", out.string()}, dir / "log.txt");
    ASSERT_TRUE(wait_until([&] { return fs::exists(out / "signals" / "frame_00001"); }, 120))
        << read_text_file(dir / "log.txt");
    ASSERT_EQ(::kill(pid, SIGTERM), 0);
    const int status = exit_status(pid, 60);
    const std::string log = read_text_file(dir / "log.txt");
    ASSERT_EQ(status, 128 + SIGTERM) << "the run ended before the signal (make the sequence longer)\n" << log;
    EXPECT_TRUE(contains(log, "compdisp: interrupted")) << log;

    // Only complete frames: each committed frame has the files of frame 0, nothing unfinished.
    EXPECT_FALSE(any_unfinished(out));
    const auto complete = entries_starting(out / "signals", "frame_");
    EXPECT_GE(complete.size(), 2u);
    EXPECT_LT(complete.size(), std::size_t(frames));
    for (const auto& f : complete) EXPECT_TRUE(fs::exists(f / "tonemapped.png")) << f;

    // --resume generates the rest only.
    const Result r = run_cli("-q tonemap " + seq.string() + " --eval fast --resume -o " + out.string());
    ASSERT_EQ(r.code, 0) << r.out;
    EXPECT_EQ(entries_starting(out / "signals", "frame_").size(), std::size_t(frames));
    const auto s = first_section_data(out);
    EXPECT_EQ(s["resumed"].get<int>(), int(complete.size()));
    EXPECT_EQ(s["generated"].get<int>(), frames - int(complete.size()));
    fs::remove_all(dir);
}

namespace {

// The command as a user without the right to read others' files: as root
// (CI), through setpriv without the capabilities that bypass file permissions;
// "-" where that is impossible here.
std::string unprivileged_prefix() {
    if (::geteuid() != 0) return "";
    if (std::system("setpriv --bounding-set -dac_override,-dac_read_search -- true > /dev/null 2>&1") != 0) return "-";
    return "setpriv --bounding-set -dac_override,-dac_read_search -- ";
}

}  // namespace

TEST(FaultPathsCli, UnreadableInputsNameTheFileAndTheReason) {
    const std::string prefix = unprivileged_prefix();
    if (prefix == "-") GTEST_SKIP() << "running as root without setpriv: permissions cannot be denied here";
    const auto dir = fresh_temp_dir("faults", "unreadable");
    // An image, a display description and a light-field folder nobody may read.
    Image img(16, 8, 3);
    for (auto& v : img.values()) v = 0.5f;
    const fs::path png = dir / "image.png";
    write_png(png, quantize(img, 8));
    const fs::path json = write_text(dir, "display.json", R"({"type": "tonemap"})");
    const fs::path lf = dir / "lightfield";
    fs::create_directories(lf);
    for (const fs::path& p : {png, json, lf}) fs::permissions(p, fs::perms::none);
    const fs::path out = dir / "out";
    struct Case {
        std::string args;
        fs::path named;
    };
    for (const Case& c : std::vector<Case>{{"bitdepth " + png.string() + " -o " + out.string(), png},
                                           {"info " + png.string(), png},
                                           {"run " + json.string() + " -o " + out.string(), json},
                                           {"tonemap -d " + json.string() + " -o " + out.string(), json},
                                           {"lightfield " + lf.string() + " -o " + out.string(), lf}}) {
        const Result r = run_cli("-q " + c.args, prefix);
        EXPECT_EQ(r.code, 2) << c.args << "\n" << r.out;
        EXPECT_TRUE(contains(r.out, c.named.string())) << r.out;
        EXPECT_TRUE(contains(r.out, "Permission denied")) << r.out;
        EXPECT_EQ(std::count(r.out.begin(), r.out.end(), '\n'), 1) << r.out;
        EXPECT_FALSE(fs::exists(out)) << c.args;
    }
    for (const fs::path& p : {png, json, lf}) fs::permissions(p, fs::perms::owner_all);
    fs::remove_all(dir);
}
