#include "core/progress.h"

#include "core/config.h"
#include "core/console.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>

namespace compdisp {

ProgressReporter::Style ProgressReporter::style_for(std::FILE* stream, bool quiet) {
    if (quiet) return Style::quiet;
    return ::isatty(::fileno(stream)) ? Style::bar : Style::plain;
}

// Progress on stderr goes to the console (core/console.h): image reads on
// other threads silence fd 2 for a moment, and a line written then would be lost.
ProgressReporter::ProgressReporter(Style style, std::FILE* stream)
    : style_(style), stream_(stream == stderr ? console() : stream) {}

ProgressReporter::~ProgressReporter() { finish(); }

void ProgressReporter::update(std::string_view stage, double fraction) {
    if (style_ == Style::quiet) return;
    std::lock_guard lock(mutex_);
    fraction = std::clamp(fraction, 0.0, 1.0);
    if (stage != stage_) {
        if (bar_open_) std::fputc('\n', stream_);
        bar_open_ = false;
        stage_ = stage;
        last_step_ = -1;
    }
    if (style_ == Style::json) {
        // One line per stage and per percent (a solver's iterations, a sequence's frames).
        const int percent = static_cast<int>(std::floor(fraction * 100.0));
        if (percent == last_step_) return;
        last_step_ = percent;
        Json line = {{"event", "progress"}, {"stage", stage_}, {"fraction", fraction},
                     {"elapsed_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count()}};
        unsigned k = 0, n = 0;
        const auto at = stage_.find(" frame ");
        if (at != std::string::npos && std::sscanf(stage_.c_str() + at, " frame %u of %u", &k, &n) == 2) {
            line["frame"] = k;
            line["frames"] = n;
        }
        std::fprintf(stream_, "%s\n", line.dump().c_str());
        std::fflush(stream_);
        return;
    }
    if (style_ == Style::plain) {
        // A line per started stage and per 25%, so logs stay short.
        const int step = static_cast<int>(std::floor(fraction * 4.0));
        if (step == last_step_) return;
        last_step_ = step;
        std::fprintf(stream_, "%s: %3d%%\n", stage_.c_str(), step * 25);
        std::fflush(stream_);
        return;
    }
    const int percent = static_cast<int>(std::floor(fraction * 100.0));
    if (percent == last_step_) return;
    last_step_ = percent;
    constexpr int kWidth = 30;
    const int filled = percent * kWidth / 100;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.append(static_cast<std::size_t>(kWidth - filled), '.');
    std::fprintf(stream_, "\r%-24.24s [%s] %3d%%", stage_.c_str(), bar.c_str(), percent);
    std::fflush(stream_);
    bar_open_ = true;
}

void ProgressReporter::finish() {
    std::lock_guard lock(mutex_);
    if (bar_open_) std::fputc('\n', stream_);
    bar_open_ = false;
    stage_.clear();
    last_step_ = -1;
}

ProgressCallback ProgressReporter::callback() {
    return [this](std::string_view stage, double fraction) { update(stage, fraction); };
}

}  // namespace compdisp
