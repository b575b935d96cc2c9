#include "displays/hdr/dual_modulation.h"

#include <algorithm>
#include <array>
#include <bit>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <atomic>
#include <string_view>

#include <immintrin.h>

#include "core/cpu_dispatch.h"
#include "core/error.h"
#include "core/parallel.h"
#include "perception/filter.h"
#include "perception/pu21.h"

namespace compdisp::hdr {

namespace {
constexpr int kRetrial = 16;  // frames between two timed trials of the split refinement
}  // namespace

// --- the LCD encoder ---

LcdEncoder::LcdEncoder(const LcdPanel& lcd) : max_code_((1 << lcd.bits) - 1) {
    threshold_.resize(std::size_t(max_code_) + 1);
    for (int c = 0; c < max_code_; ++c) {
        double t;
        if (lcd.response == LcdPanel::Response::lut)
            t = 0.5 * (lcd.lut[std::size_t(c)] + lcd.lut[std::size_t(c) + 1]);  // the LUT inverted linearly, then rounded
        else
            t = std::pow((c + 0.5) / max_code_, lcd.gamma);  // round(u^(1/gamma) * max)
        threshold_[std::size_t(c)] = float(t);
    }
    threshold_[std::size_t(max_code_)] = std::numeric_limits<float>::infinity();
    transmittance_.resize(std::size_t(max_code_) + 1);
    for (int c = 0; c <= max_code_; ++c) transmittance_[std::size_t(c)] = float(lcd.transmittance(c));

    shift_ = 23 - std::clamp(lcd.bits + 1, 10, 14);
    base_ = bits_of(kMinU) >> shift_;
    const std::uint32_t top = bits_of(1.0f) >> shift_;
    table_.resize(top - base_ + 1);
    for (std::uint32_t i = 0; i < table_.size(); ++i) {
        const float lower_edge = std::bit_cast<float>((base_ + i) << shift_);
        table_[i] = search(0, max_code_, lower_edge);
    }
    table_[0] = 0;  // bin 0 also holds everything below 2^-24, down to 0
    // u = 1 falls at the start of the last bin, whose code must then be the top one.
    CD_ASSERT(table_.back() == max_code_, "LCD encoder table top {}", table_.back());
    for (std::size_t i = 0; i + 1 < table_.size(); ++i) max_scan_ = std::max(max_scan_, int(table_[i + 1]) - int(table_[i]));

    // The single-step table: bins of bits + 2 kept mantissa bits hold at most one
    // boundary on gamma panels (fewer than one code step per bin at any u).
    // (At least 8 kept bits, so that an offset fits in 16 bits.)
    const int fine_shift = 23 - std::max(lcd.bits + 2, 8);
    std::uint32_t first = 0;
    fine_ = single_step_table(fine_shift, first);
    if (!fine_.empty()) {
        fine_shift_ = fine_shift;
        fine_base_ = first;
    }
    // The pair table: the coarsest bins that still hold at most one boundary each
    // (a smaller table, closer to the core), each entry with its code's transmittance.
    for (int kept = 8; kept <= std::max(lcd.bits + 2, 8) && pairs_.empty(); ++kept) {
        const std::vector<std::uint32_t> entries = single_step_table(23 - kept, first);
        if (entries.empty()) continue;
        pairs_.resize(2 * entries.size() + 2);
        for (std::size_t i = 0; i < entries.size(); ++i) {
            pairs_[2 * i] = entries[i];
            pairs_[2 * i + 1] = std::bit_cast<std::uint32_t>(transmittance_[entries[i] & 0xFFFFu]);
        }
        // One spare pair past the top bin, so that every bin's 16-byte load stays inside.
        pairs_[2 * entries.size()] = pairs_[2 * entries.size() - 2];
        pairs_[2 * entries.size() + 1] = pairs_[2 * entries.size() - 1];
        pairs_shift_ = 23 - kept;
        pairs_base_ = first;
    }
}

// Per bin of the float's bits >> shift from the bin below the first boundary's up to
// the bin of 1: the code of the bin's lower edge | the boundary's low-bit offset << 16
// (2^shift: none). Empty where a bin holds two boundaries or the table is too large.
std::vector<std::uint32_t> LcdEncoder::single_step_table(int shift, std::uint32_t& first) const {
    const std::uint32_t first_boundary_bin = bits_of(threshold_[0]) >> shift;
    if (shift < 1 || shift > 15 || first_boundary_bin < 1) return {};
    first = first_boundary_bin - 1;
    const std::uint32_t last = bits_of(1.0f) >> shift;
    if (last - first + 1 > (1u << 19)) return {};
    std::vector<std::uint32_t> table(last - first + 1);
    table[0] = std::uint32_t(1u << shift) << 16;  // code 0, no boundary
    for (std::uint32_t i = 1; i < table.size(); ++i) {
        const std::uint32_t lower = (first + i) << shift;
        const int c0 = search(0, max_code_, std::bit_cast<float>(lower));
        const int c1 = i + 1 < table.size() ? search(0, max_code_, std::bit_cast<float>((first + i + 1) << shift)) : c0;
        if (c1 - c0 > 1) return {};
        const std::uint32_t offset = c1 > c0 ? bits_of(threshold_[std::size_t(c0)]) - lower : (1u << shift);
        table[i] = std::uint32_t(c0) | (offset << 16);
    }
    return table;
}

namespace detail {

constexpr int kOctaves = 24;      // bin b: [2^(b - 9), 2^(b - 8)) cd/m², open at both ends
constexpr int kOctaveBias = 9;

// The octave of a drive luminance v >= 0: [2^(b - 9), 2^(b - 8)) cd/m², clamped to the ends.

int octave_of(float v) {
    const int b = int(std::bit_cast<std::uint32_t>(v) >> 23) - 127 + kOctaveBias;
    return b < 0 ? 0 : b > kOctaves - 1 ? kOctaves - 1 : b;
}

namespace {
// The fixed sum of 16 lane partial sums: halves added lane by lane (the vector
// form's order of reduction).
float sum_of_lanes(const float* p) {
    float t8[8], t4[4];
    for (int k = 0; k < 8; ++k) t8[k] = p[k] + p[k + 8];
    for (int k = 0; k < 4; ++k) t4[k] = t8[k] + t8[k + 4];
    return (t4[0] + t4[2]) + (t4[1] + t4[3]);
}
}  // namespace

void cell_row_histogram(const float* dv, int n, float* sum, std::uint32_t* count) {
    float part[kOctaves][16];
    std::uint32_t cnt[kOctaves];
    std::uint32_t touched = 0;
    for (int i = 0; 2 * i < n; ++i) {
        const float v = dv[2 * i];
        const int b = octave_of(v);
        if (!(touched >> b & 1u)) {
            std::fill(part[b], part[b] + 16, 0.0f);
            cnt[b] = 0;
            touched |= 1u << b;
        }
        part[b][i & 15] += v;
        ++cnt[b];
    }
    for (; touched; touched &= touched - 1) {
        const int b = std::countr_zero(touched);
        sum[b] += sum_of_lanes(part[b]);
        count[b] += cnt[b];
    }
}

// 16 samples per step, pulled from 32 values by one permute; one masked add per
// octave present in the step (mostly one: the samples of a cell row are alike).
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl,avx2,popcnt,bmi")
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
void cell_row_histogram_avx512(const float* dv, int n, float* sum, std::uint32_t* count) {
    __m512 part[kOctaves];
    std::uint32_t cnt[kOctaves];
    std::uint32_t touched = 0;
    const __m512i even = _mm512_setr_epi32(0, 2, 4, 6, 8, 10, 12, 14, 16, 18, 20, 22, 24, 26, 28, 30);
    const __m512i bias = _mm512_set1_epi32(127 - kOctaveBias), zero = _mm512_setzero_si512(), top = _mm512_set1_epi32(kOctaves - 1);
    const int samples = (n + 1) / 2;
    for (int i = 0; i < samples; i += 16) {
        const int values = std::min(32, n - 2 * i);
        const auto first = [](int k) { return __mmask16(k >= 16 ? 0xFFFFu : (1u << k) - 1u); };
        const __m512 a = _mm512_maskz_loadu_ps(first(values), dv + 2 * i);
        const __m512 b = _mm512_maskz_loadu_ps(first(std::max(0, values - 16)), dv + 2 * i + 16);
        const __m512 v = _mm512_permutex2var_ps(a, even, b);
        const __m512i o = _mm512_min_epi32(_mm512_max_epi32(_mm512_sub_epi32(_mm512_srli_epi32(_mm512_castps_si512(v), 23), bias), zero), top);
        alignas(64) std::int32_t oct[16];
        _mm512_store_si512(oct, o);
        std::uint32_t remaining = first(samples - i);
        while (remaining) {
            const int k = oct[std::countr_zero(remaining)];
            const __mmask16 m = _mm512_mask_cmpeq_epi32_mask(__mmask16(remaining), o, _mm512_set1_epi32(k));
            if (!(touched >> k & 1u)) {
                part[k] = _mm512_setzero_ps();
                cnt[k] = 0;
                touched |= 1u << k;
            }
            part[k] = _mm512_mask_add_ps(part[k], m, part[k], v);
            cnt[k] += std::uint32_t(std::popcount(std::uint32_t(m)));
            remaining &= ~std::uint32_t(m);
        }
    }
    for (; touched; touched &= touched - 1) {
        const int k = std::countr_zero(touched);
        const __m512 p = part[k];
        const __m256 t8 = _mm256_add_ps(_mm512_castps512_ps256(p), _mm512_extractf32x8_ps(p, 1));
        const __m128 t4 = _mm_add_ps(_mm256_castps256_ps128(t8), _mm256_extractf128_ps(t8, 1));
        const __m128 t2 = _mm_add_ps(t4, _mm_movehl_ps(t4, t4));  // lanes 0, 1: t4[0] + t4[2], t4[1] + t4[3]
        sum[k] += _mm_cvtss_f32(_mm_add_ss(t2, _mm_movehdup_ps(t2)));
        count[k] += cnt[k];
    }
}
#pragma GCC diagnostic pop
#pragma GCC pop_options

}  // namespace detail

// --- small grid operations for the solvers ---

namespace {

struct Grid {
    int w = 0, h = 0;
    std::vector<float> v;
    Grid() = default;
    Grid(int width, int height, float fill = 0.0f) : w(width), h(height), v(std::size_t(width) * std::size_t(height), fill) {}
    float& at(int x, int y) { return v[std::size_t(y) * std::size_t(w) + std::size_t(x)]; }
    float at(int x, int y) const { return v[std::size_t(y) * std::size_t(w) + std::size_t(x)]; }
};

// Per solver cell: mean and maximum of the drive luminance, clamped to [0, peak].
// White LEDs are driven by max(R, G, B) (the LCD must pass the strongest channel),
// RGB LEDs each by their own channel.
// Each cell also keeps an octave histogram of its pixels (count and sum per
// power of two of cd/m²), so that the mean over the cell of a pixelwise
// min(D, Y / leak) can be evaluated later for any D without another pass over
// the frame (Zerman's bound is per pixel).
using detail::kOctaves;
using detail::kOctaveBias;
using detail::octave_of;
struct CellStats {
    std::vector<Grid> mean, max;  // one per LED channel
    std::vector<float> hist_sum;  // [((channel * gh + gy) * gw + gx) * kOctaves + b]
    std::vector<std::uint32_t> hist_count;
    std::vector<std::uint32_t> pixels;  // per cell: pixels in its histogram
    int gw = 0, gh = 0;

