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
    enum class Style { quiet, plain, bar };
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
    std::FILE* own_ = nullptr;  // our duplicate of the stream's descriptor (closed by the destructor)
    std::mutex mutex_;
    std::string stage_;
    int last_step_ = -1;  // last printed tenth (plain) or percent (bar)
    bool bar_open_ = false;
};

}  // namespace compdisp
