#include "render/scene_renderer.h"

#include <array>

#include "core/error.h"

namespace compdisp::render {

const std::string& shading_glsl() {
    static const std::string s = R"(
uniform vec3 u_base_color;
uniform bool u_has_texture;
uniform sampler2D u_texture;
uniform vec3 u_light_dir;   // unit, towards the light
uniform float u_ambient;
uniform float u_intensity;
vec3 shade_surface(vec3 normal, vec2 uv) {
    vec3 albedo = u_base_color;
    if (u_has_texture) albedo *= texture(u_texture, uv).rgb;
    float lambert = max(0.0, dot(normalize(normal), u_light_dir));
    return albedo * (u_ambient + (1.0 - u_ambient) * u_intensity * lambert);
}
)";
    return s;
}

const std::string& scene_vertex_glsl() {
    static const std::string s = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
uniform mat4 u_view_projection;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
void main() {
    v_world = a_position;
    v_normal = a_normal;
    v_uv = a_uv;
    gl_Position = u_view_projection * vec4(a_position, 1.0);
}
)";
    return s;
}

const std::string& scene_fragment_glsl() {
    static const std::string s = std::string(R"(#version 450 core
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
layout(location = 0) out vec4 o_color;
)") + shading_glsl() + R"(
void main() { o_color = vec4(shade_surface(v_normal, v_uv), 1.0); }
)";
    return s;
}

namespace {
struct Vertex {
    float position[3], normal[3], uv[2];
};

std::vector<Vertex> pack(const WorldScene& s) {
    std::vector<Vertex> v(s.positions.size());
    for (std::size_t i = 0; i < v.size(); ++i)
        for (int k = 0; k < 3; ++k) {
            v[i].position[k] = static_cast<float>(s.positions[i][k]);
            v[i].normal[k] = static_cast<float>(s.normals[i][k]);
            if (k < 2) v[i].uv[k] = static_cast<float>(s.uvs[i][k]);
        }
    return v;
}
}  // namespace

SceneRenderer::SceneRenderer(const WorldScene& scene) : scene_(scene) {
    const auto vertices = pack(scene);
    glCreateBuffers(1, &vbo_);
    glNamedBufferData(vbo_, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data(), GL_DYNAMIC_DRAW);
    glCreateBuffers(1, &ebo_);
    glNamedBufferData(ebo_, GLsizeiptr(scene.indices.size() * sizeof(std::uint32_t)), scene.indices.data(),
                      GL_STATIC_DRAW);
    glCreateVertexArrays(1, &vao_);
    glVertexArrayVertexBuffer(vao_, 0, vbo_, 0, sizeof(Vertex));
    glVertexArrayElementBuffer(vao_, ebo_);
    set_float_attribs(vao_, {{3, offsetof(Vertex, position)}, {3, offsetof(Vertex, normal)}, {2, offsetof(Vertex, uv)}});
    auto make_texture = [](int w, int h, const std::uint8_t* data) {
        GLuint t = 0;
        glCreateTextures(GL_TEXTURE_2D, 1, &t);
        glTextureStorage2D(t, 1, GL_SRGB8_ALPHA8, w, h);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 1);
        glTextureSubImage2D(t, 0, 0, 0, w, h, GL_RGBA, GL_UNSIGNED_BYTE, data);
        // No mipmaps: the ray caster samples bilinearly at one level too.
        glTextureParameteri(t, GL_TEXTURE_MIN_FILTER, GL_LINEAR);
        glTextureParameteri(t, GL_TEXTURE_MAG_FILTER, GL_LINEAR);
        glTextureParameteri(t, GL_TEXTURE_WRAP_S, GL_REPEAT);
        glTextureParameteri(t, GL_TEXTURE_WRAP_T, GL_REPEAT);
        return t;
    };
    const std::uint8_t white[4] = {255, 255, 255, 255};
    white_ = make_texture(1, 1, white);
    for (const auto& t : *scene.textures) textures_.push_back(make_texture(t.width, t.height, t.srgb8.data()));
    check_gl("SceneRenderer");
}

SceneRenderer::~SceneRenderer() {
    glDeleteVertexArrays(1, &vao_);
    glDeleteBuffers(1, &vbo_);
    glDeleteBuffers(1, &ebo_);
    glDeleteTextures(1, &white_);
    if (!textures_.empty()) glDeleteTextures(GLsizei(textures_.size()), textures_.data());
}

void SceneRenderer::update(const WorldScene& scene) {
    CD_ASSERT(scene.positions.size() == scene_.positions.size(), "update with a different vertex count");
    const auto vertices = pack(scene);
    glNamedBufferSubData(vbo_, 0, GLsizeiptr(vertices.size() * sizeof(Vertex)), vertices.data());
}

void SceneRenderer::set_light_uniforms(const ShaderProgram& p) const {
    const Vec3 l = scene_.light.direction.normalized();
    glUniform3f(p.uniform("u_light_dir"), float(l.x()), float(l.y()), float(l.z()));
    glUniform1f(p.uniform("u_ambient"), float(scene_.light.ambient));
    glUniform1f(p.uniform("u_intensity"), float(scene_.light.intensity));
    glUniform1i(p.uniform("u_texture"), 0);
}

void SceneRenderer::bind_material(const ShaderProgram& p, std::size_t g) const {
    const Material& m = scene_.materials[scene_.groups[g].material];
    glUniform3f(p.uniform("u_base_color"), float(m.base_color.x()), float(m.base_color.y()), float(m.base_color.z()));
    glUniform1i(p.uniform("u_has_texture"), m.texture >= 0);
    glBindTextureUnit(0, m.texture >= 0 ? textures_[m.texture] : white_);
}

void SceneRenderer::draw(const ShaderProgram& p, GLuint elements, const std::vector<Range>* ranges) const {
    glBindVertexArray(vao_);
    if (elements) glVertexArrayElementBuffer(vao_, elements);
    const GLint first_tri = p.uniform("u_group_first_triangle");
    for (std::size_t g = 0; g < scene_.groups.size(); ++g) {
        const auto& group = scene_.groups[g];
        const std::size_t first = ranges ? (*ranges)[g].first_index : group.first_index;
        const std::size_t count = ranges ? (*ranges)[g].index_count : group.index_count;
        if (count == 0) continue;
        bind_material(p, g);
        if (first_tri >= 0) glUniform1i(first_tri, GLint(first / 3));
        glDrawElements(GL_TRIANGLES, GLsizei(count), GL_UNSIGNED_INT,
                       reinterpret_cast<const void*>(first * sizeof(std::uint32_t)));
    }
    if (elements) glVertexArrayElementBuffer(vao_, ebo_);
    glBindVertexArray(0);
}

}  // namespace compdisp::render