    // Mean over cell (gx, gy) of min(D, Y / leak), from the histogram (exact except
    // in the one octave that straddles D * leak, where the smaller of the two sums is used).
    float bounded_mean(int channel, int gx, int gy, float D, float leak) const {
        const std::size_t cell = std::size_t(gy) * std::size_t(gw) + std::size_t(gx);
        const std::size_t base = ((std::size_t(channel) * std::size_t(gh) + std::size_t(gy)) * std::size_t(gw) + std::size_t(gx)) * kOctaves;
        // The octaves' edges, computed once (the same values as ldexp per call).
        static const std::array<double, kOctaves + 1> edge = [] {
            std::array<double, kOctaves + 1> e{};
            for (int b = 0; b <= kOctaves; ++b) e[std::size_t(b)] = b == 0 ? 0.0 : b == kOctaves ? 1e300 : std::ldexp(1.0, b - kOctaveBias);
            return e;
        }();
        double acc = 0;
        for (int b = 0; b < kOctaves; ++b) {
            const std::uint32_t n = hist_count[base + std::size_t(b)];
            if (!n) continue;
            const double lo = edge[std::size_t(b)], hi = edge[std::size_t(b) + 1];
            const double bounded = hist_sum[base + std::size_t(b)] / leak, capped = double(n) * D;
            acc += hi / leak <= D ? bounded : lo / leak >= D ? capped : std::min(bounded, capped);
        }
        return pixels[cell] ? float(acc / pixels[cell]) : 0.0f;
    }

    // The non-empty octaves of every cell (in octave order) with their pixel count,
    // mean luminance and its PU21 value, for pu_error: they do not change during the
    // refinement, which then visits a few octaves per cell instead of all of them.
    struct Octave {
        float count, mean, pu;
    };
    std::vector<Octave> octaves;
    std::vector<std::uint32_t> octaves_begin;  // per (channel, cell), and one past the end
    void prepare_pu() {
        const std::size_t cells = hist_sum.size() / kOctaves;
        octaves.clear();
        octaves_begin.assign(cells + 1, 0);
        for (std::size_t cell = 0; cell < cells; ++cell) {
            octaves_begin[cell] = std::uint32_t(octaves.size());
            for (std::size_t b = 0; b < kOctaves; ++b) {
                const std::size_t k = cell * kOctaves + b;
                if (!hist_count[k]) continue;
                const float y = hist_sum[k] / float(hist_count[k]);
                octaves.push_back({float(hist_count[k]), y, pu21_fast(y)});
            }
        }
        octaves_begin[cells] = std::uint32_t(octaves.size());
    }

