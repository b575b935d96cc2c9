#include "render/image_player.h"

#include <algorithm>

#include "core/error.h"

namespace compdisp::render {

namespace {
// A full-window triangle; the fragment stage fetches the texel under each
// window pixel (no filtering, so codes pass unchanged at scale 1).
const char* kVertex = R"(#version 450 core
void main() {
    const vec2 p[3] = vec2[3](vec2(-1, -1), vec2(3, -1), vec2(-1, 3));
    gl_Position = vec4(p[gl_VertexID], 0, 1);
}
)";
const char* kFragment = R"(#version 450 core
uniform sampler2D u_image;
uniform vec2 u_origin;   // window pixel (bottom-left origin) of the image's bottom-left corner
uniform float u_scale;   // window pixels per image pixel
uniform ivec2 u_size;
out vec4 color;
void main() {
    ivec2 t = ivec2(floor((gl_FragCoord.xy - u_origin) / u_scale));
    if (any(lessThan(t, ivec2(0))) || any(greaterThanEqual(t, u_size))) { color = vec4(0, 0, 0, 1); return; }
    color = vec4(texelFetch(u_image, ivec2(t.x, u_size.y - 1 - t.y), 0).rgb, 1);  // texture row 0 = image top
}
)";
}  // namespace

ImagePlayer::ImagePlayer(WindowContext& window)
    : window_(window),
      program_("image player", {{ShaderStage::vertex, kVertex}, {ShaderStage::fragment, kFragment}}) {
    glCreateVertexArrays(1, &vao_);
}

ImagePlayer::~ImagePlayer() {
    if (texture_) glDeleteTextures(1, &texture_);
    if (vao_) glDeleteVertexArrays(1, &vao_);
}

namespace {
// Codes (at most 8 bits) as RGBA8 texels; fewer bits are the panel's top bits
// (bit replication is not what a panel gets).
void to_rgba(const CodeImage& codes, std::vector<std::uint8_t>& rgba) {
    CD_ASSERT(codes.bits() <= 8, "ImagePlayer draws 8-bit codes, got {} bits", codes.bits());
    const int w = codes.width(), h = codes.height(), nc = codes.channels();
    rgba.assign(static_cast<std::size_t>(w) * h * 4, 255);
    const int shift = 8 - codes.bits();
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c)
                rgba[(static_cast<std::size_t>(y) * w + x) * 4 + std::size_t(c)] =
                    static_cast<std::uint8_t>(codes.at(x, y, nc >= 3 ? c : 0) << shift);
}
}  // namespace

GLuint ImagePlayer::upload_texture(const CodeImage& codes) {
    std::vector<std::uint8_t> rgba;
    to_rgba(codes, rgba);
    GLuint t = 0;
    glCreateTextures(GL_TEXTURE_2D, 1, &t);
    glTextureStorage2D(t, 1, GL_RGBA8, codes.width(), codes.height());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(t, 0, 0, 0, codes.width(), codes.height(), GL_RGBA, GL_UNSIGNED_BYTE, rgba.data());
    check_gl("ImagePlayer::upload_texture");
    return t;
}

void ImagePlayer::draw(const CodeImage& codes, bool fit) {
    const int w = codes.width(), h = codes.height();
    if (w != tex_width_ || h != tex_height_) {
        if (texture_) glDeleteTextures(1, &texture_);
        glCreateTextures(GL_TEXTURE_2D, 1, &texture_);
        glTextureStorage2D(texture_, 1, GL_RGBA8, w, h);
        tex_width_ = w;
        tex_height_ = h;
    }
    to_rgba(codes, rgba_);
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(texture_, 0, 0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, rgba_.data());
    draw_texture(texture_, w, h, fit);
}

void ImagePlayer::draw_texture(GLuint texture, int w, int h, bool fit) {
    window_.bind_default_framebuffer();
    const double fw = window_.framebuffer_width(), fh = window_.framebuffer_height();
    const double scale = fit ? std::min(fw / w, fh / h) : 1.0;
    const double ox = std::floor((fw - scale * w) / 2), oy = std::floor((fh - scale * h) / 2);
    glDisable(GL_DEPTH_TEST);
    program_.use();
    glBindTextureUnit(0, texture);
    glUniform1i(program_.uniform("u_image"), 0);
    glUniform2f(program_.uniform("u_origin"), float(ox), float(oy));
    glUniform1f(program_.uniform("u_scale"), float(scale));
    glUniform2i(program_.uniform("u_size"), w, h);
    glBindVertexArray(vao_);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    check_gl("ImagePlayer::draw");
}

}  // namespace compdisp::render
