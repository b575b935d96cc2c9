#include "render/context.h"

#include <dlfcn.h>
#include <link.h>
#include <malloc.h>

#include <EGL/egl.h>
#include <EGL/eglext.h>

#include <cstring>
#include <vector>

#include <fmt/format.h>

#include "core/error.h"
#include "render/gl.h"

namespace compdisp::render {

std::string gl_error_name(GLenum e) {
    switch (e) {
        case GL_INVALID_ENUM: return "GL_INVALID_ENUM";
        case GL_INVALID_VALUE: return "GL_INVALID_VALUE";
        case GL_INVALID_OPERATION: return "GL_INVALID_OPERATION";
        case GL_INVALID_FRAMEBUFFER_OPERATION: return "GL_INVALID_FRAMEBUFFER_OPERATION";
        case GL_OUT_OF_MEMORY: return "GL_OUT_OF_MEMORY";
        default: return fmt::format("GL error 0x{:04x}", e);
    }
}

void check_gl(const char* where) {
    const GLenum e = glGetError();
    CD_ASSERT(e == GL_NO_ERROR, "OpenGL error {} in {}", gl_error_name(e), where);
}

void set_float_attribs(GLuint vao, std::initializer_list<FloatAttrib> attribs, GLuint binding) {
    GLuint index = 0;
    for (const FloatAttrib& a : attribs) {
        glEnableVertexArrayAttrib(vao, index);
        glVertexArrayAttribFormat(vao, index, a.size, GL_FLOAT, GL_FALSE, a.offset);
        glVertexArrayAttribBinding(vao, index, binding);
        ++index;
    }
}

void GlContext::query_info(std::string platform) {
    auto str = [](GLenum name) {
        const auto* s = glGetString(name);
        return s ? std::string(reinterpret_cast<const char*>(s)) : std::string();
    };
    info_.version = str(GL_VERSION);
    info_.renderer = str(GL_RENDERER);
    info_.vendor = str(GL_VENDOR);
    info_.glsl = str(GL_SHADING_LANGUAGE_VERSION);
    info_.platform = std::move(platform);
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &info_.max_texture_size);
    glGetIntegerv(GL_MAX_ARRAY_TEXTURE_LAYERS, &info_.max_array_layers);
    glGetIntegerv(GL_MAX_VIEWPORTS, &info_.max_viewports);
    glGetIntegerv(GL_MAX_CLIP_DISTANCES, &info_.max_clip_distances);
    for (const char* sw : {"llvmpipe", "softpipe", "swrast", "SwiftShader"})
        if (info_.renderer.find(sw) != std::string::npos) info_.software = true;
    if (info_.software) {
        // A software rasterizer allocates each frame's binned commands and
        // vertices from the heap (tens of MB per frame at 100k triangles) and
        // frees them at the end of the frame. glibc's default trims the heap top
        // back to the system once more than 128 KiB is free, so every frame
        // faulted its memory in again: 3x the CPU time per frame until glibc's
        // adaptive thresholds happened to rise (measured with bench_multiplanar,
        // docs/performance.md). Keep freed memory in the process instead.
        mallopt(M_MMAP_THRESHOLD, 32 << 20);
        mallopt(M_TRIM_THRESHOLD, 512 << 20);
    }
}

