#include <gtest/gtest.h>

#include <cmath>

#include "render/raycaster.h"

using namespace compdisp;
using namespace compdisp::render;

TEST(RayCaster, HitsAQuadAtTheRightDistanceAndShading) {
    Scene s;
    s.materials.push_back({"grey", Vec3(0.5, 0.5, 0.5), -1});
    s.meshes.push_back(make_quad(2, 2));
    s.objects.push_back({"q", 0, 0, Mat4::Identity(), {}});
    s.light.direction = Vec3(0, 0, 1);
    s.light.ambient = 0.2;
    const WorldScene w = flatten(s);
    const RayCaster rc(w);
    const auto hit = rc.intersect({0.3, -0.4, 5}, {0, 0, -1});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->t, 5.0, 1e-12);
    EXPECT_FALSE(rc.intersect({1.3, 0, 5}, {0, 0, -1}));
    // Lambert with n·l = 1: albedo · (ambient + (1 − ambient)).
    EXPECT_NEAR(rc.trace({0, 0, 5}, {0, 0, -1}).x(), 0.5, 1e-12);
}

// Depth along the camera's axis: a quad facing the camera 5 units away reads 5
// at every pixel it covers, the oblique rays included; the sky reads miss_depth.
TEST(RayCaster, DepthIsAlongTheAxis) {
    Scene s;
    s.materials.push_back({"grey", Vec3(0.5, 0.5, 0.5), -1});
    s.meshes.push_back(make_quad(10, 10));  // wider than the view (±3.1 x ±1.55 at 5 units)
    s.objects.push_back({"q", 0, 0, Mat4::Identity(), {}});
    const WorldScene w = flatten(s);
    const RayCaster rc(w);
    PinholeCamera cam;
    cam.eye = Vec3(0, 0, 5);
    cam.target = Vec3(0, 0, 0);
    cam.width = 32;
    cam.height = 16;
    cam.fovy_radians = 0.6;
    const auto cd = rc.render_camera_depth(cam, 1e4);
    EXPECT_NEAR(cd.depth.at(0, 0, 0), 5.0f, 1e-5f);   // a corner: oblique ray, same plane
    EXPECT_NEAR(cd.depth.at(16, 8, 0), 5.0f, 1e-5f);
    const Image colour = rc.render_camera(cam);
    EXPECT_EQ(colour.at(3, 3, 1), cd.color.at(3, 3, 1));
    cam.eye = Vec3(8, 0, 5);  // now the right part of the view misses the quad
    cam.target = Vec3(8, 0, 0);
    EXPECT_EQ(rc.render_camera_depth(cam, 1e4).depth.at(31, 8, 0), 1e4f);
}

// The BVH must return the same nearest hit as testing every triangle.
TEST(RayCaster, BvhAgreesWithBruteForce) {
    const Scene s = builtin_scene("depths");
    const WorldScene w = flatten(s);
    const RayCaster rc(w);
    EXPECT_GT(rc.node_count(), 100u);
    std::uint64_t state = 12345;
    auto rnd = [&] {
        state = state * 6364136223846793005ULL + 1442695040888963407ULL;
        return double(state >> 11) / double(1ULL << 53);
    };
    int hits = 0;
    for (int i = 0; i < 60; ++i) {
        const Vec3 o(rnd() - 0.5, rnd() - 0.5, 1.5);
        const Vec3 d = (Vec3(rnd() - 0.5, rnd() - 0.5, 0) - o).normalized();
        double best = 1e300;
        for (std::size_t t = 0; t < w.triangle_count(); ++t) {
            const Vec3& p0 = w.positions[w.indices[3 * t]];
            const Vec3 e1 = w.positions[w.indices[3 * t + 1]] - p0, e2 = w.positions[w.indices[3 * t + 2]] - p0;
            Mat3 m;
            m << -d, e1, e2;
            const Vec3 x = m.colPivHouseholderQr().solve(o - p0);
            if (x[0] > 1e-9 && x[1] >= 0 && x[2] >= 0 && x[1] + x[2] <= 1) best = std::min(best, x[0]);
        }
        const auto h = rc.intersect(o, d);
        if (best < 1e300) {
            ++hits;
            ASSERT_TRUE(h);
            EXPECT_NEAR(h->t, best, 1e-9);
        } else {
            EXPECT_FALSE(h);
        }
    }
    EXPECT_GT(hits, 40);
}

TEST(Texture, BilinearSamplingAtTexelCentresAndBetween) {
    Texture t;
    t.width = 2;
    t.height = 1;
    t.srgb8 = {0, 0, 0, 255, 255, 255, 255, 255};
    EXPECT_NEAR(sample_texture(t, {0.25, 0.5}).x(), 0.0, 1e-12);
    EXPECT_NEAR(sample_texture(t, {0.75, 0.5}).x(), 1.0, 1e-12);
    EXPECT_NEAR(sample_texture(t, {0.5, 0.5}).x(), 0.5, 1e-12);  // linear-light average
    EXPECT_NEAR(sample_texture(t, {1.0, 0.5}).x(), 0.5, 1e-12);  // GL_REPEAT wraps to texel 0
}

TEST(Scene, AnimationInterpolatesKeyframes) {
    Object o;
    o.animation = {{0, {0, 0, 0}, {0, 0, 0}}, {2, {2, 0, 0}, {0, 90, 0}}};
    const Mat4 m = o.transform_at(1.0);
    EXPECT_NEAR(m(0, 3), 1.0, 1e-12);
    const Vec3 x = m.block<3, 3>(0, 0) * Vec3(1, 0, 0);
    EXPECT_NEAR(x.z(), -std::sin(std::numbers::pi / 4), 1e-12);  // 45° about +y
    EXPECT_NEAR(o.transform_at(5.0)(0, 3), 2.0, 1e-12);          // held after the last keyframe
}
