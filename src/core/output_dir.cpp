#include "core/output_dir.h"

#include <unistd.h>

#include "core/error.h"

namespace compdisp {

namespace fs = std::filesystem;

OutputDir::OutputDir(fs::path target, bool force) : target_(std::move(target)), force_(force) {
    if (target_.empty()) throw_user_error("", "-o/--output", "a directory path", "\"\"", "no output directory given");
    target_ = fs::absolute(target_).lexically_normal();
    if (target_.filename().empty()) target_ = target_.parent_path();
    std::error_code ec;
    if (fs::exists(target_, ec)) {
        if (!fs::is_directory(target_, ec))
            throw_file_error(target_.string(), "output path exists and is not a directory");
        if (!fs::is_empty(target_, ec) && !force_)
            throw_user_error(target_.string(), "-o/--output", "an empty or new directory (or pass --force)",
                             "a non-empty directory", "refusing to write into a non-empty output directory");
    }
    // Missing parents are created (`-o out/demo` on a fresh clone), and removed
    // again if the run fails, so a failed run leaves nothing behind.
    const fs::path parent = target_.parent_path();
    for (fs::path p = parent; !p.empty() && !fs::exists(p, ec); p = p.parent_path()) {
        created_parents_.push_back(p);
        if (p == p.parent_path()) break;
    }
    if (fs::exists(parent, ec) && !fs::is_directory(parent, ec))
        throw_file_error(target_.string(), "cannot create output directory: " + parent.string() + " is not a directory");
    fs::create_directories(parent, ec);
    if (ec || !fs::is_directory(parent)) {
        remove_created_parents();
        throw_file_error(target_.string(), "cannot create output directory " + parent.string() + ": " +
                                               (ec ? ec.message() : std::string("a parent is not a directory")));
    }
    if (::access(parent.c_str(), W_OK) != 0) {
        remove_created_parents();
        throw_file_error(target_.string(), "cannot create output directory: " + parent.string() + " is not writable");
    }
    staging_ = parent / ("." + target_.filename().string() + ".partial-" + std::to_string(::getpid()));
    fs::remove_all(staging_, ec);
    fs::create_directories(signals(), ec);
    if (!ec) fs::create_directories(perceived(), ec);
    if (ec) {
        fs::remove_all(staging_, ec);
        remove_created_parents();
        throw_file_error(target_.string(), "cannot create output directory: " + ec.message());
    }
}

void OutputDir::remove_created_parents() noexcept {
    std::error_code ec;
    for (const auto& p : created_parents_) fs::remove(p, ec);  // innermost first; only if still empty
    created_parents_.clear();
}

OutputDir::~OutputDir() {
    if (!committed_) {
        std::error_code ec;
        fs::remove_all(staging_, ec);
        remove_created_parents();
    }
}

void OutputDir::commit() {
    CD_ASSERT(!committed_, "output directory committed twice");
    std::error_code ec;
    if (fs::exists(target_, ec)) {
        // Either empty, or non-empty with --force (checked at construction).
        fs::remove_all(target_, ec);
        if (ec) throw_file_error(target_.string(), "cannot replace output directory: " + ec.message());
    }
    fs::rename(staging_, target_, ec);
    if (ec) throw_file_error(target_.string(), "cannot move output into place: " + ec.message());
    committed_ = true;
}

}  // namespace compdisp
