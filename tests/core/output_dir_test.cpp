#include <gtest/gtest.h>

#include "core/output_dir.h"
#include "core/error.h"
#include "test_util.h"

using namespace compdisp;
namespace fs = std::filesystem;

TEST(OutputDir, StagesThenCommits) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    const fs::path target = dir / "run";
    {
        OutputDir out(target, false);
        EXPECT_TRUE(fs::is_directory(out.signals()));
        EXPECT_TRUE(fs::is_directory(out.perceived()));
        compdisp::test_util::write_bytes(out.root() / "report.json", "{}");
        EXPECT_FALSE(fs::exists(target));  // nothing visible before commit
        out.commit();
    }
    EXPECT_TRUE(fs::exists(target / "report.json"));
    EXPECT_TRUE(fs::is_directory(target / "signals"));
    int entries = 0;
    for (const auto& e : fs::directory_iterator(dir)) { (void)e; ++entries; }
    EXPECT_EQ(entries, 1);  // no staging folder left
}

TEST(OutputDir, AbandonedRunLeavesNothing) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    {
        OutputDir out(dir / "run", false);
        compdisp::test_util::write_bytes(out.signals() / "half.png", "x");
    }
    EXPECT_FALSE(fs::exists(dir / "run"));
    EXPECT_TRUE(fs::is_empty(dir));
}

TEST(OutputDir, RefusesNonEmptyUnlessForced) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    fs::create_directories(dir / "run");
    compdisp::test_util::write_bytes(dir / "run" / "old.txt", "old");
    EXPECT_THROW(OutputDir(dir / "run", false), UserError);
    {
        OutputDir out(dir / "run", true);
        EXPECT_TRUE(fs::exists(dir / "run" / "old.txt"));  // kept until commit
        out.commit();
    }
    EXPECT_FALSE(fs::exists(dir / "run" / "old.txt"));
    compdisp::test_util::write_bytes(dir / "file", "x");
    EXPECT_THROW(OutputDir(dir / "file", true), UserError);
    EXPECT_THROW(OutputDir(dir / "file" / "below", false), UserError);  // a parent that is a file
}

// `-o out/demo` on a fresh clone: missing parents are created, and removed
// again when the run does not commit.
TEST(OutputDir, CreatesMissingParentsAndRemovesThemWhenAbandoned) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    {
        OutputDir out(dir / "no" / "such" / "run", false);
        EXPECT_TRUE(fs::is_directory(out.signals()));
        EXPECT_TRUE(fs::is_directory(dir / "no" / "such"));
    }
    EXPECT_FALSE(fs::exists(dir / "no"));
    {
        OutputDir out(dir / "a" / "b" / "run", false);
        out.commit();
    }
    EXPECT_TRUE(fs::is_directory(dir / "a" / "b" / "run" / "signals"));
}

// In place (streamed sequences): files land in the target at once, an abandoned
// run keeps them, --resume keeps what is there, --force empties it first.
TEST(OutputDir, InPlaceKeepsFilesResumesAndForces) {
    const auto dir = compdisp::test_util::fresh_temp_dir();
    const fs::path target = dir / "run";
    {
        OutputDir out(target, false, OutputDir::Mode::in_place, false);
        EXPECT_EQ(out.root(), fs::absolute(target).lexically_normal());
        compdisp::test_util::write_bytes(out.signals() / "frame.png", "x");
        EXPECT_TRUE(fs::exists(target / "signals" / "frame.png"));  // visible before commit
    }  // abandoned
    EXPECT_TRUE(fs::exists(target / "signals" / "frame.png"));
    EXPECT_THROW(OutputDir(target, false, OutputDir::Mode::in_place, false), UserError);
    {
        OutputDir out(target, false, OutputDir::Mode::in_place, true);  // --resume
        out.commit();
    }
    EXPECT_TRUE(fs::exists(target / "signals" / "frame.png"));
    { OutputDir out(target, true, OutputDir::Mode::in_place, false); }  // -f
    EXPECT_FALSE(fs::exists(target / "signals" / "frame.png"));
    // A target this run created and left without any file goes again.
    { OutputDir out(dir / "empty", false, OutputDir::Mode::in_place, false); }
    EXPECT_FALSE(fs::exists(dir / "empty"));
}
