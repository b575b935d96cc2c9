// The projector-camera forward model: geometry, light, reflectance, the
// camera's response and noise, each against a value worked out by hand.
#include <gtest/gtest.h>

#include <cmath>

#include "core/config.h"
#include "displays/projector/model.h"
#include "displays/projector/params.h"

using namespace compdisp;
using namespace compdisp::projector;

namespace {

// One 64x48 projector filling a 64x48 canvas exactly, no falloff, 100 cd/m².
projector::Setup one_projector(double ambient = 0) {
    projector::Setup s;
    s.screen.width = 64, s.screen.height = 48;
    s.screen.ambient_nits = {ambient, ambient, ambient};
    ProjectorSpec p;
    p.width = 64, p.height = 48, p.peak_nits = 100, p.black_level = 0, p.gamma = 2.0;
    s.projectors.push_back(p);
    s.camera.width = 64, s.camera.height = 48, s.camera.noise = 0, s.camera.white_nits = 200, s.camera.bits = 16;
    return s;
}

}  // namespace

TEST(ProjectorModel, CornersGiveTheirHomographyAndCollinearOnesNone) {
    const std::array<Point2, 4> to = {Point2{10, 5}, Point2{90, 0}, Point2{100, 70}, Point2{0, 60}};
    const Mat3 h = homography_from_corners(frame_corners(32, 24), to);
    const auto from = frame_corners(32, 24);
    for (int i = 0; i < 4; ++i) {
        const Point2 p = apply(h, from[std::size_t(i)].x, from[std::size_t(i)].y);
        EXPECT_NEAR(p.x, to[std::size_t(i)].x, 1e-9);
        EXPECT_NEAR(p.y, to[std::size_t(i)].y, 1e-9);
    }
    const std::array<Point2, 4> line = {Point2{0, 0}, Point2{1, 1}, Point2{2, 2}, Point2{0, 5}};
    EXPECT_TRUE(homography_from_corners(frame_corners(32, 24), line).isZero());
}

TEST(ProjectorModel, RadianceIsProjectorLightPlusAmbientTimesReflectance) {
    projector::Setup s = one_projector(2.0);
    // Drive 0.5 with gamma 2 gives a quarter of the peak.
    const Image r = screen_radiance(s, {Image(64, 48, 3, 0.5f)});
    EXPECT_NEAR(r.at(32, 24, 0), 25.0 + 2.0, 1e-3);
    auto refl = std::make_shared<Image>(64, 48, 3, 0.5f);
    s.screen.reflectance = refl;
    EXPECT_NEAR(screen_radiance(s, {Image(64, 48, 3, 0.5f)}).at(32, 24, 1), 0.5 * 27.0, 1e-3);
    // Half the canvas width: outside the projector's frame only the ambient is left.
    s.screen.reflectance = nullptr;
    s.projectors[0].to_canvas = homography_from_corners(frame_corners(64, 48), frame_corners(32, 48));
    const Image half = screen_radiance(s, {Image(64, 48, 3, 1.0f)});
    EXPECT_NEAR(half.at(10, 10, 0), 102.0, 1e-3);
    EXPECT_NEAR(half.at(50, 10, 0), 2.0, 1e-6);
}

TEST(ProjectorModel, BlackLevelAndPrimariesShapeTheLight) {
    projector::Setup s = one_projector();
    s.projectors[0].black_level = 0.01;
    s.projectors[0].primaries << 0.9, 0.1, 0, 0, 1, 0, 0, 0, 0.8;  // green leaks into red
    Image drive(64, 48, 3, 0.0f);
    for (int y = 0; y < 48; ++y)
        for (int x = 0; x < 64; ++x) drive.at(x, y, 1) = 1.0f;  // green only
    const Image r = screen_radiance(s, {drive});
    EXPECT_NEAR(r.at(5, 5, 0), 100 * (0.01 + 0.99 * 0.1), 1e-3);
    EXPECT_NEAR(r.at(5, 5, 1), 100 * (0.01 + 0.99 * 1.0), 1e-3);
    EXPECT_NEAR(r.at(5, 5, 2), 100 * 0.01, 1e-3);
}

