#include "displays/lightfield/operators.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <immintrin.h>

#include "core/cpu_dispatch.h"
#include "core/error.h"
#include "displays/lightfield/backlight.h"
#include "core/parallel.h"
#include "solvers/loops.h"

namespace compdisp::lightfield {

using solvers::ResidualNorm;
using solvers::for_rows;

namespace {

PlaneRef layer_plane(const RayGeometry& g, const float* data) {
    return {data, g.width(), 0, {0, 0, g.width(), g.height()}};
}
PlaneRef view_plane(const RayGeometry& g, const float* data, int v) {
    return {data, g.width(), 0, g.valid(v)};
}

// One ray row of P x: the sum of every layer's samples over the valid columns.
void forward_row(const RayGeometry& g, const float* x, int v, int j, float* row) {
    const Rect& r = g.valid(v);
    if (j < r.y || j >= r.y + r.height || r.width == 0) {
        std::fill(row, row + g.width(), 0.0f);
        return;
    }
    std::fill(row, row + r.x, 0.0f);
    std::fill(row + r.x + r.width, row + g.width(), 0.0f);
    for (int k = 0; k < g.layer_count(); ++k) {
        const PlaneRef layer = layer_plane(g, x + std::size_t(k) * g.plane_size());
        if (k == 0) sample_row_set(row, r.x, r.x + r.width, j, layer, g.shift(v, k));
        else sample_row_add(row, r.x, r.x + r.width, j, layer, g.shift(v, k));
    }
}

double sum_in_order(const std::vector<double>& parts) {
    double s = 0;
    for (double p : parts) s += p;
    return s;
}

}  // namespace

void LayerStackOperator::apply(std::span<const float> x, std::span<float> y) const {
    CD_ASSERT(x.size() == cols() && y.size() == rows(), "layer stack operator sizes");
    const int H = g_.height(), W = g_.width();
    for_rows(std::int64_t(g_.view_count()) * H, std::int64_t(W) * g_.layer_count(), 32, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t row = b; row < e; ++row)
            forward_row(g_, x.data(), int(row / H), int(row % H), y.data() + std::size_t(row) * g_.width());
    });
}

void LayerStackOperator::apply_adjoint(std::span<const float> y, std::span<float> x) const {
    CD_ASSERT(x.size() == cols() && y.size() == rows(), "layer stack operator sizes");
    const int H = g_.height(), W = g_.width(), K = g_.layer_count();
    // Row n of every layer in turn: the ray rows the K layers gather from lie
    // within a few rows of each other, so each ray plane streams from memory once
    // per pass instead of once per layer.
    for_rows(H, std::int64_t(W) * K * g_.view_count(), 4, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t n = b; n < e; ++n)
            for (int k = 0; k < K; ++k) {
                float* out = x.data() + std::size_t(k) * g_.plane_size() + std::size_t(n) * W;
                std::fill(out, out + W, 0.0f);
                for (int v = 0; v < g_.view_count(); ++v)
                    sample_row_add(out, 0, W, int(n), view_plane(g_, y.data() + std::size_t(v) * g_.plane_size(), v),
                                   opposite(g_.shift(v, k)));
            }
    });
}

ResidualNorm LayerStackOperator::weighted_residual(std::span<const float> x, std::span<const float> b,
                                                   std::span<const float> w, std::span<float> r) const {
    CD_ASSERT(x.size() == cols() && r.size() == rows() && b.size() == rows() && w.size() == rows(), "residual sizes");
    const int H = g_.height(), W = g_.width();
    const std::int64_t total = std::int64_t(g_.view_count()) * H;
    constexpr std::int64_t grain = 32;
    std::vector<double> sums((total + grain - 1) / grain, 0.0), counts(sums.size(), 0.0);
    for_rows(total, std::int64_t(W) * g_.layer_count(), grain, [&](std::int64_t s, std::int64_t e) {
        double ss = 0, n = 0;
        for (std::int64_t row = s; row < e; ++row) {
            const std::size_t off = std::size_t(row) * W;
            float* rr = r.data() + off;
            forward_row(g_, x.data(), int(row / H), int(row % H), rr);
            const float* bb = b.data() + off;
            const float* ww = w.data() + off;
            float row_ss = 0, row_n = 0;
            for (int i = 0; i < W; ++i) {
                const float d = bb[i] - rr[i];
                const float on = ww[i] > 0.0f ? 1.0f : 0.0f;
                row_ss += on * d * d;
                row_n += on;
                rr[i] = ww[i] * d;
            }
            ss += row_ss;
            n += row_n;
        }
        sums[s / grain] = ss;
        counts[s / grain] = n;
    });
    return {sum_in_order(sums), sum_in_order(counts)};
}

namespace {

// Σ over rays with w > 0 of (b − 0)² for ray row j of view v outside the valid
// columns (the operator's rows there are zero), and how many such rays.
void invalid_columns_norm(const RayGeometry& g, int v, const float* b, const float* w, double& ss, double& n) {
    const Rect& r = g.valid(v);
    const int W = g.width();
    auto add = [&](int i0, int i1) {
        for (int i = i0; i < i1; ++i)
            if (w[i] > 0.0f) ss += double(b[i]) * double(b[i]), n += 1;
    };
    add(0, r.x);
    add(r.x + r.width, W);
}

// The residual of ray row j of view v: row = w·(b − P x) on the valid columns
// (the other columns are not written); returns Σ (b − P x)² and the count over
// the valid columns with w > 0. A null w means the constant weight c.
inline void residual_row(const RayGeometry& g, const float* x, int v, int j, const float* __restrict b,
                         const float* __restrict w, float c, float* __restrict row, float& ss, float& count) {
    const Rect& r = g.valid(v);
    const int c0 = r.x, c1 = r.x + r.width;
    for (int k = 0; k < g.layer_count(); ++k) {
        const PlaneRef layer = layer_plane(g, x + std::size_t(k) * g.plane_size());
        if (k == 0) sample_row_set(row, c0, c1, j, layer, g.shift(v, k));
        else sample_row_add(row, c0, c1, j, layer, g.shift(v, k));
    }
    float s = 0, n = 0;
    if (!w) {
#pragma omp simd reduction(+ : s)
        for (int i = c0; i < c1; ++i) {
            const float d = b[i] - row[i];
            s += d * d;
            row[i] = c * d;
        }
        ss = s, count = float(c1 - c0);
        return;
    }
#pragma omp simd reduction(+ : s, n)
    for (int i = c0; i < c1; ++i) {
        const float d = b[i] - row[i];
        const float on = w[i] > 0.0f ? 1.0f : 0.0f;
        s += on * d * d;
        n += on;
        row[i] = w[i] * d;
    }
    ss = s, count = n;
}

}  // namespace

