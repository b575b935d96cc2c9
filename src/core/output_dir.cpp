#include "core/output_dir.h"

#include <unistd.h>

#include "core/error.h"

namespace compdisp {

namespace fs = std::filesystem;

OutputDir::OutputDir(fs::path target, bool force) : OutputDir(std::move(target), force, Mode::staged, false) {}

OutputDir::OutputDir(fs::path target, bool force, Mode mode, bool resume)
    : target_(std::move(target)), force_(force), mode_(mode) {
    if (target_.empty()) throw_user_error("", "-o/--output", "a directory path", "\"\"", "no output directory given");
    target_ = fs::absolute(target_).lexically_normal();
    if (target_.filename().empty()) target_ = target_.parent_path();
    std::error_code ec;
    if (fs::exists(target_, ec)) {
        if (!fs::is_directory(target_, ec))
            throw_file_error(target_.string(), "output path exists and is not a directory");
        if (!fs::is_empty(target_, ec) && !force_ && !(resume && mode_ == Mode::in_place))
            throw_user_error(target_.string(), "-o/--output",
                             mode_ == Mode::in_place ? "an empty or new directory (or pass --force, or --resume)"
                                                     : "an empty or new directory (or pass --force)",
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
    if (mode_ == Mode::in_place) {
        staging_ = target_;
        if (fs::exists(target_, ec)) {
            if (force_ && !resume)
                for (const auto& e : fs::directory_iterator(target_)) fs::remove_all(e.path(), ec);
        } else {
            created_target_ = true;
        }
        fs::create_directories(signals(), ec);
        if (!ec) fs::create_directories(perceived(), ec);
        if (ec) {
            remove_created_parents();
            throw_file_error(target_.string(), "cannot create output directory: " + ec.message());
        }
        on_interrupt_ = std::make_unique<InterruptCleanup>([this] { abandon(); });
        return;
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
    on_interrupt_ = std::make_unique<InterruptCleanup>([this] { abandon(); });
}

void OutputDir::remove_created_parents() noexcept {
    std::error_code ec;
    for (const auto& p : created_parents_) fs::remove(p, ec);  // innermost first; only if still empty
    created_parents_.clear();
}

OutputDir::~OutputDir() {
    on_interrupt_.reset();  // waits for an interruption's cleanup in progress
    abandon();
}

namespace {

// An unfinished file of this process under `root`: a frame folder not yet
// complete (".frame_NNNNN.partial", runner.h) or an atomic write's temporary
// (".NAME.tmp-PID-N.ext", image_io.cpp).
bool unfinished(const fs::path& p, const std::string& tmp_marker) {
    const std::string name = p.filename().string();
    return (name.starts_with(".frame_") && name.ends_with(".partial")) || name.find(tmp_marker) != std::string::npos;
}

}  // namespace

void OutputDir::abandon() noexcept {
    if (committed_) return;
    std::error_code ec;
    if (mode_ == Mode::in_place) {
        // Complete frames stay (for --resume); what was being written goes.
        const std::string marker = ".tmp-" + std::to_string(::getpid()) + "-";
        std::vector<fs::path> doomed;
        for (auto it = fs::recursive_directory_iterator(target_, ec); !ec && it != fs::recursive_directory_iterator();
             it.increment(ec))
            if (unfinished(it->path(), marker)) {
                doomed.push_back(it->path());
                if (it->is_directory()) it.disable_recursion_pending();
            }
        for (const auto& p : doomed) fs::remove_all(p, ec);
        // A target this run created and left without any file goes again.
        if (created_target_) {
            bool empty = true;
            for (const auto& e : fs::recursive_directory_iterator(target_, ec))
                if (!e.is_directory()) { empty = false; break; }
            if (empty && !ec) fs::remove_all(target_, ec);
            remove_created_parents();
        }
        return;
    }
    // Writers on other threads may still add files while this runs (an
    // interruption): a few passes.
    for (int pass = 0; pass < 5 && fs::exists(staging_, ec); ++pass) fs::remove_all(staging_, ec);
    remove_created_parents();
}

void OutputDir::commit() {
    CD_ASSERT(!committed_, "output directory committed twice");
    if (mode_ == Mode::in_place) {
        committed_ = true;
        return;
    }
    // An interruption waits for the move: the output is then either the old
    // one (staging removed) or the new one, never neither.
    InterruptCleanup::uninterrupted([&] {
        std::error_code ec;
        if (fs::exists(target_, ec)) {
            // Either empty, or non-empty with --force (checked at construction).
            fs::remove_all(target_, ec);
            if (ec) throw_file_error(target_.string(), "cannot replace output directory: " + ec.message());
        }
        fs::rename(staging_, target_, ec);
        if (ec) throw_file_error(target_.string(), "cannot move output into place: " + ec.message());
        committed_ = true;
    });
}

}  // namespace compdisp
