#include "displays/lightfield/geometry.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numbers>

#include "core/cpu_dispatch.h"
#include "core/error.h"

namespace compdisp::lightfield {

Shift make_shift(double dx, double dy) {
    Shift s;
    const double fx = std::floor(dx), fy = std::floor(dy);
    s.ax = int(fx);
    s.ay = int(fy);
    s.wx1 = float(dx - fx);
    s.wx0 = 1.0f - s.wx1;
    s.wy1 = float(dy - fy);
    s.wy0 = 1.0f - s.wy1;
    return s;
}

Shift opposite(const Shift& s) {
    // Forward taps t and t+1 with weights w0, w1 become taps -t-1 and -t with
    // weights w1, w0 (a whole-pixel shift keeps one tap).
    Shift o;
    if (s.wx1 == 0.0f) {
        o.ax = -s.ax, o.wx0 = s.wx0, o.wx1 = 0.0f;
    } else {
        o.ax = -s.ax - 1, o.wx0 = s.wx1, o.wx1 = s.wx0;
    }
    if (s.wy1 == 0.0f) {
        o.ay = -s.ay, o.wy0 = s.wy0, o.wy1 = 0.0f;
    } else {
        o.ay = -s.ay - 1, o.wy0 = s.wy1, o.wy1 = s.wy0;
    }
    return o;
}

namespace {

// dst[i] += a0·S0(i+a) + a1·S0(i+a+1) + b0·S1(i+a) + b1·S1(i+a+1), zero outside
// [lo, hi): the two rows of a bilinear sample in one pass over dst.
template <bool Set>
inline void blend2_body(float* __restrict dst, int i0, int i1, const float* __restrict r0, const float* __restrict r1,
                        int lo, int hi, int a, float a0, float a1, float b0, float b1) {
    auto tap = [&](const float* r, int t) { return t >= lo && t < hi ? r[t] : 0.0f; };
    const int in0 = std::clamp(lo - a, i0, i1);
    const int in1 = std::clamp(hi - a - 1, in0, i1);
    auto out = [&](int i, float v) {
        if constexpr (Set) dst[i] = v;
        else dst[i] += v;
    };
    for (int i = i0; i < in0; ++i)
        out(i, a0 * tap(r0, i + a) + a1 * tap(r0, i + a + 1) + b0 * tap(r1, i + a) + b1 * tap(r1, i + a + 1));
    const float* p0 = r0 + a;
    const float* p1 = r1 + a;
    for (int i = in0; i < in1; ++i) out(i, a0 * p0[i] + a1 * p0[i + 1] + b0 * p1[i] + b1 * p1[i + 1]);
    for (int i = in1; i < i1; ++i)
        out(i, a0 * tap(r0, i + a) + a1 * tap(r0, i + a + 1) + b0 * tap(r1, i + a) + b1 * tap(r1, i + a + 1));
}

template <bool Set>
void blend2_default(float* dst, int i0, int i1, const float* r0, const float* r1, int lo, int hi, int a, float a0,
                    float a1, float b0, float b1) {
    blend2_body<Set>(dst, i0, i1, r0, r1, lo, hi, a, a0, a1, b0, b1);
}

// AVX2 + FMA: four unaligned loads and four FMAs per 8 outputs.
template <bool Set>
[[gnu::target("avx2,fma")]] void blend2_avx2(float* dst, int i0, int i1, const float* r0, const float* r1, int lo,
                                             int hi, int a, float a0, float a1, float b0, float b1) {
    blend2_body<Set>(dst, i0, i1, r0, r1, lo, hi, a, a0, a1, b0, b1);
}

// The AVX2 form where core::simd_level() allows it, asked per call (one row), so
// a test's ScopedSimdLimit applies.
template <bool Set>
void blend2(float* dst, int i0, int i1, const float* r0, const float* r1, int lo, int hi, int a, float a0, float a1,
            float b0, float b1) {
    if (core::simd_enabled(core::SimdLevel::avx2))
        return blend2_avx2<Set>(dst, i0, i1, r0, r1, lo, hi, a, a0, a1, b0, b1);
    blend2_default<Set>(dst, i0, i1, r0, r1, lo, hi, a, a0, a1, b0, b1);
}

}  // namespace

void blend_row_add(float* dst, int i0, int i1, const float* src, int lo, int hi, int a, float w0, float w1) {
    if (i1 <= i0 || hi <= lo) return;
    blend2<false>(dst, i0, i1, src, src, lo, hi, a, w0, w1, 0.0f, 0.0f);
}

void sample_row_add(float* dst, int i0, int i1, int j, const PlaneRef& src, const Shift& s) {
    const int lo = src.valid.x, hi = src.valid.x + src.valid.width;
    if (i1 <= i0 || hi <= lo) return;
    const int r0 = src.valid.y, r1 = src.valid.y + src.valid.height;
    const int row = j + s.ay;
    const bool top = s.wy0 != 0.0f && row >= r0 && row < r1;
    const bool bottom = s.wy1 != 0.0f && row + 1 >= r0 && row + 1 < r1;
    if (!top && !bottom) return;
    const float* p0 = top ? src.row(row) : src.row(row + 1);
    const float* p1 = bottom ? src.row(row + 1) : p0;
    const float t = top ? s.wy0 : 0.0f, b = bottom ? s.wy1 : 0.0f;
    blend2<false>(dst, i0, i1, p0, p1, lo, hi, s.ax, t * s.wx0, t * s.wx1, b * s.wx0, b * s.wx1);
}

void sample_row_set(float* dst, int i0, int i1, int j, const PlaneRef& src, const Shift& s) {
    if (i1 <= i0) return;
    const int lo = src.valid.x, hi = src.valid.x + src.valid.width;
    const int r0 = src.valid.y, r1 = src.valid.y + src.valid.height;
    const int row = j + s.ay;
    const bool top = s.wy0 != 0.0f && row >= r0 && row < r1;
    const bool bottom = s.wy1 != 0.0f && row + 1 >= r0 && row + 1 < r1;
    if (hi <= lo || (!top && !bottom)) {
        std::fill(dst + i0, dst + i1, 0.0f);
        return;
    }
    const float* p0 = top ? src.row(row) : src.row(row + 1);
    const float* p1 = bottom ? src.row(row + 1) : p0;
    const float t = top ? s.wy0 : 0.0f, b = bottom ? s.wy1 : 0.0f;
    blend2<true>(dst, i0, i1, p0, p1, lo, hi, s.ax, t * s.wx0, t * s.wx1, b * s.wx0, b * s.wx1);
}

std::vector<ViewDirection> RayGeometry::grid_views(int rows, int cols, double fov_x_deg, double fov_y_deg) {
    auto slope = [](int i, int n, double fov) {
        if (n <= 1) return 0.0;
        const double half = std::tan(fov * 0.5 * std::numbers::pi / 180.0);
        return -half + 2.0 * half * double(i) / double(n - 1);
    };
    std::vector<ViewDirection> v;
    for (int r = 0; r < rows; ++r)
        for (int c = 0; c < cols; ++c) v.push_back({slope(c, cols, fov_x_deg), slope(r, rows, fov_y_deg)});
    return v;
}

RayGeometry::RayGeometry(int width, int height, double pitch_mm, std::vector<ViewDirection> views,
                         std::vector<double> depths_mm, int pad)
    : width_(width), height_(height), pitch_(pitch_mm), pad_(pad), views_(std::move(views)), depths_(std::move(depths_mm)) {
    CD_ASSERT(width > 0 && height > 0 && pitch_mm > 0 && !views_.empty() && pad >= 0 && 2 * pad < width &&
                  2 * pad < height,
              "ray geometry {}x{} pitch {} pad {}", width, height, pitch_mm, pad);
    const int K = layer_count();
    for (int v = 0; v < view_count(); ++v) {
        int x0 = pad_, x1 = width_ - pad_, y0 = pad_, y1 = height_ - pad_;
        for (int k = 0; k < K; ++k) {
            const Shift s = make_shift(offset_x(v, k), offset_y(v, k));
            shifts_.push_back(s);
            // Taps i+ax (and i+ax+1 when weighted) must lie in [0, width).
            x0 = std::max(x0, -s.ax);
            x1 = std::min(x1, width_ - s.ax - (s.wx1 != 0.0f ? 1 : 0));
            y0 = std::max(y0, -s.ay);
            y1 = std::min(y1, height_ - s.ay - (s.wy1 != 0.0f ? 1 : 0));
        }
        valid_.push_back({x0, y0, std::max(0, x1 - x0), std::max(0, y1 - y0)});
    }
}

std::size_t RayGeometry::valid_rays() const {
    std::size_t n = 0;
    for (const auto& r : valid_) n += std::size_t(r.width) * std::size_t(r.height);
    return n;
}

}  // namespace compdisp::lightfield
