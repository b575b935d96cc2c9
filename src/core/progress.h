// Progress reporting: library code calls a ProgressCallback; the CLI decides
// how it looks (a bar on a terminal, plain lines in a log, nothing with --quiet).
#pragma once

#include <chrono>
#include <cstdio>
#include <functional>
#include <mutex>
#include <string>
#include <string_view>

namespace compdisp {

// fraction in [0, 1] of the named stage. May be called from any thread.
using ProgressCallback = std::function<void(std::string_view stage, double fraction)>;

class ProgressReporter {
public:
    // json: one JSON line per progress event (--log-json), for tools:
    //   {"event":"progress","stage":"...","fraction":0.25,"elapsed_s":1.234}
    // plus "frame" and "frames" when the stage is a sequence's
    // "<family> frame K of N (...)" (framework/runner.h, run_sequence).
    enum class Style { quiet, plain, bar, json };
    // bar when `stream` is a terminal, plain lines otherwise, nothing when quiet.
    static Style style_for(std::FILE* stream, bool quiet);

    explicit ProgressReporter(Style style, std::FILE* stream = stderr);
    ~ProgressReporter();

    void update(std::string_view stage, double fraction);
    // Ends the current line of a bar; plain output needs nothing.
    void finish();
    ProgressCallback callback();
    Style style() const { return style_; }

private:
    Style style_;
    std::FILE* stream_;
    std::mutex mutex_;
    std::string stage_;
    int last_step_ = -1;  // last printed quarter (plain) or percent (bar, json)
    std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
    bool bar_open_ = false;
};

}  // namespace compdisp
