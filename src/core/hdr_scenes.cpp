#include "core/hdr_scenes.h"

#include <algorithm>
#include <cmath>
#include <cstdint>

#include "core/color.h"
#include "core/parallel.h"

namespace compdisp {

namespace {

// Deterministic hash noise in [0, 1) from integer lattice coordinates.
float hash01(std::uint32_t x, std::uint32_t y, std::uint32_t seed) {
    std::uint32_t h = x * 0x8da6b343u ^ y * 0xd8163841u ^ seed * 0xcb1ab31fu;
    h ^= h >> 16;
    h *= 0x7feb352du;
    h ^= h >> 15;
    h *= 0x846ca68bu;
    h ^= h >> 16;
    return float(h >> 8) * (1.0f / 16777216.0f);
}

// Smooth value noise over a lattice of `cell` units (bilinear with smoothstep).
float value_noise(float u, float v, float cell, std::uint32_t seed) {
    const float fu = u / cell, fv = v / cell;
    const float iu = std::floor(fu), iv = std::floor(fv);
    float tu = fu - iu, tv = fv - iv;
    tu = tu * tu * (3 - 2 * tu);
    tv = tv * tv * (3 - 2 * tv);
    const auto xi = std::uint32_t(std::int32_t(iu) + 4096), yi = std::uint32_t(std::int32_t(iv) + 4096);
    const float a = hash01(xi, yi, seed), b = hash01(xi + 1, yi, seed);
    const float c = hash01(xi, yi + 1, seed), d = hash01(xi + 1, yi + 1, seed);
    return (a + (b - a) * tu) + ((c + (d - c) * tu) - (a + (b - a) * tu)) * tv;
}

struct Rgb {
    float r, g, b;
};

// A colour scaled so that its Rec.709 luminance is `nits`.
Rgb with_luminance(Rgb c, float nits) {
    const float y = 0.2126f * c.r + 0.7152f * c.g + 0.0722f * c.b;
    const float s = nits / y;
    return {c.r * s, c.g * s, c.b * s};
}

// Scene coordinates: y in [0, 1] down the image, x in [0, aspect]; lengths in
// units of the image height. `px` is one pixel in those units.
struct Frame {
    int width, height;
    float aspect, px;
    Frame(int w, int h) : width(w), height(h), aspect(float(w) / float(h)), px(1.0f / float(h)) {}
    // A feature radius that never falls below what guarantees one covered pixel.
    float radius(float r) const { return std::max(r, 0.75f * px); }
};

void render(Image& img, const Frame& f, auto&& shade) {
    parallel_for(0, f.height, [&](std::int64_t yi) {
        const int y = int(yi);
        float* row = img.row(y);
        for (int x = 0; x < f.width; ++x) {
            const float sx = (float(x) + 0.5f) * f.px, sy = (float(y) + 0.5f) * f.px;
            const Rgb c = shade(sx, sy);
            row[3 * x] = c.r;
            row[3 * x + 1] = c.g;
            row[3 * x + 2] = c.b;
        }
    });
}

void add(Rgb& a, Rgb b, float w = 1.0f) {
    a.r += w * b.r;
    a.g += w * b.g;
    a.b += w * b.b;
}

}  // namespace

Image hdr_sunlit_scene(int width, int height) {
    CD_ASSERT(width > 0 && height > 0, "scene size {}x{}", width, height);
    Image img(width, height, 3);
    img.set_nits_per_unit(1.0f);
    const Frame f(width, height);
    const float horizon = 0.55f;
    const float sun_x = 0.78f * f.aspect, sun_y = 0.14f, sun_r = f.radius(0.022f);
    // Light direction (towards the sun, seen from the scene): up, right, towards the viewer.
    const float lx = 0.55f, ly = -0.62f, lz = 0.56f;
    struct Sphere { float cx, cy, r; Rgb albedo; };
    const Sphere spheres[] = {{0.58f * f.aspect, 0.80f, 0.10f, {0.80f, 0.12f, 0.10f}},
                              {0.72f * f.aspect, 0.86f, f.radius(0.06f), {0.75f, 0.75f, 0.78f}},
                              {0.86f * f.aspect, 0.83f, f.radius(0.035f), {0.15f, 0.35f, 0.80f}}};
    const float bx0 = 0.08f * f.aspect, bx1 = 0.42f * f.aspect, by0 = 0.24f, by1 = 0.75f;  // building
    render(img, f, [&](float x, float y) -> Rgb {
        Rgb c{0, 0, 0};
        if (y < horizon) {
            // Sky: brighter and paler towards the horizon and the sun.
            const float t = y / horizon;
            c = with_luminance({0.45f + 0.3f * t, 0.65f + 0.2f * t, 1.0f}, 1200.0f + 1600.0f * t);
            const float ds = std::hypot(x - sun_x, y - sun_y);
            add(c, with_luminance({1.0f, 0.95f, 0.85f}, 1.0f), 18000.0f * std::exp(-ds / 0.05f));
            if (ds <= sun_r) c = with_luminance({1.0f, 0.97f, 0.9f}, 60000.0f);
        } else {
            // Sun-lit ground with texture; the building's shadow falls to its left.
            const float n = value_noise(x, y, 0.02f, 11) * 0.5f + value_noise(x, y, 0.006f, 12) * 0.5f;
            float nits = (180.0f + 500.0f * (y - horizon) / (1 - horizon)) * (0.7f + 0.6f * n);
            const bool shadow = x < bx1 + 0.12f * (y - by1) / (1 - by1) && x > bx0 - 0.25f && y > by1;
            if (shadow) nits *= 0.06f;
            c = with_luminance({0.55f, 0.5f, 0.38f}, nits);
        }
        if (x >= bx0 && x < bx1 && y >= by0 && y < by1) {
            // Sun-lit facade, dark windows, a doorway in deep shade.
            const float n = value_noise(x, y, 0.01f, 21);
            c = with_luminance({0.85f, 0.78f, 0.65f}, 900.0f * (0.85f + 0.3f * n));
            const float wu = (x - bx0) / (bx1 - bx0), wv = (y - by0) / (by1 - by0);
            const float gu = std::fmod(wu * 5.0f, 1.0f), gv = std::fmod(wv * 5.0f, 1.0f);
            if (wv < 0.6f && gu > 0.3f && gu < 0.7f && gv > 0.25f && gv < 0.75f)
                c = with_luminance({0.5f, 0.55f, 0.6f}, 3.0f + 5.0f * gv);
            if (wu > 0.40f && wu < 0.62f && wv > 0.62f) c = with_luminance({0.6f, 0.55f, 0.5f}, 0.3f + 1.2f * (wv - 0.62f));
        }
        for (const Sphere& s : spheres) {
            const float dx = (x - s.cx) / s.r, dy = (y - s.cy) / s.r, d2 = dx * dx + dy * dy;
            if (d2 > 1.0f) continue;
            const float nz = std::sqrt(1.0f - d2);
            const float ndotl = std::max(0.0f, dx * lx + dy * ly + nz * lz);
            // Blinn-Phong highlight with the viewer along +z.
            float hx = lx, hy = ly, hz = lz + 1.0f;
            const float hn = std::sqrt(hx * hx + hy * hy + hz * hz);
            hx /= hn, hy /= hn, hz /= hn;
            const float ndoth = std::max(0.0f, dx * hx + dy * hy + nz * hz);
            const float diffuse = 700.0f * ndotl + 15.0f;
            c = {s.albedo.r * diffuse, s.albedo.g * diffuse, s.albedo.b * diffuse};
            add(c, {1, 1, 1}, 26000.0f * std::pow(ndoth, 300.0f));
        }
        return c;
    });
    return img;
}

Image hdr_night_scene(int width, int height) {
    CD_ASSERT(width > 0 && height > 0, "scene size {}x{}", width, height);
    Image img(width, height, 3);
    img.set_nits_per_unit(1.0f);
    const Frame f(width, height);
    const float horizon = 0.62f;
    const float lamp_y = 0.50f, lamp_r = f.radius(0.007f), pole_w = std::max(0.004f, 0.6f * f.px);
    const float lamps[] = {0.12f, 0.37f, 0.62f, 0.87f};
    struct Light { float x, y; };
    const Light headlights[] = {{0.30f, 0.86f}, {0.34f, 0.86f}, {0.71f, 0.80f}, {0.735f, 0.80f}};
    const float head_r = f.radius(0.003f);
    render(img, f, [&](float x, float y) -> Rgb {
        const float u = x / f.aspect;
        Rgb c;
        if (y < horizon) {
            c = with_luminance({0.35f, 0.45f, 0.9f}, 0.02f + 0.05f * y / horizon);
            // Stars: a sparse hash lattice of one-pixel points.
            const auto sx = std::uint32_t(x / f.px), sy = std::uint32_t(y / f.px);
            if (y < 0.3f && hash01(sx / 3, sy / 3, 5) > 0.9985f) c = with_luminance({0.9f, 0.9f, 1.0f}, 8.0f);
            // Two blocks of buildings with lit windows.
            const bool block = (u > 0.05f && u < 0.30f && y > 0.20f) || (u > 0.55f && u < 0.95f && y > 0.28f);
            if (block) {
                c = with_luminance({0.5f, 0.5f, 0.55f}, 0.03f);
                const float wx = u * 60.0f, wy = y * 40.0f;
                const float gu = wx - std::floor(wx), gv = wy - std::floor(wy);
                if (gu > 0.25f && gu < 0.75f && gv > 0.2f && gv < 0.7f) {
                    const float h = hash01(std::uint32_t(wx), std::uint32_t(wy), 9);
                    if (h > 0.55f) c = with_luminance({1.0f, 0.75f, 0.45f}, 40.0f + 110.0f * (h - 0.55f) / 0.45f);
                }
            }
        } else {
            const float n = value_noise(x, y, 0.01f, 31);
            c = with_luminance({0.5f, 0.5f, 0.5f}, 0.08f + 0.06f * n);
        }
        for (float lu : lamps) {
            const float lx = lu * f.aspect;
            // Pole, pool of light on the street, the glowing head.
            if (std::abs(x - lx) < pole_w && y > lamp_y && y < horizon + 0.08f) c = with_luminance({0.4f, 0.4f, 0.4f}, 0.3f);
            if (y > horizon) {
                const float dx = (x - lx) / 0.12f, dy = (y - (horizon + 0.10f)) / 0.05f;
                add(c, with_luminance({1.0f, 0.8f, 0.5f}, 1.0f), 2.5f * std::exp(-(dx * dx + dy * dy)));
            }
            const float d = std::hypot(x - lx, y - lamp_y);
            add(c, with_luminance({1.0f, 0.8f, 0.5f}, 1.0f), 40.0f * std::exp(-d / 0.012f));
            if (d <= lamp_r) c = with_luminance({1.0f, 0.85f, 0.6f}, 6000.0f);
        }
        for (const Light& l : headlights)
            if (std::hypot(x - l.x * f.aspect, y - l.y) <= head_r) c = with_luminance({0.95f, 0.97f, 1.0f}, 4000.0f);
        return c;
    });
    return img;
}

}  // namespace compdisp
