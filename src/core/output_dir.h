// The output directory of a run (DESIGN §1): signals/, perceived/, report.json,
// report.html. Everything is written into a hidden staging folder beside the
// target and moved into place by commit(), so a failed run leaves nothing behind.
#pragma once

#include <filesystem>
#include <vector>

namespace compdisp {

class OutputDir {
public:
    // Refuses a non-empty `target` unless `force`; creates missing parents
    // (removed again when the run is abandoned) and checks they are writable.
    OutputDir(std::filesystem::path target, bool force);
    ~OutputDir();  // removes the staging folder unless committed
    OutputDir(const OutputDir&) = delete;
    OutputDir& operator=(const OutputDir&) = delete;

    const std::filesystem::path& root() const { return staging_; }  // write here
    std::filesystem::path signals() const { return staging_ / "signals"; }
    std::filesystem::path perceived() const { return staging_ / "perceived"; }
    const std::filesystem::path& target() const { return target_; }

    // Replaces `target` with the staged contents (previous contents are removed
    // only now, and only when forced).
    void commit();

private:
    void remove_created_parents() noexcept;

    std::filesystem::path target_, staging_;
    std::vector<std::filesystem::path> created_parents_;  // innermost first
    bool force_;
    bool committed_ = false;
};

}  // namespace compdisp
