// The windowed backend under an X server (Xvfb in `make test` and CI, through
// xvfb-run; see tests/CMakeLists.txt): a default framebuffer with known pixels,
// the FBO and shader code shared with the headless context, resize and close,
// and present timing (reported, not asserted: Xvfb has no real vblank).
#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <thread>

#include "core/error.h"
#include "perception/metrics.h"
#include "render/framebuffer.h"
#include "render/image_player.h"
#include "render/scene_renderer.h"
#include "render/shader.h"
#include "render/window_context.h"

using namespace compdisp;
using namespace compdisp::render;

namespace {

#define SKIP_WITHOUT_DISPLAY()                                                          \
    do {                                                                                \
        std::string why;                                                                \
        if (!window_system_available(&why)) GTEST_SKIP() << "no X display: " << why;    \
    } while (0)

// A pattern that names each pixel: red = x, green = y (GL rows, bottom up), blue = 1 in the right half.
const char* kPatternVertex = R"(#version 450 core
void main() {
    const vec2 p[3] = vec2[3](vec2(-1, -1), vec2(3, -1), vec2(-1, 3));
    gl_Position = vec4(p[gl_VertexID], 0, 1);
})";
const char* kPatternFragment = R"(#version 450 core
uniform int u_width;
out vec4 color;
void main() {
    ivec2 p = ivec2(gl_FragCoord.xy);
    color = vec4(float(p.x) / 255.0, float(p.y) / 255.0, p.x >= u_width / 2 ? 1.0 : 0.0, 1.0);
})";

void draw_pattern(WindowContext& w) {
    GLuint vao = 0;  // per call: vertex arrays belong to one context
    glCreateVertexArrays(1, &vao);
    ShaderProgram p("pattern", {{ShaderStage::vertex, kPatternVertex}, {ShaderStage::fragment, kPatternFragment}});
    w.bind_default_framebuffer();
    p.use();
    glUniform1i(p.uniform("u_width"), w.framebuffer_width());
    glBindVertexArray(vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glBindVertexArray(0);
    glDeleteVertexArrays(1, &vao);
    check_gl("draw_pattern");
}

void expect_pattern(const Image& img) {
    const int w = img.width(), h = img.height();
    int wrong = 0;
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) {
            const int gl_y = h - 1 - y;  // read_back_buffer puts the top row first
            wrong += std::abs(img.at(x, y, 0) - float(x) / 255.0f) > 0.5f / 255 ||
                     std::abs(img.at(x, y, 1) - float(gl_y) / 255.0f) > 0.5f / 255 ||
                     img.at(x, y, 2) != (x >= w / 2 ? 1.0f : 0.0f);
        }
    EXPECT_EQ(wrong, 0) << "of " << w * h << " pixels";
}

Image render_scene_fbo(int width, int height, bool blit_to_window = false) {
    const Scene s = builtin_scene("depths");
    const WorldScene world = flatten(s, 0.5);
    SceneRenderer renderer(world);
    ShaderProgram program("scene", {{ShaderStage::vertex, scene_vertex_glsl()}, {ShaderStage::fragment, scene_fragment_glsl()}});
    PinholeCamera cam;
    cam.eye = {0.3, 0.2, 1.4};
    cam.target = {0, -0.1, 0};
    cam.width = width;
    cam.height = height;
    cam.fovy_radians = 0.9;
    Framebuffer fb(width, height, ColorFormat::rgba8);
    fb.bind();
    fb.clear(0, 0, 0);
    glEnable(GL_DEPTH_TEST);
    program.use();
    renderer.set_light_uniforms(program);
    const Eigen::Matrix4f vp = (cam.projection() * cam.view()).cast<float>();
    glUniformMatrix4fv(program.uniform("u_view_projection"), 1, GL_FALSE, vp.data());
    renderer.draw(program);
    glDisable(GL_DEPTH_TEST);
    if (blit_to_window)
        glBlitNamedFramebuffer(fb.id(), 0, 0, 0, width, height, 0, 0, width, height, GL_COLOR_BUFFER_BIT, GL_NEAREST);
    check_gl("render_scene_fbo");
    return fb.read();
}

}  // namespace

TEST(WindowContext, IsOpenGl45CoreWithAWindow) {
    SKIP_WITHOUT_DISPLAY();
    auto w = create_window_context({.width = 64, .height = 48, .title = "compdisp test"});
    EXPECT_TRUE(w->has_window());
    EXPECT_NE(w->info().version.find("4.5"), std::string::npos) << w->info().version;
    EXPECT_NE(w->info().platform.find("GLFW"), std::string::npos);
    EXPECT_EQ(w->framebuffer_width(), 64);
    EXPECT_EQ(w->framebuffer_height(), 48);
    EXPECT_EQ(w->swap_interval(), 1);
    std::printf("window context: %s, %s, %s\n", w->info().version.c_str(), w->info().renderer.c_str(),
                w->info().platform.c_str());
}

TEST(WindowContext, DefaultFramebufferHoldsTheRenderedPattern) {
    SKIP_WITHOUT_DISPLAY();
    auto w = create_window_context({.width = 96, .height = 64});
    draw_pattern(*w);
    const Image back = w->read_back_buffer();
    ASSERT_EQ(back.width(), 96);
    ASSERT_EQ(back.height(), 64);
    expect_pattern(back);
    w->present();
}

