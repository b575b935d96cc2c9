// One OpenGL context abstraction for every backend: headless through EGL
// (Mesa llvmpipe in CI, the vendor driver on a GPU) and, later, a window with
// vsync for driving real panels (render/window_context.h). Code that renders takes a GlContext& and never
// asks which backend it has; a windowed backend adds a default framebuffer
// and swap_buffers().
#pragma once

#include <memory>
#include <string>

namespace compdisp::render {

struct GlInfo {
    std::string version;    // GL_VERSION
    std::string renderer;   // GL_RENDERER, e.g. "llvmpipe (LLVM 15.0.6, 256 bits)"
    std::string vendor;     // GL_VENDOR
    std::string glsl;       // GL_SHADING_LANGUAGE_VERSION
    std::string platform;   // how the context was made, e.g. "EGL surfaceless (Mesa)"
    int max_texture_size = 0;
    int max_array_layers = 0;
    int max_viewports = 0;
    int max_clip_distances = 0;
    bool software = false;  // a CPU rasterizer (llvmpipe, softpipe, swrast)
};

class GlContext {
public:
    virtual ~GlContext() = default;
    GlContext() = default;
    GlContext(const GlContext&) = delete;
    GlContext& operator=(const GlContext&) = delete;

    // Binds the context to the calling thread (GL calls go to the current context).
    virtual void make_current() = 0;
    // A window backend presents its default framebuffer (at vsync); headless has none.
    virtual bool has_window() const = 0;
    virtual void swap_buffers() {}

    const GlInfo& info() const { return info_; }

protected:
    void query_info(std::string platform);  // fills info_ from the current context
    GlInfo info_;
};

// An OpenGL 4.5 core context without a window: EGL on the surfaceless Mesa
// platform, else the first EGL device. Rendering goes to framebuffer objects.
// Throws UserError (field "OpenGL context") naming the EGL error when no such
// context can be made on this machine.
std::unique_ptr<GlContext> create_headless_context();

namespace detail {
// Marks every loaded library (the GL driver a backend just pulled in among
// them) as never unloaded; both backends call it after making their context.
void pin_loaded_libraries();
}  // namespace detail

}  // namespace compdisp::render
