// The multi-window synchronized player: N windows (one per monitor,
// projector, facet, tile, light-field layer or sub-frame stream) that present
// frame k at the same present: one GL context per window, all sharing one set
// of textures (uploaded once), one render thread per window, and per present
// glFinish in every window, then a barrier, then every swap. The frame clock
// is the present index: present k shows frame k / hold of each window's
// sequence. Per-window present statistics (intervals, late presents) and the
// spread of the present times across the windows come back from play().
#pragma once

#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/quantize.h"
#include "render/window_context.h"

namespace compdisp::render {

struct SyncPlayerOptions {
    int width = 640, height = 480;  // each window's client area (windowed mode)
    int swap_interval = 1;          // 1: vsync
    bool fit = false;               // scale images to the windows (else 1:1, centred)
    bool visible = true;
    // Full screen: window i on monitors[i] (else windows side by side, `gap` pixels apart).
    bool fullscreen = false;
    std::vector<int> monitors;
    int gap = 8;
    std::string title = "compdisp view";
};

struct SyncStats {
    int windows = 0, presents = 0;
    std::vector<PresentStats> per_window;
    // Present-time spread between the windows at each present (max - min of
    // the times the windows' swaps returned), ms.
    double spread_mean_ms = 0, spread_max_ms = 0;
    int late = 0;  // presents late in any window (> 1.5 x its median interval)
};

// Called on window `window`'s render thread with its back buffer after
// drawing present `present` (before the barrier and the swap).
using SyncReadback = std::function<void(int window, long present, const Image& back_buffer)>;

class SyncPlayer {
public:
    // Opens `windows` windows (windows >= 1; a UserError when no window system).
    SyncPlayer(int windows, const SyncPlayerOptions& options);
    ~SyncPlayer();
    SyncPlayer(const SyncPlayer&) = delete;
    SyncPlayer& operator=(const SyncPlayer&) = delete;

    // frames[w] is window w's sequence (8-bit codes); present k shows
    // frames[w][(k / hold) % frames[w].size()]. `presents` presents (0: the
    // longest sequence once), or fewer if a window is closed.
    SyncStats play(const std::vector<std::vector<CodeImage>>& frames, long presents, int hold = 1,
                   const SyncReadback& readback = {});
    int windows() const { return int(windows_.size()); }
    WindowContext& window(int w) { return *windows_[std::size_t(w)]; }

private:
    SyncPlayerOptions options_;
    std::vector<std::unique_ptr<WindowContext>> windows_;
};

// The statistics of per-window present logs (times in seconds, one vector per window).
SyncStats sync_stats(const std::vector<std::vector<double>>& present_times, const std::vector<double>& refresh_hz);

}  // namespace compdisp::render