std::vector<std::vector<int>> view_row_groups(const RayGeometry& g) {
    const int K = g.layer_count();
    auto same_rows = [&](int a, int b) {
        for (int k = 0; k < K; ++k) {
            const Shift &s = g.shift(a, k), &t = g.shift(b, k);
            if (s.ay != t.ay || s.wy0 != t.wy0 || s.wy1 != t.wy1) return false;
        }
        return true;
    };
    std::vector<std::vector<int>> groups;
    for (int v = 0; v < g.view_count(); ++v) {
        auto it = std::find_if(groups.begin(), groups.end(),
                               [&](const std::vector<int>& grp) { return same_rows(grp.front(), v); });
        if (it == groups.end()) groups.push_back({v});
        else it->push_back(v);
    }
    return groups;
}

LayerStackOperator::LayerStackOperator(const RayGeometry& g) : g_(g), row_groups_(view_row_groups(g)) {}

namespace {

// What one band of the fused SART pass needs, shared by its threads.
struct FusedPass {
    const RayGeometry& g;
    const std::vector<std::vector<int>>& groups;
    const std::vector<int>& lo_ay;  // per group: the lowest ray row offset the adjoint reads
    const std::vector<int>& hi_ay;  // and one past the highest
    const float* x;
    const float* b;
    const float* w;  // null: the implicit weights 1/K on valid rays, 0 elsewhere
    float* u;
    int pad;
    float inv_k;  // zeros either side of a residual row: the largest |horizontal tap offset| + 1
};

// Per thread: K rows of vertically blended layers (stride W + 1, the last
// entry 0 so a zero-weight right tap reads 0), one residual row per view of
// the group (zero outside its valid columns, with `pad` zeros either side), and
// the group's horizontally backprojected rows Z.
struct FusedScratch {
    std::vector<float> y, rows, z;
};

// Two-tap blends of up to four sources summed in registers:
// dst[i] (= or +=) Σ_t w0[t]·src[t][i] + w1[t]·src[t][i + 1], i in [0, n).
template <int T, bool Set>
[[gnu::always_inline]] inline void taps_body(float* __restrict dst, int n, const float* const* src, const float* w0,
                                             const float* w1) {
    const float* __restrict s0 = src[0];
    const float* __restrict s1 = T > 1 ? src[1] : src[0];
    const float* __restrict s2 = T > 2 ? src[2] : src[0];
    const float* __restrict s3 = T > 3 ? src[3] : src[0];
    const float a0 = w0[0], b0 = w1[0];
    const float a1 = T > 1 ? w0[1] : 0.0f, b1 = T > 1 ? w1[1] : 0.0f;
    const float a2 = T > 2 ? w0[2] : 0.0f, b2 = T > 2 ? w1[2] : 0.0f;
    const float a3 = T > 3 ? w0[3] : 0.0f, b3 = T > 3 ? w1[3] : 0.0f;
    for (int i = 0; i < n; ++i) {
        float acc = a0 * s0[i] + b0 * s0[i + 1];
        if constexpr (T > 1) acc += a1 * s1[i] + b1 * s1[i + 1];
        if constexpr (T > 2) acc += a2 * s2[i] + b2 * s2[i + 1];
        if constexpr (T > 3) acc += a3 * s3[i] + b3 * s3[i + 1];
        if constexpr (Set) dst[i] = acc;
        else dst[i] += acc;
    }
}

// Any number of sources, four at a time (the first group sets dst).
template <int Isa>
[[gnu::always_inline]] inline void sum_taps(float* dst, int n, int count, const float* const* src, const float* w0,
                                            const float* w1) {
    for (int t = 0; t < count; t += 4) {
        const int c = std::min(4, count - t);
        const bool set = t == 0;
        const float* const* s = src + t;
        switch (c * 2 + (set ? 1 : 0)) {
            case 9: taps_body<4, true>(dst, n, s, w0 + t, w1 + t); break;
            case 8: taps_body<4, false>(dst, n, s, w0 + t, w1 + t); break;
            case 7: taps_body<3, true>(dst, n, s, w0 + t, w1 + t); break;
            case 6: taps_body<3, false>(dst, n, s, w0 + t, w1 + t); break;
            case 5: taps_body<2, true>(dst, n, s, w0 + t, w1 + t); break;
            case 4: taps_body<2, false>(dst, n, s, w0 + t, w1 + t); break;
            case 3: taps_body<1, true>(dst, n, s, w0 + t, w1 + t); break;
            default: taps_body<1, false>(dst, n, s, w0 + t, w1 + t); break;
        }
    }
}

// Σ over rays with w > 0 outside view v's valid rectangle, ray rows [n0, n1),
// of b² (the operator's rows are zero there), and their count.
void invalid_rays_norm(const RayGeometry& g, int v, int n0, int n1, const float* b, const float* w, double& ss,
                       double& count) {
    const Rect& r = g.valid(v);
    const int W = g.width();
    for (int j = n0; j < n1; ++j) {
        const std::size_t off = std::size_t(v) * g.plane_size() + std::size_t(j) * W;
        if (j < r.y || j >= r.y + r.height || r.width == 0) {
            for (int i = 0; i < W; ++i)
                if (w[off + i] > 0.0f) ss += double(b[off + i]) * double(b[off + i]), count += 1;
        } else {
            invalid_columns_norm(g, v, b + off, w + off, ss, count);
        }
    }
}

// o = w·(b − o) over n values; ss = Σ (b − o)² and count = #(w > 0) over them.
inline void residual_plain(const float* __restrict b, const float* __restrict w, float* __restrict o, int n, float& ss,
                           float& count) {
    float s = 0, c = 0;
    for (int i = 0; i < n; ++i) {
        const float d = b[i] - o[i];
        const float on = w[i] > 0.0f ? 1.0f : 0.0f;
        s += on * d * d;
        c += on;
        o[i] = w[i] * d;
    }
    ss = s, count = c;
}

// The same with eight partial sums (the compiler keeps a float reduction
// scalar, which made it the slowest loop of the pass).
[[gnu::target("avx2,fma")]] inline void residual_avx2(const float* b, const float* w, float* o, int n, float& ss,
                                                      float& count) {
    __m256 s = _mm256_setzero_ps(), c = _mm256_setzero_ps();
    const __m256 zero = _mm256_setzero_ps(), one = _mm256_set1_ps(1.0f);
    int i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 d = _mm256_sub_ps(_mm256_loadu_ps(b + i), _mm256_loadu_ps(o + i));
        const __m256 wv = _mm256_loadu_ps(w + i);
        const __m256 on = _mm256_and_ps(_mm256_cmp_ps(wv, zero, _CMP_GT_OQ), one);
        s = _mm256_fmadd_ps(_mm256_mul_ps(on, d), d, s);
        c = _mm256_add_ps(c, on);
        _mm256_storeu_ps(o + i, _mm256_mul_ps(wv, d));
    }
    alignas(32) float ls[8], lc[8];
    _mm256_store_ps(ls, s);
    _mm256_store_ps(lc, c);
    float ts = 0, tc = 0;
    for (int l = 0; l < 8; ++l) ts += ls[l], tc += lc[l];
    float rs, rc;
    residual_plain(b + i, w + i, o + i, n - i, rs, rc);
    ss = ts + rs, count = tc + rc;
}

