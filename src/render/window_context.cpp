#include "render/window_context.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <mutex>

#define GLFW_INCLUDE_NONE
#include <GLFW/glfw3.h>
#include <fmt/format.h>

#include "core/error.h"
#include "render/gl.h"

namespace compdisp::render {

namespace {

// GLFW reports errors through a callback; keep the last one for the message.
std::mutex glfw_mutex;
std::string last_glfw_error;
// GLFW stays initialised (its X connection open) from the first use to the
// process exit: an X server resets when its last client disconnects, and a
// window opened during that reset fails (seen with Xvfb between tests).
bool glfw_ready = false;

void on_glfw_error(int code, const char* description) {
    last_glfw_error = fmt::format("{} (GLFW error 0x{:05x})", description ? description : "unknown", code);
}

bool init_glfw(std::string* why) {
    if (glfw_ready) return true;
    glfwSetErrorCallback(on_glfw_error);
    last_glfw_error.clear();
    if (glfwInit() == GLFW_TRUE) {
        glfw_ready = true;
        std::atexit([] { glfwTerminate(); });
        return true;
    }
    if (why) {
        const char* display = std::getenv("DISPLAY");
        *why = last_glfw_error.empty() ? std::string("glfwInit failed") : last_glfw_error;
        *why += display ? fmt::format(" (DISPLAY={})", display) : std::string(" (DISPLAY is not set)");
    }
    return false;
}

double steady_seconds() {
    return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count();
}

[[noreturn]] void fail(const std::string& problem) {
    throw_user_error("", "OpenGL context", "an OpenGL 4.5 core context in a window (GLFW, an X display)", "",
                     "cannot open the window: " + problem);
}

}  // namespace

PresentStats present_stats(const std::vector<double>& times, double refresh_hz) {
    PresentStats s;
    s.presents = int(times.size());
    s.refresh_hz = refresh_hz;
    if (times.size() < 2) return s;
    std::vector<double> d;
    d.reserve(times.size() - 1);
    for (std::size_t i = 1; i < times.size(); ++i) d.push_back(1000.0 * (times[i] - times[i - 1]));
    double sum = 0;
    for (double v : d) sum += v;
    s.mean_ms = sum / double(d.size());
    double var = 0;
    for (double v : d) var += (v - s.mean_ms) * (v - s.mean_ms);
    s.stddev_ms = std::sqrt(var / double(d.size()));
    s.min_ms = *std::min_element(d.begin(), d.end());
    s.max_ms = *std::max_element(d.begin(), d.end());
    std::vector<double> sorted = d;
    std::nth_element(sorted.begin(), sorted.begin() + std::ptrdiff_t(sorted.size() / 2), sorted.end());
    s.median_ms = sorted[sorted.size() / 2];
    for (double v : d) s.late += v > 1.5 * s.median_ms;
    return s;
}

struct WindowContext::Impl {
    GLFWwindow* window = nullptr;
};

WindowContext::WindowContext(const WindowOptions& o) : impl_(std::make_unique<Impl>()) {
    if (o.width < 1 || o.height < 1 || o.width > 16384 || o.height > 16384)
        throw_user_error("", "window size", "1..16384 x 1..16384 pixels", fmt::format("{} x {}", o.width, o.height),
                         "bad window size");
    std::lock_guard lock(glfw_mutex);
    std::string why;
    if (!init_glfw(&why)) fail("no window system: " + why);
    glfwDefaultWindowHints();
    glfwWindowHint(GLFW_CLIENT_API, GLFW_OPENGL_API);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MAJOR, 4);
    glfwWindowHint(GLFW_CONTEXT_VERSION_MINOR, 5);
    glfwWindowHint(GLFW_OPENGL_PROFILE, GLFW_OPENGL_CORE_PROFILE);
    glfwWindowHint(GLFW_OPENGL_FORWARD_COMPAT, GLFW_TRUE);
    glfwWindowHint(GLFW_VISIBLE, o.visible ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_RESIZABLE, o.resizable ? GLFW_TRUE : GLFW_FALSE);
    glfwWindowHint(GLFW_DOUBLEBUFFER, GLFW_TRUE);
    // Drive signals are code values: no sRGB conversion, no multisampling in the default framebuffer.
    glfwWindowHint(GLFW_SRGB_CAPABLE, GLFW_FALSE);
    glfwWindowHint(GLFW_SAMPLES, 0);
    GLFWmonitor* monitor = nullptr;
    if (o.fullscreen) {
        int count = 0;
        GLFWmonitor** monitors = glfwGetMonitors(&count);
        if (o.monitor < 0 || o.monitor >= count) {
            throw_user_error("", "monitor", fmt::format("0..{}", count - 1), fmt::format("{}", o.monitor),
                             count == 0 ? "no monitor is connected" : "no such monitor");
        }
        monitor = monitors[o.monitor];
    }
    int width = o.width, height = o.height;
    if (monitor) {
        const GLFWvidmode* mode = glfwGetVideoMode(monitor);
        width = mode->width;
        height = mode->height;
        glfwWindowHint(GLFW_REFRESH_RATE, mode->refreshRate);
    }
    GLFWwindow* share = o.share ? static_cast<GLFWwindow*>(o.share->native_window()) : nullptr;
    impl_->window = glfwCreateWindow(width, height, o.title.c_str(), monitor, share);
    if (!impl_->window) {
        const std::string error = last_glfw_error.empty() ? "glfwCreateWindow failed" : last_glfw_error;
        fail("no OpenGL 4.5 core context for a window: " + error);
    }
    if (!monitor && o.x >= 0 && o.y >= 0) glfwSetWindowPos(impl_->window, o.x, o.y);
    glfwMakeContextCurrent(impl_->window);
    swap_interval_ = o.swap_interval;
    glfwSwapInterval(swap_interval_);
    glfwGetFramebufferSize(impl_->window, &fb_width_, &fb_height_);
    GLFWmonitor* shown_on = monitor ? monitor : glfwGetPrimaryMonitor();
    if (shown_on)
        if (const GLFWvidmode* mode = glfwGetVideoMode(shown_on)) refresh_hz_ = mode->refreshRate;
    query_info(fmt::format("GLFW {} window (GLX), swap interval {}", glfwGetVersionString(), swap_interval_));
    detail::pin_loaded_libraries();
}

