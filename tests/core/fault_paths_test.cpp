// Output writes that fail half-way (docs/hardening.md, "Fault paths"): a write
// refused by the kernel gives one UserError naming the file, leaves no file and
// no temporary behind, and a staged output directory leaves nothing (and any
// earlier output untouched). The failure is injected with RLIMIT_FSIZE (EFBIG,
// no privileges needed) and, where this process may mount one, made real with a
// full tmpfs (ENOSPC).
#include <gtest/gtest.h>

#include <sys/mount.h>
#include <sys/resource.h>

#include <csignal>
#include <string>

#include "core/image_io.h"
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
