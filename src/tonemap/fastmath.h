// Branch-free float log2 / exp2 for the per-pixel loops of tone mapping, so
// that they vectorize (std::log2 / std::exp2 are scalar library calls).
// Relative error below 3e-7 over the normal float range. The library is built
// with -fno-trapping-math so that GCC if-converts the selects below, far below one code
// value at 16 bits (1.5e-5); tested against std:: in tests/tonemap.
#pragma once

#include <bit>
#include <cmath>
#include <cstdint>

namespace compdisp::tonemap::fast {

// log2(x) for x > 0 (normal floats; denormals are treated as the smallest normal).
inline float log2(float x) {
    x = x < 1.17549435e-38f ? 1.17549435e-38f : x;
    const std::int32_t bits = std::bit_cast<std::int32_t>(x);
    float e = float(((bits >> 23) & 0xff) - 127);
    float m = std::bit_cast<float>((bits & 0x007fffff) | 0x3f800000);  // [1, 2)
    // Centre the mantissa on 1 ([√½, √2)) so the series below converges fast.
    const bool high = m > 1.41421356f;
    m = high ? m * 0.5f : m;
    e = high ? e + 1.0f : e;
    // log2(m) = 2/ln2 · atanh(t), t = (m − 1)/(m + 1), |t| <= 0.1716.
    const float t = (m - 1.0f) / (m + 1.0f);
    const float t2 = t * t;
    const float series = t * (2.88539008f + t2 * (0.961796694f + t2 * (0.577078016f + t2 * (0.412198583f + t2 * 0.320598898f))));
    return e + series;
}

// 2^y, y clamped to [-126, 127].
inline float exp2(float y) {
    y = y < -126.0f ? -126.0f : (y > 127.0f ? 127.0f : y);
    // floor without a library call (truncate, then step down for negatives).
    std::int32_t k = std::int32_t(y);
    k -= float(k) > y ? 1 : 0;
    const float u = y - float(k) - 0.5f;  // [-0.5, 0.5)
    // 2^u by its Taylor series in u·ln2 (|u·ln2| <= 0.347), times √2.
    constexpr float l1 = 0.693147181f, l2 = 0.240226507f, l3 = 0.0555041087f, l4 = 0.00961812911f,
                    l5 = 0.00133335581f, l6 = 0.000154035304f, l7 = 1.52527338e-05f;
    const float p = 1.0f + u * (l1 + u * (l2 + u * (l3 + u * (l4 + u * (l5 + u * (l6 + u * l7))))));
    const float scale = std::bit_cast<float>((k + 127) << 23);
    return p * scale * 1.41421356f;
}

// x^a for x >= 0 and a > 0; 0 gives 2^(−126·a), zero for any use here (a
// select for it would stop GCC from vectorizing the loops that call this).
inline float pow(float x, float a) { return fast::exp2(a * fast::log2(x)); }

}  // namespace compdisp::tonemap::fast