namespace {

std::string egl_error_name(EGLint e) {
    switch (e) {
        case EGL_SUCCESS: return "EGL_SUCCESS";
        case EGL_NOT_INITIALIZED: return "EGL_NOT_INITIALIZED";
        case EGL_BAD_ACCESS: return "EGL_BAD_ACCESS";
        case EGL_BAD_ALLOC: return "EGL_BAD_ALLOC";
        case EGL_BAD_ATTRIBUTE: return "EGL_BAD_ATTRIBUTE";
        case EGL_BAD_CONFIG: return "EGL_BAD_CONFIG";
        case EGL_BAD_CONTEXT: return "EGL_BAD_CONTEXT";
        case EGL_BAD_DISPLAY: return "EGL_BAD_DISPLAY";
        case EGL_BAD_MATCH: return "EGL_BAD_MATCH";
        case EGL_BAD_PARAMETER: return "EGL_BAD_PARAMETER";
        default: return fmt::format("EGL error 0x{:04x}", e);
    }
}

bool has_extension(const char* list, const char* name) {
    if (!list) return false;
    const std::size_t n = std::strlen(name);
    for (const char* p = std::strstr(list, name); p; p = std::strstr(p + 1, name))
        if ((p == list || p[-1] == ' ') && (p[n] == ' ' || p[n] == '\0')) return true;
    return false;
}

class EglHeadlessContext final : public GlContext {
public:
    EglHeadlessContext() {
        const char* client_ext = eglQueryString(EGL_NO_DISPLAY, EGL_EXTENSIONS);
        auto get_platform_display =
            reinterpret_cast<PFNEGLGETPLATFORMDISPLAYEXTPROC>(eglGetProcAddress("eglGetPlatformDisplayEXT"));
        std::vector<std::string> tried;
        std::string platform;
        if (get_platform_display && has_extension(client_ext, "EGL_MESA_platform_surfaceless")) {
            display_ = get_platform_display(EGL_PLATFORM_SURFACELESS_MESA, EGL_DEFAULT_DISPLAY, nullptr);
            if (try_initialize()) platform = "EGL surfaceless (Mesa)";
            else tried.push_back("surfaceless: " + egl_error_name(eglGetError()));
        }
        if (platform.empty() && get_platform_display && has_extension(client_ext, "EGL_EXT_platform_device")) {
            auto query_devices =
                reinterpret_cast<PFNEGLQUERYDEVICESEXTPROC>(eglGetProcAddress("eglQueryDevicesEXT"));
            EGLDeviceEXT devices[16];
            EGLint count = 0;
            if (query_devices && query_devices(16, devices, &count)) {
                for (EGLint i = 0; i < count && platform.empty(); ++i) {
                    display_ = get_platform_display(EGL_PLATFORM_DEVICE_EXT, devices[i], nullptr);
                    if (try_initialize()) platform = fmt::format("EGL device {}", i);
                    else tried.push_back(fmt::format("device {}: {}", i, egl_error_name(eglGetError())));
                }
            }
        }
        if (platform.empty()) {
            fail(tried.empty() ? std::string("no EGL platform without a window (EGL_MESA_platform_surfaceless or "
                                             "EGL_EXT_platform_device) is offered")
                               : fmt::format("eglInitialize failed ({})", fmt::join(tried, "; ")));
        }
        if (!eglBindAPI(EGL_OPENGL_API)) fail("eglBindAPI(EGL_OPENGL_API): " + egl_error_name(eglGetError()));
        const EGLint attribs[] = {EGL_CONTEXT_MAJOR_VERSION, 4, EGL_CONTEXT_MINOR_VERSION, 5,
                                  EGL_CONTEXT_OPENGL_PROFILE_MASK, EGL_CONTEXT_OPENGL_CORE_PROFILE_BIT, EGL_NONE};
        // Without a window there is no surface, so no config is needed (EGL_KHR_no_config_context,
        // core in EGL 1.5); fall back to the first config where it is not offered.
        EGLConfig config = EGL_NO_CONFIG_KHR;
        if (!has_extension(eglQueryString(display_, EGL_EXTENSIONS), "EGL_KHR_no_config_context")) {
            const EGLint want[] = {EGL_RENDERABLE_TYPE, EGL_OPENGL_BIT, EGL_NONE};
            EGLint n = 0;
            if (!eglChooseConfig(display_, want, &config, 1, &n) || n < 1)
                fail("no EGL config renders OpenGL: " + egl_error_name(eglGetError()));
        }
        context_ = eglCreateContext(display_, config, EGL_NO_CONTEXT, attribs);
        if (context_ == EGL_NO_CONTEXT)
            fail("eglCreateContext(OpenGL 4.5 core): " + egl_error_name(eglGetError()) + " on " + platform);
        make_current();
        query_info(platform);
        detail::pin_loaded_libraries();
    }

    ~EglHeadlessContext() override {
        if (display_ != EGL_NO_DISPLAY) {
            eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, EGL_NO_CONTEXT);
            if (context_ != EGL_NO_CONTEXT) eglDestroyContext(display_, context_);
            eglTerminate(display_);
        }
    }

    void make_current() override {
        if (!eglMakeCurrent(display_, EGL_NO_SURFACE, EGL_NO_SURFACE, context_))
            fail("eglMakeCurrent: " + egl_error_name(eglGetError()));
    }
    bool has_window() const override { return false; }

private:
    bool try_initialize() {
        if (display_ == EGL_NO_DISPLAY) return false;
        EGLint major = 0, minor = 0;
        if (eglInitialize(display_, &major, &minor)) return true;
        display_ = EGL_NO_DISPLAY;
        return false;
    }
    [[noreturn]] void fail(const std::string& problem) {
        if (display_ != EGL_NO_DISPLAY) eglTerminate(display_);
        display_ = EGL_NO_DISPLAY;
        throw_user_error("", "OpenGL context", "an OpenGL 4.5 core context through EGL without a window", "",
                         "cannot create the rendering context: " + problem);
    }

    EGLDisplay display_ = EGL_NO_DISPLAY;
    EGLContext context_ = EGL_NO_CONTEXT;
};

}  // namespace

// Marks every loaded library (the GL driver that EGL just pulled in among them)
// as never unloaded: a later context reuses the driver instead of loading it
// again, and sanitizer reports about the driver's own allocations keep their
// symbols after eglTerminate.
void detail::pin_loaded_libraries() {
    dl_iterate_phdr(
        [](dl_phdr_info* info, std::size_t, void*) {
            if (info->dlpi_name && info->dlpi_name[0]) dlopen(info->dlpi_name, RTLD_NOW | RTLD_NOLOAD | RTLD_NODELETE);
            return 0;
        },
        nullptr);
}

std::unique_ptr<GlContext> create_headless_context() { return std::make_unique<EglHeadlessContext>(); }

}  // namespace compdisp::render