// The FBO, shader and scene code of the headless backend, unchanged, in a
// window: the frame blitted to the default framebuffer reads back as the FBO
// did, and matches the same frame from the headless EGL context.
TEST(WindowContext, SameFramebufferAndShaderCodeAsHeadless) {
    SKIP_WITHOUT_DISPLAY();
    const int width = 80, height = 60;
    Image headless;
    {
        auto egl = create_headless_context();
        headless = render_scene_fbo(width, height);
    }
    auto w = create_window_context({.width = width, .height = height});
    const Image fbo = render_scene_fbo(width, height, true);
    EXPECT_GT(psnr(headless, fbo, 1.0), 50.0) << "the same frame on both backends";
    const Image shown = w->read_back_buffer();
    float worst = 0;
    for (std::size_t i = 0; i < shown.value_count(); ++i) worst = std::max(worst, std::abs(shown.data()[i] - fbo.data()[i]));
    EXPECT_LE(worst, 0.5f / 255) << "the window shows the FBO's 8-bit values";
    w->present();
}

TEST(WindowContext, ResizeReachesTheDefaultFramebufferAndCloseIsHonoured) {
    SKIP_WITHOUT_DISPLAY();
    auto w = create_window_context({.width = 64, .height = 48});
    w->resize(120, 70);
    for (int i = 0; i < 200 && (w->framebuffer_width() != 120 || w->framebuffer_height() != 70); ++i) {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        w->poll_events();
    }
    ASSERT_EQ(w->framebuffer_width(), 120);
    ASSERT_EQ(w->framebuffer_height(), 70);
    EXPECT_GE(w->resize_events(), 1);
    // Mesa's software GLX resizes the back buffer at a present (window_context.h).
    w->present();
    draw_pattern(*w);
    expect_pattern(w->read_back_buffer());
    w->present();
    EXPECT_FALSE(w->should_close());
    w->request_close();
    w->poll_events();
    EXPECT_TRUE(w->should_close());
}

// Present intervals with swap interval 1 (Xvfb has no vblank, so they are
// whatever the X server does; on a real panel they sit at 1/refresh).
TEST(WindowContext, MeasuresPresentIntervals) {
    SKIP_WITHOUT_DISPLAY();
    auto w = create_window_context({.width = 64, .height = 48});
    for (int i = 0; i < 30; ++i) {
        w->poll_events();
        glClearColor(float(i % 2), 0, 0, 1);
        w->bind_default_framebuffer();
        glClear(GL_COLOR_BUFFER_BIT);
        w->present();
    }
    const PresentStats s = w->stats();
    EXPECT_EQ(s.presents, 30);
    EXPECT_GT(s.max_ms, 0.0);
    EXPECT_LE(s.min_ms, s.median_ms);
    EXPECT_LE(s.median_ms, s.max_ms);
    std::printf("present intervals (swap interval 1, %s): mean %.3f ms, sd %.3f, median %.3f, min %.3f, max %.3f, "
                "late %d, monitor %.0f Hz\n",
                w->info().renderer.c_str(), s.mean_ms, s.stddev_ms, s.median_ms, s.min_ms, s.max_ms, s.late, s.refresh_hz);
    RecordProperty("present_interval_mean_ms", std::to_string(s.mean_ms));
}

TEST(PresentStats, IntervalsAndLateFrames) {
    // 60 Hz with one present that missed a vblank (33.3 ms).
    std::vector<double> t = {0.0};
    for (int i = 1; i <= 10; ++i) t.push_back(t.back() + (i == 5 ? 2.0 : 1.0) / 60.0);
    const PresentStats s = present_stats(t, 60);
    EXPECT_EQ(s.presents, 11);
    EXPECT_NEAR(s.median_ms, 1000.0 / 60, 1e-9);
    EXPECT_NEAR(s.max_ms, 2000.0 / 60, 1e-9);
    EXPECT_NEAR(s.mean_ms, 11.0 / 10 * 1000.0 / 60, 1e-9);
    EXPECT_EQ(s.late, 1);
}

TEST(ImagePlayer, ShowsCodesOneToOneAndFitted) {
    SKIP_WITHOUT_DISPLAY();
    auto w = create_window_context({.width = 40, .height = 30});
    CodeImage codes(20, 10, 3, 8);
    for (int y = 0; y < 10; ++y)
        for (int x = 0; x < 20; ++x) {
            codes.at(x, y, 0) = std::uint16_t(x * 12);
            codes.at(x, y, 1) = std::uint16_t(y * 25);
            codes.at(x, y, 2) = std::uint16_t((x + y) % 2 * 255);
        }
    ImagePlayer player(*w);
    player.draw(codes, false);
    Image shown = w->read_back_buffer();
    // 1:1, centred: image pixel (x, y) at window (10 + x, 10 + y), black outside.
    int wrong = 0;
    for (int y = 0; y < 30; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 3; ++c) {
                const bool inside = x >= 10 && x < 30 && y >= 10 && y < 20;
                const int want = inside ? codes.at(x - 10, y - 10, c) : 0;
                wrong += std::lround(shown.at(x, y, c) * 255) != want;
            }
    EXPECT_EQ(wrong, 0);
    w->present();
    // Fitted: scale 2, the image fills 40 x 20 at rows 5..24.
    player.draw(codes, true);
    shown = w->read_back_buffer();
    wrong = 0;
    for (int y = 5; y < 25; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 3; ++c) wrong += std::lround(shown.at(x, y, c) * 255) != codes.at(x / 2, (y - 5) / 2, c);
    EXPECT_EQ(wrong, 0);
    w->present();
}

TEST(WindowContext, BadSizeIsAUserError) {
    try {
        create_window_context({.width = 0, .height = 10});
        FAIL() << "a 0-pixel window was made";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "window size");
    }
}
