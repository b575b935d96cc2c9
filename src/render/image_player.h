// Shows images in a window, one per present at vsync: drive signals and
// simulated views on a real panel (`compdisp view`). Pixels map 1:1 by
// default (a drive signal's codes reach the panel unchanged in an 8-bit
// default framebuffer), or scale to fit the window (nearest neighbour).
#pragma once

#include <cstdint>
#include <vector>

#include "core/quantize.h"
#include "render/gl.h"
#include "render/shader.h"
#include "render/window_context.h"

namespace compdisp::render {

class ImagePlayer {
public:
    explicit ImagePlayer(WindowContext& window);
    ~ImagePlayer();
    ImagePlayer(const ImagePlayer&) = delete;
    ImagePlayer& operator=(const ImagePlayer&) = delete;

    // Draws `codes` (8-bit, 1, 3 or 4 channels) into the window's back buffer,
    // centred, black around it; `fit` scales it to the window by an integer or
    // fractional factor keeping its aspect. Call window.present() to show it.
    void draw(const CodeImage& codes, bool fit = false);
    // Draws a texture made by upload_texture (in this context or one sharing
    // its objects: the synchronized player's windows share one set).
    void draw_texture(GLuint texture, int width, int height, bool fit = false);
    // An RGBA8 texture of 8-bit codes (grey repeated), in the current context.
    static GLuint upload_texture(const CodeImage& codes);

private:
    WindowContext& window_;
    ShaderProgram program_;
    GLuint texture_ = 0, vao_ = 0;
    int tex_width_ = 0, tex_height_ = 0;
    std::vector<std::uint8_t> rgba_;
};

}  // namespace compdisp::render
