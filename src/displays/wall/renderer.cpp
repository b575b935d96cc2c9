#include "displays/wall/renderer.h"

#include "render/framebuffer.h"
#include "render/scene_renderer.h"

namespace compdisp::wall {

GlTileRenderer::GlTileRenderer(render::GlContext& gl) : gl_(gl) {
    gl_.make_current();
    program_ = render::ShaderProgram("wall tile", {{render::ShaderStage::vertex, render::scene_vertex_glsl()},
                                                   {render::ShaderStage::fragment, render::scene_fragment_glsl()}});
}

Image GlTileRenderer::render(const render::Scene& scene, const render::Mat4& vp, int width, int height) {
    gl_.make_current();
    render::Framebuffer fb(width, height, render::ColorFormat::rgba32f);
    fb.bind();
    const render::Vec3& bg = scene.background;
    fb.clear(float(bg.x()), float(bg.y()), float(bg.z()));
    const render::WorldScene world = render::flatten(scene, 0);
    if (world.triangle_count() > 0) {
        glEnable(GL_DEPTH_TEST);
        glDepthFunc(GL_LESS);
        render::SceneRenderer renderer(world);
        program_.use();
        renderer.set_light_uniforms(program_);
        const Eigen::Matrix4f m = vp.cast<float>();
        glUniformMatrix4fv(program_.uniform("u_view_projection"), 1, GL_FALSE, m.data());
        renderer.draw(program_);
        glFinish();
    }
    return fb.read(3);
}

}  // namespace compdisp::wall
