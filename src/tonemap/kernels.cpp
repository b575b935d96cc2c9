#include "tonemap/kernels.h"

#include <algorithm>
#include <cstdlib>

#include "core/cpu_dispatch.h"
#include "tonemap/fastmath.h"

namespace compdisp::tonemap::kernels {

namespace {
constexpr float kLog10Of2 = 0.301029996f;

[[gnu::always_inline]] inline void log10_body(const float* in, float* out, std::size_t n, float lo, float hi) {
    for (std::size_t i = 0; i < n; ++i) out[i] = fast::log2(std::min(std::max(in[i], lo), hi)) * kLog10Of2;
}

constexpr float kK0 = 0.05f, kK1 = 0.25f, kK2 = 0.4f;  // the pyramid kernel (display_adaptive.h)

[[gnu::always_inline]] inline void column_body(const float* a, const float* b, const float* c, const float* d,
                                               const float* e, float* o, std::size_t n) {
    for (std::size_t x = 0; x < n; ++x) o[x] = kK0 * (a[x] + e[x]) + kK1 * (b[x] + d[x]) + kK2 * c[x];
}

[[gnu::always_inline]] inline void row_body(const float* s, float* d, int lo, int hi, int step) {
    for (int c = lo; c < hi; ++c)
        d[c] = kK0 * (s[c - 2 * step] + s[c + 2 * step]) + kK1 * (s[c - step] + s[c + step]) + kK2 * s[c];
}

[[gnu::always_inline]] inline ScanResult scan_body(const float* src, float* v, std::size_t n, float wr, float wg, float wb) {
    constexpr std::size_t kBlock = 256;
    constexpr float kMax = 3.40282347e38f;
    alignas(32) float block[kBlock];
    float lo = kMax, hi = 0.0f;
    int bad = 0;
    double sum = 0;
    for (std::size_t s0 = 0; s0 < n; s0 += kBlock) {
        const std::size_t m = std::min(kBlock, n - s0);
        for (std::size_t i = 0; i < m; ++i) {
            const float* p = src + 3 * (s0 + i);
            // NaN fails v >= 0 and infinity fails v <= max; bitwise & keeps it branch-free.
            bad |= int(!(p[0] >= 0.0f) | !(p[0] <= kMax) | !(p[1] >= 0.0f) | !(p[1] <= kMax) | !(p[2] >= 0.0f) | !(p[2] <= kMax));
            const float x = wr * p[0] + wg * p[1] + wb * p[2];
            v[s0 + i] = x;
            lo = std::min(lo, x > 0.0f ? x : kMax);
            hi = std::max(hi, x);
            block[i] = fast::log2(1e-4f + x);
        }
        float part = 0;
        for (std::size_t i = 0; i < m; ++i) part += block[i];
        sum += double(part);
    }
    return {lo, hi, sum, bad == 0};
}

[[gnu::always_inline]] inline void bin_body(const BinParams& p, const float* high, const float* low, std::size_t n,
                                            std::uint32_t* hist) {
    constexpr std::size_t kBlock = 256;
    alignas(32) std::int32_t idx[kBlock];
    const float xmax = float(p.x_count), gmax = float(p.g_count);
    for (std::size_t s0 = 0; s0 < n; s0 += kBlock) {
        const std::size_t m = std::min(kBlock, n - s0);
        // Bin indices (vectorized); out-of-range pixels get -1.
        for (std::size_t i = 0; i < m; ++i) {
            const float l = low[s0 + i], g = high[s0 + i] - l;
            const float xf = l * p.inv_delta + p.x_origin, gf = g * p.inv_delta + p.g_origin;
            const bool inside = xf >= 0.0f && xf < xmax && gf >= 0.0f && gf < gmax;
            // Clamped before the integer conversion (out-of-range conversions are undefined).
            std::int32_t gi = std::int32_t(std::min(std::max(gf, 0.0f), gmax));
            gi = g > p.threshold && g < p.half_bin ? p.centre + 1 : gi;
            gi = g < -p.threshold && g > -p.half_bin ? p.centre - 1 : gi;
            const std::int32_t flat = gi * p.x_count + std::int32_t(std::min(std::max(xf, 0.0f), xmax));
            idx[i] = inside ? flat : -1;
        }
        for (std::size_t i = 0; i < m; ++i)
            if (idx[i] >= 0) ++hist[idx[i]];
    }
}

[[gnu::always_inline]] inline void apply_body(const CurveTables& t, const float* rgb, float* rel, std::size_t pixels) {
    constexpr std::size_t kBlock = 256;
    constexpr float kMinRatioLog2 = -26.5754248f;  // log2(1e-8): pfstmo's floor for colour ratios
    alignas(32) float ly[kBlock], lr[kBlock], lg[kBlock], lb[kBlock], lo[kBlock], sv[kBlock];
    const float last = float(t.nodes - 1);
    for (std::size_t s0 = 0; s0 < pixels; s0 += kBlock) {
        const std::size_t n = std::min(kBlock, pixels - s0);
        const float* p = rgb + s0 * 3;
        // log2 of luminance and of each channel (vectorized).
        for (std::size_t i = 0; i < n; ++i) {
            const float r = p[3 * i], g = p[3 * i + 1], b = p[3 * i + 2];
            ly[i] = fast::log2(std::max(t.wr * r + t.wg * g + t.wb * b, 1e-8f));
            lr[i] = fast::log2(r);
            lg[i] = fast::log2(g);
            lb[i] = fast::log2(b);
        }
        // Node look-up (gathers), linear between nodes as pfstmo interpolates.
        for (std::size_t i = 0; i < n; ++i) {
            const float f = std::min(std::max((ly[i] * kLog10Of2 - t.x0) * t.inv_dx, 0.0f), last);
            const int k = std::min(int(f), t.nodes - 2);
            const float w = f - float(k);
            lo[i] = t.out_nits[k] + (t.out_nits[k + 1] - t.out_nits[k]) * w;
            sv[i] = t.exponent[k] + (t.exponent[k + 1] - t.exponent[k]) * w;
        }
        // C_out = (C/L)^s · L_out, as display-relative light (vectorized).
        float* q = rel + s0 * 3;
        for (std::size_t i = 0; i < n; ++i) {
            const float l_out = fast::log2(lo[i]);
            const float cr = fast::exp2(sv[i] * std::max(lr[i] - ly[i], kMinRatioLog2) + l_out);
            const float cg = fast::exp2(sv[i] * std::max(lg[i] - ly[i], kMinRatioLog2) + l_out);
            const float cb = fast::exp2(sv[i] * std::max(lb[i] - ly[i], kMinRatioLog2) + l_out);
            q[3 * i] = std::min(std::max((cr - t.offset) * t.inv_gain, 0.0f), 1.0f);
            q[3 * i + 1] = std::min(std::max((cg - t.offset) * t.inv_gain, 0.0f), 1.0f);
            q[3 * i + 2] = std::min(std::max((cb - t.offset) * t.inv_gain, 0.0f), 1.0f);
        }
    }
}

[[gnu::always_inline]] inline void encode_body(const float* r, std::uint16_t* c, float* a, std::size_t n, float inv_gamma,
                                               float fmax, const float* shown) {
    for (std::size_t i = 0; i < n; ++i) {
        const float x = std::min(std::max(r[i], 0.0f), 1.0f);
        const float v = std::min(fast::pow(x, inv_gamma) * fmax + 0.5f, fmax);
        c[i] = std::uint16_t(std::int32_t(v));
    }
    for (std::size_t i = 0; i < n; ++i) a[i] = shown[c[i]];
}

#if defined(__x86_64__)
[[gnu::target("avx2,fma")]] void log10_avx2(const float* in, float* out, std::size_t n, float lo, float hi) {
    log10_body(in, out, n, lo, hi);
}
[[gnu::target("avx2,fma")]] void column_avx2(const float* a, const float* b, const float* c, const float* d,
                                             const float* e, float* o, std::size_t n) {
    column_body(a, b, c, d, e, o, n);
}
[[gnu::target("avx2,fma")]] void row_avx2(const float* s, float* d, int lo, int hi, int step) { row_body(s, d, lo, hi, step); }
[[gnu::target("avx2,fma")]] ScanResult scan_avx2(const float* src, float* v, std::size_t n, float wr, float wg, float wb) {
    return scan_body(src, v, n, wr, wg, wb);
}
[[gnu::target("avx2,fma")]] void bin_avx2(const BinParams& p, const float* high, const float* low, std::size_t n,
                                          std::uint32_t* hist) {
    bin_body(p, high, low, n, hist);
}
[[gnu::target("avx2,fma")]] void apply_avx2(const CurveTables& t, const float* rgb, float* rel, std::size_t pixels) {
    apply_body(t, rgb, rel, pixels);
}
[[gnu::target("avx2,fma")]] void encode_avx2(const float* r, std::uint16_t* c, float* a, std::size_t n, float g, float m,
                                             const float* shown) {
    encode_body(r, c, a, n, g, m, shown);
}
#endif
}  // namespace

void log10_clamped(const float* in, float* out, std::size_t n, float lo, float hi) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return log10_avx2(in, out, n, lo, hi);
#endif
    log10_body(in, out, n, lo, hi);
}