// o = c·(b − o) with a constant weight c > 0; ss = Σ (b − o)².
inline void residual_const_plain(const float* __restrict b, float c, float* __restrict o, int n, float& ss) {
    float s = 0;
    for (int i = 0; i < n; ++i) {
        const float d = b[i] - o[i];
        s += d * d;
        o[i] = c * d;
    }
    ss = s;
}
[[gnu::target("avx2,fma")]] inline void residual_const_avx2(const float* b, float c, float* o, int n, float& ss) {
    __m256 s = _mm256_setzero_ps();
    const __m256 cv = _mm256_set1_ps(c);
    int i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 d = _mm256_sub_ps(_mm256_loadu_ps(b + i), _mm256_loadu_ps(o + i));
        s = _mm256_fmadd_ps(d, d, s);
        _mm256_storeu_ps(o + i, _mm256_mul_ps(cv, d));
    }
    alignas(32) float ls[8];
    _mm256_store_ps(ls, s);
    float ts = 0;
    for (float v : ls) ts += v;
    float rs;
    residual_const_plain(b + i, c, o + i, n - i, rs);
    ss = ts + rs;
}

// One band [n0, n1) of layer rows: u on those rows, and the norm of the ray
// rows [n0, n1). Per group, ray rows are visited once each (j outer, views
// inner), so the blended layer rows, residual rows and Z rows are hot while used.
template <int Isa>
[[gnu::always_inline]] inline void fused_band_body(const FusedPass& p, int n0, int n1, FusedScratch& sc,
                                                   double& ss_out, double& count_out) {
    const RayGeometry& g = p.g;
    const int W = g.width(), K = g.layer_count();
    const std::size_t plane = g.plane_size();
    const int Wy = W + 1;
    const int pad = p.pad, Wr = W + 2 * pad;
    sc.y.assign(std::size_t(K) * Wy, 0.0f);
    double ss = 0, count = 0;
    for (int k = 0; k < K; ++k) std::fill_n(p.u + std::size_t(k) * plane + std::size_t(n0) * W, (n1 - n0) * W, 0.0f);
    std::vector<const float*> src;
    std::vector<float> w0, w1;
    for (std::size_t gi = 0; gi < p.groups.size(); ++gi) {
        const std::vector<int>& views = p.groups[gi];
        const int nv = int(views.size());
        if (p.w)
            for (int v : views) invalid_rays_norm(g, v, n0, n1, p.b, p.w, ss, count);
        const Rect& rg = g.valid(views.front());  // the group shares its valid rows
        if (rg.height == 0) continue;
        // Every valid row of [n0, n1) is computed here, so each ray's norm is
        // counted by exactly one band.
        const int j0 = std::max(rg.y, std::min(n0, n0 + p.lo_ay[gi]));
        const int j1 = std::min(rg.y + rg.height, std::max(n1, n1 + p.hi_ay[gi]));
        if (j1 <= j0) continue;
        const int span = j1 - j0;
        sc.z.resize(std::size_t(K) * span * W);
        sc.rows.assign(std::size_t(nv) * Wr, 0.0f);
        for (int j = j0; j < j1; ++j) {
            // Y_k = the group's vertical blend of layer k at ray row j.
            for (int k = 0; k < K; ++k) {
                const Shift& s = g.shift(views.front(), k);
                const float* __restrict top = p.x + std::size_t(k) * plane + std::size_t(j + s.ay) * W;
                float* __restrict yk = sc.y.data() + std::size_t(k) * Wy;
                if (s.wy1 == 0.0f) {
                    const float t = s.wy0;
                    for (int i = 0; i < W; ++i) yk[i] = t * top[i];
                } else {
                    const float* __restrict bot = top + W;
                    const float t = s.wy0, bo = s.wy1;
                    for (int i = 0; i < W; ++i) yk[i] = t * top[i] + bo * bot[i];
                }
            }
            const bool owned = j >= n0 && j < n1;
            for (int vi = 0; vi < nv; ++vi) {
                const int v = views[std::size_t(vi)];
                const Rect& r = g.valid(v);
                if (r.width == 0) continue;
                const int c0 = r.x, c1 = r.x + r.width, n = c1 - c0;
                float* o = sc.rows.data() + std::size_t(vi) * Wr + pad + c0;
                // Forward: Σ_k horizontal blend of Y_k (taps inside the layer on valid rays).
                src.resize(std::size_t(K)), w0.resize(std::size_t(K)), w1.resize(std::size_t(K));
                for (int k = 0; k < K; ++k) {
                    const Shift& s = g.shift(v, k);
                    src[std::size_t(k)] = sc.y.data() + std::size_t(k) * Wy + c0 + s.ax;
                    w0[std::size_t(k)] = s.wx0, w1[std::size_t(k)] = s.wx1;
                }
                sum_taps<Isa>(o, n, K, src.data(), w0.data(), w1.data());
                const std::size_t off = std::size_t(v) * plane + std::size_t(j) * W + std::size_t(c0);
                float row_ss = 0, row_n = float(n);
                if (!p.w) {
                    // The implicit SART weights: 1/K on every valid ray.
                    if constexpr (Isa == 1) residual_const_avx2(p.b + off, p.inv_k, o, n, row_ss);
                    else residual_const_plain(p.b + off, p.inv_k, o, n, row_ss);
                } else if constexpr (Isa == 1) {
                    residual_avx2(p.b + off, p.w + off, o, n, row_ss, row_n);
                } else {
                    residual_plain(p.b + off, p.w + off, o, n, row_ss, row_n);
                }
                if (owned) ss += row_ss, count += row_n;
            }
            // Z_k = Σ over the group's views of the horizontal backprojection of
            // their residual rows (zero outside the valid columns).
            src.resize(std::size_t(nv)), w0.resize(std::size_t(nv)), w1.resize(std::size_t(nv));
            for (int k = 0; k < K; ++k) {
                int used = 0;
                for (int vi = 0; vi < nv; ++vi) {
                    const int v = views[std::size_t(vi)];
                    if (g.valid(v).width == 0) continue;
                    const Shift back = opposite(g.shift(v, k));
                    src[std::size_t(used)] = sc.rows.data() + std::size_t(vi) * Wr + pad + back.ax;
                    w0[std::size_t(used)] = back.wx0, w1[std::size_t(used)] = back.wx1;
                    ++used;
                }
                float* zk = sc.z.data() + (std::size_t(k) * span + std::size_t(j - j0)) * W;
                if (used == 0) std::fill_n(zk, W, 0.0f);
                else sum_taps<Isa>(zk, W, used, src.data(), w0.data(), w1.data());
            }
        }
        // u_k += the group's vertical backprojection of Z_k (zero outside rows [j0, j1)).
        for (int k = 0; k < K; ++k) {
            const Shift back = opposite(g.shift(views.front(), k));
            float* out = p.u + std::size_t(k) * plane;
            for (int nr = n0; nr < n1; ++nr) {
                float* __restrict o = out + std::size_t(nr) * W;
                const int t0 = nr + back.ay, t1 = t0 + 1;
                if (back.wy0 != 0.0f && t0 >= j0 && t0 < j1) {
                    const float* __restrict z0 = sc.z.data() + (std::size_t(k) * span + std::size_t(t0 - j0)) * W;
                    const float wt = back.wy0;
                    for (int i = 0; i < W; ++i) o[i] += wt * z0[i];
                }
                if (back.wy1 != 0.0f && t1 >= j0 && t1 < j1) {
                    const float* __restrict z1 = sc.z.data() + (std::size_t(k) * span + std::size_t(t1 - j0)) * W;
                    const float wt = back.wy1;
                    for (int i = 0; i < W; ++i) o[i] += wt * z1[i];
                }
            }
        }
    }
    ss_out = ss, count_out = count;
}

