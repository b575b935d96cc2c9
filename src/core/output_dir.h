// The output directory of a run (DESIGN §1): signals/, perceived/, report.json,
// report.html. Everything is written into a hidden staging folder beside the
// target and moved into place by commit(), so a failed run leaves nothing behind.
//
// In place (the streaming path for sequences, runner.h run_sequence): files go
// straight into the target, each written atomically by its writer, so an
// interrupted run leaves complete frames behind and `--resume` continues.
#pragma once

#include <filesystem>
#include <memory>
#include <vector>

#include "core/interrupt.h"

namespace compdisp {

class OutputDir {
public:
    // Refuses a non-empty `target` unless `force`; creates missing parents
    // (removed again when the run is abandoned) and checks they are writable.
    OutputDir(std::filesystem::path target, bool force);
    enum class Mode { staged, in_place };
    // in_place: a non-empty `target` is kept with `resume`, emptied first with
    // `force`, refused otherwise.
    OutputDir(std::filesystem::path target, bool force, Mode mode, bool resume);
    // Unless committed: removes the staging folder (in place: the unfinished
    // frames and temporaries of this process). The same runs when the process
    // is interrupted (core/interrupt.h).
    ~OutputDir();
    OutputDir(const OutputDir&) = delete;
    OutputDir& operator=(const OutputDir&) = delete;

    const std::filesystem::path& root() const { return staging_; }  // write here
    std::filesystem::path signals() const { return staging_ / "signals"; }
    std::filesystem::path perceived() const { return staging_ / "perceived"; }
    const std::filesystem::path& target() const { return target_; }

    // Replaces `target` with the staged contents (previous contents are removed
    // only now, and only when forced). In place: only marks the run done.
    void commit();
    bool in_place() const { return mode_ == Mode::in_place; }

private:
    void remove_created_parents() noexcept;
    void abandon() noexcept;

    std::filesystem::path target_, staging_;
    std::vector<std::filesystem::path> created_parents_;  // innermost first
    bool force_;
    Mode mode_ = Mode::staged;
    bool created_target_ = false;
    bool committed_ = false;
    std::unique_ptr<InterruptCleanup> on_interrupt_;
};

}  // namespace compdisp
