// Frame rate, shutter and McGuire et al.'s (2012) motion-blur reconstruction,
// against hand computations, brute-force tile maxima, the paper's invariants
// (no motion: the image as it is; a still foreground stays sharp over a moving
// background) and the ground truth of temporal supersampling.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include "core/parallel.h"
#include "displays/filmic/math.h"
#include "displays/filmic/motion_blur.h"
#include "displays/filmic/motion_reference.h"
#include "perception/metrics.h"

using namespace compdisp;
using namespace compdisp::filmic;

namespace {

MotionParams shutter(int fps, double angle) {
    MotionParams m;
    m.fps = fps;
    m.shutter_angle_deg = angle;
    return m;
}

bool bitwise_equal(const Image& a, const Image& b) {
    return a.value_count() == b.value_count() &&
           std::memcmp(a.data(), b.data(), a.value_count() * sizeof(float)) == 0;
}

// The scene of the ground-truth tests: a disc moving right at `speed` px per
// content frame over a background drifting left at a quarter of it.
LayeredScene moving_disc(double speed) {
    LayeredScene s;
    s.fg_velocity = {speed, 0.25 * speed};
    s.bg_velocity = {-0.25 * speed, 0.0};
    return s;
}

}  // namespace

TEST(FilmicShutter, ExposureIsAngleOver360OverFps) {
    EXPECT_DOUBLE_EQ(exposure_seconds(shutter(24, 180)), 1.0 / 48.0);
    EXPECT_DOUBLE_EQ(exposure_seconds(shutter(60, 90)), 1.0 / 240.0);
    EXPECT_DOUBLE_EQ(exposure_seconds(shutter(25, 360)), 1.0 / 25.0);
    // Motion vectors per 24 fps content frame: a 180° shutter at 24 fps sweeps half
    // of it, 60 fps at 90° a tenth, 48 fps at 360° half.
    EXPECT_DOUBLE_EQ(shutter_extent(shutter(24, 180), 24.0), 0.5);
    EXPECT_DOUBLE_EQ(shutter_extent(shutter(60, 90), 24.0), 0.1);
    EXPECT_DOUBLE_EQ(shutter_extent(shutter(48, 360), 24.0), 0.5);
}

TEST(FilmicMotionBlur, HalfVelocitiesAreClampedToK) {
    Image motion(3, 1, 3, 0.0f);
    motion.at(0, 0, 0) = 10.0f;                                  // 10 px/frame, extent 0.5: half = 2.5
    motion.at(1, 0, 0) = 300.0f, motion.at(1, 0, 1) = 400.0f;    // 500 px: clamped to K = 20 along (0.6, 0.8)
    const auto v = half_velocities(motion, 0.5, 20);
    EXPECT_FLOAT_EQ(v[0].x, 2.5f);
    EXPECT_FLOAT_EQ(v[0].y, 0.0f);
    EXPECT_NEAR(v[1].x, 12.0f, 1e-5);
    EXPECT_NEAR(v[1].y, 16.0f, 1e-5);
    EXPECT_FLOAT_EQ(v[2].x, 0.0f);
}

TEST(FilmicMotionBlur, TileAndNeighbourMaximaMatchBruteForce) {
    const int w = 37, h = 23, K = 5;  // partial tiles at the right and bottom edges
    std::vector<Velocity> v(std::size_t(w) * h);
    for (std::size_t i = 0; i < v.size(); ++i)
        v[i] = {float(unit_from_hash(mix64(2 * i)) * 8 - 4), float(unit_from_hash(mix64(2 * i + 1)) * 8 - 4)};
    const int tx = (w + K - 1) / K, ty = (h + K - 1) / K;
    const auto tiles = tile_max(v, w, h, K);
    const auto nm = neighbor_max(tiles, tx, ty);
    ASSERT_EQ(tiles.size(), std::size_t(tx * ty));
    auto len2 = [](Velocity a) { return a.x * a.x + a.y * a.y; };
    for (int j = 0; j < ty; ++j)
        for (int i = 0; i < tx; ++i) {
            // The longest velocity over the pixels of the tile, and over those of the
            // 3 x 3 tiles around it, found directly.
            float tile_best = 0, nb_best = 0;
            for (int y = 0; y < h; ++y)
                for (int x = 0; x < w; ++x) {
                    const float l = len2(v[std::size_t(y) * w + x]);
                    if (x / K == i && y / K == j) tile_best = std::max(tile_best, l);
                    if (std::abs(x / K - i) <= 1 && std::abs(y / K - j) <= 1) nb_best = std::max(nb_best, l);
                }
            EXPECT_EQ(len2(tiles[std::size_t(j) * tx + i]), tile_best);
            EXPECT_EQ(len2(nm[std::size_t(j) * tx + i]), nb_best);
        }
}

