#include "displays/curved/simulate.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "render/framebuffer.h"
#include "render/gl.h"
#include "render/shader.h"

namespace compdisp::curved {

using namespace render;

namespace {
const char* kMeshVertex = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec2 a_st;
uniform mat4 u_view_projection;
out vec2 v_st;
void main() {
    v_st = a_st;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";
const char* kMeshFragment = R"(#version 450 core
in vec2 v_st;
uniform sampler2D u_base;
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(texture(u_base, v_st).rgb, 1.0); }
)";
}  // namespace

Image simulate_view(GlContext& gl, const CurvedDisplay& d, const Image& base, const PinholeCamera& cam, int ss, Image* mask) {
    gl.make_current();
    const ParametricSurface& surf = *d.surface;
    const TextureMapping mapping = d.texture_mapping();
    const int nu = d.mesh_segments, nv = std::max(4, d.mesh_segments / 2);
    const Vec2 ext = surf.v_extent();
    std::vector<float> verts;
    verts.reserve(std::size_t((nu + 1) * (nv + 1)) * 5);
    for (int j = 0; j <= nv; ++j)
        for (int i = 0; i <= nu; ++i) {
            const Vec2 uv(double(i) / nu, ext.x() + (ext.y() - ext.x()) * j / nv);
            const Vec3 p = surf.point(uv);
            const Vec2 st = mapping.to_texture(uv);
            for (double c : {p.x(), p.y(), p.z(), st.x(), st.y()}) verts.push_back(float(c));
        }
    std::vector<std::uint32_t> idx;
    for (int j = 0; j < nv; ++j)
        for (int i = 0; i < nu; ++i) {
            const std::uint32_t a = std::uint32_t(j * (nu + 1) + i), b = a + 1, c = a + std::uint32_t(nu + 1), e = c + 1;
            for (std::uint32_t k : {a, b, e, a, e, c}) idx.push_back(k);
        }
    GLuint vao = 0, vbo = 0, ebo = 0, tex = 0;
    glCreateBuffers(1, &vbo);
    glNamedBufferData(vbo, GLsizeiptr(verts.size() * sizeof(float)), verts.data(), GL_STATIC_DRAW);
    glCreateBuffers(1, &ebo);
    glNamedBufferData(ebo, GLsizeiptr(idx.size() * sizeof(std::uint32_t)), idx.data(), GL_STATIC_DRAW);
    glCreateVertexArrays(1, &vao);
    glVertexArrayVertexBuffer(vao, 0, vbo, 0, 5 * sizeof(float));
    glVertexArrayElementBuffer(vao, ebo);
    render::set_float_attribs(vao, {{3, 0}, {2, 3 * sizeof(float)}});  // position, uv
    // The base texture, row 0 at the top of the Image = t = 1 (GL's last row).
    Image rgb(base.width(), base.height(), 3);
    for (int y = 0; y < base.height(); ++y)
        for (int x = 0; x < base.width(); ++x)
            for (int c = 0; c < 3; ++c) rgb.at(x, base.height() - 1 - y, c) = base.at(x, y, std::min(c, base.channels() - 1));
    glCreateTextures(GL_TEXTURE_2D, 1, &tex);
    glTextureStorage2D(tex, 1, GL_RGB32F, base.width(), base.height());
    glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
    glTextureSubImage2D(tex, 0, 0, 0, base.width(), base.height(), GL_RGB, GL_FLOAT, rgb.values().data());
    glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
    glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_S, mapping.periodic_s() ? GL_REPEAT : GL_CLAMP_TO_EDGE);
    glTextureParameteri(tex, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);

    const ShaderProgram prog("curved display mesh", {{ShaderStage::vertex, kMeshVertex}, {ShaderStage::fragment, kMeshFragment}});
    const int w = cam.width * ss, h = cam.height * ss;
    Framebuffer fb(w, h, ColorFormat::rgba32f, true);
    fb.bind();
    glClearColor(0, 0, 0, 0);
    glClearDepth(1.0);
    glClear(GL_COLOR_BUFFER_BIT | GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glDisable(GL_CULL_FACE);
    prog.use();
    const Eigen::Matrix4f vp = (cam.projection() * cam.view()).cast<float>();
    glUniformMatrix4fv(prog.uniform("u_view_projection"), 1, GL_FALSE, vp.data());
    glUniform1i(prog.uniform("u_base"), 0);
    glBindTextureUnit(0, tex);
    glBindVertexArray(vao);
    glDrawElements(GL_TRIANGLES, GLsizei(idx.size()), GL_UNSIGNED_INT, nullptr);
    glBindVertexArray(0);
    glDisable(GL_DEPTH_TEST);
    const Image big = fb.read(4);
    check_gl("curved simulate_view");
    glDeleteVertexArrays(1, &vao);
    glDeleteBuffers(1, &vbo);
    glDeleteBuffers(1, &ebo);
    glDeleteTextures(1, &tex);

    Image out(cam.width, cam.height, 3, 0.0f);
    if (mask) *mask = Image(cam.width, cam.height, 1, 0.0f);
    for (int y = 0; y < cam.height; ++y)
        for (int x = 0; x < cam.width; ++x) {
            double acc[4] = {0, 0, 0, 0};
            for (int j = 0; j < ss; ++j)
                for (int i = 0; i < ss; ++i) {
                    const float* p = big.pixel(x * ss + i, y * ss + j);
                    for (int c = 0; c < 4; ++c) acc[c] += p[c];
                }
            const double n = double(ss * ss);
            for (int c = 0; c < 3; ++c) out.at(x, y, c) = float(acc[c] / n);
            if (mask) mask->at(x, y, 0) = acc[3] / n > 0.999 ? 1.0f : 0.0f;
        }
    return out;
}

PinholeCamera viewer_camera(const CurvedDisplay& d, const Vec3& eye, const WorldScene& scene, int size) {
    PinholeCamera cam;
    cam.eye = eye;
    cam.width = cam.height = size;
    cam.near_z = 0.001;
    cam.far_z = 1000;
    const Vec3 c = d.surface->center();
    if (d.side == ViewSide::outside) {
        cam.target = c;
        const double dist = (eye - c).norm();
        cam.fovy_radians = std::min(2.6, 2.3 * std::asin(std::min(1.0, d.surface->bounding_radius() / dist)));
    } else {
        Vec3 target = 0.5 * (scene.bounds_min + scene.bounds_max);
        if ((target - eye).norm() < 1e-3 * d.surface->bounding_radius()) target = eye + Vec3(0, 0, -1);
        cam.target = target;
        cam.fovy_radians = 1.7;
    }
    const Vec3 fwd = (cam.target - eye).normalized();
    cam.up = std::abs(fwd.y()) > 0.99 ? Vec3(0, 0, -1) : Vec3(0, 1, 0);
    return cam;
}

PinholeCamera third_person_camera(const CurvedDisplay& d, int size) {
    const double r = d.surface->bounding_radius();
    const Vec3 c = d.surface->center();
    PinholeCamera cam;
    cam.eye = d.third_person_eye.value_or(c + Vec3(-3.0 * r, 2.5 * r, 3.0 * r));
    cam.target = c;
    cam.fovy_radians = 2 * std::atan(1.3 * r / std::max((cam.eye - c).norm(), 1e-9));
    cam.width = cam.height = size;
    cam.near_z = 0.001;
    cam.far_z = 1000;
    return cam;
}

}  // namespace compdisp::curved