    // Mean PU21 error of the cell's pixels shown on backlight B (pu_b = its PU21 value):
    // positive where the LCD clips (Y > B), negative where it cannot darken (Y < B leak);
    // each octave of the histogram stands for its pixels at their mean luminance.
    // Needs prepare_pu().
    // pu_black is the PU21 value of B * leak.
    float pu_error(int channel, int gx, int gy, float B, float pu_b, float leak, float pu_black) const {
        const std::size_t cell = std::size_t(gy) * std::size_t(gw) + std::size_t(gx);
        const std::size_t index = std::size_t(channel) * std::size_t(gh) * std::size_t(gw) + cell;
        double acc = 0;
        const float black = B * leak;
        for (std::uint32_t o = octaves_begin[index]; o < octaves_begin[index + 1]; ++o) {
            const Octave& oc = octaves[o];
            if (oc.mean > B) acc += double(oc.count) * (oc.pu - pu_b);
            else if (oc.mean < black) acc += double(oc.count) * (oc.pu - pu_black);
        }
        return pixels[cell] ? float(acc / pixels[cell]) : 0.0f;
    }
};

// Value selects (not std::max's reference select), which the vectorizer if-converts.
inline float vmax(float a, float b) { return a > b ? a : b; }
inline float vmin(float a, float b) { return a < b ? a : b; }


// One row's LED drive luminance of LED channel lc, clamped to [0, peak] (a
// channel of RGB LEDs, max(R, G, B) for white LEDs under an RGB LCD), added to
// the column sums and maxima, in one pass. Inlined into a portable and an AVX2
// caller (the baseline ISA is x86-64-v2: the AVX2 copy does twice the pixels per
// instruction).
[[gnu::always_inline]] inline void drive_row(const float* __restrict row, int W, int ch, int led_channels, int lc, float peak,
                                             float* __restrict out, float* __restrict cs, float* __restrict cm) {
    if (ch == 1) {
        for (int x = 0; x < W; ++x) {
            const float d = vmin(vmax(row[x], 0.0f), peak);
            out[x] = d;
            cs[x] += d;
            cm[x] = vmax(cm[x], d);
        }
    } else if (led_channels == 3) {
        for (int x = 0; x < W; ++x) {
            const float d = vmin(vmax(row[3 * x + lc], 0.0f), peak);
            out[x] = d;
            cs[x] += d;
            cm[x] = vmax(cm[x], d);
        }
    } else {
        for (int x = 0; x < W; ++x) {
            const float d = vmin(vmax(vmax(row[3 * x], vmax(row[3 * x + 1], row[3 * x + 2])), 0.0f), peak);
            out[x] = d;
            cs[x] += d;
            cm[x] = vmax(cm[x], d);
        }
    }
}
void drive_row_baseline(const float* row, int W, int ch, int led_channels, int lc, float peak, float* out, float* cs, float* cm) {
    drive_row(row, W, ch, led_channels, lc, peak, out, cs, cm);
}
[[gnu::target("avx2")]] void drive_row_avx2(const float* row, int W, int ch, int led_channels, int lc, float peak, float* out, float* cs,
                                            float* cm) {
    drive_row(row, W, ch, led_channels, lc, peak, out, cs, cm);
}
bool use_avx512();

// The RGB rows' AVX-512 form: 16 pixels' channels pulled apart by two-register
// permutes (GCC's AVX2 form of the stride-3 loads costs twice as much), then the
// same per-column arithmetic in the same order: the same bits.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl,avx2")
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
// Channel c of 16 RGB pixels from their 48 values a | b | e.
[[gnu::always_inline]] inline __m512 channel16(__m512 a, __m512 b, __m512 e, int c) {
    const __m512i idx = _mm512_add_epi32(_mm512_setr_epi32(0, 3, 6, 9, 12, 15, 18, 21, 24, 27, 30, 33, 36, 39, 42, 45), _mm512_set1_epi32(c));
    const __mmask16 from_e = _mm512_cmpgt_epi32_mask(idx, _mm512_set1_epi32(31));  // values 32..47 are e's
    return _mm512_mask_permutexvar_ps(_mm512_permutex2var_ps(a, idx, b), from_e, idx, e);
}
void drive_row_rgb_avx512(const float* __restrict row, int W, int led_channels, int lc, float peak, float* __restrict out,
                          float* __restrict cs, float* __restrict cm) {
    const __m512 zero = _mm512_setzero_ps(), top = _mm512_set1_ps(peak);
    int x = 0;
    for (; x + 16 <= W; x += 16) {
        const float* p = row + 3 * x;
        const __m512 a = _mm512_loadu_ps(p), b = _mm512_loadu_ps(p + 16), e = _mm512_loadu_ps(p + 32);
        const __m512 v = led_channels == 3 ? channel16(a, b, e, lc)
                                           : _mm512_max_ps(channel16(a, b, e, 0), _mm512_max_ps(channel16(a, b, e, 1), channel16(a, b, e, 2)));
        const __m512 d = _mm512_min_ps(_mm512_max_ps(v, zero), top);
        _mm512_storeu_ps(out + x, d);
        _mm512_storeu_ps(cs + x, _mm512_add_ps(_mm512_loadu_ps(cs + x), d));
        _mm512_storeu_ps(cm + x, _mm512_max_ps(_mm512_loadu_ps(cm + x), d));
    }
    drive_row(row + 3 * x, W - x, 3, led_channels, lc, peak, out + x, cs + x, cm + x);
}
#pragma GCC diagnostic pop
#pragma GCC pop_options

// The one pass over the frame for the solvers. Per band of cell rows the drive
// luminance is summed and maximized per pixel column (vector work, no serial
// dependency), and reduced to cells once at the end of the band.
// The statistics live in one instance per thread, reused from frame to frame: a
// fresh 1.6 MB of histograms per frame cost more in page faults (the kernel
// zeroing fresh pages) than filling them.
CellStats& cell_stats(const Image& target, const BacklightModel& model, int led_channels, float peak, bool histograms) {
    const int gw = model.grid_width(), gh = model.grid_height(), cell = model.cell();
    const int W = target.width(), H = target.height(), ch = target.channels();
    static thread_local CellStats mine;
    CellStats& s = mine;  // the calling thread's: the workers below fill it
    s.mean.resize(std::size_t(led_channels));
    s.max.resize(std::size_t(led_channels));
    for (int c = 0; c < led_channels; ++c)
        for (Grid* g : {&s.mean[std::size_t(c)], &s.max[std::size_t(c)]}) {
            g->w = gw;
            g->h = gh;
            g->v.assign(std::size_t(gw) * std::size_t(gh), 0.0f);
        }
    s.gw = gw;
    s.gh = gh;
    s.hist_sum.assign(histograms ? std::size_t(led_channels) * std::size_t(gw) * std::size_t(gh) * kOctaves : 0, 0.0f);
    s.hist_count.assign(s.hist_sum.size(), 0u);
    s.pixels.assign(std::size_t(gw) * std::size_t(gh), 0);
    const std::size_t Wz = std::size_t(W);
    const bool avx2 = core::simd_enabled(core::SimdLevel::avx2), wide = use_avx512(), avx512 = wide && ch == 3;
    parallel_for(0, gh, [&](std::int64_t gy) {
        const int y0 = int(gy) * cell, y1 = std::min(H, y0 + cell);
        std::vector<float> drive(Wz), colsum(Wz * std::size_t(led_channels), 0.0f), colmax(colsum.size(), 0.0f);
        std::vector<std::uint32_t> sampled(std::size_t(gw), 0);
        for (int y = y0; y < y1; ++y) {
            const float* row = target.row(y);
            for (int lc = 0; lc < led_channels; ++lc) {
                float* cs = colsum.data() + std::size_t(lc) * Wz;
                float* cm = colmax.data() + std::size_t(lc) * Wz;
                if (avx512) drive_row_rgb_avx512(row, W, led_channels, lc, peak, drive.data(), cs, cm);
                else (avx2 ? drive_row_avx2 : drive_row_baseline)(row, W, ch, led_channels, lc, peak, drive.data(), cs, cm);
                const float* __restrict dv = drive.data();
                if (!histograms || (y & 1) != 0) continue;
                // The histogram from every other pixel of every other row: a quarter
                // of the scatter work, hundreds of samples per cell all the same.
                for (int gx = 0; gx < gw; ++gx) {
                    const int x0 = gx * cell, x1 = std::min(W, x0 + cell);
                    const std::size_t hb = ((std::size_t(lc) * std::size_t(gh) + std::size_t(gy)) * std::size_t(gw) + std::size_t(gx)) * kOctaves;
                    (wide ? detail::cell_row_histogram_avx512 : detail::cell_row_histogram)(dv + x0, x1 - x0, s.hist_sum.data() + hb,
                                                                                           s.hist_count.data() + hb);
                    if (lc == 0) sampled[std::size_t(gx)] += std::uint32_t((x1 - x0 + 1) / 2);
                }
            }
        }
        for (int gx = 0; gx < gw; ++gx) {
            const int x0 = gx * cell, x1 = std::min(W, x0 + cell);
            const double count = double(x1 - x0) * double(y1 - y0);
            for (int lc = 0; lc < led_channels; ++lc) {
                const float* cs = colsum.data() + std::size_t(lc) * Wz;
                const float* cm = colmax.data() + std::size_t(lc) * Wz;
                double sum = 0;
                float m = 0;
                for (int x = x0; x < x1; ++x) {
                    sum += cs[x];
                    m = vmax(m, cm[x]);
                }
                s.mean[std::size_t(lc)].at(gx, int(gy)) = count > 0 ? float(sum / count) : 0.0f;
                s.max[std::size_t(lc)].at(gx, int(gy)) = m;
            }
            s.pixels[std::size_t(gy) * std::size_t(gw) + std::size_t(gx)] = sampled[std::size_t(gx)];
        }
    });
    return s;
}

Grid gaussian_blur(const Grid& g, double sigma) {
    if (sigma <= 0) return g;
    const int r = std::max(1, int(std::ceil(3 * sigma)));
    const auto k = gaussian_kernel(sigma, r);
    Image img(g.w, g.h, 1);
    std::copy(g.v.begin(), g.v.end(), img.data());
    const Image out = convolve_separable(img, k, k);
    Grid o(g.w, g.h);
    std::copy(out.data(), out.data() + o.v.size(), o.v.begin());
    return o;
}

// Grey dilation with a (2r+1)² square, as a row pass and a column pass.
Grid dilate(const Grid& g, int r) {
    if (r <= 0) return g;
    Grid tmp(g.w, g.h), out(g.w, g.h);
    for (int y = 0; y < g.h; ++y)
        for (int x = 0; x < g.w; ++x) {
            float m = 0;
            for (int k = std::max(0, x - r); k <= std::min(g.w - 1, x + r); ++k) m = std::max(m, g.at(k, y));
            tmp.at(x, y) = m;
        }
    for (int y = 0; y < g.h; ++y)
        for (int x = 0; x < g.w; ++x) {
            float m = 0;
            for (int k = std::max(0, y - r); k <= std::min(g.h - 1, y + r); ++k) m = std::max(m, tmp.at(x, k));
            out.at(x, y) = m;
        }
    return out;
}

// Mean over a disc of radius r cells (edges repeated).
Grid disk_blur(const Grid& g, double r) {
    if (r < 1) return g;
    const int ri = int(std::floor(r));
    std::vector<std::pair<int, int>> taps;
    for (int dy = -ri; dy <= ri; ++dy)
        for (int dx = -ri; dx <= ri; ++dx)
            if (dx * dx + dy * dy <= r * r) taps.emplace_back(dx, dy);
    Grid out(g.w, g.h);
    const float inv = 1.0f / float(taps.size());
    parallel_for(0, g.h, [&](std::int64_t yi) {
        const int y = int(yi);
        for (int x = 0; x < g.w; ++x) {
            float s = 0;
            for (const auto& [dx, dy] : taps) s += g.at(std::clamp(x + dx, 0, g.w - 1), std::clamp(y + dy, 0, g.h - 1));
            out.at(x, y) = s * inv;
        }
    });
    return out;
}

double pitch_of(const HdrDisplay& d) { return 0.5 * (d.backlight.layout.pitch_x + d.backlight.layout.pitch_y); }

}  // namespace

namespace {
// PU21 on a table indexed by the float's bits: 256 bins per octave over PU21's
// clamped range [0.005, 10000] cd/m², each bin holding the value at its lower
// edge and the slope to the next edge (|error| < 0.01 PU, and no logarithm).
constexpr int kPu21Shift = 15;  // 8 mantissa bits kept
struct Pu21Table {
    std::uint32_t first, last;  // bins of the range's ends
    std::vector<float> value, slope;
    float lo, hi;  // PU21 at the range's ends
};
const Pu21Table& pu21_table() {
    static const Pu21Table t = [] {
        Pu21Table tab;
        tab.first = std::bit_cast<std::uint32_t>(float(kPu21MinNits)) >> kPu21Shift;
        tab.last = std::bit_cast<std::uint32_t>(float(kPu21MaxNits)) >> kPu21Shift;
        const std::size_t n = tab.last - tab.first + 1;
        tab.value.resize(n);
        tab.slope.resize(n);
        auto edge = [&](std::size_t i) { return double(std::bit_cast<float>(std::uint32_t(tab.first + i) << kPu21Shift)); };
        for (std::size_t i = 0; i < n; ++i) {
            // The line through the bin's part inside the range (the end bins straddle its ends).
            const double x0 = edge(i), a = std::max(x0, kPu21MinNits), b = std::min(edge(i + 1), kPu21MaxNits);
            const double slope = (pu21_encode(b) - pu21_encode(a)) / (b - a);
            tab.value[i] = float(pu21_encode(a) - slope * (a - x0));
            tab.slope[i] = float(slope);
        }
        tab.lo = float(pu21_encode(kPu21MinNits));
        tab.hi = float(pu21_encode(kPu21MaxNits));
        return tab;
    }();
    return t;
}

[[gnu::always_inline]] inline float pu21_from(const Pu21Table& t, float nits) {
    if (!(nits > float(kPu21MinNits))) return t.lo;
    if (nits >= float(kPu21MaxNits)) return t.hi;
    const std::uint32_t bits = std::bit_cast<std::uint32_t>(nits);
    const std::size_t i = (bits >> kPu21Shift) - t.first;
    const float x0 = std::bit_cast<float>((bits >> kPu21Shift) << kPu21Shift);
    return t.value[i] + t.slope[i] * (nits - x0);
}

// The same for 16 values, the table read by two gathers (lanes outside the range masked off).
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl,avx2")
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
int pu21_row_avx512(const Pu21Table& t, const float* in, int n, float scale, float* out) {
    const __m512 lo_nits = _mm512_set1_ps(float(kPu21MinNits)), hi_nits = _mm512_set1_ps(float(kPu21MaxNits));
    const __m512 lo = _mm512_set1_ps(t.lo), hi = _mm512_set1_ps(t.hi), k = _mm512_set1_ps(scale);
    const __m512i first = _mm512_set1_epi32(int(t.first));
    int i = 0;
    for (; i + 16 <= n; i += 16) {
        const __m512 v = _mm512_mul_ps(_mm512_loadu_ps(in + i), k);
        const __mmask16 above_lo = _mm512_cmp_ps_mask(v, lo_nits, _CMP_GT_OQ), at_hi = _mm512_cmp_ps_mask(v, hi_nits, _CMP_GE_OQ);
        const __mmask16 inside = above_lo & __mmask16(~at_hi);
        const __m512i bin = _mm512_srli_epi32(_mm512_castps_si512(v), kPu21Shift);
        const __m512i at = _mm512_sub_epi32(bin, first);
        const __m512 x0 = _mm512_castsi512_ps(_mm512_slli_epi32(bin, kPu21Shift));
        const __m512 value = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), inside, at, t.value.data(), 4);
        const __m512 slope = _mm512_mask_i32gather_ps(_mm512_setzero_ps(), inside, at, t.slope.data(), 4);
        const __m512 r = _mm512_add_ps(value, _mm512_mul_ps(slope, _mm512_sub_ps(v, x0)));
        _mm512_storeu_ps(out + i, _mm512_mask_blend_ps(above_lo, lo, _mm512_mask_blend_ps(at_hi, r, hi)));
    }
    return i;
}
#pragma GCC diagnostic pop
#pragma GCC pop_options
}  // namespace

