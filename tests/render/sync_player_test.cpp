// The multi-window synchronized player under Xvfb (window_tests run through
// xvfb-run): three windows sharing one set of textures present a 60-frame
// sequence; every window's back buffer, read back at every present index
// before the barrier and the swap, shows frame k of its own sequence at
// present k, and the present logs give per-window statistics and the spread.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <mutex>

#include "render/sync_player.h"

using namespace compdisp;
using namespace compdisp::render;

namespace {

// Frame k of window w: red = 4k (k < 64), green = 80 w, blue = 255 - 4k; 32 x 24.
CodeImage frame(int w, int k) {
    CodeImage c(32, 24, 3, 8);
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 32; ++x) {
            c.at(x, y, 0) = std::uint16_t(4 * k);
            c.at(x, y, 1) = std::uint16_t(80 * w);
            c.at(x, y, 2) = std::uint16_t(255 - 4 * k);
        }
    return c;
}

int code(const Image& img, int x, int y, int c) { return int(std::lround(img.at(x, y, c) * 255.0f)); }

}  // namespace

TEST(SyncPlayer, ThreeWindowsShowFrameKAtPresentK) {
    std::string why;
    if (!window_system_available(&why)) GTEST_SKIP() << "no X display: " << why;
    constexpr int kWindows = 3, kFrames = 60;
    SyncPlayerOptions o;
    o.width = 32;
    o.height = 24;
    SyncPlayer player(kWindows, o);
    std::vector<std::vector<CodeImage>> frames(kWindows);
    for (int w = 0; w < kWindows; ++w)
        for (int k = 0; k < kFrames; ++k) frames[std::size_t(w)].push_back(frame(w, k));

    // (window, present) -> the red, green and blue codes at the centre and a corner.
    std::map<std::pair<int, long>, std::array<int, 6>> seen;
    const SyncStats s = player.play(frames, 0, 1, [&](int w, long k, const Image& back) {
        seen[{w, k}] = {code(back, 16, 12, 0), code(back, 16, 12, 1), code(back, 16, 12, 2),
                        code(back, 0, 0, 0), code(back, 31, 23, 1), code(back, 31, 23, 2)};
    });
    ASSERT_EQ(seen.size(), std::size_t(kWindows * kFrames));
    for (long k = 0; k < kFrames; ++k)
        for (int w = 0; w < kWindows; ++w) {
            const auto& v = seen.at({w, k});
            EXPECT_EQ(v[0], 4 * k) << "window " << w << " present " << k;
            EXPECT_EQ(v[1], 80 * w) << "window " << w << " present " << k;
            EXPECT_EQ(v[2], 255 - 4 * k) << "window " << w << " present " << k;
            EXPECT_EQ(v[3], 4 * k);
            EXPECT_EQ(v[4], 80 * w);
            EXPECT_EQ(v[5], 255 - 4 * k);
        }
    // Every window presented every frame; the statistics cover them.
    EXPECT_EQ(s.windows, kWindows);
    EXPECT_EQ(s.presents, kFrames);
    ASSERT_EQ(s.per_window.size(), std::size_t(kWindows));
    for (int w = 0; w < kWindows; ++w) {
        EXPECT_EQ(int(player.window(w).present_times().size()), kFrames);
        EXPECT_EQ(s.per_window[std::size_t(w)].presents, kFrames);
    }
    EXPECT_GE(s.spread_max_ms, s.spread_mean_ms);
    EXPECT_GE(s.spread_mean_ms, 0.0);
    std::printf("sync player under Xvfb: %d windows x %d presents, spread mean %.3f ms max %.3f ms, %d late\n",
                s.windows, s.presents, s.spread_mean_ms, s.spread_max_ms, s.late);
}

TEST(SyncPlayer, HoldRepeatsFramesAndStatsFromLogs) {
    // sync_stats on hand-made logs: the spread is max - min per present.
    const std::vector<std::vector<double>> times = {{0.000, 0.010, 0.020, 0.040}, {0.001, 0.012, 0.020, 0.041}};
    const SyncStats s = sync_stats(times, {100, 100});
    EXPECT_EQ(s.presents, 4);
    EXPECT_NEAR(s.spread_max_ms, 2.0, 1e-9);
    EXPECT_NEAR(s.spread_mean_ms, (1.0 + 2.0 + 0.0 + 1.0) / 4, 1e-9);
    EXPECT_EQ(s.late, 1);  // present 3: 20 and 21 ms intervals, over 1.5 x the medians (10 and 11 ms)

    std::string why;
    if (!window_system_available(&why)) GTEST_SKIP() << "no X display: " << why;
    SyncPlayerOptions o;
    o.width = 16;
    o.height = 8;
    SyncPlayer player(2, o);
    std::vector<std::vector<CodeImage>> frames(2);
    for (int w = 0; w < 2; ++w)
        for (int k = 0; k < 3; ++k) {
            CodeImage c(16, 8, 1, 8);
            for (int i = 0; i < 16 * 8; ++i) c.data()[i] = std::uint16_t(10 * k + w);
            frames[std::size_t(w)].push_back(c);
        }
    std::mutex m;
    std::vector<std::vector<int>> shown(2);
    player.play(frames, 0, 2, [&](int w, long, const Image& back) {
        std::lock_guard lock(m);
        shown[std::size_t(w)].push_back(code(back, 8, 4, 0));
    });
    for (int w = 0; w < 2; ++w) EXPECT_EQ(shown[std::size_t(w)], (std::vector<int>{w, w, 10 + w, 10 + w, 20 + w, 20 + w}));
}