TEST(ProjectorModel, ChannelOffsetMovesOnlyThatChannel) {
    projector::Setup s = one_projector();
    s.projectors[0].channel_offset[0] = {3, 0};  // red lands 3 px to the right
    Image drive(64, 48, 3, 0.0f);
    for (int y = 0; y < 48; ++y)
        for (int c = 0; c < 3; ++c) drive.at(20, y, c) = 1.0f;
    const Image r = screen_radiance(s, {drive});
    EXPECT_NEAR(r.at(23, 10, 0), 100.0, 1e-3);
    EXPECT_NEAR(r.at(20, 10, 0), 0.0, 1e-3);
    EXPECT_NEAR(r.at(20, 10, 1), 100.0, 1e-3);
}

TEST(ProjectorModel, KeystoneAndVignettingDimTheFarSide) {
    ProjectorSpec p;
    p.width = 100, p.height = 100;
    // The right edge spread over twice the height: its pixels are larger, so dimmer.
    p.to_canvas = homography_from_corners(frame_corners(100, 100), {Point2{0, 25}, Point2{100, 0}, Point2{100, 100}, Point2{0, 75}});
    EXPECT_NEAR(relative_brightness(p, {50, 50}), 1.0, 1e-12);
    EXPECT_LT(relative_brightness(p, {95, 50}), relative_brightness(p, {5, 50}));
    p.to_canvas = Mat3::Identity();
    p.vignetting = 0.4;
    EXPECT_NEAR(relative_brightness(p, {0, 0}), 0.6, 1e-9);  // the corner: r = 1
    EXPECT_EQ(relative_brightness(p, {-1, 50}), 0.0);        // outside the frame
}

TEST(ProjectorModel, CameraNoiseIsSeededAndTheResponseInverts) {
    projector::Setup s = one_projector(1.0);
    const Image r = screen_radiance(s, {Image(64, 48, 3, 0.7f)});
    const Image clean = camera_to_radiance(s.camera, capture(s.camera, r, 0));
    EXPECT_NEAR(clean.at(30, 20, 0), r.at(30, 20, 0), 0.01);
    s.camera.noise = 0.02, s.camera.bits = 8;
    const Image a = capture(s.camera, r, 5), b = capture(s.camera, r, 5), c = capture(s.camera, r, 6);
    double diff_same = 0, diff_other = 0, mean = 0, var = 0;
    for (std::size_t i = 0; i < a.value_count(); ++i) {
        diff_same += std::abs(a.data()[i] - b.data()[i]);
        diff_other += std::abs(a.data()[i] - c.data()[i]);
        mean += a.data()[i];
    }
    mean /= double(a.value_count());
    for (float v : a.values()) var += (v - mean) * (v - mean);
    EXPECT_EQ(diff_same, 0.0);
    EXPECT_GT(diff_other, 0.0);
    // The spread of the codes is the noise (plus a little quantization).
    EXPECT_NEAR(std::sqrt(var / double(a.value_count())), 0.02, 0.004);
}

TEST(ProjectorModel, PoseGivesAHomographyThatLooksAtTheTarget) {
    // A projector 2 m in front of the centre of a 2 m x 1 m screen, looking at it.
    const Mat3 h = pose_homography({800, 800, 320, 200}, {1.0, 0.5, -2.0}, {1.0, 0.5, 0.0}, {0, -1, 0}, 400, 200, {2.0, 1.0});
    const Point2 c = apply(h, 320, 200);  // the principal point lands on the screen's centre
    EXPECT_NEAR(c.x, 200, 1e-6);
    EXPECT_NEAR(c.y, 100, 1e-6);
    // 800 px focal length at 2 m: 400 px per metre on the screen, 200 canvas px per metre.
    const Point2 r = apply(h, 320 + 400, 200);
    EXPECT_NEAR(r.x - c.x, 200, 1e-6);
}