float pu21_fast(float nits) { return pu21_from(pu21_table(), nits); }

namespace detail {
void pu21_fast_row(const float* in, int n, float scale, float* out, bool wide) {
    const Pu21Table& t = pu21_table();
    int i = wide ? pu21_row_avx512(t, in, n, scale, out) : 0;
    for (; i < n; ++i) out[i] = pu21_from(t, in[i] * scale);
}
}  // namespace detail

void temporal_filter(const TemporalFilter& f, const std::vector<float>& previous, std::vector<float>& drive) {
    CD_ASSERT(previous.size() == drive.size(), "temporal filter sizes");
    const double dt = 1.0 / f.frame_rate_hz;
    // alpha = 1 - exp(-dt / tau): the step response reaches 63% after tau.
    const float a_rise = f.rise_ms > 0 ? float(1.0 - std::exp(-dt * 1000.0 / f.rise_ms)) : 1.0f;
    const float a_fall = f.fall_ms > 0 ? float(1.0 - std::exp(-dt * 1000.0 / f.fall_ms)) : 1.0f;
    for (std::size_t i = 0; i < drive.size(); ++i) {
        const float p = previous[i], d = drive[i];
        drive[i] = p + (d > p ? a_rise : a_fall) * (d - p);
    }
}

// --- DualModulation ---

DualModulation::DualModulation(const HdrDisplay& display)
    : display_(display), encoder_(display.lcd) {
    simulation_ = std::make_unique<BacklightModel>(display_, default_simulation_cell(display_));
    solver_ = std::make_unique<BacklightModel>(display_, default_solver_cell(display_));
    full_on_.resize(solver_->grid_size());
    solver_->splat(std::vector<float>(std::size_t(solver_->led_count()), 1.0f), full_on_);
}

double DualModulation::power(const LedFrame& leds) const {
    const PowerModel& p = display_.power;
    double sum = 0;
    for (float d : leds.drive) sum += d;
    // RGB LEDs: led_watts is one LED package at full white, a third per channel.
    return p.static_watts + p.led_watts / leds.channels * sum;
}

namespace {
// The LED code of a drive value in [0, 1] (finalize() stores it; Zerman's
// refinement measures its error on it).
std::uint16_t led_code(float drive, int max_code) {
    return std::uint16_t(std::lround(std::clamp(drive, 0.0f, 1.0f) * float(max_code)));
}

// Per-LED limits and the total cap; the part of each drive above the minimum is
// scaled down uniformly when the total exceeds the cap.
void apply_power_cap(const PowerModel& p, LedFrame& leds) {
    const float lo = float(p.min_led_drive), hi = float(p.led_drive_limit());
    for (float& d : leds.drive) d = std::clamp(d, lo, hi);
    if (p.max_total_watts <= 0) return;
    const double per_channel = p.led_watts / leds.channels;
    double above = 0;
    for (float d : leds.drive) above += d - lo;
    const double budget = p.max_total_watts - p.static_watts - per_channel * lo * double(leds.drive.size());
    if (per_channel * above <= budget || above <= 0) return;
    const float k = float(std::max(0.0, budget) / (per_channel * above));
    for (float& d : leds.drive) d = lo + (d - lo) * k;
}
}  // namespace

void DualModulation::finalize(LedFrame& leds) const {
    apply_power_cap(display_.power, leds);
    const int max_code = (1 << display_.backlight.bits) - 1;
    leds.codes.resize(leds.drive.size());
    for (std::size_t i = 0; i < leds.drive.size(); ++i) {
        const std::uint16_t code = led_code(leds.drive[i], max_code);
        leds.codes[i] = code;
        leds.drive[i] = float(code) / float(max_code);
    }
    leds.power_watts = power(leds);
}

LedFrame DualModulation::solve(const Image& target, const MethodParams& m) const {
    const int lc = led_channels();
    const int n = solver_->led_count();
    const float peak = float(display_.backlight.peak_nits);
    LedFrame out;
    out.channels = lc;
    out.leds = n;
    out.drive.assign(std::size_t(lc) * std::size_t(n), 0.0f);
    const auto& leds = display_.backlight.layout.leds;
    const double pitch_cells = pitch_of(display_) / solver_->cell();

    if (m.method == Method::full_backlight) {
        std::fill(out.drive.begin(), out.drive.end(), 1.0f);
        apply_power_cap(display_.power, out);
        return out;
    }
    CellStats& stats = cell_stats(target, *solver_, lc, peak, m.method == Method::zerman2016);
    if (m.method == Method::zerman2016) stats.prepare_pu();
    for (int c = 0; c < lc; ++c) {
        float* d = out.drive.data() + std::size_t(c) * std::size_t(n);
        const Grid& mean = stats.mean[std::size_t(c)];
        const Grid& mx = stats.max[std::size_t(c)];
        if (m.method == Method::global_dimming) {
            // The lowest uniform drive that clips nothing, given that the full-on
            // backlight falls off towards the panel edges.
            float level = 0;
            for (std::size_t k = 0; k < mx.v.size(); ++k)
                if (mx.v[k] > 0) level = std::max(level, full_on_[k] > 0 ? mx.v[k] / full_on_[k] : 1.0f);
            // Rounded up to an LED code, so quantization cannot clip.
            const float codes = float((1 << display_.backlight.bits) - 1);
            std::fill(d, d + n, std::min(std::ceil(level * codes * (1.0f - 1e-6f)) / codes, 1.0f));
        } else if (m.method == Method::seetzen2004) {
            // Square-root split, low-pass, sample at the LED positions.
            Grid field(mean.w, mean.h);
            for (std::size_t k = 0; k < field.v.size(); ++k) field.v[k] = std::sqrt(mean.v[k] / peak);
            field = gaussian_blur(field, m.lowpass_pitch * pitch_cells);
            for (int i = 0; i < n; ++i) d[i] = solver_->sample(field.v, leds[std::size_t(i)].x, leds[std::size_t(i)].y);
            std::vector<float> grid(solver_->grid_size());
            for (int it = 0; it < m.iterations; ++it) {
                // Overlap correction: led *= target / (led ⊛ PSF) at each LED.
                solver_->splat(std::span<const float>(d, std::size_t(n)), grid);
                for (int i = 0; i < n; ++i) {
                    const double x = leds[std::size_t(i)].x, y = leds[std::size_t(i)].y;
                    const float b = solver_->sample(grid, x, y) / peak;
                    if (b > 0) d[i] = std::clamp(d[i] * solver_->sample(field.v, x, y) / b, 0.0f, 1.0f);
                }
                out.iterations = it + 1;
            }
        } else {
            // Zerman et al. 2016: dilated target with headroom, disc-blurred, bounded by
            // what the LCD can still darken (Y / leak), then multiplicative refinement.
            Grid t(mx.w, mx.h);
            for (std::size_t k = 0; k < t.v.size(); ++k) t.v[k] = mx.v[k] * float(m.headroom);
            t = dilate(t, int(std::lround(m.dilation_pitch * pitch_cells)));
            t = disk_blur(t, m.disk_pitch * pitch_cells);
            // The pixelwise bound min(D, Y / leak), averaged over each cell.
            const float leak = float(display_.lcd.leakage);
            parallel_for(0, t.h, [&](std::int64_t gy) {
                for (int gx = 0; gx < t.w; ++gx) t.at(gx, int(gy)) = std::clamp(stats.bounded_mean(c, gx, int(gy), t.at(gx, int(gy)), leak), 0.0f, peak);
            });
            for (int i = 0; i < n; ++i) d[i] = solver_->sample(t.v, leds[std::size_t(i)].x, leds[std::size_t(i)].y) / peak;
            // Refinement: each LED's drive is multiplied by exp(step * mean PU21 error over
            // its footprint), the error measured against the band [Y, Y / leak] that the
            // LCD can reach, until the backlight changes by less than the tolerance.
            std::vector<float> grid(solver_->grid_size()), pu_prev(grid.size()), err(grid.size()),
                num(static_cast<std::size_t>(n)), norm(static_cast<std::size_t>(n));
            solver_->gather(std::vector<float>(grid.size(), 1.0f), norm);
            const float lo = float(display_.power.min_led_drive), hi = float(display_.power.led_drive_limit());
            const int gw = solver_->grid_width(), gh = solver_->grid_height();
            LedFrame one;
            one.channels = lc;
            std::vector<double> cell_change(grid.size());
            // The error is measured on the drive the LEDs will show: rounded to their
            // codes as finalize() rounds it. In float the refinement settles dim
            // regions (a night scene's ground) on drives below half a code, which the
            // rounding then turns off, leaving their pixels black; on the codes an
            // LED that rounds to off sees its pixels clip and rises to one code.
            const int max_code = (1 << display_.backlight.bits) - 1;
            std::vector<float> shown(static_cast<std::size_t>(n));
            const auto round_to_codes = [&] {
                for (int i = 0; i < n; ++i) shown[std::size_t(i)] = float(led_code(d[i], max_code)) / float(max_code);
            };
            round_to_codes();
            const std::span<const float> drive(shown);
            // PU21 of every cell's backlight and of its black (B * leak), a row at a time.
            std::vector<float> pu_cell(grid.size()), pu_black(grid.size());
            const bool wide = use_avx512();
            // An iteration in two parts, each over a range (so that threads can split it):
            // the splat and PU21 error of grid rows [r0, r1), and the gather and update
            // of LEDs [i0, i1). Every value is computed as on one thread, and the change
            // is summed afterwards in cell order: the same bits however it is split.
            auto error_rows = [&](int r0, int r1) {
                solver_->splat_rows(drive, grid, r0, r1);
                const std::size_t at = std::size_t(r0) * std::size_t(gw);
                const int cells = (r1 - r0) * gw;
                detail::pu21_fast_row(grid.data() + at, cells, 1.0f, pu_cell.data() + at, wide);
                detail::pu21_fast_row(grid.data() + at, cells, leak, pu_black.data() + at, wide);
                for (int gy = r0; gy < r1; ++gy)
                    for (int gx = 0; gx < gw; ++gx) {
                        const std::size_t k = std::size_t(gy) * std::size_t(gw) + std::size_t(gx);
                        const float pu = pu_cell[k];
                        cell_change[k] = std::abs(pu - pu_prev[k]);
                        pu_prev[k] = pu;
                        err[k] = stats.pu_error(c, gx, gy, grid[k], pu, leak, pu_black[k]);
                    }
            };
            auto update_leds = [&](int i0, int i1) {
                solver_->gather_leds(err, num, i0, i1);
                for (int i = i0; i < i1; ++i) {
                    const float e = norm[std::size_t(i)] > 0 ? num[std::size_t(i)] / norm[std::size_t(i)] : 0.0f;
                    // An LED that is off but whose pixels need light restarts from one LED code.
                    const float base = e > 0 ? std::max(d[i], 1.0f / 255.0f) : d[i];
                    d[i] = std::clamp(base * std::exp(float(m.step) * e), lo, hi);
                }
            };
            // On all threads where that pays. Every kRetrial-th frame (process-wide) is a
            // trial: its first iteration runs on the calling thread and its second split
            // over the threads, both timed, and the faster way runs the rest of it and the
            // frames up to the next trial. On idle cores the split halves the refinement;
            // on shared ones each of its two joins per iteration can wait a scheduler time
            // slice for the other thread, and the serial way wins (a trial on every frame
            // cost that wait every frame).
            // COMPDISP_HDR_REFINE_SPLIT=always / never fixes the choice (tests, A/B runs).
            static std::atomic<int> frames_since_trial{kRetrial};
            static std::atomic<bool> split_won{false};
            const char* force = std::getenv("COMPDISP_HDR_REFINE_SPLIT");
            const bool always = force && std::string_view(force) == "always", never = force && std::string_view(force) == "never";
            const int parts = never ? 1 : std::min(thread_count(), 8);
            const bool trial_frame = parts > 1 && !always && frames_since_trial.fetch_add(1) >= kRetrial;
            if (trial_frame) frames_since_trial = 0;
            bool split = parts > 1 && (always || (!trial_frame && split_won.load()));
            double serial_s = 0;
            using Clock = std::chrono::steady_clock;
            for (int it = 0; it < m.max_iterations; ++it) {
                const bool trial = trial_frame && it == 1;
                const Clock::time_point start = Clock::now();
                if (split || trial)
                    parallel_for(0, parts, [&](std::int64_t p) { error_rows(int(p * gh / parts), int((p + 1) * gh / parts)); });
                else
                    error_rows(0, gh);
                double change = 0;
                for (double v : cell_change) change += v;
                change /= double(grid.size());
                out.iterations = it + 1;
                out.final_change_pu = change;
                if (it > 0 && change < m.tolerance_pu) break;
                if (split || trial)
                    parallel_for(0, parts, [&](std::int64_t p) { update_leds(int(p * n / parts), int((p + 1) * n / parts)); });
                else
                    update_leds(0, n);
                // The total cap inside the loop, so the refinement works within it.
                one.drive.assign(d, d + n);
                apply_power_cap(display_.power, one);
                std::copy(one.drive.begin(), one.drive.end(), d);
                round_to_codes();
                const double seconds = std::chrono::duration<double>(Clock::now() - start).count();
                if (trial_frame && it == 0) serial_s = seconds;
                if (trial) {
                    split = seconds < serial_s;
                    split_won = split;
                }
            }
        }
    }
    apply_power_cap(display_.power, out);
    return out;
}