void fused_band_default(const FusedPass& p, int n0, int n1, FusedScratch& sc, double& ss, double& count) {
    fused_band_body<0>(p, n0, n1, sc, ss, count);
}
[[gnu::target("avx2,fma")]] void fused_band_avx2(const FusedPass& p, int n0, int n1, FusedScratch& sc, double& ss,
                                                 double& count) {
    fused_band_body<1>(p, n0, n1, sc, ss, count);
}

}  // namespace


ResidualNorm LayerStackOperator::residual_adjoint(std::span<const float> x, std::span<const float> b,
                                                  std::span<const float> w, std::span<float> u) const {
    CD_ASSERT(x.size() == cols() && u.size() == cols() && b.size() == rows() && (w.empty() || w.size() == rows()),
              "residual adjoint sizes");
    const int H = g_.height(), W = g_.width(), K = g_.layer_count(), V = g_.view_count();
    const std::size_t G = row_groups_.size();
    // Per group, the ray rows the adjoint reads lie at n + back.ay and n + back.ay + 1.
    std::vector<int> lo_ay(G, 0), hi_ay(G, 0);
    for (std::size_t gi = 0; gi < G; ++gi) {
        int lo = 1 << 30, hi = -(1 << 30);
        for (int k = 0; k < K; ++k) {
            const Shift back = opposite(g_.shift(row_groups_[gi].front(), k));
            lo = std::min(lo, back.ay);
            hi = std::max(hi, back.ay + 1);
        }
        lo_ay[gi] = lo, hi_ay[gi] = hi;
    }
    int pad = 1;
    for (int v = 0; v < V; ++v)
        for (int k = 0; k < K; ++k) {
            const Shift back = opposite(g_.shift(v, k));
            pad = std::max({pad, std::abs(back.ax) + 1, std::abs(back.ax + 1) + 1});
        }
    pad = std::min(pad, W + 1);
    const FusedPass pass{g_,       row_groups_,           lo_ay, hi_ay, x.data(), b.data(), w.empty() ? nullptr : w.data(),
                         u.data(), pad, 1.0f / float(K)};
    // Bands of 48 rows: the halo rows computed twice cost ~(|Δay| + 1) / 48.
    constexpr int band = 48;
    const int bands = (H + band - 1) / band;
    std::vector<double> sums(std::size_t(bands), 0.0), counts(std::size_t(bands), 0.0);
    const bool avx2 = core::simd_enabled(core::SimdLevel::avx2);
    for_rows(bands, std::int64_t(W) * band * V * K, 1, [&](std::int64_t bb, std::int64_t be) {
        FusedScratch sc;
        for (std::int64_t bi = bb; bi < be; ++bi) {
            const int n0 = int(bi) * band, n1 = std::min(H, n0 + band);
            if (avx2) fused_band_avx2(pass, n0, n1, sc, sums[std::size_t(bi)], counts[std::size_t(bi)]);
            else fused_band_default(pass, n0, n1, sc, sums[std::size_t(bi)], counts[std::size_t(bi)]);
        }
    });
    return {sum_in_order(sums), sum_in_order(counts)};
}

