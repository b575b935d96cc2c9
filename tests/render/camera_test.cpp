#include <gtest/gtest.h>

#include <cmath>
#include <numbers>

#include "render/camera.h"

using namespace compdisp::render;

namespace {
Vec3 project(const Mat4& vp, const Vec3& p) {
    const Vec4 c = vp * p.homogeneous();
    return c.head<3>() / c.w();
}
}  // namespace

// A screen 2 wide, 1 high in the z = 0 plane, centred on the origin, eye at
// (0.5, 0.25, 2): by hand, d = 2, and with n = 1 the near-plane extents are
// l = (−1 − 0.5)/2, r = (1 − 0.5)/2, b = (−0.5 − 0.25)/2, t = (0.5 − 0.25)/2.
TEST(OffAxis, ExtentsMatchHandComputation) {
    const Screen s{{-1, -0.5, 0}, {1, -0.5, 0}, {-1, 0.5, 0}};
    const OffAxis o = off_axis_projection(s, {0.5, 0.25, 2}, 1.0, 10.0);
    EXPECT_DOUBLE_EQ(o.left, -0.75);
    EXPECT_DOUBLE_EQ(o.right, 0.25);
    EXPECT_DOUBLE_EQ(o.bottom, -0.375);
    EXPECT_DOUBLE_EQ(o.top, 0.125);
    // glFrustum entries by hand: 2n/(r−l) = 2, (r+l)/(r−l) = −0.5, 2n/(t−b) = 4, (t+b)/(t−b) = −0.5.
    EXPECT_DOUBLE_EQ(o.projection(0, 0), 2.0);
    EXPECT_DOUBLE_EQ(o.projection(0, 2), -0.5);
    EXPECT_DOUBLE_EQ(o.projection(1, 1), 4.0);
    EXPECT_DOUBLE_EQ(o.projection(1, 2), -0.5);
    EXPECT_DOUBLE_EQ(o.projection(2, 2), -11.0 / 9.0);
    EXPECT_DOUBLE_EQ(o.projection(2, 3), -20.0 / 9.0);
}

// The screen's corners land on the NDC corners, and any point on the line from
// the eye through a screen point lands where that screen point does.
TEST(OffAxis, CornersMapToNdcCornersForATiltedScreen) {
    const Vec3 center(0.3, -0.2, -0.4);
    const Vec3 right = Eigen::AngleAxisd(0.7, Vec3(0.2, 1, 0.1).normalized()) * Vec3(1, 0, 0);
    const Vec3 up = Eigen::AngleAxisd(0.7, Vec3(0.2, 1, 0.1).normalized()) * Vec3(0, 1, 0);
    const Screen s = Screen::from_center(center, right, up, 0.6, 0.35);
    const Vec3 eye = center + 0.9 * s.normal() + 0.2 * right - 0.1 * up;
    const Mat4 vp = off_axis_projection(s, eye, 0.05, 20).view_projection();
    const Vec3 pa = project(vp, s.pa), pb = project(vp, s.pb), pc = project(vp, s.pc),
               pd = project(vp, s.corner_upper_right());
    EXPECT_NEAR(pa.x(), -1, 1e-12);
    EXPECT_NEAR(pa.y(), -1, 1e-12);
    EXPECT_NEAR(pb.x(), 1, 1e-12);
    EXPECT_NEAR(pb.y(), -1, 1e-12);
    EXPECT_NEAR(pc.x(), -1, 1e-12);
    EXPECT_NEAR(pc.y(), 1, 1e-12);
    EXPECT_NEAR(pd.x(), 1, 1e-12);
    EXPECT_NEAR(pd.y(), 1, 1e-12);
    const Vec3 on_screen = s.point_at(0.3, 0.8);
    const Vec3 behind = eye + 3.7 * (on_screen - eye);
    const Vec3 a = project(vp, on_screen), b = project(vp, behind);
    EXPECT_NEAR(a.x(), b.x(), 1e-12);
    EXPECT_NEAR(a.y(), b.y(), 1e-12);
    EXPECT_NEAR(a.x(), 2 * 0.3 - 1, 1e-12);
    EXPECT_NEAR(a.y(), 1 - 2 * 0.8, 1e-12);
    EXPECT_LT(a.z(), b.z());  // farther is deeper
}

// With the eye on the screen's axis, the off-axis frustum is the symmetric
// perspective frustum of the same field of view.
TEST(OffAxis, CentredEyeGivesSymmetricPerspective) {
    const Screen s = Screen::from_center({0, 0, 0}, {1, 0, 0}, {0, 1, 0}, 2, 2);
    const OffAxis o = off_axis_projection(s, {0, 0, 1}, 0.1, 10);
    const Mat4 p = perspective(std::numbers::pi / 2, 1.0, 0.1, 10);
    EXPECT_TRUE(o.projection.isApprox(p, 1e-12));
    EXPECT_TRUE(o.view.isApprox(look_at({0, 0, 1}, {0, 0, 0}, {0, 1, 0}), 1e-12));
}

TEST(Screen, CentreFormAndCornerFormAgree) {
    const Screen s = Screen::from_center({1, 2, 3}, {0, 0, -2}, {0, 5, 0}, 0.4, 0.3);
    EXPECT_TRUE(s.pa.isApprox(Vec3(1, 1.85, 3.2)));
    EXPECT_TRUE(s.pb.isApprox(Vec3(1, 1.85, 2.8)));
    EXPECT_TRUE(s.pc.isApprox(Vec3(1, 2.15, 3.2)));
    EXPECT_NEAR(s.width(), 0.4, 1e-15);
    EXPECT_TRUE(s.normal().isApprox(Vec3(1, 0, 0)));
}

TEST(PinholeCamera, PixelDirectionMatchesProjection) {
    PinholeCamera cam;
    cam.eye = {0.2, 0.5, 2};
    cam.target = {0, 0, 0};
    cam.width = 64;
    cam.height = 48;
    const Mat4 vp = cam.projection() * cam.view();
    const Vec3 p = cam.eye + 2.5 * cam.pixel_direction(10.5, 30.5);
    const Vec3 ndc = project(vp, p);
    EXPECT_NEAR((ndc.x() + 1) / 2 * 64, 10.5, 1e-9);
    EXPECT_NEAR((1 - ndc.y()) / 2 * 48, 30.5, 1e-9);
}