std::vector<float> DualModulation::backlight_grid(const LedFrame& leds) const {
    const std::size_t g = simulation_->grid_size(), n = std::size_t(leds.leds);
    std::vector<float> grid(g * std::size_t(leds.channels));
    for (int c = 0; c < leds.channels; ++c)
        simulation_->splat(std::span<const float>(leds.drive.data() + std::size_t(c) * n, n),
                           std::span<float>(grid.data() + std::size_t(c) * g, g));
    return grid;
}

namespace {
// The per-row upsampled backlight of every LED channel.
struct RowBacklight {
    std::vector<float> rows;  // channel-major, (grid_width + 1) each
    int stride;
    RowBacklight(int gw, int channels) : rows(std::size_t(gw + 1) * std::size_t(channels)), stride(gw + 1) {}
    float* row(int c) { return rows.data() + std::size_t(c) * std::size_t(stride); }
};
// The same on borrowed memory.
struct RowBacklightView {
    float* rows;
    int stride;
    float* row(int c) { return rows + std::size_t(c) * std::size_t(stride); }
};
}  // namespace

namespace {
// One row of the LCD compensation for white LEDs (one backlight value per pixel):
// simple passes over the row so that the arithmetic ones vectorize and the
// table lookups of the encoder run alone.

// The buffers and constants of one row of the white-LED compensation.
struct RowJob {
    const float* in;   // target row, CH values per pixel
    const float* B;    // backlight per pixel
    int W;
    float leak, peak, reflected;
    const LcdEncoder* enc;
    std::uint16_t* codes;  // CH per pixel
    float* out;            // CH per pixel
    float* u;              // scratch, CH * W: relative LCD response wanted (portable path)
    float* ib;             // scratch, W: 1 / B
    float* bx;             // scratch, CH * W: B per value (portable path, CH = 3)
    bool avx512 = false;   // the AVX-512 form (where the pair table exists)
};

// 1 / B per pixel and the clipping counts of pixels [from, W). The counts need
// only each pixel's largest and smallest channel: T = clamp(Y) / B is monotonic
// in Y, and so is its float rounding.
constexpr float kClipTolerance = 1e-3f;  // relative slack before a pixel counts as clipped

template <int CH>
[[gnu::always_inline]] inline void row_stats(const RowJob& j, CompensationStats& s, int from = 0) {
    const int W = j.W;
    const float leak = j.leak, peak = j.peak;
    const float hi = 1.0f + kClipTolerance, lo = leak * (1.0f - kClipTolerance), over = peak * (1.0f + kClipTolerance);
    const float* __restrict in = j.in;
    const float* __restrict B = j.B;
    float* __restrict ib = j.ib;
    // With no backlight (B = 0) any light counts as clipped (1 / B taken as 1e30).
    // (The division is unconditional so that it vectorizes: a conditional one may trap.)
    for (int x = from; x < W; ++x) {
        const float r = 1.0f / vmax(B[x], 1e-30f);
        ib[x] = B[x] > 0.0f ? r : 1e30f;
    }
    int bright = 0, black = 0, any = 0, above = 0;
    for (int x = from; x < W; ++x) {
        float ymax = in[CH * x], ymin = in[CH * x];
        for (int c = 1; c < CH; ++c) {
            ymax = vmax(ymax, in[CH * x + c]);
            ymin = vmin(ymin, in[CH * x + c]);
        }
        const float tmax = vmin(vmax(ymax, 0.0f), peak) * ib[x], tmin = vmin(vmax(ymin, 0.0f), peak) * ib[x];
        const int pb = tmax > hi, pk = (tmin < lo) & (B[x] > 0.0f);
        bright += pb;
        black += pk;
        any += pb | pk;
        above += ymax > over;
    }
    s.clipped_bright += std::size_t(bright);
    s.raised_black += std::size_t(black);
    s.clipped_any += std::size_t(any);
    s.above_peak += std::size_t(above);
}

// The relative response wanted, u = (clamp(T, leak, 1) - leak) / (1 - leak), per value.
inline float wanted_response(float y, float ib, float leak, float peak, float inv_range) {
    const float T = vmin(vmax(y, 0.0f), peak) * ib;
    return (vmin(vmax(T, leak), 1.0f) - leak) * inv_range;
}

// Encode and shade, portable: codes from u, out = b * transmittance(code) + reflected.
void encode_shade_baseline(const float* u, const float* b, int n, const LcdEncoder& enc, float reflected,
                           std::uint16_t* __restrict codes, float* __restrict out) {
    enc.encode_row(u, n, codes);
    const float* tt = enc.transmittance().data();
    for (int k = 0; k < n; ++k) out[k] = b[k] * tt[codes[k]] + reflected;
}

template <int CH>
void row_baseline(const RowJob& j, CompensationStats& s) {
    row_stats<CH>(j, s);
    const float inv_range = 1.0f / (1.0f - j.leak);
    for (int x = 0; x < j.W; ++x)
        for (int c = 0; c < CH; ++c) {
            j.u[CH * x + c] = wanted_response(j.in[CH * x + c], j.ib[x], j.leak, j.peak, inv_range);
            if constexpr (CH > 1) j.bx[CH * x + c] = j.B[x];
        }
    encode_shade_baseline(j.u, CH > 1 ? j.bx : j.B, CH * j.W, *j.enc, j.reflected, j.codes, j.out);
}

// The AVX2 form, 8 values at a time, in one pass from the target row to the
// outputs: T and u, the single-step table (one gather), the transmittance (one
// gather), the forward model. Bit-identical to the portable form (no FMA: the
// forward model must round exactly as simulate() does). Outputs go straight to
// memory (non-temporal stores) when aligned: nothing reads them soon, and it saves
// reading every output line before writing it.
struct Avx2Consts {
    __m128i shift;
    __m256i base, low16, mask, one;
    __m256 zero, peak, leak, unit, inv_range, refl;
    const int* entries;
    const float* tt;
};

// The start of both forms: the wanted relative response u of 8 values, as float
// bits (wanted_response's arithmetic).
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i wanted_response8(const Avx2Consts& k, const float* in, __m256 ib) {
    const __m256 T = _mm256_mul_ps(_mm256_min_ps(_mm256_max_ps(_mm256_loadu_ps(in), k.zero), k.peak), ib);
    const __m256 u = _mm256_mul_ps(_mm256_sub_ps(_mm256_min_ps(_mm256_max_ps(T, k.leak), k.unit), k.leak), k.inv_range);
    return _mm256_castps_si256(u);
}

// The end of both forms: 8 codes (16 bits) and 8 shaded values.
template <bool Stream>
[[gnu::target("avx2"), gnu::always_inline]] inline void store8(__m256i c, __m256 o, std::uint16_t* codes, float* out) {
    const __m128i packed = _mm_packus_epi32(_mm256_castsi256_si128(c), _mm256_extracti128_si256(c, 1));
    if constexpr (Stream) {
        _mm256_stream_ps(out, o);
        _mm_stream_si128(reinterpret_cast<__m128i*>(codes), packed);
    } else {
        _mm256_storeu_ps(out, o);
        _mm_storeu_si128(reinterpret_cast<__m128i*>(codes), packed);
    }
}

template <bool Stream>
[[gnu::target("avx2"), gnu::always_inline]] inline void values8_avx2(const Avx2Consts& k, const float* in, __m256 b, __m256 ib,
                                                                    std::uint16_t* codes, float* out) {
    const __m256i v = wanted_response8(k, in, ib);
    const __m256i bin = _mm256_sub_epi32(_mm256_max_epu32(_mm256_srl_epi32(v, k.shift), k.base), k.base);
    const __m256i e = _mm256_i32gather_epi32(k.entries, bin, 4);
    // low bits >= offset, as low > offset - 1 (both below 2^16: the signed compare is
    // safe); a true compare is all ones (-1), so subtracting it steps to the next code.
    const __m256i step = _mm256_cmpgt_epi32(_mm256_and_si256(v, k.mask), _mm256_sub_epi32(_mm256_srli_epi32(e, 16), k.one));
    const __m256i c = _mm256_sub_epi32(_mm256_and_si256(e, k.low16), step);
    const __m256 o = _mm256_add_ps(_mm256_mul_ps(b, _mm256_i32gather_ps(k.tt, c, 4)), k.refl);
    store8<Stream>(c, o, codes, out);
}

// The same with the pair table: per value one 16-byte load (the code entry and the
// transmittances of the code and the one above it) instead of two dependent gathers.
// The 8 loads land as 128-bit lanes [entry, t(c), entry', t(c + 1)]; a 4x4 transpose
// per 128-bit half gives the entries, t(c) and t(c + 1) of the 8 values in order.
// Two bins' 16 bytes of the pair table, one per 128-bit half.
[[gnu::target("avx2"), gnu::always_inline]] inline __m256i two_pairs_avx2(const int* lo, const int* hi) {
    return _mm256_inserti128_si256(_mm256_castsi128_si256(_mm_loadu_si128(reinterpret_cast<const __m128i*>(lo))),
                                   _mm_loadu_si128(reinterpret_cast<const __m128i*>(hi)), 1);
}

template <bool Stream>
[[gnu::target("avx2"), gnu::always_inline]] inline void values8_pairs_avx2(const Avx2Consts& k, const float* in, __m256 b, __m256 ib,
                                                                          std::uint16_t* codes, float* out) {
    const __m256i v = wanted_response8(k, in, ib);
    // Word offsets of the bins' pairs (2 words per bin).
    const __m256i at = _mm256_slli_epi32(_mm256_sub_epi32(_mm256_max_epu32(_mm256_srl_epi32(v, k.shift), k.base), k.base), 1);
    alignas(32) std::uint32_t idx[8];
    _mm256_store_si256(reinterpret_cast<__m256i*>(idx), at);
    const int* w = k.entries;
    const __m256i A = two_pairs_avx2(w + idx[0], w + idx[4]), B = two_pairs_avx2(w + idx[1], w + idx[5]),
                  C = two_pairs_avx2(w + idx[2], w + idx[6]), D = two_pairs_avx2(w + idx[3], w + idx[7]);
    const __m256i ab = _mm256_unpacklo_epi32(A, B), cd = _mm256_unpacklo_epi32(C, D);      // [e0 e1 t0 t1] [e2 e3 t2 t3]
    const __m256i ab_up = _mm256_unpackhi_epi32(A, B), cd_up = _mm256_unpackhi_epi32(C, D);  // [. . u0 u1] [. . u2 u3]
    const __m256i e = _mm256_unpacklo_epi64(ab, cd);
    const __m256 t_here = _mm256_castsi256_ps(_mm256_unpackhi_epi64(ab, cd));
    const __m256 t_up = _mm256_castsi256_ps(_mm256_unpackhi_epi64(ab_up, cd_up));
    const __m256i step = _mm256_cmpgt_epi32(_mm256_and_si256(v, k.mask), _mm256_sub_epi32(_mm256_srli_epi32(e, 16), k.one));
    const __m256i c = _mm256_sub_epi32(_mm256_and_si256(e, k.low16), step);
    const __m256 t = _mm256_blendv_ps(t_here, t_up, _mm256_castsi256_ps(step));
    const __m256 o = _mm256_add_ps(_mm256_mul_ps(b, t), k.refl);
    store8<Stream>(c, o, codes, out);
}

template <bool Stream, bool Pairs>
[[gnu::target("avx2"), gnu::always_inline]] inline void values8(const Avx2Consts& k, const float* in, __m256 b, __m256 ib,
                                                               std::uint16_t* codes, float* out) {
    if constexpr (Pairs) values8_pairs_avx2<Stream>(k, in, b, ib, codes, out);
    else values8_avx2<Stream>(k, in, b, ib, codes, out);
}

template <int CH, bool Stream, bool Pairs>
[[gnu::target("avx2")]] int pixels_avx2(const RowJob& j, const Avx2Consts& k, int x) {
    if constexpr (CH == 1) {
        for (; x + 8 <= j.W; x += 8)
            values8<Stream, Pairs>(k, j.in + x, _mm256_loadu_ps(j.B + x), _mm256_loadu_ps(j.ib + x), j.codes + x, j.out + x);
    } else {
        // 8 RGB pixels are 24 values, 3 vectors; each gets its pixels' B and 1 / B.
        const __m256i p0 = _mm256_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2), p1 = _mm256_setr_epi32(2, 3, 3, 3, 4, 4, 4, 5),
                      p2 = _mm256_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7);
        for (; x + 8 <= j.W; x += 8) {
            const __m256 b = _mm256_loadu_ps(j.B + x), r = _mm256_loadu_ps(j.ib + x);
            const std::size_t v = std::size_t(3 * x);
            values8<Stream, Pairs>(k, j.in + v, _mm256_permutevar8x32_ps(b, p0), _mm256_permutevar8x32_ps(r, p0), j.codes + v, j.out + v);
            values8<Stream, Pairs>(k, j.in + v + 8, _mm256_permutevar8x32_ps(b, p1), _mm256_permutevar8x32_ps(r, p1), j.codes + v + 8, j.out + v + 8);
            values8<Stream, Pairs>(k, j.in + v + 16, _mm256_permutevar8x32_ps(b, p2), _mm256_permutevar8x32_ps(r, p2), j.codes + v + 16, j.out + v + 16);
        }
    }
    if constexpr (Stream) _mm_sfence();
    return x;
}