ResidualNorm LayerStackOperator::residual_norm(std::span<const float> x, std::span<const float> b,
                                               std::span<const float> w) const {
    CD_ASSERT(x.size() == cols() && b.size() == rows() && (w.empty() || w.size() == rows()), "residual norm sizes");
    const bool implicit = w.empty();  // 1/K on valid rays, 0 elsewhere
    const float inv_k = 1.0f / float(g_.layer_count());
    const int H = g_.height(), W = g_.width();
    const std::int64_t total = std::int64_t(g_.view_count()) * H;
    constexpr std::int64_t grain = 32;
    std::vector<double> sums((total + grain - 1) / grain, 0.0), counts(sums.size(), 0.0);
    for_rows(total, std::int64_t(W) * g_.layer_count(), grain, [&](std::int64_t s, std::int64_t e) {
        std::vector<float> row(static_cast<std::size_t>(W));
        double ss = 0, n = 0;
        for (std::int64_t ray_row = s; ray_row < e; ++ray_row) {
            const int v = int(ray_row / H), j = int(ray_row % H);
            const Rect& r = g_.valid(v);
            const std::size_t off = std::size_t(ray_row) * W;
            if (j < r.y || j >= r.y + r.height || r.width == 0) {
                if (implicit) continue;
                for (int i = 0; i < W; ++i)
                    if (w[off + i] > 0.0f) ss += double(b[off + i]) * double(b[off + i]), n += 1;
                continue;
            }
            float row_ss, row_n;
            if (implicit) {
                residual_row(g_, x.data(), v, j, b.data() + off, nullptr, inv_k, row.data(), row_ss, row_n);
            } else {
                invalid_columns_norm(g_, v, b.data() + off, w.data() + off, ss, n);
                residual_row(g_, x.data(), v, j, b.data() + off, w.data() + off, 0.0f, row.data(), row_ss, row_n);
            }
            ss += row_ss, n += row_n;
        }
        sums[s / grain] = ss;
        counts[s / grain] = n;
    });
    return {sum_in_order(sums), sum_in_order(counts)};
}

bool LayerStackOperator::row_sums(std::span<float> out) const {
    CD_ASSERT(out.size() == rows(), "row sums size");
    const int H = g_.height(), W = g_.width();
    const float K = float(g_.layer_count());
    parallel_for_chunks(0, std::int64_t(g_.view_count()) * H, 64, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t row = b; row < e; ++row) {
            const int v = int(row / H), j = int(row % H);
            const Rect& r = g_.valid(v);
            float* o = out.data() + std::size_t(row) * W;
            std::fill(o, o + W, 0.0f);
            if (j >= r.y && j < r.y + r.height) std::fill(o + r.x, o + r.x + r.width, K);
        }
    });
    return true;
}

void SingleLayerOperator::apply(std::span<const float> x, std::span<float> y) const {
    const int H = g_.height(), W = g_.width();
    parallel_for(0, std::int64_t(g_.view_count()) * H, [&](std::int64_t row) {
        const int v = int(row / H), j = int(row % H);
        float* out = y.data() + std::size_t(row) * W;
        std::fill(out, out + W, 0.0f);
        const Rect& r = g_.valid(v);
        if (j < r.y || j >= r.y + r.height) return;
        sample_row_add(out, r.x, r.x + r.width, j, layer_plane(g_, x.data()), g_.shift(v, k_));
    });
}

void SingleLayerOperator::apply_adjoint(std::span<const float> y, std::span<float> x) const {
    const int H = g_.height(), W = g_.width();
    parallel_for(0, H, [&](std::int64_t n) {
        float* out = x.data() + std::size_t(n) * W;
        std::fill(out, out + W, 0.0f);
        for (int v = 0; v < g_.view_count(); ++v)
            sample_row_add(out, 0, W, int(n), view_plane(g_, y.data() + std::size_t(v) * g_.plane_size(), v),
                           opposite(g_.shift(v, k_)));
    });
}

std::vector<float> valid_ray_weights(const RayGeometry& g) {
    std::vector<float> w(std::size_t(g.view_count()) * g.plane_size(), 0.0f);
    for (int v = 0; v < g.view_count(); ++v) {
        const Rect& r = g.valid(v);
        for (int j = r.y; j < r.y + r.height; ++j)
            std::fill_n(w.begin() + std::ptrdiff_t(std::size_t(v) * g.plane_size() + std::size_t(j) * g.width() + r.x),
                        r.width, 1.0f);
    }
    return w;
}