WindowContext::~WindowContext() {
    std::lock_guard lock(glfw_mutex);
    if (impl_->window) {
        if (glfwGetCurrentContext() == impl_->window) glfwMakeContextCurrent(nullptr);
        glfwDestroyWindow(impl_->window);
    }
}

void WindowContext::make_current() { glfwMakeContextCurrent(impl_->window); }

void WindowContext::release_current() { glfwMakeContextCurrent(nullptr); }

void* WindowContext::native_window() const { return impl_->window; }

void WindowContext::swap_buffers() {
    glfwSwapBuffers(impl_->window);
    present_times_.push_back(steady_seconds());
}

void WindowContext::poll_events() {
    glfwPollEvents();
    const int w = fb_width_, h = fb_height_;
    glfwGetFramebufferSize(impl_->window, &fb_width_, &fb_height_);
    resize_events_ += w != fb_width_ || h != fb_height_;
}

bool WindowContext::should_close() const { return glfwWindowShouldClose(impl_->window) == GLFW_TRUE; }
void WindowContext::request_close() { glfwSetWindowShouldClose(impl_->window, GLFW_TRUE); }

void WindowContext::resize(int width, int height) {
    CD_ASSERT(width >= 1 && height >= 1, "window resize to {} x {}", width, height);
    glfwSetWindowSize(impl_->window, width, height);
}

void WindowContext::bind_default_framebuffer() const {
    glBindFramebuffer(GL_FRAMEBUFFER, 0);
    glViewport(0, 0, fb_width_, fb_height_);
}

Image WindowContext::read_back_buffer(int channels) const {
    CD_ASSERT(channels == 3 || channels == 4, "read_back_buffer with {} channels", channels);
    const int w = fb_width_, h = fb_height_;
    std::vector<std::uint8_t> bytes(static_cast<std::size_t>(w) * h * 4);
    glBindFramebuffer(GL_READ_FRAMEBUFFER, 0);
    glReadBuffer(GL_BACK);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glReadPixels(0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, bytes.data());
    check_gl("read_back_buffer");
    Image img(w, h, channels);
    for (int y = 0; y < h; ++y) {
        const std::uint8_t* row = &bytes[static_cast<std::size_t>(h - 1 - y) * w * 4];  // GL rows go up
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < channels; ++c) img.at(x, y, c) = float(row[x * 4 + c]) / 255.0f;
    }
    return img;
}

bool window_system_available(std::string* why) {
    std::lock_guard lock(glfw_mutex);
    return init_glfw(why);
}

std::unique_ptr<WindowContext> create_window_context(const WindowOptions& options) {
    return std::make_unique<WindowContext>(options);
}

}  // namespace compdisp::render