// The AVX-512 form of the pair-table pass, 16 values per vector, with the
// clipping counts folded in (the AVX2 form counts them in a pass of its own, a
// quarter of its time on RGB rows): each value's T is compared where it is
// computed and a pixel counts when any of its channels does, which is the
// portable count of its largest and smallest channel (T is monotonic in Y).
// 1 / B is computed here per 16 pixels. Same bits as the other forms.
// A target region (not attributes): only the functions defined in it are AVX-512
// code, the dispatcher is not.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512dq,avx512vl,avx2,bmi2,popcnt")
// GCC 12's AVX-512 headers start some intrinsics from _mm512_undefined_ps(),
// which -Wmaybe-uninitialized reports once they are inlined.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
struct Avx512Consts {
    __m128i shift;
    __m512i base, low16, mask, one;
    __m512 zero, peak, leak, unit, inv_range, refl, hi, lo, over, tiny, none, ones;
    const int* words;
};

// The 16-byte pair-table entries of values a, a + 4, a + 8, a + 12, one per 128-bit lane.
[[gnu::always_inline]] inline __m128i pair_at(const int* w, std::uint32_t word) {
    return _mm_loadu_si128(reinterpret_cast<const __m128i*>(w + word));
}
[[gnu::always_inline]] inline __m512i four_pairs_avx512(const int* w, const std::uint32_t* idx, int a) {
    __m512i r = _mm512_castsi128_si512(pair_at(w, idx[a]));
    r = _mm512_inserti32x4(r, pair_at(w, idx[a + 4]), 1);
    r = _mm512_inserti32x4(r, pair_at(w, idx[a + 8]), 2);
    return _mm512_inserti32x4(r, pair_at(w, idx[a + 12]), 3);
}

// A pixel's three channel bits of a 48-bit mask of 16 RGB pixels, folded onto its first.
inline std::uint64_t per_pixel(std::uint64_t m) { return (m | m >> 1 | m >> 2) & 0x249249249249ull; }
inline std::uint64_t join48(__mmask16 a, __mmask16 b, __mmask16 c) {
    return std::uint64_t(a) | std::uint64_t(b) << 16 | std::uint64_t(c) << 32;
}

// Masks of the counts of 16 values.
struct ClipMasks {
    __mmask16 bright, black, above;
};

