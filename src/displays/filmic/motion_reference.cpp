#include "displays/filmic/motion_reference.h"

#include <cmath>

#include "core/parallel.h"

namespace compdisp::filmic {

namespace {

constexpr double kTwoPi = 6.283185307179586;

// Smooth periodic textures (closed forms, so a shifted rendering is exact):
// a mix of frequencies along x, the direction things move in, and along y.
void background(double u, double v, double* c) {
    c[0] = 0.45 + 0.30 * std::sin(kTwoPi * u / 23.0) * std::cos(kTwoPi * v / 31.0) + 0.10 * std::sin(kTwoPi * u / 5.0);
    c[1] = 0.40 + 0.25 * std::sin(kTwoPi * (u + v) / 17.0);
    c[2] = 0.50 + 0.30 * std::cos(kTwoPi * u / 11.0) * std::sin(kTwoPi * v / 13.0);
}
void foreground(double u, double v, double* c) {
    const double stripes = std::sin(kTwoPi * u / 7.0), rings = std::cos(kTwoPi * std::hypot(u, v) / 9.0);
    c[0] = 0.85 + 0.12 * stripes;
    c[1] = 0.35 + 0.25 * rings;
    c[2] = 0.15 + 0.10 * stripes * rings;
}

bool in_disc(const LayeredScene& s, double x, double y, double t) {
    const double dx = x - (s.disc_centre[0] + s.fg_velocity[0] * t), dy = y - (s.disc_centre[1] + s.fg_velocity[1] * t);
    return dx * dx + dy * dy < s.disc_radius_px * s.disc_radius_px;
}

// The colour seen at image point (x, y) at time t: the disc's texture moves with
// the disc, the background's with the background.
void shade(const LayeredScene& s, double x, double y, double t, double* c) {
    if (in_disc(s, x, y, t))
        foreground(x - s.disc_centre[0] - s.fg_velocity[0] * t, y - s.disc_centre[1] - s.fg_velocity[1] * t, c);
    else
        background(x - s.bg_velocity[0] * t, y - s.bg_velocity[1] * t, c);
}

// Adds the pixel-area mean at time t (weighted by `weight`) to `out`.
void accumulate(const LayeredScene& s, double t, double weight, Image& out) {
    const int n = s.supersample;
    const double inv = weight / double(n * n);
    parallel_for(0, s.height, [&](std::int64_t y) {
        for (int x = 0; x < s.width; ++x) {
            double acc[3] = {0, 0, 0}, c[3];
            for (int j = 0; j < n; ++j)
                for (int i = 0; i < n; ++i) {
                    shade(s, x + (i + 0.5) / n, double(y) + (j + 0.5) / n, t, c);
                    for (int k = 0; k < 3; ++k) acc[k] += c[k];
                }
            for (int k = 0; k < 3; ++k) out.at(x, int(y), k) += float(acc[k] * inv);
        }
    });
}

}  // namespace

std::vector<double> subframe_times(double extent, int subframes) {
    std::vector<double> t(static_cast<std::size_t>(subframes));
    for (int k = 0; k < subframes; ++k) t[std::size_t(k)] = extent * ((k + 0.5) / subframes - 0.5);
    return t;
}

LayeredFrame render_layers(const LayeredScene& s, double t) {
    LayeredFrame f{Image(s.width, s.height, 3), Image(s.width, s.height, 1), Image(s.width, s.height, 3)};
    accumulate(s, t, 1.0, f.color);
    for (int y = 0; y < s.height; ++y)
        for (int x = 0; x < s.width; ++x) {
            const bool fg = in_disc(s, x + 0.5, y + 0.5, t);
            f.depth.at(x, y, 0) = float(fg ? s.fg_depth_m : s.bg_depth_m);
            const auto& v = fg ? s.fg_velocity : s.bg_velocity;
            f.motion.at(x, y, 0) = float(v[0]);
            f.motion.at(x, y, 1) = float(v[1]);
        }
    return f;
}

Image layered_temporal_reference(const LayeredScene& s, double extent, int subframes) {
    Image out(s.width, s.height, 3);
    for (double t : subframe_times(extent, subframes)) accumulate(s, t, 1.0 / subframes, out);
    return out;
}

}  // namespace compdisp::filmic
