#include "displays/hdr/evaluate.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/color.h"
#include "core/parallel.h"
#include "perception/flip.h"
#include "perception/metrics.h"

namespace compdisp::hdr {

Json finite_or_null(double v) { return std::isfinite(v) ? Json(v) : Json(nullptr); }

Json FrameMetrics::to_json() const {
    return {{"pu21_psnr", finite_or_null(pu21_psnr)},
            {"pu21_ssim", pu21_ssim},
            {"hdr_flip", hdr_flip},
            {"clipped_fraction", clipped_fraction},
            {"clipped_bright_fraction", clipped_bright_fraction},
            {"raised_black_fraction", raised_black_fraction},
            {"above_peak_fraction", above_peak_fraction},
            {"halo_energy", halo_energy},
            {"halo_pu", halo_pu},
            {"halo_region_fraction", halo_region_fraction},
            {"power_watts", power_watts},
            {"mean_led_drive", mean_led_drive}};
}

namespace {

// Halo around bright features. Bright: drive luminance (max channel) at least a
// fifth of the peak. Surround: pixels within one PSF radius of a bright pixel
// (found on the solver grid, dilated by the PSF radius) whose target is below a
// fiftieth of the peak. Energy: the light added there beyond the target, relative
// to the light of the bright features.
void halo_metrics(const DualModulation& dm, const Image& target, const Image& shown, FrameMetrics& m) {
    const HdrDisplay& d = dm.display();
    const BacklightModel& grid = dm.solver_model();
    const int W = target.width(), H = target.height(), ch = target.channels(), cell = grid.cell();
    const int gw = grid.grid_width(), gh = grid.grid_height();
    const float peak = float(d.backlight.peak_nits);
    const float bright_level = 0.2f * peak, dark_level = 0.02f * peak;
    auto drive = [&](const float* p) { return ch == 1 ? p[0] : std::max(p[0], std::max(p[1], p[2])); };
    auto lum = [&](const float* p) { return ch == 1 ? p[0] : 0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2]; };
    std::vector<std::uint8_t> bright_cell(std::size_t(gw) * std::size_t(gh), 0);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x)
            if (drive(target.pixel(x, y)) >= bright_level) bright_cell[std::size_t(y / cell) * std::size_t(gw) + std::size_t(x / cell)] = 1;
    const int r = int(std::ceil(d.backlight.psf.radius_px / cell));
    std::vector<std::uint8_t> near(bright_cell.size(), 0);
    for (int gy = 0; gy < gh; ++gy)
        for (int gx = 0; gx < gw; ++gx) {
            if (!bright_cell[std::size_t(gy) * std::size_t(gw) + std::size_t(gx)]) continue;
            for (int y = std::max(0, gy - r); y <= std::min(gh - 1, gy + r); ++y)
                for (int x = std::max(0, gx - r); x <= std::min(gw - 1, gx + r); ++x)
                    if ((x - gx) * (x - gx) + (y - gy) * (y - gy) <= r * r) near[std::size_t(y) * std::size_t(gw) + std::size_t(x)] = 1;
        }
    double excess = 0, bright_light = 0, pu_excess = 0;
    std::size_t region = 0;
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) {
            const float* t = target.pixel(x, y);
            const float td = drive(t);
            if (td >= bright_level) {
                bright_light += std::min(lum(t), peak);
                continue;
            }
            if (td >= dark_level || !near[std::size_t(y / cell) * std::size_t(gw) + std::size_t(x / cell)]) continue;
            const float yt = lum(t), ys = lum(shown.pixel(x, y));
            ++region;
            excess += std::max(0.0f, ys - yt);
            pu_excess += std::max(0.0f, pu21_fast(ys) - pu21_fast(yt));
        }
    m.halo_energy = bright_light > 0 ? excess / bright_light : 0.0;
    m.halo_pu = region ? pu_excess / double(region) : 0.0;
    m.halo_region_fraction = double(region) / (double(W) * H);
}

Image uniform(int w, int h, float nits) {
    Image img(w, h, 1, nits);
    img.set_nits_per_unit(1.0f);
    return img;
}

// Mean of a centred window (a quarter of the box's size) of a 1-channel image.
double centre_mean(const Image& img, int x0, int y0, int x1, int y1) {
    const int bw = x1 - x0, bh = y1 - y0;
    const int wx0 = x0 + bw * 3 / 8, wx1 = std::max(wx0 + 1, x0 + bw * 5 / 8);
    const int wy0 = y0 + bh * 3 / 8, wy1 = std::max(wy0 + 1, y0 + bh * 5 / 8);
    double s = 0;
    for (int y = wy0; y < wy1; ++y)
        for (int x = wx0; x < wx1; ++x) s += img.at(x, y, 0);
    return s / (double(wx1 - wx0) * (wy1 - wy0));
}

double ratio(double a, double b) { return b > 0 ? a / b : std::numeric_limits<double>::infinity(); }