void blur_column_row(const float* a, const float* b, const float* c, const float* d, const float* e, float* out,
                     std::size_t n) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return column_avx2(a, b, c, d, e, out, n);
#endif
    column_body(a, b, c, d, e, out, n);
}

void blur_row_interior(const float* in, float* out, int lo, int hi, int step) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return row_avx2(in, out, lo, hi, step);
#endif
    row_body(in, out, lo, hi, step);
}

ScanResult scan_rgb(const float* rgb, float* y, std::size_t pixels, float wr, float wg, float wb) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return scan_avx2(rgb, y, pixels, wr, wg, wb);
#endif
    return scan_body(rgb, y, pixels, wr, wg, wb);
}

void bin_contrasts(const BinParams& p, const float* high, const float* low, std::size_t n, std::uint32_t* hist) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return bin_avx2(p, high, low, n, hist);
#endif
    bin_body(p, high, low, n, hist);
}

void apply_curve(const CurveTables& t, const float* rgb, float* rel, std::size_t pixels) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return apply_avx2(t, rgb, rel, pixels);
#endif
    apply_body(t, rgb, rel, pixels);
}

void encode(const float* r, std::uint16_t* c, float* a, std::size_t n, float inv_gamma, float fmax, const float* shown) {
#if defined(__x86_64__)
    if (core::simd_enabled(core::SimdLevel::avx2)) return encode_avx2(r, c, a, n, inv_gamma, fmax, shown);
#endif
    encode_body(r, c, a, n, inv_gamma, fmax, shown);
}

}  // namespace compdisp::tonemap::kernels
