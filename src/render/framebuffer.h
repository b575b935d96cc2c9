// Off-screen render targets: a colour texture (linear float or 8-bit) and a
// depth buffer (32-bit float unless asked otherwise), read back into Image with row 0 at the top.
#pragma once

#include "core/image.h"
#include "render/gl.h"

namespace compdisp::render {

enum class ColorFormat { rgba32f, rgba16f, rgba8 };
// The depth attachment's format (32-bit float unless a cheaper one suffices).
enum class DepthFormat { float32, unorm24, unorm16 };

class Framebuffer {
public:
    Framebuffer() = default;
    Framebuffer(int width, int height, ColorFormat format = ColorFormat::rgba32f, bool depth = true,
                DepthFormat depth_format = DepthFormat::float32);
    ~Framebuffer();
    Framebuffer(Framebuffer&& o) noexcept;
    Framebuffer& operator=(Framebuffer&& o) noexcept;
    Framebuffer(const Framebuffer&) = delete;
    Framebuffer& operator=(const Framebuffer&) = delete;

    int width() const { return width_; }
    int height() const { return height_; }
    GLuint id() const { return fbo_; }
    GLuint color_texture() const { return color_; }

    // Binds for drawing with the whole target as viewport.
    void bind() const;
    void clear(float r, float g, float b, float a = 1.0f) const;
    // The colour of a rectangle (GL window coordinates: origin bottom-left) as
    // an Image with `channels` (3 or 4), flipped so that row 0 is the top row.
    Image read(int channels = 3) const;
    Image read(Rect gl_rect, int channels = 3) const;

private:
    void release();
    int width_ = 0, height_ = 0;
    GLuint fbo_ = 0, color_ = 0, depth_ = 0;
};

// GPU time of a span of commands: two GL_TIMESTAMP queries around them
// (Mesa 22's llvmpipe returns a garbage GL_TIME_ELAPSED for a context's first
// query, timestamps are right from the start). milliseconds() waits for the result.
class GpuTimer {
public:
    GpuTimer();
    ~GpuTimer();
    GpuTimer(const GpuTimer&) = delete;
    GpuTimer& operator=(const GpuTimer&) = delete;
    void begin();
    void end();
    double milliseconds() const;

private:
    GLuint queries_[2] = {0, 0};
};

}  // namespace compdisp::render