template <bool Stream>
[[gnu::always_inline]] inline ClipMasks values16_avx512(const Avx512Consts& k, const float* in, __m512 b,
                                                                                          __m512 ib, std::uint16_t* codes, float* out) {
    const __m512 y = _mm512_loadu_ps(in);
    const __m512 T = _mm512_mul_ps(_mm512_min_ps(_mm512_max_ps(y, k.zero), k.peak), ib);
    const __m512 u = _mm512_mul_ps(_mm512_sub_ps(_mm512_min_ps(_mm512_max_ps(T, k.leak), k.unit), k.leak), k.inv_range);
    const __m512i v = _mm512_castps_si512(u);
    const ClipMasks m{_mm512_cmp_ps_mask(T, k.hi, _CMP_GT_OQ),
                      _mm512_mask_cmp_ps_mask(_mm512_cmp_ps_mask(b, k.zero, _CMP_GT_OQ), T, k.lo, _CMP_LT_OQ),
                      _mm512_cmp_ps_mask(y, k.over, _CMP_GT_OQ)};
    // Word offsets of the bins' pairs (2 words per bin); the 16 loads, transposed
    // per 128-bit lane as in the AVX2 form.
    const __m512i at = _mm512_slli_epi32(_mm512_sub_epi32(_mm512_max_epu32(_mm512_srl_epi32(v, k.shift), k.base), k.base), 1);
    alignas(64) std::uint32_t idx[16];
    _mm512_store_si512(idx, at);
    // Through memory: 16 scalar loads are cheaper than the 16 lane extractions GCC
    // would otherwise make of the store (they compete with the shuffles below).
    asm("" : "+m"(idx));
    const __m512i A = four_pairs_avx512(k.words, idx, 0), B = four_pairs_avx512(k.words, idx, 1), C = four_pairs_avx512(k.words, idx, 2),
                  D = four_pairs_avx512(k.words, idx, 3);
    const __m512i ab = _mm512_unpacklo_epi32(A, B), cd = _mm512_unpacklo_epi32(C, D);
    const __m512i ab_up = _mm512_unpackhi_epi32(A, B), cd_up = _mm512_unpackhi_epi32(C, D);
    const __m512i e = _mm512_unpacklo_epi64(ab, cd);
    const __m512 t_here = _mm512_castsi512_ps(_mm512_unpackhi_epi64(ab, cd));
    const __m512 t_up = _mm512_castsi512_ps(_mm512_unpackhi_epi64(ab_up, cd_up));
    const __mmask16 step = _mm512_cmpgt_epi32_mask(_mm512_and_si512(v, k.mask), _mm512_sub_epi32(_mm512_srli_epi32(e, 16), k.one));
    const __m512i c0 = _mm512_and_si512(e, k.low16);
    const __m512i c = _mm512_mask_add_epi32(c0, step, c0, k.one);
    const __m512 o = _mm512_add_ps(_mm512_mul_ps(b, _mm512_mask_blend_ps(step, t_here, t_up)), k.refl);
    const __m256i packed = _mm512_cvtepi32_epi16(c);
    // The shaded values go straight to memory; the codes (half a line per store)
    // measured as fast or a little faster with ordinary stores.
    if constexpr (Stream) {
        _mm512_stream_ps(out, o);
        _mm256_store_si256(reinterpret_cast<__m256i*>(codes), packed);
    } else {
        _mm512_storeu_ps(out, o);
        _mm256_storeu_si256(reinterpret_cast<__m256i*>(codes), packed);
    }
    return m;
}

// Pixels [0, 16 n) of a row; returns 16 n. The counts of those pixels go to s.
template <int CH, bool Stream>
int pixels_avx512(const RowJob& j, const Avx512Consts& k, CompensationStats& s) {
    std::uint64_t bright = 0, black = 0, any = 0, above = 0;
    const __m512i q0 = _mm512_setr_epi32(0, 0, 0, 1, 1, 1, 2, 2, 2, 3, 3, 3, 4, 4, 4, 5),
                  q1 = _mm512_setr_epi32(5, 5, 6, 6, 6, 7, 7, 7, 8, 8, 8, 9, 9, 9, 10, 10),
                  q2 = _mm512_setr_epi32(10, 11, 11, 11, 12, 12, 12, 13, 13, 13, 14, 14, 14, 15, 15, 15);
    int x = 0;
    for (; x + 16 <= j.W; x += 16) {
        const __m512 b = _mm512_loadu_ps(j.B + x);
        const __m512 r = _mm512_div_ps(k.ones, _mm512_max_ps(b, k.tiny));
        const __m512 ib = _mm512_mask_blend_ps(_mm512_cmp_ps_mask(b, k.zero, _CMP_GT_OQ), k.none, r);
        if constexpr (CH == 1) {
            const ClipMasks m = values16_avx512<Stream>(k, j.in + x, b, ib, j.codes + x, j.out + x);
            bright += std::uint64_t(__builtin_popcount(m.bright));
            black += std::uint64_t(__builtin_popcount(m.black));
            any += std::uint64_t(__builtin_popcount(m.bright | m.black));
            above += std::uint64_t(__builtin_popcount(m.above));
        } else {
            const std::size_t v = std::size_t(3 * x);
            const ClipMasks m0 = values16_avx512<Stream>(k, j.in + v, _mm512_permutexvar_ps(q0, b), _mm512_permutexvar_ps(q0, ib),
                                                         j.codes + v, j.out + v);
            const ClipMasks m1 = values16_avx512<Stream>(k, j.in + v + 16, _mm512_permutexvar_ps(q1, b),
                                                         _mm512_permutexvar_ps(q1, ib), j.codes + v + 16, j.out + v + 16);
            const ClipMasks m2 = values16_avx512<Stream>(k, j.in + v + 32, _mm512_permutexvar_ps(q2, b),
                                                         _mm512_permutexvar_ps(q2, ib), j.codes + v + 32, j.out + v + 32);
            const std::uint64_t pb = per_pixel(join48(m0.bright, m1.bright, m2.bright)),
                                pk = per_pixel(join48(m0.black, m1.black, m2.black));
            bright += std::uint64_t(__builtin_popcountll(pb));
            black += std::uint64_t(__builtin_popcountll(pk));
            any += std::uint64_t(__builtin_popcountll(pb | pk));
            above += std::uint64_t(__builtin_popcountll(per_pixel(join48(m0.above, m1.above, m2.above))));
        }
    }
    if constexpr (Stream) _mm_sfence();
    s.clipped_bright += bright;
    s.raised_black += black;
    s.clipped_any += any;
    s.above_peak += above;
    return x;
}

template <int CH>
int row_avx512(const RowJob& j, const LcdEncoder::Pairs& p, CompensationStats& s) {
    const Avx512Consts k{_mm_cvtsi32_si128(p.shift),
                         _mm512_set1_epi32(int(p.base)),
                         _mm512_set1_epi32(0xFFFF),
                         _mm512_set1_epi32(int((1u << p.shift) - 1u)),
                         _mm512_set1_epi32(1),
                         _mm512_setzero_ps(),
                         _mm512_set1_ps(j.peak),
                         _mm512_set1_ps(j.leak),
                         _mm512_set1_ps(1.0f),
                         _mm512_set1_ps(1.0f / (1.0f - j.leak)),
                         _mm512_set1_ps(j.reflected),
                         _mm512_set1_ps(1.0f + kClipTolerance),
                         _mm512_set1_ps(j.leak * (1.0f - kClipTolerance)),
                         _mm512_set1_ps(j.peak * (1.0f + kClipTolerance)),
                         _mm512_set1_ps(1e-30f),
                         _mm512_set1_ps(1e30f),
                         _mm512_set1_ps(1.0f),
                         reinterpret_cast<const int*>(p.words)};
    const bool stream = reinterpret_cast<std::uintptr_t>(j.out) % 64 == 0 && reinterpret_cast<std::uintptr_t>(j.codes) % 32 == 0;
    return stream ? pixels_avx512<CH, true>(j, k, s) : pixels_avx512<CH, false>(j, k, s);
}
#pragma GCC diagnostic pop
#pragma GCC pop_options

// The AVX-512 forms where core::simd_level() allows them (the fused pass: where
// the pair table exists), else the AVX2 ones, else the portable ones; asked once
// per frame, so one frame never mixes forms.
bool use_avx512() { return core::simd_enabled(core::SimdLevel::avx512); }

// Which table the fused AVX2 pass reads: the pair table (one load per value) unless
// COMPDISP_HDR_TWO_GATHERS is set (the single-step table and the transmittance, two
// gathers: the previous form, kept for A/B measurements and panels without pairs).
bool use_pairs() {
    static const bool yes = std::getenv("COMPDISP_HDR_TWO_GATHERS") == nullptr;
    return yes;
}

template <int CH>
[[gnu::target("avx2")]] void row_avx2(const RowJob& j, CompensationStats& s) {
    const bool pairs = j.enc->has_pairs() && use_pairs();
    if (!pairs && !j.enc->has_fine()) {
        row_baseline<CH>(j, s);
        return;
    }
    const LcdEncoder::Fine f = j.enc->fine();
    const LcdEncoder::Pairs p = j.enc->pairs();
    const int wide = pairs && j.avx512 ? row_avx512<CH>(j, p, s) : 0;
    row_stats<CH>(j, s, wide);
    const int shift = pairs ? p.shift : f.shift;
    const Avx2Consts k{_mm_cvtsi32_si128(shift), _mm256_set1_epi32(int(pairs ? p.base : f.base)), _mm256_set1_epi32(0xFFFF),
                       _mm256_set1_epi32(int((1u << shift) - 1u)), _mm256_set1_epi32(1), _mm256_setzero_ps(),
                       _mm256_set1_ps(j.peak), _mm256_set1_ps(j.leak), _mm256_set1_ps(1.0f), _mm256_set1_ps(1.0f / (1.0f - j.leak)),
                       _mm256_set1_ps(j.reflected), reinterpret_cast<const int*>(pairs ? p.words : f.entries),
                       j.enc->transmittance().data()};
    const bool stream = reinterpret_cast<std::uintptr_t>(j.out) % 32 == 0 && reinterpret_cast<std::uintptr_t>(j.codes) % 16 == 0;
    const int done = pairs ? (stream ? pixels_avx2<CH, true, true>(j, k, wide) : pixels_avx2<CH, false, true>(j, k, wide))
                           : (stream ? pixels_avx2<CH, true, false>(j, k, wide) : pixels_avx2<CH, false, false>(j, k, wide));
    // The last pixels (fewer than 8), value by value.
    const float inv_range = 1.0f / (1.0f - j.leak);
    const float* tt = j.enc->transmittance().data();
    for (int x = done; x < j.W; ++x)
        for (int c = 0; c < CH; ++c) {
            const std::size_t v = std::size_t(CH * x + c);
            const std::uint16_t code = j.enc->encode(wanted_response(j.in[v], j.ib[x], j.leak, j.peak, inv_range));
            j.codes[v] = code;
            j.out[v] = j.B[x] * tt[code] + j.reflected;
        }
}

