// Small numeric pieces of the filmic stack: fp16 storage of working buffers,
// the branch-free error function of the thesis's appendix (here
// Abramowitz–Stegun 7.1.26), the pixel-integrated Gaussian weight built on it,
// and a counter-based hash for reproducible noise.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>

#include "core/image.h"

namespace compdisp::filmic {

// The largest finite half-precision value; engines clamp to it so that a
// highlight stays finite in an RGBA16F target.
constexpr float kHalfMax = 65504.0f;

// float -> IEEE binary16 (round to nearest even) -> float: what storing a value
// in an RGBA16F render target keeps. NaN stays NaN; beyond ±65504 clamps.
// Written out rather than through _Float16, which clang 14 (the fuzz build)
// does not have on x86-64: normals keep 10 mantissa bits, rounded to nearest
// even at bit 13; below 2^-14 the step is the subnormal 2^-24.
inline float to_half_precision(float v) {
    if (std::isnan(v)) return v;
    const float a = std::min(std::fabs(v), kHalfMax);
    if (a < 6.103515625e-05f)  // scaling by 2^24 is exact; nearbyint rounds to nearest even
        return std::copysign(std::nearbyint(a * 16777216.0f) / 16777216.0f, v);
    std::uint32_t bits;
    std::memcpy(&bits, &a, sizeof bits);
    bits += 0x0fffu + ((bits >> 13) & 1u);
    bits &= ~0x1fffu;
    float r;
    std::memcpy(&r, &bits, sizeof r);
    return std::copysign(r, v);
}
// Every value of an image through to_half_precision (in parallel).
void quantize_to_half(Image& img);

// erf(x) by Abramowitz & Stegun 7.1.26: 1 − (a1 t + … + a5 t^5) e^(−x²),
// t = 1/(1 + p|x|), with the sign restored by copysign, so there is no branch.
// |error| <= 1.5e-7 (A&S's bound) for every x.
inline double erf_as(double x) {
    constexpr double p = 0.3275911, a1 = 0.254829592, a2 = -0.284496736, a3 = 1.421413741, a4 = -1.453152027,
                     a5 = 1.061405429;
    const double ax = std::fabs(x);
    const double t = 1.0 / (1.0 + p * ax);
    const double poly = ((((a5 * t + a4) * t + a3) * t + a2) * t + a1) * t;
    return std::copysign(1.0 - poly * std::exp(-ax * ax), x);
}

// The weight of a Gaussian of standard deviation `sigma` over [a, b]:
// ½ (erf(b / (σ√2)) − erf(a / (σ√2))). Exact per pixel where point samples
// of the Gaussian would be wrong for small σ.
inline double gaussian_integral(double a, double b, double sigma) {
    const double k = 1.0 / (sigma * 1.4142135623730951);
    return 0.5 * (erf_as(b * k) - erf_as(a * k));
}

// A 64-bit mix (splitmix64's finaliser): a counter-based generator, so each
// pixel's noise depends only on (seed, frame, x, y) and not on thread order.
inline std::uint64_t mix64(std::uint64_t z) {
    z += 0x9e3779b97f4a7c15ull;
    z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ull;
    z = (z ^ (z >> 27)) * 0x94d049bb133111ebull;
    return z ^ (z >> 31);
}
// A uniform double in (0, 1) from a hash.
inline double unit_from_hash(std::uint64_t h) { return (double(h >> 11) + 0.5) * (1.0 / 9007199254740992.0); }

// Bilinear fetch of channel c at continuous pixel coordinates (x, y) (pixel
// centres at integer + ½), clamped to the edge.
inline float sample_bilinear(const Image& img, float x, float y, int c) {
    const float fx = x - 0.5f, fy = y - 0.5f;
    const int w = img.width(), h = img.height();
    const float cx = std::clamp(fx, 0.0f, float(w - 1)), cy = std::clamp(fy, 0.0f, float(h - 1));
    const int x0 = std::min(int(cx), w - 1), y0 = std::min(int(cy), h - 1);
    const int x1 = std::min(x0 + 1, w - 1), y1 = std::min(y0 + 1, h - 1);
    const float tx = cx - float(x0), ty = cy - float(y0);
    const float top = img.at(x0, y0, c) * (1 - tx) + img.at(x1, y0, c) * tx;
    const float bottom = img.at(x0, y1, c) * (1 - tx) + img.at(x1, y1, c) * tx;
    return top * (1 - ty) + bottom * ty;
}

// Rec. 709 luminance of linear RGB.
inline float luma709(const float* rgb) { return 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2]; }

}  // namespace compdisp::filmic