namespace {

// Per-thread rows for one ray row of the factor model: every layer's samples
// for every frame, the product of the other layers per frame, and L̃.
struct RayRowScratch {
    std::vector<float> samples;  // [m][k][W]
    std::vector<float> others;   // [m][W]: Π_{l≠k} samples
    std::vector<float> model;    // L̃ row
    RayRowScratch(int frames, int layers, int width)
        : samples(std::size_t(frames) * layers * width), others(std::size_t(frames) * width), model(std::size_t(width)) {}
};

// Samples every layer of every frame on ray row j of view v over columns
// [c0, c1), forms the other layers' product for layer `k` (k < 0: none) and L̃
// there; returns Σ (scale·b − L̃)² over those columns. Every inner loop runs
// over contiguous columns, so it vectorizes.
template <int Dummy>
inline double model_row_body(const RayGeometry& g, const solvers::Factors& f, int v, int j, int c0, int c1, int k,
                             const float* __restrict target, float scale, RayRowScratch& s) {
    const int W = g.width(), K = g.layer_count(), M = f.frames;
    const int n = c1 - c0;
    float* __restrict model = s.model.data() + c0;
    std::fill(model, model + n, 0.0f);
    const float inv_m = 1.0f / float(M);
    for (int m = 0; m < M; ++m) {
        for (int l = 0; l < K; ++l) {
            float* row = s.samples.data() + (std::size_t(m) * K + l) * W;
            sample_row_set(row, c0, c1, j, {f.at(m, l).data(), W, 0, {0, 0, W, g.height()}}, g.shift(v, l));
        }
        float* __restrict q = s.others.data() + std::size_t(m) * W + c0;
        std::fill(q, q + n, inv_m);
        for (int l = 0; l < K; ++l) {
            if (l == k) continue;
            const float* __restrict sl = s.samples.data() + (std::size_t(m) * K + l) * W + c0;
            for (int i = 0; i < n; ++i) q[i] *= sl[i];
        }
        if (k >= 0) {
            const float* __restrict sk = s.samples.data() + (std::size_t(m) * K + k) * W + c0;
            for (int i = 0; i < n; ++i) model[i] += q[i] * sk[i];
        } else {
            for (int i = 0; i < n; ++i) model[i] += q[i];
        }
    }
    const float* __restrict t = target + c0;
    double err = 0;
    for (int i = 0; i < n; ++i) {
        const float d = scale * t[i] - model[i];
        err += double(d * d);
    }
    return err;
}

double model_row_default(const RayGeometry& g, const solvers::Factors& f, int v, int j, int c0, int c1, int k,
                         const float* target, float scale, RayRowScratch& s) {
    return model_row_body<0>(g, f, v, j, c0, c1, k, target, scale, s);
}
[[gnu::target("avx2,fma")]] double model_row_avx2(const RayGeometry& g, const solvers::Factors& f, int v, int j, int c0,
                                                  int c1, int k, const float* target, float scale, RayRowScratch& s) {
    return model_row_body<1>(g, f, v, j, c0, c1, k, target, scale, s);
}

double model_row(const RayGeometry& g, const solvers::Factors& f, int v, int j, int c0, int c1, int k,
                 const float* target, float scale, RayRowScratch& s) {
    if (core::simd_enabled(core::SimdLevel::avx2)) return model_row_avx2(g, f, v, j, c0, c1, k, target, scale, s);
    return model_row_default(g, f, v, j, c0, c1, k, target, scale, s);
}

}  // namespace