Image shown_by(const DualModulation& dm, const Image& target, const MethodParams& method) {
    LedFrame leds = dm.solve(target, method);
    dm.finalize(leds);
    return dm.compensate(target, leds).perceived;
}

}  // namespace

FrameMetrics evaluate_frame(const DualModulation& dm, const Image& target, const FrameResult& result, const LedFrame& leds,
                            bool with_hdr_flip) {
    FrameMetrics m;
    m.pu21_psnr = pu21_psnr(target, result.perceived);
    m.pu21_ssim = pu21_ssim(target, result.perceived);
    if (with_hdr_flip) {
        HdrFlipParams fp;
        fp.pixels_per_degree = dm.display().viewing.pixels_per_degree;
        m.hdr_flip = hdr_flip(target, result.perceived, fp).mean;
    }
    const double n = double(result.stats.pixels);
    m.clipped_fraction = double(result.stats.clipped_any) / n;
    m.clipped_bright_fraction = double(result.stats.clipped_bright) / n;
    m.raised_black_fraction = double(result.stats.raised_black) / n;
    m.above_peak_fraction = double(result.stats.above_peak) / n;
    halo_metrics(dm, target, result.perceived, m);
    m.power_watts = leds.power_watts;
    double s = 0;
    for (float v : leds.drive) s += v;
    m.mean_led_drive = leds.drive.empty() ? 0.0 : s / double(leds.drive.size());
    return m;
}

ContrastResult measure_contrast(const DualModulation& dm, const MethodParams& method) {
    const HdrDisplay& d = dm.display();
    const int W = d.lcd.width, H = d.lcd.height;
    const float peak = float(d.backlight.peak_nits);
    ContrastResult c;
    {
        const Image white = shown_by(dm, uniform(W, H, peak), method);
        const Image black = shown_by(dm, uniform(W, H, 0.0f), method);
        c.white_nits = centre_mean(white, 0, 0, W, H);
        c.black_nits = centre_mean(black, 0, 0, W, H);
        c.sequential = ratio(c.white_nits, c.black_nits);
    }
    // ANSI/IEC checkerboard: 4x4 patches, white patch top-left.
    Image board(W, H, 1);
    board.set_nits_per_unit(1.0f);
    for (int y = 0; y < H; ++y)
        for (int x = 0; x < W; ++x) board.at(x, y, 0) = ((x * 4 / W + y * 4 / H) % 2 == 0) ? peak : 0.0f;
    const Image shown = shown_by(dm, board, method);
    double ws = 0, bs = 0;
    for (int py = 0; py < 4; ++py)
        for (int px = 0; px < 4; ++px) {
            const double v = centre_mean(shown, px * W / 4, py * H / 4, (px + 1) * W / 4, (py + 1) * H / 4);
            ((px + py) % 2 == 0 ? ws : bs) += v / 8.0;
        }
    c.ansi_white_nits = ws;
    c.ansi_black_nits = bs;
    c.ansi = ratio(ws, bs);
    return c;
}

BacklightAccuracy backlight_accuracy(const DualModulation& dm, const LedFrame& leds, const std::vector<float>& grid,
                                     int stride) {
    const HdrDisplay& d = dm.display();
    const BacklightModel& sim = dm.simulation_model();
    const Image up = dm.backlight_image(grid, 0);
    const double peak = d.backlight.peak_nits;
    BacklightAccuracy a;
    a.cell = sim.cell();
    std::vector<std::pair<int, int>> pts;
    for (int y = stride / 2; y < d.lcd.height; y += stride)
        for (int x = stride / 3; x < d.lcd.width; x += stride) pts.emplace_back(x, y);
    std::vector<double> abs_err(pts.size()), rel_err(pts.size(), -1.0);
    const std::span<const float> drive(leds.drive.data(), std::size_t(leds.leds));
    parallel_for(0, std::int64_t(pts.size()), [&](std::int64_t i) {
        const auto [x, y] = pts[std::size_t(i)];
        const double exact = sim.exact(x + 0.5, y + 0.5, drive);
        const double e = std::abs(double(up.at(x, y, 0)) - exact);
        abs_err[std::size_t(i)] = e / peak;
        if (exact > 0.01 * peak) rel_err[std::size_t(i)] = e / exact;
    });
    double sum = 0;
    int n = 0;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        a.max_abs_error_of_peak = std::max(a.max_abs_error_of_peak, abs_err[i]);
        if (rel_err[i] >= 0) sum += rel_err[i], ++n;
    }
    a.mean_rel_error = n ? sum / n : 0.0;
    a.points = int(pts.size());
    return a;
}

Image log_preview(const Image& nits) {
    Image p(nits.width(), nits.height(), nits.channels(), 0.0f, Encoding::srgb);
    const float* in = nits.data();
    float* out = p.data();
    parallel_for_chunks(0, std::int64_t(nits.value_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i)
            out[i] = std::clamp((std::log10(std::max(in[i], 1e-6f)) + 2.0f) / 6.0f, 0.0f, 1.0f);
    });
    return p;
}

}  // namespace compdisp::hdr
