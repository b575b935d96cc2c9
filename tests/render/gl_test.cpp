#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "perception/metrics.h"
#include "render/framebuffer.h"
#include "render/raycaster.h"
#include "render/scene_renderer.h"
#include "render/shader.h"
#include "tests/render/render_test_util.h"

using namespace compdisp;
using namespace compdisp::render;

namespace {
void set_matrix(const ShaderProgram& p, const char* name, const Mat4& m) {
    const Eigen::Matrix4f f = m.cast<float>();
    glUniformMatrix4fv(p.uniform(name), 1, GL_FALSE, f.data());  // Eigen is column-major, as GL expects
}

Image rasterize(const WorldScene& w, const Mat4& view_projection, int width, int height) {
    SceneRenderer renderer(w);
    ShaderProgram program("scene", {{ShaderStage::vertex, scene_vertex_glsl()},
                                    {ShaderStage::fragment, scene_fragment_glsl()}});
    Framebuffer fb(width, height);
    fb.bind();
    fb.clear(float(w.background.x()), float(w.background.y()), float(w.background.z()));
    glEnable(GL_DEPTH_TEST);
    program.use();
    renderer.set_light_uniforms(program);
    set_matrix(program, "u_view_projection", view_projection);
    renderer.draw(program);
    check_gl("rasterize");
    return fb.read();
}
}  // namespace

TEST(GlContext, IsOpenGl45Core) {
    const auto& info = test_util::gl_context().info();
    EXPECT_NE(info.version.find("4.5"), std::string::npos) << info.version;
    EXPECT_GE(info.max_clip_distances, 4);
    EXPECT_GE(info.max_texture_size, 4096);
    EXPECT_FALSE(info.platform.empty());
}

TEST(Shader, CompileErrorNamesShaderStageAndDriverLog) {
    test_util::gl_context();
    try {
        ShaderProgram p("broken_effect.frag", {{ShaderStage::vertex, scene_vertex_glsl()},
                                               {ShaderStage::fragment, "#version 450 core\nvoid main() { oops; }\n"}});
        FAIL() << "a shader with an undeclared identifier compiled";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, "broken_effect.frag");
        EXPECT_EQ(e.where().field, "fragment shader");
        EXPECT_NE(e.where().found.find("oops"), std::string::npos) << e.where().found;  // the driver's log
        EXPECT_EQ(e.where().found.find('\n'), std::string::npos);                      // one line
        EXPECT_NE(std::string(e.what()).find("does not compile"), std::string::npos);
    }
}

TEST(Shader, LinkErrorIsAUserError) {
    test_util::gl_context();
    // The fragment stage reads an input that the vertex stage never writes.
    const std::string vs = "#version 450 core\nvoid main() { gl_Position = vec4(0); }\n";
    const std::string fs = "#version 450 core\nin vec3 v_missing_in_vertex;\nout vec4 c;\n"
                           "void main() { c = vec4(v_missing_in_vertex, 1); }\n";
    try {
        ShaderProgram p("mismatch", {{ShaderStage::vertex, vs}, {ShaderStage::fragment, fs}});
        FAIL() << "mismatched stages linked";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "program link");
        EXPECT_NE(e.where().found.find("v_missing_in_vertex"), std::string::npos) << e.where().found;
    }
}

TEST(GpuTimer, MeasuresAPositiveTime) {
    test_util::gl_context();
    Framebuffer fb(64, 64);
    GpuTimer timer;
    timer.begin();
    fb.clear(1, 0, 0);
    timer.end();
    const double ms = timer.milliseconds();
    EXPECT_GE(ms, 0.0);
    EXPECT_LT(ms, 1000.0);
    const Image img = fb.read();
    EXPECT_FLOAT_EQ(img.at(5, 5, 0), 1.0f);
}

// The rasterizer and the double-precision ray caster agree on the same scene,
// seen through a physical screen with Kooima's projection (an off-centre eye).
TEST(Rasterizer, MatchesRayCasterThroughAnOffAxisScreen) {
    test_util::gl_context();
    const Scene s = builtin_scene("depths");
    const WorldScene w = flatten(s, 0.5);
    const Screen screen = Screen::from_center({0, 0, 0.6}, {1, 0, 0}, {0, 1, 0}, 1.2, 0.9);
    const Vec3 eye(0.35, 0.25, 1.7);
    const int width = 128, height = 96;
    const OffAxis o = off_axis_projection(screen, eye, 0.05, 50);
    const Image gl = rasterize(w, o.view_projection(), width, height);
    const Image truth = RayCaster(w).render_screen(screen, width, height, eye, 0.05);
    const double p = psnr(truth, gl, 1.0);
    EXPECT_GT(p, 30.0);
    // Most pixels agree closely; the rest are silhouette pixels where a sample
    // falls on the other side of an edge.
    std::size_t close = 0;
    for (std::size_t i = 0; i < gl.value_count(); ++i) close += std::abs(gl.data()[i] - truth.data()[i]) < 2e-3f;
    EXPECT_GT(double(close) / double(gl.value_count()), 0.97);
}

TEST(Rasterizer, MatchesRayCasterThroughAPinholeCamera) {
    test_util::gl_context();
    const Scene s = builtin_scene("checker_room");
    const WorldScene w = flatten(s);
    PinholeCamera cam;
    cam.eye = {0.3, 0.1, 0.8};
    cam.target = {-0.1, -0.3, -0.5};
    cam.width = 96;
    cam.height = 96;
    cam.fovy_radians = 1.2;
    const Image gl = rasterize(w, cam.projection() * cam.view(), cam.width, cam.height);
    const Image truth = RayCaster(w).render_camera(cam);
    EXPECT_GT(psnr(truth, gl, 1.0), 30.0);
}