namespace {

// Σ (scale·t − m)² over n values.
inline double sq_error_plain(const float* __restrict t, const float* __restrict m, float scale, int n) {
    double e = 0;
    for (int i = 0; i < n; ++i) {
        const float d = scale * t[i] - m[i];
        e += double(d * d);
    }
    return e;
}
// The same with eight float partial sums (a scalar double reduction was a
// quarter of the pass).
[[gnu::target("avx2,fma")]] inline double sq_error_avx2(const float* t, const float* m, float scale, int n) {
    __m256 acc = _mm256_setzero_ps();
    const __m256 sv = _mm256_set1_ps(scale);
    int i = 0;
    for (; i + 8 <= n; i += 8) {
        const __m256 d = _mm256_sub_ps(_mm256_mul_ps(sv, _mm256_loadu_ps(t + i)), _mm256_loadu_ps(m + i));
        acc = _mm256_fmadd_ps(d, d, acc);
    }
    alignas(32) float l[8];
    _mm256_store_ps(l, acc);
    double e = 0;
    for (float v : l) e += double(v);
    return e + sq_error_plain(t + i, m + i, scale, n - i);
}

struct TensorPass {
    const RayGeometry& g;
    const std::vector<std::vector<int>>& groups;
    const solvers::Factors& f;
    const float* target;
    float scale;
    int k;  // the layer whose update terms are formed
    std::vector<std::vector<float>>& numerator;
    std::vector<std::vector<float>>& denominator;
    int pad;
};

struct TensorScratch {
    std::vector<float> y;        // [m][l] vertical blends of the factors at one ray row, stride W + 1
    std::vector<float> samples;  // [l] one frame's samples on one ray row
    std::vector<float> q;        // [m] Π_{l≠k} samples
    std::vector<float> model;    // L̃ on the ray row
    std::vector<float> rows;     // [view][2m + {0: N, 1: D}] padded rows, zero outside the valid columns
    std::vector<float> z;        // [2m + {0, 1}][span rows] the group's horizontal backprojections
};

// One band [n0, n1) of layer rows of the update terms of layer k, and the
// error of the ray rows [n0, n1): per row group of views, ray rows once each,
// the factors blended vertically once per group and horizontally per view,
// N_m = b·Q_m and D_m = L̃·Q_m backprojected horizontally into a group sum and
// vertically once per group.
template <int Isa>
[[gnu::always_inline]] inline double tensor_band_body(const TensorPass& p, int n0, int n1, TensorScratch& sc) {
    const RayGeometry& g = p.g;
    const int W = g.width(), K = g.layer_count(), M = p.f.frames, k = p.k;
    const std::size_t plane = g.plane_size();
    const int Wy = W + 1, pad = p.pad, Wr = W + 2 * pad;
    const float inv_m = 1.0f / float(M);
    sc.y.assign(std::size_t(M) * K * Wy, 0.0f);
    sc.samples.resize(std::size_t(K) * W);
    sc.q.resize(std::size_t(M) * W);
    sc.model.resize(std::size_t(W));
    for (int m = 0; m < M; ++m) {
        std::fill_n(p.numerator[std::size_t(m)].data() + std::size_t(n0) * W, (n1 - n0) * W, 0.0f);
        std::fill_n(p.denominator[std::size_t(m)].data() + std::size_t(n0) * W, (n1 - n0) * W, 0.0f);
    }
    double err = 0;
    std::vector<const float*> src;
    std::vector<float> w0, w1;
    for (const std::vector<int>& views : p.groups) {
        const int nv = int(views.size());
        const Rect& rg = g.valid(views.front());
        if (rg.height == 0) continue;
        const Shift back_y = opposite(g.shift(views.front(), k));
        const int j0 = std::max(rg.y, std::min(n0, n0 + back_y.ay));
        const int j1 = std::min(rg.y + rg.height, std::max(n1, n1 + back_y.ay + 1));
        if (j1 <= j0) continue;
        const int span = j1 - j0;
        sc.z.resize(std::size_t(2 * M) * span * W);
        sc.rows.assign(std::size_t(nv) * 2 * M * Wr, 0.0f);
        for (int j = j0; j < j1; ++j) {
            for (int m = 0; m < M; ++m)
                for (int l = 0; l < K; ++l) {
                    const Shift& s = g.shift(views.front(), l);
                    const float* __restrict top = p.f.at(m, l).data() + std::size_t(j + s.ay) * W;
                    float* __restrict yl = sc.y.data() + (std::size_t(m) * K + l) * Wy;
                    if (s.wy1 == 0.0f) {
                        const float t = s.wy0;
                        for (int i = 0; i < W; ++i) yl[i] = t * top[i];
                    } else {
                        const float* __restrict bot = top + W;
                        const float t = s.wy0, bo = s.wy1;
                        for (int i = 0; i < W; ++i) yl[i] = t * top[i] + bo * bot[i];
                    }
                }
            const bool owned = j >= n0 && j < n1;
            for (int vi = 0; vi < nv; ++vi) {
                const int v = views[std::size_t(vi)];
                const Rect& r = g.valid(v);
                if (r.width == 0) continue;
                const int c0 = r.x, n = r.width;
                float* __restrict model = sc.model.data();
                for (int m = 0; m < M; ++m) {
                    for (int l = 0; l < K; ++l) {
                        const Shift& s = g.shift(v, l);
                        const float* yl = sc.y.data() + (std::size_t(m) * K + l) * Wy + c0 + s.ax;
                        taps_body<1, true>(sc.samples.data() + std::size_t(l) * W, n, &yl, &s.wx0, &s.wx1);
                    }
                    float* __restrict q = sc.q.data() + std::size_t(m) * W;
                    bool first = true;
                    for (int l = 0; l < K; ++l) {
                        if (l == k) continue;
                        const float* __restrict sl = sc.samples.data() + std::size_t(l) * W;
                        if (first) std::copy_n(sl, n, q);
                        else
                            for (int i = 0; i < n; ++i) q[i] *= sl[i];
                        first = false;
                    }
                    if (first) std::fill_n(q, n, 1.0f);  // a single layer: no other factor
                    const float* __restrict sk = sc.samples.data() + std::size_t(k) * W;
                    if (m == 0)
                        for (int i = 0; i < n; ++i) model[i] = q[i] * sk[i];
                    else
                        for (int i = 0; i < n; ++i) model[i] += q[i] * sk[i];
                }
                for (int i = 0; i < n; ++i) model[i] *= inv_m;
                const float* __restrict t = p.target + std::size_t(v) * plane + std::size_t(j) * W + c0;
                if (owned) {
                    if constexpr (Isa == 1) err += sq_error_avx2(t, model, p.scale, n);
                    else err += sq_error_plain(t, model, p.scale, n);
                }
                for (int m = 0; m < M; ++m) {
                    const float* __restrict q = sc.q.data() + std::size_t(m) * W;
                    float* __restrict nr = sc.rows.data() + (std::size_t(vi) * 2 * M + 2 * m) * Wr + pad + c0;
                    float* __restrict dr = nr + Wr;
                    for (int i = 0; i < n; ++i) {
                        nr[i] = t[i] * q[i];
                        dr[i] = model[i] * q[i];
                    }
                }
            }
            // Z = Σ over the group's views of the horizontal backprojection of N_m and D_m.
            src.resize(std::size_t(nv)), w0.resize(std::size_t(nv)), w1.resize(std::size_t(nv));
            for (int c = 0; c < 2 * M; ++c) {
                int used = 0;
                for (int vi = 0; vi < nv; ++vi) {
                    const int v = views[std::size_t(vi)];
                    if (g.valid(v).width == 0) continue;
                    const Shift back = opposite(g.shift(v, k));
                    src[std::size_t(used)] = sc.rows.data() + (std::size_t(vi) * 2 * M + c) * Wr + pad + back.ax;
                    w0[std::size_t(used)] = back.wx0, w1[std::size_t(used)] = back.wx1;
                    ++used;
                }
                float* zc = sc.z.data() + (std::size_t(c) * span + std::size_t(j - j0)) * W;
                if (used == 0) std::fill_n(zc, W, 0.0f);
                else sum_taps<Isa>(zc, W, used, src.data(), w0.data(), w1.data());
            }
        }
        // The vertical backprojection, once per group.
        for (int c = 0; c < 2 * M; ++c) {
            float* out = (c % 2 == 0 ? p.numerator : p.denominator)[std::size_t(c / 2)].data();
            for (int nr = n0; nr < n1; ++nr) {
                float* __restrict o = out + std::size_t(nr) * W;
                const int t0 = nr + back_y.ay, t1 = t0 + 1;
                if (back_y.wy0 != 0.0f && t0 >= j0 && t0 < j1) {
                    const float* __restrict z0 = sc.z.data() + (std::size_t(c) * span + std::size_t(t0 - j0)) * W;
                    const float wt = back_y.wy0;
                    for (int i = 0; i < W; ++i) o[i] += wt * z0[i];
                }
                if (back_y.wy1 != 0.0f && t1 >= j0 && t1 < j1) {
                    const float* __restrict z1 = sc.z.data() + (std::size_t(c) * span + std::size_t(t1 - j0)) * W;
                    const float wt = back_y.wy1;
                    for (int i = 0; i < W; ++i) o[i] += wt * z1[i];
                }
            }
        }
    }
    return err;
}

double tensor_band_default(const TensorPass& p, int n0, int n1, TensorScratch& sc) {
    return tensor_band_body<0>(p, n0, n1, sc);
}
[[gnu::target("avx2,fma")]] double tensor_band_avx2(const TensorPass& p, int n0, int n1, TensorScratch& sc) {
    return tensor_band_body<1>(p, n0, n1, sc);
}

}  // namespace

