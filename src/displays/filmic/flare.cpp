#include "displays/filmic/flare.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/parallel.h"
#include "displays/filmic/math.h"

namespace compdisp::filmic {

namespace {

double total(const Image& img) {
    return parallel_sum(img.value_count(), [&](std::size_t i) { return double(img.data()[i]); });
}

void scale(Image& img, float k) {
    for (float& v : img.values()) v *= k;
}

// a += k · b (same shape).
void add_scaled(Image& a, const Image& b, float k) {
    float* pa = a.data();
    const float* pb = b.data();
    parallel_for_chunks(0, std::int64_t(a.value_count()), 1 << 15, [&](std::int64_t s, std::int64_t e) {
        for (std::int64_t i = s; i < e; ++i) pa[i] += k * pb[i];
    });
}

// `img` resampled bilinearly to w x h (the flare is computed at half resolution).
Image resize_bilinear(const Image& img, int w, int h) {
    Image out(w, h, img.channels());
    const float sx = float(img.width()) / float(w), sy = float(img.height()) / float(h);
    parallel_for(0, h, [&](std::int64_t y) {
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < img.channels(); ++c)
                out.at(x, int(y), c) = sample_bilinear(img, (float(x) + 0.5f) * sx, (float(y) + 0.5f) * sy, c);
    });
    return out;
}

// The value of `img` at uv in [0, 1]², bilinear.
inline float at_uv(const Image& img, float u, float v, int c) {
    return sample_bilinear(img, u * float(img.width()), v * float(img.height()), c);
}

}  // namespace

Image bright_pass(const Image& rgb, double threshold, double knee) {
    Image out(rgb.width(), rgb.height(), 3);
    const float t = float(threshold), k = float(knee);
    parallel_for_chunks(0, std::int64_t(rgb.pixel_count()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            const float* c = rgb.data() + 3 * i;
            const float m = std::max({c[0], c[1], c[2]});
            float* o = out.data() + 3 * i;
            if (!(m > 0)) {
                o[0] = o[1] = o[2] = 0;
                continue;
            }
            // The soft knee: a quadratic from m = T − k to T + k that joins the line m − T.
            float soft = k > 0 ? std::clamp(m - t + k, 0.0f, 2 * k) : 0.0f;
            soft = k > 0 ? soft * soft / (4 * k) : 0.0f;
            const float f = std::max(soft, m - t) / m;
            for (int ch = 0; ch < 3; ++ch) o[ch] = c[ch] * std::max(f, 0.0f);
        }
    });
    return out;
}

Image downsample13(const Image& src) {
    const int w = (src.width() + 1) / 2, h = (src.height() + 1) / 2;
    Image out(w, h, src.channels());
    // Offsets in source texels from the destination's centre and their weights: the
    // centre 2x2 box (0.5) and four corner boxes (0.125 each), taps shared between boxes.
    struct Tap { float dx, dy, w; };
    static const Tap taps[13] = {{-2, -2, 0.03125f}, {0, -2, 0.0625f}, {2, -2, 0.03125f}, {-1, -1, 0.125f},
                                 {1, -1, 0.125f},    {-2, 0, 0.0625f}, {0, 0, 0.125f},    {2, 0, 0.0625f},
                                 {-1, 1, 0.125f},    {1, 1, 0.125f},   {-2, 2, 0.03125f}, {0, 2, 0.0625f},
                                 {2, 2, 0.03125f}};
    const float sx = float(src.width()) / float(w), sy = float(src.height()) / float(h);
    parallel_for(0, h, [&](std::int64_t y) {
        for (int x = 0; x < w; ++x) {
            const float cx = (float(x) + 0.5f) * sx, cy = (float(y) + 0.5f) * sy;
            for (int c = 0; c < src.channels(); ++c) {
                float acc = 0;
                for (const Tap& t : taps) acc += t.w * sample_bilinear(src, cx + t.dx, cy + t.dy, c);
                out.at(x, int(y), c) = acc;
            }
        }
    });
    return out;
}

Image upsample_tent(const Image& low, int w, int h) {
    Image out(w, h, low.channels());
    const float sx = float(low.width()) / float(w), sy = float(low.height()) / float(h);
    static const float k[3] = {0.25f, 0.5f, 0.25f};
    parallel_for(0, h, [&](std::int64_t y) {
        for (int x = 0; x < w; ++x) {
            const float u = (float(x) + 0.5f) * sx, v = (float(y) + 0.5f) * sy;
            for (int c = 0; c < low.channels(); ++c) {
                float acc = 0;
                for (int j = -1; j <= 1; ++j)
                    for (int i = -1; i <= 1; ++i) acc += k[i + 1] * k[j + 1] * sample_bilinear(low, u + float(i), v + float(j), c);
                out.at(x, int(y), c) = acc;
            }
        }
    });
    return out;
}

Image bloom(const Image& bright, int levels) {
    std::vector<Image> chain{bright};
    for (int i = 1; i < levels && chain.back().width() > 2 && chain.back().height() > 2; ++i)
        chain.push_back(downsample13(chain.back()));
    // Up the chain: each level is the tent-filtered coarser sum plus itself.
    Image up = chain.back();
    for (int i = int(chain.size()) - 2; i >= 0; --i) {
        Image u = upsample_tent(up, chain[std::size_t(i)].width(), chain[std::size_t(i)].height());
        add_scaled(u, chain[std::size_t(i)], 1.0f);
        up = std::move(u);
    }
    // Every level carries the bright pass's whole energy: their mean keeps it once.
    scale(up, 1.0f / float(chain.size()));
    return up;
}