TEST(FilmicMotionBlur, ZeroMotionLeavesTheImageUnchangedExactly) {
    const LayeredFrame f = render_layers(moving_disc(0.0), 0.0);
    const MotionParams m = shutter(24, 360);
    EXPECT_TRUE(bitwise_equal(motion_blur(f.color, f.depth, f.motion, 24.0, m), f.color));
    // Motion that sweeps at most half a pixel while the shutter is open is no blur either.
    const LayeredFrame slow = render_layers(moving_disc(0.9), 0.0);
    EXPECT_TRUE(bitwise_equal(motion_blur(slow.color, slow.depth, slow.motion, 24.0, m), slow.color));
}

TEST(FilmicMotionBlur, StillForegroundStaysSharpOverAMovingBackground) {
    // The paper's depth classification: a background sample behind a still pixel
    // reaches it neither by its own motion (it is behind) nor by the pixel's (it
    // has none), so every pixel of the still disc keeps its value, even at the edge.
    LayeredScene s;
    s.fg_velocity = {0.0, 0.0};
    s.bg_velocity = {30.0, 0.0};
    const LayeredFrame f = render_layers(s, 0.0);
    const Image out = motion_blur(f.color, f.depth, f.motion, 24.0, shutter(24, 360));
    int disc = 0, background_changed = 0;
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            const bool fg = f.depth.at(x, y, 0) < 5.0f;
            for (int c = 0; c < 3; ++c) {
                if (fg) EXPECT_NEAR(out.at(x, y, c), f.color.at(x, y, c), 1e-6) << x << "," << y;
                else background_changed += out.at(x, y, c) != f.color.at(x, y, c);
            }
            disc += fg;
        }
    EXPECT_GT(disc, 2000);
    EXPECT_GT(background_changed, 10000);  // and the background is blurred
}

TEST(FilmicMotionBlur, DeterministicAcrossThreadCountsAndSeeded) {
    const LayeredFrame f = render_layers(moving_disc(12.0), 0.0);
    MotionParams m = shutter(24, 180);
    set_thread_count(1);
    const Image one = motion_blur(f.color, f.depth, f.motion, 24.0, m);
    set_thread_count(0);
    EXPECT_TRUE(bitwise_equal(one, motion_blur(f.color, f.depth, f.motion, 24.0, m)));
    m.seed = 7;  // another jitter pattern: the same blur, other noise
    const Image other = motion_blur(f.color, f.depth, f.motion, 24.0, m);
    EXPECT_FALSE(bitwise_equal(one, other));
    EXPECT_GT(psnr(one, other, 1.0), 30.0);
}

TEST(FilmicMotionBlur, TemporalReferenceAveragesExactShiftedRenderings) {
    // One sub-frame at the shutter's centre is the frame itself; the average of
    // the sub-frames of a still scene is the frame too (to rounding).
    const LayeredScene s = moving_disc(10.0);
    EXPECT_TRUE(bitwise_equal(layered_temporal_reference(s, 1.0, 1), render_layers(s, 0.0).color));
    const Image still = layered_temporal_reference(moving_disc(0.0), 1.0, 8);
    EXPECT_GT(psnr(render_layers(moving_disc(0.0), 0.0).color, still, 1.0), 120.0);
    const auto t = subframe_times(0.5, 4);
    EXPECT_DOUBLE_EQ(t.front(), -0.1875);
    EXPECT_DOUBLE_EQ(t.back(), 0.1875);
}

// The ground truth: PSNR against temporal supersampling (the average of exact
// renderings across a 360° shutter at 24 fps, so a speed of v px/frame is a blur
// of v px), McGuire's reconstruction against the no-blur baseline. The margins
// are below the measured gains (docs/filmic.md, "Motion blur").
TEST(FilmicMotionBlur, BeatsNoBlurAgainstTemporalSupersampling) {
    const MotionParams m = shutter(24, 360);
    const struct {
        double speed, margin_db;
    } cases[] = {{2.0, 0.5}, {8.0, 5.0}, {20.0, 4.0}};  // measured gains 0.95, 7.6, 6.2 dB
    for (const auto& c : cases) {
        const LayeredScene s = moving_disc(c.speed);
        const LayeredFrame f = render_layers(s, 0.0);
        const Image ref = layered_temporal_reference(s, 1.0, std::max(16, int(2 * c.speed)));
        const double none = psnr(ref, f.color, 1.0);
        const double mcguire = psnr(ref, motion_blur(f.color, f.depth, f.motion, 24.0, m), 1.0);
        RecordProperty("psnr_" + std::to_string(int(c.speed)), std::to_string(mcguire) + " vs " + std::to_string(none));
        EXPECT_GT(mcguire, none + c.margin_db) << "speed " << c.speed << " px/frame";
    }
}
