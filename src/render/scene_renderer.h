// The scene on the GPU: one vertex buffer of world-space triangles (position,
// normal, uv), one index buffer sorted by material, the textures as sRGB8
// (decoded to linear before filtering, as the ray caster does), and the GLSL
// twin of `shade`. Draws with any program that includes `shading_glsl()`.
#pragma once

#include <string>
#include <vector>

#include "render/gl.h"
#include "render/scene.h"
#include "render/shader.h"

namespace compdisp::render {

// GLSL (4.50) source shared by every program that shades scene surfaces:
// uniforms u_base_color, u_has_texture, u_texture, u_light_dir, u_ambient,
// u_intensity and `vec3 shade_surface(vec3 normal, vec2 uv)`.
const std::string& shading_glsl();
// The default vertex stage: in position (0), normal (1), uv (2); uniform
// mat4 u_view_projection; out v_world, v_normal, v_uv.
const std::string& scene_vertex_glsl();
// The default fragment stage: linear RGB to colour 0.
const std::string& scene_fragment_glsl();

class SceneRenderer {
public:
    explicit SceneRenderer(const WorldScene& scene);
    ~SceneRenderer();
    SceneRenderer(const SceneRenderer&) = delete;
    SceneRenderer& operator=(const SceneRenderer&) = delete;

    // Replaces vertex positions and normals (an animated frame of the same scene).
    void update(const WorldScene& scene);

    // Sets the light uniforms of `program` (it must be in use).
    void set_light_uniforms(const ShaderProgram& program) const;
    // Draws every material group with `program` (in use), binding each group's
    // texture and material uniforms. With `elements` and `ranges`, draws those
    // index ranges of that element buffer instead (ranges[g] for group g); a
    // uniform "u_group_first_triangle" receives each range's first triangle.
    struct Range {
        std::size_t first_index = 0, index_count = 0;
    };
    void draw(const ShaderProgram& program, GLuint elements = 0, const std::vector<Range>* ranges = nullptr) const;

    // Binds group g's texture and sets its material uniforms on `program` (in use).
    void bind_material(const ShaderProgram& program, std::size_t group) const;

    const WorldScene& scene() const { return scene_; }
    GLuint vertex_array() const { return vao_; }
    // The interleaved vertices (position 3, normal 3, uv 2 floats; 32 bytes each),
    // for shaders that fetch vertices themselves from a storage buffer.
    GLuint vertex_buffer() const { return vbo_; }
    GLuint index_buffer() const { return ebo_; }

private:
    const WorldScene& scene_;
    GLuint vao_ = 0, vbo_ = 0, ebo_ = 0, white_ = 0;
    std::vector<GLuint> textures_;
};

}  // namespace compdisp::render