Image kawase_streaks(const Image& bright, int count, double rotation_deg, int passes, double attenuation) {
    Image sum(bright.width(), bright.height(), 3);
    const float a = float(attenuation);
    for (int k = 0; k < count; ++k) {
        const double theta = rotation_deg * std::numbers::pi / 180.0 + 2.0 * std::numbers::pi * k / count;
        const float dx = float(std::cos(theta)), dy = float(std::sin(theta));
        Image cur = bright;
        for (int p = 1; p <= passes; ++p) {
            const float b = std::pow(4.0f, float(p - 1));  // each pass reaches 4x further
            float wt[4], wsum = 0;
            for (int s = 0; s < 4; ++s) wsum += wt[s] = std::pow(a, b * float(s));
            Image next(cur.width(), cur.height(), 3);
            parallel_for(0, cur.height(), [&](std::int64_t y) {
                for (int x = 0; x < cur.width(); ++x)
                    for (int c = 0; c < 3; ++c) {
                        float acc = 0;
                        for (int s = 0; s < 4; ++s)
                            acc += wt[s] * sample_bilinear(cur, float(x) + 0.5f + dx * b * float(s), float(y) + 0.5f + dy * b * float(s), c);
                        next.at(x, int(y), c) = acc / wsum;
                    }
            });
            cur = std::move(next);
        }
        add_scaled(sum, cur, 1.0f / float(count));
    }
    return sum;
}

Image ghosts_and_halo(const Image& bright, const FlareParams& p, Image* halo_out) {
    const int w = bright.width(), h = bright.height();
    Image ghosts(w, h, 3), halo(w, h, 3);
    const float spacing = float(p.ghost_spacing), halo_r = float(p.halo_radius);
    const float kHalfDiag = 0.70710678f;  // |(½, ½)|: the falloff reaches 0 at the corners
    parallel_for(0, h, [&](std::int64_t yy) {
        const int y = int(yy);
        for (int x = 0; x < w; ++x) {
            const float u = (float(x) + 0.5f) / float(w), v = (float(y) + 0.5f) / float(h);
            // The ghost axis runs through the image centre (the lens's optical axis).
            const float gx = (0.5f - u) * spacing, gy = (0.5f - v) * spacing;
            const float gl = std::max(std::sqrt(gx * gx + gy * gy), 1e-6f);
            const float nx = gx / gl, ny = gy / gl;
            float* g = ghosts.pixel(x, y);
            for (int i = 1; i <= p.ghost_count; ++i) {
                float ou = u + gx * float(i), ov = v + gy * float(i);
                ou -= std::floor(ou);
                ov -= std::floor(ov);
                const float d = std::hypot(0.5f - ou, 0.5f - ov) / kHalfDiag;
                const float wgt = std::pow(std::max(1.0f - d, 0.0f), 2.0f);
                for (int c = 0; c < 3; ++c) {
                    const float off = float(p.chroma_px[std::size_t(c)]);
                    g[c] += wgt * at_uv(bright, ou + nx * off / float(w), ov + ny * off / float(h), c);
                }
            }
            // The halo: a ring at halo_radius, strongest where the ring passes the centre.
            const float hu = u + nx * halo_r, hv = v + ny * halo_r;
            const float d = std::hypot(0.5f - hu, 0.5f - hv) / kHalfDiag;
            const float wgt = std::pow(std::max(1.0f - d, 0.0f), 5.0f);
            float* hp = halo.pixel(x, y);
            for (int c = 0; c < 3; ++c) {
                const float off = float(p.chroma_px[std::size_t(c)]);
                hp[c] = wgt * at_uv(bright, hu + nx * off / float(w), hv + ny * off / float(h), c);
            }
        }
    });
    if (halo_out) *halo_out = std::move(halo);
    return ghosts;
}

void lens_flare(Image& rgb, const FlareParams& p, FlareStats* stats) {
    const Image bright = bright_pass(rgb, p.threshold, p.knee);
    const double bright_total = total(bright);
    if (stats) stats->bright_energy = bright_total;
    if (!(bright_total > 0)) return;
    // Flares are soft: computed at half resolution from the 13-tap downsample.
    const Image half = downsample13(bright);
    const double half_total = total(half);
    Image effect(half.width(), half.height(), 3);
    if (p.bloom > 0) add_scaled(effect, bloom(half, p.bloom_levels), float(p.bloom));
    if (p.streaks > 0)
        add_scaled(effect,
                   kawase_streaks(half, p.streak_count, p.streak_rotation_deg, p.streak_passes, p.streak_attenuation),
                   float(p.streaks));
    if (p.ghosts > 0 || p.halo > 0) {
        Image halo;
        Image ghosts = ghosts_and_halo(half, p, &halo);
        // Ghosts and halo are reflections of the bright light: with energy
        // conservation they carry exactly their share of it.
        const double g = total(ghosts), hl = total(halo);
        const bool conserve = p.energy_conserving;
        if (p.ghosts > 0 && g > 0) add_scaled(effect, ghosts, float(p.ghosts * (conserve ? half_total / g : 1.0)));
        if (p.halo > 0 && hl > 0) add_scaled(effect, halo, float(p.halo * (conserve ? half_total / hl : 1.0)));
    }
    const Image full = resize_bilinear(effect, rgb.width(), rgb.height());
    add_scaled(rgb, full, 1.0f);
    if (p.energy_conserving) add_scaled(rgb, bright, -float(p.bloom + p.streaks + p.ghosts + p.halo));
}

}  // namespace compdisp::filmic
