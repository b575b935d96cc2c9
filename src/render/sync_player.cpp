#include "render/sync_player.h"

#include <algorithm>
#include <atomic>
#include <barrier>
#include <chrono>
#include <exception>
#include <mutex>
#include <thread>

#include <fmt/format.h>

#include "core/error.h"
#include "render/gl.h"
#include "render/image_player.h"

namespace compdisp::render {

SyncPlayer::SyncPlayer(int windows, const SyncPlayerOptions& o) : options_(o) {
    if (windows < 1 || windows > 64)
        throw_user_error("", "windows", "1..64", std::to_string(windows), "number of synchronized windows");
    for (int w = 0; w < windows; ++w) {
        WindowOptions wo;
        wo.width = o.width;
        wo.height = o.height;
        wo.title = fmt::format("{} [{}]", o.title, w);
        wo.swap_interval = o.swap_interval;
        wo.visible = o.visible;
        wo.resizable = false;
        wo.fullscreen = o.fullscreen;
        wo.monitor = o.fullscreen ? (std::size_t(w) < o.monitors.size() ? o.monitors[std::size_t(w)] : w) : 0;
        wo.x = o.fullscreen ? -1 : w * (o.width + o.gap);
        wo.y = o.fullscreen ? -1 : 0;
        wo.share = w > 0 ? windows_.front().get() : nullptr;  // one share group: textures uploaded once
        windows_.push_back(create_window_context(wo));
    }
    WindowContext::release_current();
}

SyncPlayer::~SyncPlayer() = default;

SyncStats sync_stats(const std::vector<std::vector<double>>& times, const std::vector<double>& refresh_hz) {
    SyncStats s;
    s.windows = int(times.size());
    std::size_t n = times.empty() ? 0 : times.front().size();
    for (const auto& t : times) n = std::min(n, t.size());
    s.presents = int(n);
    for (std::size_t w = 0; w < times.size(); ++w) {
        s.per_window.push_back(present_stats(times[w], w < refresh_hz.size() ? refresh_hz[w] : 0.0));
    }
    double sum = 0;
    for (std::size_t k = 0; k < n; ++k) {
        double lo = times[0][k], hi = times[0][k];
        for (const auto& t : times) lo = std::min(lo, t[k]), hi = std::max(hi, t[k]);
        const double spread = (hi - lo) * 1e3;
        sum += spread;
        s.spread_max_ms = std::max(s.spread_max_ms, spread);
    }
    s.spread_mean_ms = n ? sum / double(n) : 0.0;
    // A present is late when any window's interval into it exceeds 1.5 x that window's median.
    for (std::size_t k = 1; k < n; ++k) {
        bool late = false;
        for (std::size_t w = 0; w < times.size(); ++w)
            late |= (times[w][k] - times[w][k - 1]) * 1e3 > 1.5 * s.per_window[w].median_ms;
        s.late += late;
    }
    return s;
}

SyncStats SyncPlayer::play(const std::vector<std::vector<CodeImage>>& frames, long presents, int hold,
                           const SyncReadback& readback) {
    const int n = windows();
    CD_ASSERT(int(frames.size()) == n, "SyncPlayer::play: {} sequences for {} windows", frames.size(), n);
    CD_ASSERT(hold >= 1, "SyncPlayer::play: hold {}", hold);
    std::size_t longest = 0;
    for (const auto& f : frames) {
        CD_ASSERT(!f.empty(), "SyncPlayer::play: a window without frames");
        longest = std::max(longest, f.size());
    }
    if (presents <= 0) presents = long(longest) * hold;

    // Every frame uploaded once, in window 0's context; the share group sees them all.
    windows_.front()->make_current();
    std::vector<std::vector<GLuint>> textures(static_cast<std::size_t>(n));
    for (int w = 0; w < n; ++w)
        for (const CodeImage& c : frames[std::size_t(w)]) textures[std::size_t(w)].push_back(ImagePlayer::upload_texture(c));
    glFinish();  // uploads complete before other contexts draw from them
    WindowContext::release_current();

    // Events before the first frame (the windows mapped and sized), then the
    // main thread takes part in the barriers: it polls window events only
    // while every render thread waits (Xlib calls on a window must not run
    // beside that window's GLX calls on another thread).
    for (auto& win : windows_) win->poll_events();
    std::barrier sync(n + 1);
    std::atomic<bool> stop{false};
    std::mutex readback_mutex;
    std::vector<std::exception_ptr> errors(static_cast<std::size_t>(n));
    std::vector<std::thread> threads;
    for (int w = 0; w < n; ++w) {
        threads.emplace_back([&, w] {
            WindowContext& win = *windows_[std::size_t(w)];
            try {
                win.make_current();
                ImagePlayer player(win);  // this context's program and vertex array
                const auto& seq = frames[std::size_t(w)];
                for (long k = 0; k < presents; ++k) {
                    const std::size_t f = std::size_t((k / hold) % long(seq.size()));
                    player.draw_texture(textures[std::size_t(w)][f], seq[f].width(), seq[f].height(), options_.fit);
                    glFinish();  // this window's frame is rendered ...
                    if (readback) {
                        const Image back = win.read_back_buffer(3);
                        std::lock_guard lock(readback_mutex);
                        readback(w, k, back);
                    }
                    sync.arrive_and_wait();  // A: ... and so is every other window's: swap together
                    win.swap_buffers();
                    sync.arrive_and_wait();  // B: all swapped; the main thread polls events
                    sync.arrive_and_wait();  // C: polled; `stop` is the same for everyone now
                    if (stop.load()) break;
                }
            } catch (...) {
                errors[std::size_t(w)] = std::current_exception();
                stop = true;
                sync.arrive_and_drop();  // the others go on to the next check of `stop`, and end
            }
            WindowContext::release_current();
        });
    }
    for (long k = 0; k < presents; ++k) {
        sync.arrive_and_wait();  // A
        sync.arrive_and_wait();  // B
        for (auto& win : windows_) {
            win->poll_events();
            if (win->should_close()) stop = true;  // a closed window ends the play
        }
        sync.arrive_and_wait();  // C
        if (stop.load()) break;
    }
    for (auto& t : threads) t.join();
    for (auto& e : errors)
        if (e) std::rethrow_exception(e);

    windows_.front()->make_current();
    for (auto& list : textures) glDeleteTextures(GLsizei(list.size()), list.data());
    WindowContext::release_current();

    std::vector<std::vector<double>> times;
    std::vector<double> hz;
    for (auto& win : windows_) {
        times.push_back(win->present_times());
        hz.push_back(win->refresh_hz());
    }
    return sync_stats(times, hz);
}

}  // namespace compdisp::render
