#include "render/framebuffer.h"

#include <utility>
#include <vector>

namespace compdisp::render {

Framebuffer::Framebuffer(int width, int height, ColorFormat format, bool depth, DepthFormat depth_format)
    : width_(width), height_(height) {
    CD_ASSERT(width > 0 && height > 0, "framebuffer size {}x{}", width, height);
    GLint max_size = 0;
    glGetIntegerv(GL_MAX_TEXTURE_SIZE, &max_size);
    CD_ASSERT(width <= max_size && height <= max_size, "framebuffer {}x{} exceeds GL_MAX_TEXTURE_SIZE {}", width,
              height, max_size);
    const GLenum internal = format == ColorFormat::rgba32f ? GL_RGBA32F
                            : format == ColorFormat::rgba16f ? GL_RGBA16F
                                                             : GL_RGBA8;
    glCreateTextures(GL_TEXTURE_2D, 1, &color_);
    glTextureStorage2D(color_, 1, internal, width, height);
    glTextureParameteri(color_, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
    glTextureParameteri(color_, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
    glTextureParameteri(color_, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
    glTextureParameteri(color_, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
    glCreateFramebuffers(1, &fbo_);
    glNamedFramebufferTexture(fbo_, GL_COLOR_ATTACHMENT0, color_, 0);
    if (depth) {
        glCreateRenderbuffers(1, &depth_);
        const GLenum depth_internal = depth_format == DepthFormat::float32   ? GL_DEPTH_COMPONENT32F
                                     : depth_format == DepthFormat::unorm24 ? GL_DEPTH_COMPONENT24
                                                                            : GL_DEPTH_COMPONENT16;
        glNamedRenderbufferStorage(depth_, depth_internal, width, height);
        glNamedFramebufferRenderbuffer(fbo_, GL_DEPTH_ATTACHMENT, GL_RENDERBUFFER, depth_);
    }
    const GLenum status = glCheckNamedFramebufferStatus(fbo_, GL_FRAMEBUFFER);
    CD_ASSERT(status == GL_FRAMEBUFFER_COMPLETE, "framebuffer incomplete: 0x{:04x}", status);
    check_gl("Framebuffer");
}

void Framebuffer::release() {
    if (fbo_) glDeleteFramebuffers(1, &fbo_);
    if (color_) glDeleteTextures(1, &color_);
    if (depth_) glDeleteRenderbuffers(1, &depth_);
    fbo_ = color_ = depth_ = 0;
}
Framebuffer::~Framebuffer() { release(); }
Framebuffer::Framebuffer(Framebuffer&& o) noexcept
    : width_(o.width_), height_(o.height_), fbo_(std::exchange(o.fbo_, 0)), color_(std::exchange(o.color_, 0)),
      depth_(std::exchange(o.depth_, 0)) {}
Framebuffer& Framebuffer::operator=(Framebuffer&& o) noexcept {
    if (this != &o) {
        release();
        width_ = o.width_;
        height_ = o.height_;
        fbo_ = std::exchange(o.fbo_, 0);
        color_ = std::exchange(o.color_, 0);
        depth_ = std::exchange(o.depth_, 0);
    }
    return *this;
}

void Framebuffer::bind() const {
    glBindFramebuffer(GL_FRAMEBUFFER, fbo_);
    glViewport(0, 0, width_, height_);
}

void Framebuffer::clear(float r, float g, float b, float a) const {
    const float c[4] = {r, g, b, a};
    glClearNamedFramebufferfv(fbo_, GL_COLOR, 0, c);
    if (depth_) {
        const float d = 1.0f;
        glClearNamedFramebufferfv(fbo_, GL_DEPTH, 0, &d);
    }
}

Image Framebuffer::read(int channels) const { return read({0, 0, width_, height_}, channels); }

Image Framebuffer::read(Rect r, int channels) const {
    CD_ASSERT(channels == 3 || channels == 4, "read with {} channels", channels);
    CD_ASSERT(r.x >= 0 && r.y >= 0 && r.x + r.width <= width_ && r.y + r.height <= height_, "read outside target");
    std::vector<float> rows(static_cast<std::size_t>(r.width) * r.height * channels);
    glPixelStorei(GL_PACK_ALIGNMENT, 1);
    glGetTextureSubImage(color_, 0, r.x, r.y, 0, r.width, r.height, 1, channels == 4 ? GL_RGBA : GL_RGB, GL_FLOAT,
                         static_cast<GLsizei>(rows.size() * sizeof(float)), rows.data());
    check_gl("Framebuffer::read");
    Image img(r.width, r.height, channels);
    const std::size_t row_len = static_cast<std::size_t>(r.width) * channels;
    for (int y = 0; y < r.height; ++y) {
        const float* src = rows.data() + static_cast<std::size_t>(r.height - 1 - y) * row_len;
        std::copy(src, src + row_len, img.row(y));
    }
    return img;
}

GpuTimer::GpuTimer() { glGenQueries(2, queries_); }
GpuTimer::~GpuTimer() { glDeleteQueries(2, queries_); }
void GpuTimer::begin() { glQueryCounter(queries_[0], GL_TIMESTAMP); }
void GpuTimer::end() { glQueryCounter(queries_[1], GL_TIMESTAMP); }
double GpuTimer::milliseconds() const {
    GLuint64 start = 0, stop = 0;
    glGetQueryObjectui64v(queries_[0], GL_QUERY_RESULT, &start);
    glGetQueryObjectui64v(queries_[1], GL_QUERY_RESULT, &stop);
    return stop >= start ? static_cast<double>(stop - start) * 1e-6 : 0.0;
}

}  // namespace compdisp::render
