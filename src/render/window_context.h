// The windowed backend of GlContext: an OpenGL 4.5 core context in a GLFW
// window (GLX on X11), presented at vsync (swap interval 1). Everything that
// renders into framebuffer objects works unchanged on it; the window adds a
// default framebuffer, present(), resize and close handling, and a record of
// when each frame was presented.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "render/context.h"

namespace compdisp::render {

class WindowContext;

struct WindowOptions {
    int width = 640, height = 480;  // client area in screen coordinates (windowed mode)
    std::string title = "compdisp";
    int swap_interval = 1;          // 1: vsync; 0: present immediately
    bool visible = true;
    bool resizable = true;
    // Full screen on monitor `monitor` (0 = primary) at its current video mode.
    bool fullscreen = false;
    int monitor = 0;
    // Windowed mode: the client area's top-left corner on the screen (-1: the window system's choice).
    int x = -1, y = -1;
    // Another window whose context shares its objects (textures, buffers, programs) with this one's.
    const WindowContext* share = nullptr;
};

// Intervals between consecutive presents (ms); from a window's present log.
struct PresentStats {
    int presents = 0;
    double mean_ms = 0, stddev_ms = 0, min_ms = 0, max_ms = 0, median_ms = 0;
    double refresh_hz = 0;  // the monitor's reported refresh rate (0 when unknown)
    // Intervals longer than 1.5 x the median: frames that missed a vblank.
    int late = 0;
};
PresentStats present_stats(const std::vector<double>& present_times_s, double refresh_hz = 0);

class WindowContext final : public GlContext {
public:
    explicit WindowContext(const WindowOptions& options);
    ~WindowContext() override;

    void make_current() override;
    // Makes no context current on the calling thread (before another thread takes this one).
    static void release_current();
    bool has_window() const override { return true; }
    // Presents the back buffer (blocks until vsync when the swap interval is 1)
    // and records the time it returned.
    void swap_buffers() override;
    void present() { swap_buffers(); }

    // Processes window events (resize, close); call once per frame.
    void poll_events();
    bool should_close() const;
    void request_close();
    // Asks the window system for a new client size; framebuffer_size() follows
    // once the window system has applied it (after poll_events). Mesa's software
    // GLX gives the back buffer its new size at the next present, so the first
    // frame drawn after a resize may still be cut to the old size there.
    void resize(int width, int height);
    // The default framebuffer in pixels (differs from the window size on HiDPI screens).
    int framebuffer_width() const { return fb_width_; }
    int framebuffer_height() const { return fb_height_; }
    int resize_events() const { return resize_events_; }  // size changes seen by poll_events

    // Binds the default framebuffer for drawing, whole-window viewport.
    void bind_default_framebuffer() const;
    // Reads the back buffer of the default framebuffer (what the next present
    // shows) as 8-bit values in [0, 1], row 0 at the top; call before present().
    Image read_back_buffer(int channels = 3) const;

    int swap_interval() const { return swap_interval_; }
    double refresh_hz() const { return refresh_hz_; }
    // Seconds (steady clock) at which each present returned.
    const std::vector<double>& present_times() const { return present_times_; }
    PresentStats stats() const { return present_stats(present_times_, refresh_hz_); }

    void* native_window() const;  // the GLFWwindow

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    int fb_width_ = 0, fb_height_ = 0, resize_events_ = 0, swap_interval_ = 1;
    double refresh_hz_ = 0;
    std::vector<double> present_times_;
};

// Whether a window can be opened here (an X display is reachable and GLFW
// initialises); `why` says what failed when not.
bool window_system_available(std::string* why = nullptr);

// Throws UserError (field "OpenGL context") naming the window-system error
// when there is no display or no OpenGL 4.5 core context can be made for a window.
std::unique_ptr<WindowContext> create_window_context(const WindowOptions& options = {});

}  // namespace compdisp::render
