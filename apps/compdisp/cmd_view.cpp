// `compdisp view PATH...`: shows images (files, or every image in a directory
// such as a run's signals/ or perceived/) in a window at vsync, one image per
// `--hold` presents, and reports the measured present intervals (late frames).
#include <algorithm>
#include <cstdio>
#include <filesystem>

#include <fmt/format.h>

#include "apps/compdisp/commands.h"
#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "render/image_player.h"
#include "render/sync_player.h"
#include "render/window_context.h"

namespace compdisp::cli {

namespace fs = std::filesystem;

namespace {
struct ViewArgs {
    std::vector<std::string> paths;
    std::string capture;
    int hold = 1, frames = 0, monitor = 0;
    bool loop = false, fit = false, fullscreen = false, no_vsync = false, sync = false;
    std::vector<int> monitors;
};

bool is_image(const fs::path& p) {
    std::string ext = p.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext == ".png" || ext == ".exr" || ext == ".tif" || ext == ".tiff" || ext == ".jpg" || ext == ".jpeg" ||
           ext == ".hdr";
}

std::vector<fs::path> collect(const std::vector<std::string>& paths) {
    std::vector<fs::path> files;
    for (const auto& p : paths) {
        if (fs::is_directory(p)) {
            std::vector<fs::path> found;
            for (const auto& e : fs::recursive_directory_iterator(p))
                if (e.is_regular_file() && is_image(e.path())) found.push_back(e.path());
            std::sort(found.begin(), found.end());
            if (found.empty()) throw_user_error(p, "path", "a directory with images (PNG, EXR, TIFF, JPEG, HDR)", "none",
                                                "nothing to show");
            files.insert(files.end(), found.begin(), found.end());
        } else if (fs::is_regular_file(p)) {
            files.emplace_back(p);
        } else {
            throw_user_error(p, "path", "an image file or a directory of images", "", "no such file or directory");
        }
    }
    return files;
}

// What the panel is driven with: integer files as their codes (8-bit), float
// (linear) files encoded to sRGB first.
CodeImage drive_codes(const fs::path& file) {
    Image img = read_image(file);
    if (img.encoding() == Encoding::linear) {
        for (auto& v : img.values()) v = std::clamp(v, 0.0f, 1.0f);
        img = from_linear(img, Encoding::srgb);
    }
    return quantize(img, 8);
}
// --sync: window i shows PATH i's sequence; every present shows frame k in all windows.
void view_sync(const ViewArgs& a, const GlobalOptions& global) {
    std::vector<std::vector<CodeImage>> frames;
    int width = 0, height = 0;
    for (const auto& p : a.paths) {
        std::vector<CodeImage> seq;
        for (const auto& f : collect({p})) seq.push_back(drive_codes(f));
        width = std::max(width, seq.front().width());
        height = std::max(height, seq.front().height());
        frames.push_back(std::move(seq));
    }
    render::SyncPlayerOptions o;
    o.width = width;
    o.height = height;
    o.fit = a.fit;
    o.fullscreen = a.fullscreen;
    o.monitors = a.monitors;
    o.swap_interval = a.no_vsync ? 0 : 1;
    render::SyncPlayer player(int(frames.size()), o);
    const render::SyncStats s = player.play(frames, a.frames, a.hold);
    if (global.quiet) return;
    std::printf("compdisp view --sync: %d windows, %d presents each on %s\n", s.windows, s.presents,
                player.window(0).info().renderer.c_str());
    for (int w = 0; w < s.windows; ++w) {
        const render::PresentStats& p = s.per_window[std::size_t(w)];
        std::printf("window %d (%s): interval mean %.3f ms, median %.3f, max %.3f; %d late; monitor %.0f Hz\n", w,
                    a.paths[std::size_t(w)].c_str(), p.mean_ms, p.median_ms, p.max_ms, p.late, p.refresh_hz);
    }
    std::printf("present spread between windows: mean %.3f ms, max %.3f ms; %d presents late in some window\n",
                s.spread_mean_ms, s.spread_max_ms, s.late);
}
}  // namespace

void add_view_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<ViewArgs>();
    auto* cmd = app.add_subcommand("view", "Show images or a run's output in a window at vsync (drive signals on a panel)");
    cmd->add_option("paths", a->paths, "Image files or directories (all images inside, sorted by path)")->required();
    cmd->add_option("--hold", a->hold, "Presents (refreshes) per image")->check(CLI::Range(1, 100000));
    cmd->add_option("--frames", a->frames, "Stop after this many presents (0: the sequence once, or until closed with --loop)")
        ->check(CLI::Range(0, 100000000));
    cmd->add_flag("--loop", a->loop, "Repeat the sequence until the window is closed (or --frames)");
    cmd->add_flag("--fit", a->fit, "Scale images to the window (default: 1:1 pixels, centred)");
    cmd->add_flag("--fullscreen", a->fullscreen, "Full screen on --monitor at its current video mode");
    cmd->add_option("--monitor", a->monitor, "Monitor for --fullscreen (0 = primary)")->check(CLI::Range(0, 64));
    cmd->add_flag("--no-vsync", a->no_vsync, "Swap interval 0 (present as fast as possible)");
    cmd->add_option("--capture", a->capture, "Write the first presented frame, read back from the window, to this PNG");
    cmd->add_flag("--sync", a->sync,
                  "One window per PATH (a file or a folder: that window's sequence), all presenting frame k together: "
                  "shared textures, glFinish and a barrier before every swap (facets, tiles, projectors, layers)");
    cmd->add_option("--monitors", a->monitors, "With --sync --fullscreen: the monitor of each window (default 0, 1, ...)")
        ->delimiter(',');
    cmd->callback([a, &global] {
        if (a->sync) return view_sync(*a, global);
        const auto files = collect(a->paths);
        std::vector<CodeImage> images;
        for (const auto& f : files) images.push_back(drive_codes(f));
        render::WindowOptions wo;
        wo.width = images.front().width();
        wo.height = images.front().height();
        wo.title = "compdisp view: " + files.front().filename().string();
        wo.fullscreen = a->fullscreen;
        wo.monitor = a->monitor;
        wo.swap_interval = a->no_vsync ? 0 : 1;
        auto window = render::create_window_context(wo);
        render::ImagePlayer player(*window);
        const long sequence = long(images.size()) * a->hold;
        const long total = a->frames > 0 ? a->frames : (a->loop ? -1 : sequence);
        for (long k = 0; total < 0 || k < total; ++k) {
            window->poll_events();
            if (window->should_close()) break;
            const CodeImage& img = images[std::size_t((k / a->hold) % long(images.size()))];
            player.draw(img, a->fit);
            if (k == 0 && !a->capture.empty()) {
                const Image shown = window->read_back_buffer(3);
                write_png(a->capture, quantize(shown, 8));
            }
            window->present();
        }
        const render::PresentStats s = window->stats();
        if (!global.quiet) {
            std::printf("compdisp view: %d presents of %zu image%s on %s (%s)\n", s.presents, images.size(),
                        images.size() == 1 ? "" : "s", window->info().renderer.c_str(), window->info().platform.c_str());
            std::printf("present interval: mean %.3f ms, sd %.3f, median %.3f, min %.3f, max %.3f; %d late (> 1.5 x median); "
                        "monitor %.0f Hz\n",
                        s.mean_ms, s.stddev_ms, s.median_ms, s.min_ms, s.max_ms, s.late, s.refresh_hz);
        }
    });
}

}  // namespace compdisp::cli