LayerFactorModel::LayerFactorModel(const RayGeometry& g, int frames, std::span<const float> target)
    : g_(g), frames_(frames), target_(target), row_groups_(view_row_groups(g)) {}

ResidualNorm LayerFactorModel::update_terms(int k, const solvers::Factors& f, float target_scale,
                                            std::vector<std::vector<float>>& numerator,
                                            std::vector<std::vector<float>>& denominator) const {
    const int W = g_.width(), H = g_.height(), K = g_.layer_count(), M = frames_;
    CD_ASSERT(int(numerator.size()) == M && int(denominator.size()) == M, "update terms per frame");
    CD_ASSERT(f.frames == M && f.factors == K, "factors {}x{} for a model of {}x{}", f.frames, f.factors, M, K);
    int pad = 1;
    for (int v = 0; v < g_.view_count(); ++v) {
        const Shift back = opposite(g_.shift(v, k));
        pad = std::max({pad, std::abs(back.ax) + 1, std::abs(back.ax + 1) + 1});
    }
    pad = std::min(pad, W + 1);
    const TensorPass pass{g_, row_groups_, f, target_.data(), target_scale, k, numerator, denominator, pad};
    // Bands of 32 layer rows: one layer's gathers reach at most two ray rows
    // past the band, so the halo costs ~2/32.
    constexpr int band = 32;
    const int bands = (H + band - 1) / band;
    std::vector<double> err(std::size_t(bands), 0.0);
    const bool avx2 = core::simd_enabled(core::SimdLevel::avx2);
    for_rows(bands, std::int64_t(W) * band * g_.view_count() * K * M, 1, [&](std::int64_t bb, std::int64_t be) {
        TensorScratch sc;
        for (std::int64_t bi = bb; bi < be; ++bi) {
            const int n0 = int(bi) * band, n1 = std::min(H, n0 + band);
            err[std::size_t(bi)] = avx2 ? tensor_band_avx2(pass, n0, n1, sc) : tensor_band_default(pass, n0, n1, sc);
        }
    });
    return {sum_in_order(err), double(g_.valid_rays())};
}

ResidualNorm LayerFactorModel::error(const solvers::Factors& f, float target_scale) const {
    const int W = g_.width(), H = g_.height();
    const std::int64_t total = std::int64_t(g_.view_count()) * H;
    std::vector<double> err(std::size_t(total), 0.0);
    for_rows(total, std::int64_t(W) * g_.layer_count() * frames_, 16, [&](std::int64_t b, std::int64_t e) {
        RayRowScratch s(frames_, g_.layer_count(), W);
        for (std::int64_t row = b; row < e; ++row) {
            const int v = int(row / H), j = int(row % H);
            const Rect& r = g_.valid(v);
            if (j < r.y || j >= r.y + r.height) continue;
            const float* tgt = target_.data() + std::size_t(row) * W;
            err[std::size_t(row)] = model_row(g_, f, v, j, r.x, r.x + r.width, -1, tgt, target_scale, s);
        }
    });
    return {sum_in_order(err), double(g_.valid_rays())};
}

std::vector<float> render_views(const RayGeometry& g, const std::vector<std::vector<const float*>>& layers,
                                Combine combine, const BacklightGeometry* backlight,
                                const std::vector<const float*>& backlight_frames) {
    const int W = g.width(), H = g.height(), K = g.layer_count();
    const int M = int(layers.size());
    CD_ASSERT(M >= 1, "render needs a frame");
    for (const auto& fr : layers) CD_ASSERT(int(fr.size()) == K, "render: {} layers for {}", fr.size(), K);
    CD_ASSERT(!backlight || (combine == Combine::product && int(backlight_frames.size()) == M),
              "render: a directional backlight per frame of an attenuating stack");
    std::vector<float> out(std::size_t(g.view_count()) * g.plane_size(), 0.0f);
    parallel_for(0, std::int64_t(g.view_count()) * H, [&](std::int64_t row) {
        const int v = int(row / H), j = int(row % H);
        const Rect& r = g.valid(v);
        if (j < r.y || j >= r.y + r.height) return;
        float* dst = out.data() + std::size_t(row) * W;
        std::vector<float> sample(static_cast<std::size_t>(W)), acc(static_cast<std::size_t>(W));
        for (int m = 0; m < M; ++m) {
            std::fill(acc.begin(), acc.end(), combine == Combine::product ? 1.0f : 0.0f);
            for (int k = 0; k < K; ++k) {
                std::fill(sample.begin(), sample.end(), 0.0f);
                sample_row_add(sample.data(), r.x, r.x + r.width, j, layer_plane(g, layers[m][k]), g.shift(v, k));
                for (int i = r.x; i < r.x + r.width; ++i)
                    acc[i] = combine == Combine::product ? acc[i] * sample[i] : acc[i] + sample[i];
            }
            if (backlight) backlight->multiply_row(backlight_frames[std::size_t(m)], v, j, r.x, r.x + r.width, acc.data());
            for (int i = r.x; i < r.x + r.width; ++i) {
                const float s = combine == Combine::product ? acc[i] : std::sin(acc[i]) * std::sin(acc[i]);
                dst[i] += s / float(M);
            }
        }
    });
    return out;
}

}  // namespace compdisp::lightfield