// The bilinear backlight of a panel row from its vertically interpolated grid row
// br (grid_width >= 2, so br[i0 + 2] is readable: i0 <= grid_width - 2 and the row
// has one spare value), 8 pixels at a time where they fall on at most two grid
// intervals (always, for cells of 8 pixels or more): the two intervals' end values
// are broadcast and blended per pixel, with the scalar loop's arithmetic (same
// bits). Returns the pixels done.
[[gnu::target("avx2")]] int backlight_row_avx2(const float* br, const std::int32_t* i0, const float* fx, int W, float* out) {
    int x = 0;
    for (; x + 8 <= W; x += 8) {
        const int a = i0[x];
        if (i0[x + 7] - a > 1) break;
        const __m256i idx = _mm256_loadu_si256(reinterpret_cast<const __m256i*>(i0 + x));
        const __m256 second = _mm256_castsi256_ps(_mm256_cmpgt_epi32(idx, _mm256_set1_epi32(a)));
        const __m256 b0 = _mm256_set1_ps(br[a]), b1 = _mm256_set1_ps(br[a + 1]), b2 = _mm256_set1_ps(br[a + 2]);
        const __m256 left = _mm256_blendv_ps(b0, b1, second), right = _mm256_blendv_ps(b1, b2, second);
        const __m256 v = _mm256_add_ps(left, _mm256_mul_ps(_mm256_sub_ps(right, left), _mm256_loadu_ps(fx + x)));
        _mm256_storeu_ps(out + x, _mm256_max_ps(v, _mm256_setzero_ps()));
    }
    return x;
}

template <int CH>
void compensate_row(const RowJob& j, CompensationStats& s) {
    if (core::simd_enabled(core::SimdLevel::avx2)) row_avx2<CH>(j, s);
    else row_baseline<CH>(j, s);
}
}  // namespace

FrameResult DualModulation::compensate(const Image& target, const LedFrame& leds) const {
    FrameResult r;
    compensate_into(target, leds, r);
    return r;
}

void DualModulation::compensate_into(const Image& target, const LedFrame& leds, FrameResult& r) const {
    const int W = display_.lcd.width, H = display_.lcd.height, ch = target.channels();
    CD_ASSERT(target.width() == W && target.height() == H && (ch == 1 || ch == 3), "target {}x{}x{}", target.width(),
              target.height(), ch);
    CD_ASSERT(leds.channels == 1 || ch == 3, "RGB LEDs need an RGB target");
    r.backlight_grid = backlight_grid(leds);
    if (r.lcd.width() != W || r.lcd.height() != H || r.lcd.channels() != ch || r.lcd.bits() != display_.lcd.bits)
        r.lcd = CodeImage(W, H, ch, display_.lcd.bits);
    if (r.perceived.width() != W || r.perceived.height() != H || r.perceived.channels() != ch) r.perceived = Image(W, H, ch);
    r.perceived.set_nits_per_unit(1.0f);
    r.stats = {};
    const BacklightModel& sim = *simulation_;
    const std::size_t g = sim.grid_size();
    const auto& cols = sim.columns();
    const float leak = float(display_.lcd.leakage), inv_range = 1.0f / (1.0f - leak);
    const float peak = float(display_.backlight.peak_nits), reflected = float(display_.viewing.reflected_nits());
    const float* tt = encoder_.transmittance().data();
    const int lc = leds.channels;
    const bool avx2 = core::simd_enabled(core::SimdLevel::avx2), avx512 = use_avx512();
    const int chunk_rows = 8;
    const int chunks = (H + chunk_rows - 1) / chunk_rows;
    std::vector<CompensationStats> partial(static_cast<std::size_t>(chunks));
    parallel_for(0, chunks, [&](std::int64_t k) {
        // Row buffers per thread, kept from chunk to chunk and frame to frame (a
        // chunk's fresh zeroed buffers were 33 MB of memset per 4K RGB frame).
        static thread_local std::vector<float> scratch;
        const std::size_t wz = static_cast<std::size_t>(W), values = wz * static_cast<std::size_t>(ch);
        const std::size_t rb_size = std::size_t(sim.grid_width() + 1) * std::size_t(lc);
        const std::size_t need = rb_size + 2 * wz + 2 * values;
        if (scratch.size() < need) scratch.resize(need);
        RowBacklightView rb{scratch.data(), sim.grid_width() + 1};
        float* brow_data = scratch.data() + rb_size;
        float* ibuf = brow_data + wz;
        float* ubuf = ibuf + wz;
        float* bxbuf = ubuf + values;
        CompensationStats s;
        const int y0 = int(k) * chunk_rows, y1 = std::min(H, y0 + chunk_rows);
        for (int y = y0; y < y1; ++y) {
            for (int c = 0; c < lc; ++c)
                sim.vertical_row(std::span<const float>(r.backlight_grid.data() + std::size_t(c) * g, g), y, rb.row(c));
            const float* in = target.row(y);
            float* out = r.perceived.row(y);
            std::uint16_t* codes = r.lcd.data() + std::size_t(y) * std::size_t(W) * std::size_t(ch);
            if (lc == 1) {
                const float* br = rb.row(0);
                int x = avx2 && sim.grid_width() >= 2 ? backlight_row_avx2(br, cols.i0.data(), cols.fx.data(), W, brow_data) : 0;
                for (; x < W; ++x) {
                    const int i0 = cols.i0[std::size_t(x)];
                    brow_data[std::size_t(x)] = std::max(0.0f, br[i0] + (br[i0 + 1] - br[i0]) * cols.fx[std::size_t(x)]);
                }
                const RowJob job{in, brow_data, W, leak, peak, reflected, &encoder_, codes, out, ubuf, ibuf, bxbuf, avx512};
                if (ch == 1) compensate_row<1>(job, s);
                else compensate_row<3>(job, s);
                continue;
            }
            for (int x = 0; x < W; ++x) {
                const int i0 = cols.i0[std::size_t(x)];
                const float fx = cols.fx[std::size_t(x)];
                bool bright = false, black = false, above = false;
                for (int c = 0; c < ch; ++c) {
                    const float* br = rb.row(lc == 1 ? 0 : c);
                    const float B = std::max(0.0f, br[i0] + (br[i0 + 1] - br[i0]) * fx);
                    const float Y = std::max(0.0f, in[std::size_t(x) * std::size_t(ch) + std::size_t(c)]);
                    std::uint16_t code = 0;
                    if (B > 0) {
                        const float Yd = std::min(Y, peak);
                        const float T = Yd / B;
                        bright |= T > 1.0f + kClipTolerance;
                        black |= T < leak * (1.0f - kClipTolerance);
                        code = encoder_.encode((std::clamp(T, leak, 1.0f) - leak) * inv_range);
                    } else {
                        bright |= Y > 0;
                    }
                    above |= Y > peak * (1.0f + kClipTolerance);
                    codes[std::size_t(x) * std::size_t(ch) + std::size_t(c)] = code;
                    out[std::size_t(x) * std::size_t(ch) + std::size_t(c)] = B * tt[code] + reflected;
                }
                s.clipped_bright += bright;
                s.raised_black += black;
                s.clipped_any += bright || black;
                s.above_peak += above;
            }
        }
        s.pixels = std::size_t(y1 - y0) * std::size_t(W);
        partial[std::size_t(k)] = s;
    });
    for (const auto& s : partial) {
        r.stats.pixels += s.pixels;
        r.stats.clipped_bright += s.clipped_bright;
        r.stats.raised_black += s.raised_black;
        r.stats.clipped_any += s.clipped_any;
        r.stats.above_peak += s.above_peak;
    }
}

Image DualModulation::simulate(const LedFrame& leds, const CodeImage& lcd) const {
    const int W = display_.lcd.width, H = display_.lcd.height, ch = lcd.channels();
    CD_ASSERT(lcd.width() == W && lcd.height() == H, "LCD codes {}x{}", lcd.width(), lcd.height());
    const std::vector<float> grid = backlight_grid(leds);
    Image out(W, H, ch);
    out.set_nits_per_unit(1.0f);
    const BacklightModel& sim = *simulation_;
    const std::size_t g = sim.grid_size();
    const auto& cols = sim.columns();
    const float* tt = encoder_.transmittance().data();
    const float reflected = float(display_.viewing.reflected_nits());
    const int lc = leds.channels;
    parallel_for_chunks(0, H, 8, [&](std::int64_t y0, std::int64_t y1) {
        RowBacklight rb(sim.grid_width(), lc);
        for (int y = int(y0); y < int(y1); ++y) {
            for (int c = 0; c < lc; ++c)
                sim.vertical_row(std::span<const float>(grid.data() + std::size_t(c) * g, g), y, rb.row(c));
            const std::uint16_t* codes = lcd.data() + std::size_t(y) * std::size_t(W) * std::size_t(ch);
            float* o = out.row(y);
            for (int x = 0; x < W; ++x) {
                const int i0 = cols.i0[std::size_t(x)];
                const float fx = cols.fx[std::size_t(x)];
                for (int c = 0; c < ch; ++c) {
                    const float* br = rb.row(lc == 1 ? 0 : c);
                    const float B = std::max(0.0f, br[i0] + (br[i0 + 1] - br[i0]) * fx);
                    const std::size_t k = std::size_t(x) * std::size_t(ch) + std::size_t(c);
                    o[k] = B * tt[codes[k]] + reflected;
                }
            }
        }
    });
    return out;
}

Image DualModulation::backlight_image(const std::vector<float>& grid, int channel) const {
    const int W = display_.lcd.width, H = display_.lcd.height;
    Image img(W, H, 1);
    img.set_nits_per_unit(1.0f);
    const std::size_t g = simulation_->grid_size();
    simulation_->upsample(std::span<const float>(grid.data() + std::size_t(channel) * g, g), W, H, img.data());
    return img;
}

}  // namespace compdisp::hdr
