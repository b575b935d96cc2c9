// Output writes that fail half-way (docs/hardening.md, "Fault paths"): a write
// refused by the kernel gives one UserError naming the file, leaves no file and
// no temporary behind, and a staged output directory leaves nothing (and any
// earlier output untouched). The failure is injected with RLIMIT_FSIZE (EFBIG,
// no privileges needed) and, where this process may mount one, made real with a
// full tmpfs (ENOSPC).
#include <gtest/gtest.h>

#include <fcntl.h>
#include <sys/mount.h>
#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <string>
#include <thread>

#include "core/console.h"
#include "core/image_io.h"
#include "core/interrupt.h"
#include "core/output_dir.h"
#include "core/test_patterns.h"
#include "test_util.h"

using namespace compdisp;
using compdisp::test_util::count_files;
using compdisp::test_util::expect_user_error;
using compdisp::test_util::fresh_temp_dir;
using compdisp::test_util::read_bytes;
using compdisp::test_util::write_bytes;
namespace fs = std::filesystem;

namespace {

// Files this process writes may not grow past `bytes` while it lives: a write
// beyond fails with EFBIG (SIGXFSZ, which would kill the process, is ignored).
class FileSizeLimit {
public:
    explicit FileSizeLimit(rlim_t bytes) {
        ::getrlimit(RLIMIT_FSIZE, &saved_);
        old_handler_ = std::signal(SIGXFSZ, SIG_IGN);
        rlimit lower = saved_;
        lower.rlim_cur = bytes;
        EXPECT_EQ(::setrlimit(RLIMIT_FSIZE, &lower), 0);
    }
    ~FileSizeLimit() {
        ::setrlimit(RLIMIT_FSIZE, &saved_);
        std::signal(SIGXFSZ, old_handler_);
    }

private:
    rlimit saved_{};
    void (*old_handler_)(int) = SIG_DFL;
};

// Noise compresses badly: a few hundred kB as PNG or EXR.
Image noisy(int size) { return add_uniform_noise(smooth_scene_image(size, size), 0.4f, 7); }

void expect_write_error(const UserError& e, const fs::path& file) {
    const std::string what = e.what();
    EXPECT_NE(what.find(file.string()), std::string::npos) << what;
    EXPECT_NE(what.find("cannot write"), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
}

// A tmpfs of `kib` KiB at `dir`, unmounted on destruction; empty() when this
// process may not mount (not root, or no CAP_SYS_ADMIN in its container).
class SmallTmpfs {
public:
    SmallTmpfs(const fs::path& dir, int kib) : dir_(dir) {
        fs::create_directories(dir);
        mounted_ = ::mount("tmpfs", dir.c_str(), "tmpfs", 0, ("size=" + std::to_string(kib) + "k").c_str()) == 0;
    }
    ~SmallTmpfs() {
        if (mounted_) ::umount(dir_.c_str());
    }
    bool mounted() const { return mounted_; }

private:
    fs::path dir_;
    bool mounted_ = false;
};

}  // namespace

TEST(FaultPaths, FailedWritesNameTheFileAndLeaveNothing) {
    const auto dir = fresh_temp_dir();
    const Image img = noisy(256);
    FileSizeLimit limit(16 * 1024);
    expect_write_error(expect_user_error([&] { write_png(dir / "a.png", img, 8); }), dir / "a.png");
    expect_write_error(expect_user_error([&] { write_exr(dir / "a.exr", img, ExrPixelType::float32); }), dir / "a.exr");
    expect_write_error(expect_user_error([&] { write_text_file(dir / "a.json", std::string(100000, 'x')); }),
                       dir / "a.json");
    EXPECT_EQ(count_files(dir), 0);  // neither the targets nor their hidden temporaries
}

TEST(FaultPaths, StagedRunLeavesNoOutputAndKeepsTheEarlierOne) {
    const auto dir = fresh_temp_dir();
    const fs::path target = dir / "out";
    fs::create_directories(target);
    write_bytes(target / "report.json", "{\"earlier\": true}");
    const Image img = noisy(256);
    {
        OutputDir out(target, /*force=*/true);
        write_png(out.signals() / "small.png", smooth_scene_image(8, 8), 8);
        FileSizeLimit limit(16 * 1024);
        expect_user_error([&] { write_png(out.signals() / "big.png", img, 8); });
        // The run ends here without commit(), as the runner's does on an error.
    }
    EXPECT_EQ(read_bytes(target / "report.json"), "{\"earlier\": true}");
    EXPECT_EQ(count_files(dir), 1);  // the earlier report only: no staging folder, no partial file
    for (const auto& e : fs::directory_iterator(dir)) EXPECT_EQ(e.path().filename(), "out");
}

TEST(FaultPaths, FullFilesystemGivesOneErrorAndNoPartialOutput) {
    const auto dir = fresh_temp_dir();
    SmallTmpfs disk(dir / "disk", 64);
    if (!disk.mounted()) GTEST_SKIP() << "cannot mount a tmpfs here (needs root / CAP_SYS_ADMIN)";
    const fs::path target = dir / "disk" / "out";
    const Image img = noisy(256);
    {
        OutputDir out(target, false);
        const fs::path file = out.perceived() / "frame.exr";
        const UserError e = expect_user_error([&] { write_exr(file, img, ExrPixelType::float32); });
        EXPECT_NE(std::string(e.what()).find("frame.exr"), std::string::npos) << e.what();
    }
    EXPECT_FALSE(fs::exists(target));
    EXPECT_TRUE(fs::is_empty(dir / "disk"));
}

namespace {

// Appends `line` to `file` (O_APPEND: one write per line, whole).
void append_line(const fs::path& file, const std::string& line) {
    const int fd = ::open(file.c_str(), O_WRONLY | O_CREAT | O_APPEND, 0644);
    const std::string text = line + "\n";
    (void)!::write(fd, text.data(), text.size());
    ::close(fd);
}

}  // namespace

// The interruption's order, in a child process that catches interrupts as the
// program does: a write in flight finishes before the cleanup runs, a write
// that starts after the signal never happens, and the notice reaches the
// user's stderr even while an image read has fd 2 silenced.
TEST(FaultPaths, InterruptionWaitsForWritesInFlightAndTheNoticeIsSeen) {
    const auto dir = fresh_temp_dir();
    const fs::path order = dir / "order.txt", log = dir / "stderr.txt";
    int started[2];
    ASSERT_EQ(::pipe(started), 0);
    const pid_t pid = ::fork();
    if (pid == 0) {
        const int fd = ::open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
        ::dup2(fd, 2);
        catch_interrupts();
        ::dup2(fd, ::fileno(console()));  // the console may have been made before the fork
        InterruptCleanup cleanup([&] { append_line(order, "cleanup"); });
        std::thread in_flight([&] {
            const InterruptCleanup::Write w;
            (void)!::write(started[1], "x", 1);
            std::this_thread::sleep_for(std::chrono::milliseconds(400));
            append_line(order, "write finished");
        });
        std::thread late([&] {
            std::this_thread::sleep_for(std::chrono::milliseconds(200));  // after the signal
            const InterruptCleanup::Write w;
            append_line(order, "late write");
        });
        // fd 2 as an image read leaves it for a moment (image_io.cpp).
        const int null_fd = ::open("/dev/null", O_WRONLY);
        ::dup2(null_fd, 2);
        for (;;) std::this_thread::sleep_for(std::chrono::seconds(1));
    }
    char c = 0;
    ASSERT_EQ(::read(started[0], &c, 1), 1);
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
    ASSERT_EQ(::kill(pid, SIGTERM), 0);
    int status = 0;
    ASSERT_EQ(::waitpid(pid, &status, 0), pid);
    ASSERT_TRUE(WIFEXITED(status));
    EXPECT_EQ(WEXITSTATUS(status), 128 + SIGTERM);
    EXPECT_EQ(read_bytes(order), "write finished\ncleanup\n");
    EXPECT_NE(read_bytes(log).find("compdisp: interrupted (Terminated): the unfinished output was removed"),
              std::string::npos)
        << read_bytes(log);
    fs::remove_all(dir);
}
