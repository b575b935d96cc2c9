#include "displays/perceptual/content.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <string_view>

namespace compdisp::perceptual {

namespace {

// 5x7 dot capitals, one row per byte (bit 4 = leftmost dot).
struct Glyph {
    char c;
    std::array<std::uint8_t, 7> rows;
};
constexpr Glyph kFont[] = {
    {'A', {0x0E, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}}, {'B', {0x1E, 0x11, 0x11, 0x1E, 0x11, 0x11, 0x1E}},
    {'C', {0x0E, 0x11, 0x10, 0x10, 0x10, 0x11, 0x0E}}, {'D', {0x1E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x1E}},
    {'E', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x1F}}, {'F', {0x1F, 0x10, 0x10, 0x1E, 0x10, 0x10, 0x10}},
    {'G', {0x0E, 0x11, 0x10, 0x17, 0x11, 0x11, 0x0F}}, {'H', {0x11, 0x11, 0x11, 0x1F, 0x11, 0x11, 0x11}},
    {'I', {0x0E, 0x04, 0x04, 0x04, 0x04, 0x04, 0x0E}}, {'L', {0x10, 0x10, 0x10, 0x10, 0x10, 0x10, 0x1F}},
    {'M', {0x11, 0x1B, 0x15, 0x15, 0x11, 0x11, 0x11}}, {'N', {0x11, 0x19, 0x15, 0x13, 0x11, 0x11, 0x11}},
    {'O', {0x0E, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}}, {'P', {0x1E, 0x11, 0x11, 0x1E, 0x10, 0x10, 0x10}},
    {'R', {0x1E, 0x11, 0x11, 0x1E, 0x14, 0x12, 0x11}}, {'S', {0x0F, 0x10, 0x10, 0x0E, 0x01, 0x01, 0x1E}},
    {'T', {0x1F, 0x04, 0x04, 0x04, 0x04, 0x04, 0x04}}, {'U', {0x11, 0x11, 0x11, 0x11, 0x11, 0x11, 0x0E}},
    {'Y', {0x11, 0x11, 0x0A, 0x04, 0x04, 0x04, 0x04}},
};

const Glyph* glyph(char c) {
    for (const auto& g : kFont)
        if (g.c == c) return &g;
    return nullptr;  // a space
}

// A hash of integer lattice points to [0, 1).
double lattice(int x, int y, unsigned seed) {
    std::uint32_t h = std::uint32_t(x) * 0x8da6b343u ^ std::uint32_t(y) * 0xd8163841u ^ seed * 0xcb1ab31fu;
    h ^= h >> 13, h *= 0x5bd1e995u, h ^= h >> 15;
    return double(h & 0xFFFFFF) / double(0x1000000);
}

// Smooth (cubic-faded) value noise of the given period, in [0, 1).
double value_noise(double x, double y, double period, unsigned seed) {
    const double u = x / period, v = y / period;
    const int i = int(std::floor(u)), j = int(std::floor(v));
    auto fade = [](double t) { return t * t * (3 - 2 * t); };
    const double fu = fade(u - i), fv = fade(v - j);
    const double a = lattice(i, j, seed), b = lattice(i + 1, j, seed), c = lattice(i, j + 1, seed),
                 d = lattice(i + 1, j + 1, seed);
    return (a * (1 - fu) + b * fu) * (1 - fv) + (c * (1 - fu) + d * fu) * fv;
}

}  // namespace

Image text_chart(int width, int height, int dot) {
    Image img(width, height, 1, 0.9f);
    constexpr std::string_view lines[] = {"COMPUTATIONAL DISPLAYS", "APPARENT RESOLUTION", "SMOOTH PURSUIT",
                                          "TEMPORAL INTEGRATION", "SUPER RESOLUTION", "HIGH REFRESH RATE"};
    const int advance = 6 * dot, line_height = 10 * dot;
    int line = 0;
    for (int y0 = 2 * dot; y0 + 7 * dot <= height; y0 += line_height, ++line) {
        const std::string_view text = lines[std::size_t(line) % std::size(lines)];
        // Each line starts a little further in, so that glyph edges meet every pixel phase.
        int x0 = 2 * dot + line % 3;
        for (std::size_t n = 0; x0 + 5 * dot <= width; ++n, x0 += advance) {
            const Glyph* g = n % (text.size() + 1) == text.size() ? nullptr : glyph(text[n % (text.size() + 1)]);
            if (!g) continue;
            for (int r = 0; r < 7; ++r)
                for (int c = 0; c < 5; ++c)
                    if (g->rows[std::size_t(r)] & (0x10 >> c))
                        for (int dy = 0; dy < dot; ++dy)
                            for (int dx = 0; dx < dot; ++dx) img.at(x0 + c * dot + dx, y0 + r * dot + dy, 0) = 0.05f;
        }
    }
    return img;
}

Image fine_texture(int width, int height, unsigned seed) {
    Image img(width, height, 1);
    double lo = 1e30, hi = -1e30;
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            double v = 0;
            int octave = 0;
            for (double period = 64; period >= 2; period /= 2, ++octave)
                v += std::pow(period / 64.0, 0.7) * (value_noise(x, y, period, seed + unsigned(octave)) - 0.5);
            // Strands: thin bright lines along a slanted direction, a little wavy.
            const double s = 0.83 * x + 0.56 * y + 6.0 * value_noise(x, y, 32, seed + 99);
            v += 0.35 * std::pow(std::max(0.0, std::cos(2 * 3.14159265358979 * s / 5.0)), 12.0);
            img.at(x, y, 0) = float(v);
            lo = std::min(lo, v), hi = std::max(hi, v);
        }
    for (float& v : img.values()) v = float(0.05 + 0.9 * (double(v) - lo) / std::max(hi - lo, 1e-12));
    return img;
}

}  // namespace compdisp::perceptual
