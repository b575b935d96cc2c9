// Error diffusion (see error_diffusion.h).
//
// Error diffusion is sequential along its scan, so parallelism comes from the
// structure. In raster order every row scans left to right, so row y can run
// while row y-1 is a block ahead: stripes of rows form a wavefront over the
// threads (per-stripe progress counters), and within a stripe the chains of
// several rows and all channels are interleaved pixel by pixel, because one
// chain step (cell lookup, compare, level lookup, subtraction, multiply) has a
// latency of ~40 cycles while a dozen interleaved chains keep the core busy. In
// serpentine order row y+1 starts where row y ends, so each channel is a single
// chain over the whole image and only the channels run in parallel; that chain
// is shortened by finding the nearest level of the value without the carried
// error ahead of time (software-pipelined) and then moving by at most one code.
// Measured on the project's 2-vCPU machine (3840x2160 RGB, 8-bit gamma-2.2 panel,
// Floyd-Steinberg, idle): raster 15.6-16 ms with the AVX-512 lane kernel below
// (27.4 ms on one thread), 27 ms with the scalar chains; serpentine ~60 ms;
// see bench/bench_patterns.cpp. The nearest level is exact (no approximation):
// cells over the float's bit pattern bracket the midpoints.
#include "displays/bitdepth/error_diffusion.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>
#include <utility>

#include <fmt/format.h>

#include "core/cpu_dispatch.h"
#include "core/error.h"
#include "core/parallel.h"

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#define COMPDISP_PATTERNS_X86 1
#endif

// Sanitizer builds compile the error-diffusion kernels once (baseline instruction
// set) and without interleaving rows: the results are the same (interleaving only
// reorders independent chains), and the compile stays short.
#if defined(__SANITIZE_ADDRESS__)
#define COMPDISP_PATTERNS_LEAN 1
#endif

namespace compdisp::bitdepth {


namespace {

struct TapI {
    int dx, dy, num;
};

// Left-to-right kernels (numerators over den).
struct FloydSteinberg {
    static constexpr int den = 16;
    static constexpr std::array<TapI, 4> taps{{{1, 0, 7}, {-1, 1, 3}, {0, 1, 5}, {1, 1, 1}}};
};
struct SierraLite {
    static constexpr int den = 4;
    static constexpr std::array<TapI, 3> taps{{{1, 0, 2}, {-1, 1, 1}, {0, 1, 1}}};
};
struct JarvisJudiceNinke {
    static constexpr int den = 48;
    static constexpr std::array<TapI, 12> taps{{{1, 0, 7},
                                                {2, 0, 5},
                                                {-2, 1, 3},
                                                {-1, 1, 5},
                                                {0, 1, 7},
                                                {1, 1, 5},
                                                {2, 1, 3},
                                                {-2, 2, 1},
                                                {-1, 2, 3},
                                                {0, 2, 5},
                                                {1, 2, 3},
                                                {2, 2, 1}}};
};
struct Stucki {
    static constexpr int den = 42;
    static constexpr std::array<TapI, 12> taps{{{1, 0, 8},
                                                {2, 0, 4},
                                                {-2, 1, 2},
                                                {-1, 1, 4},
                                                {0, 1, 8},
                                                {1, 1, 4},
                                                {2, 1, 2},
                                                {-2, 2, 1},
                                                {-1, 2, 2},
                                                {0, 2, 4},
                                                {1, 2, 2},
                                                {2, 2, 1}}};
};
// Atkinson spreads 6/8 of the error; the remaining 2/8 is dropped by design.
struct Atkinson {
    static constexpr int den = 8;
    static constexpr std::array<TapI, 6> taps{{{1, 0, 1}, {2, 0, 1}, {-1, 1, 1}, {0, 1, 1}, {1, 1, 1}, {0, 2, 1}}};
};

template <class K>
constexpr float same_row_weight(int dx) {
    for (const TapI& t : K::taps)
        if (t.dy == 0 && t.dx == dx) return static_cast<float>(t.num) / static_cast<float>(K::den);
    return 0.0f;
}
template <class K>
std::vector<DiffusionTap> taps_of() {
    std::vector<DiffusionTap> v;
    for (const TapI& t : K::taps) v.push_back({t.dx, t.dy, static_cast<float>(t.num) / static_cast<float>(K::den)});
    return v;
}

constexpr int kPad = 2;     // zero pixels on both sides of an error row (largest |dx|)
constexpr int kBlock = 32;  // pixels per block; rows of a stripe run two blocks apart
constexpr int kPrefetchBlocks = 4;
// Raster stripes keep this many block steps more than they need between them, so
// that the follower can prefetch the leader's finished error rows (a cache line
// written by the other core costs ~250 ns on this kind of machine) and re-reads
// the leader's progress counter only every few steps.
constexpr int kSlack = 3;
constexpr int kStripeGroups = 4;
// Rows whose chains run interleaved in a raster stripe: about a dozen chains
// hide the latency of a chain step (two dependent loads) without spilling.
template <int NC>
constexpr int interleave_rows() {
#ifdef COMPDISP_PATTERNS_LEAN
    return 1;
#else
    return NC == 1 ? 12 : NC == 3 ? 4 : 3;
#endif
}

// Nearest level in linear light. Cells index the float's bit pattern (monotone
// for non-negative floats) with kCellBits mantissa bits per octave over [lo, hi],
// lo a power of two at most half the smallest positive midpoint. A cell stores the
// number of midpoints below it (b0) and the first midpoint inside it (th), so a
// value's code is b0 + (v > th) when the cell holds at most one midpoint; cells
// holding more have b0 stored negated (-b0 - 1) and take the slow path, which
// compares the remaining midpoints in turn. Exact for every value, including
// values outside [lo, hi] (their cell is the end cell, and the comparison uses v).
struct Quantizer {
    struct Cell {
        float th;
        std::int32_t b0;
    };
    static constexpr int kCellBits = 9;
    static constexpr int kShift = 23 - kCellBits;

    // Per code b, for the serpentine chain that starts from b = nearest(c) and
    // moves at most one code: v <= down -> b-1, v > up -> b+1, and either of
    // v <= down2 or v > up2 (two codes away) sends it to the slow path.
    struct alignas(32) Level {
        float down2, down, up, up2;
        float below, at, above, pad;  // level[b-1], level[b], level[b+1] (clamped)
    };

    std::vector<float> level;  // codes' levels
    std::vector<float> mid;    // mid[j] = (level[j] + level[j+1]) / 2
    std::vector<Level> level_info;
    std::vector<Cell> cells;
    std::vector<std::int32_t> cell_end;  // one past the last midpoint index of each cell
    float lo = 0, hi = 1;
    std::uint32_t lo_bits = 0;

    [[gnu::always_inline]] std::uint32_t cell_of(float v) const {
        float c = v > lo ? v : lo;
        c = c < hi ? c : hi;
        return (std::bit_cast<std::uint32_t>(c) - lo_bits) >> kShift;
    }

    // Number of midpoints below v (the code of the nearest level; ties go down).
    [[gnu::noinline]] std::uint32_t nearest_slow(float v) const {
        const std::uint32_t k = cell_of(v);
        const std::int32_t b0 = cells[k].b0;
        auto b = static_cast<std::uint32_t>(b0 < 0 ? -b0 - 1 : b0);
        const auto end = static_cast<std::uint32_t>(cell_end[k]);
        while (b < end && v > mid[b]) ++b;
        return b;
    }

    explicit Quantizer(std::span<const float> levels) : level(levels.begin(), levels.end()) {
        const auto nl = level.size();
        mid.resize(nl - 1);
        float min_pos = std::numeric_limits<float>::max();
        for (std::size_t j = 0; j + 1 < nl; ++j) {
            mid[j] = 0.5f * (level[j] + level[j + 1]);
            if (mid[j] > 0) min_pos = std::min(min_pos, mid[j]);
        }
        lo = std::max(std::ldexp(1.0f, -126), std::exp2(std::floor(std::log2(min_pos)) - 1.0f));
        hi = level.back();
        lo_bits = std::bit_cast<std::uint32_t>(lo);
        const std::size_t ncells = cell_of(hi) + 1;
        std::vector<std::int32_t> count(ncells, 0);
        for (const float m : mid) ++count[cell_of(m)];
        cells.assign(ncells, Cell{std::numeric_limits<float>::infinity(), 0});
        cell_end.assign(ncells, 0);
        std::int32_t below = 0;
        for (std::size_t k = 0; k < ncells; ++k) {
            Cell& cl = cells[k];
            if (count[k] > 0) cl.th = mid[static_cast<std::size_t>(below)];
            cl.b0 = count[k] > 1 ? -below - 1 : below;
            below += count[k];
            cell_end[k] = below;
        }
        const float inf = std::numeric_limits<float>::infinity();
        level_info.resize(nl);
        for (std::size_t b = 0; b < nl; ++b) {
            Level& l = level_info[b];
            l.down2 = b >= 2 ? mid[b - 2] : -inf;
            l.down = b >= 1 ? mid[b - 1] : -inf;
            l.up = b + 1 < nl ? mid[b] : inf;
            l.up2 = b + 2 < nl ? mid[b + 1] : inf;
            l.below = level[b >= 1 ? b - 1 : 0];
            l.at = level[b];
            l.above = level[std::min(b + 1, nl - 1)];
            l.pad = 0;
        }
    }

    [[gnu::always_inline]] std::uint32_t nearest(float v) const {
        const Cell& cl = cells[cell_of(v)];
        if (cl.b0 < 0) [[unlikely]]
            return nearest_slow(v);
        return static_cast<std::uint32_t>(cl.b0) + (v > cl.th ? 1u : 0u);
    }
};

struct EdImage {
    int w = 0, h = 0, c = 0;
    const float* target = nullptr;  // interleaved, row stride w * c
    std::uint16_t* out = nullptr;   // interleaved, row stride w * c
    const Quantizer* q = nullptr;
    float tlo = 0, thi = 1;  // target clamp
};

// A ring of error rows for `nc` interleaved channels, with kPad zero pixels at
// both ends, plus a zero row standing for the rows above the image. A row is
// always written before it is read, so only the pads and the zero row are
// cleared; the storage is kept per calling thread and reused by the next call
// (no allocation, page faults or clearing of megabytes per frame).
class ErrorRing {
public:
    ErrorRing(int w, int nc, int rows) : nc_(nc), ring_(rows), stride_((w + 2 * kPad) * nc) {
        CD_ASSERT(std::has_single_bit(static_cast<unsigned>(rows)), "ring of {} rows", rows);
        const std::size_t n = static_cast<std::size_t>(ring_ + 1) * stride_;
        if (rows <= 4) {  // small (serpentine groups, each in its own thread): a private buffer
            own_.assign(n, 0.0f);
            data_ = own_.data();
            return;
        }
        thread_local std::vector<float> storage;
        if (storage.size() < n) storage.assign(n, 0.0f);
        data_ = storage.data();
        for (int r = 0; r <= ring_; ++r) {
            float* row_start = data_ + static_cast<std::size_t>(r) * stride_;
            std::fill_n(row_start, kPad * nc_, 0.0f);
            std::fill_n(row_start + stride_ - kPad * nc_, kPad * nc_, 0.0f);
        }
        std::fill_n(data_ + static_cast<std::size_t>(ring_) * stride_, stride_, 0.0f);
    }
    float* row(int y) { return data_ + static_cast<std::size_t>(y & (ring_ - 1)) * stride_ + kPad * nc_; }
    const float* row_in(int y) { return y < 0 ? data_ + static_cast<std::size_t>(ring_) * stride_ + kPad * nc_ : row(y); }

private:
    int nc_, ring_, stride_;
    float* data_ = nullptr;
    std::vector<float> own_;
};

// Progress of one stripe: the number of block steps it has completed.
struct alignas(64) Progress {
    std::atomic<int> steps{0};
};

inline void spin_pause() {
#ifdef COMPDISP_PATTERNS_X86
    _mm_pause();
#endif
}

// Waits until p has completed `need` steps; returns the count seen (>= need).
[[gnu::noinline]] int wait_for(const Progress& p, int need) {
    int seen = p.steps.load(std::memory_order_acquire);
    for (int spins = 0; seen < need; ++spins) {
        if (spins < 512)
            spin_pause();
        else
            std::this_thread::yield();
        seen = p.steps.load(std::memory_order_acquire);
    }
    return seen;
}

template <bool Fma>
[[gnu::always_inline]] inline float madd(float a, float b, float c) {
    if constexpr (Fma)
        return __builtin_fmaf(a, b, c);
    else
        return a * b + c;
}

template <class K, std::size_t... I>
constexpr auto taps_below(std::index_sequence<I...>) {  // the taps onto later rows
    constexpr std::size_t n = ((K::taps[I].dy > 0 ? 1 : 0) + ... + 0);
    std::array<TapI, n> out{};
    std::size_t k = 0;
    ((K::taps[I].dy > 0 ? (out[k++] = K::taps[I], 0) : 0), ...);
    return out;
}
template <class K>
inline constexpr auto kTapsBelow = taps_below<K>(std::make_index_sequence<K::taps.size()>{});

// Lambdas in the hot loops must be inlined too: a lambda left out of line would be
// compiled for the baseline instruction set, not for its caller's target.
#define HOT_LAMBDA __attribute__((always_inline))

template <int N, class F>
[[gnu::always_inline]] inline void unroll(F&& f) {
    [&]<int... I>(std::integer_sequence<int, I...>) HOT_LAMBDA { (f(std::integral_constant<int, I>{}), ...); }(
        std::make_integer_sequence<int, N>{});
}

// Raster pre-pass for one row's block [p0, p0 + len): the clamped target plus the
// error diffused from the two rows above (all scanning left to right: pixel x
// receives e_{y-dy}[x - dx] through tap (dx, dy)). One flat, vectorizable loop
// over the block's interleaved values.
template <class K, int NC, bool Fma>
[[gnu::always_inline]] inline void prepass(const EdImage& im, const float* trow, const float* e1, const float* e2,
                                           int p0, int len, float* base) {
    constexpr auto taps = kTapsBelow<K>;
    constexpr float inv = 1.0f / static_cast<float>(K::den);
    const float tlo = im.tlo, thi = im.thi;
    const float* t1 = e1 + static_cast<std::ptrdiff_t>(p0) * NC;
    const float* t2 = e2 + static_cast<std::ptrdiff_t>(p0) * NC;
    const float* tp = trow + static_cast<std::ptrdiff_t>(p0) * NC;
    const int n = len * NC;
    for (int q = 0; q < n; ++q) {
        float t = tp[q];
        t = t > tlo ? t : tlo;  // NaN -> tlo
        t = t < thi ? t : thi;
        float in = t;
        unroll<static_cast<int>(taps.size())>([&](auto ti) HOT_LAMBDA {
            constexpr TapI tap = taps[ti.value];
            constexpr float wt = static_cast<float>(tap.num) * inv;
            if constexpr (tap.dy == 1)
                in = madd<Fma>(wt, t1[q - tap.dx * NC], in);
            else
                in = madd<Fma>(wt, t2[q - tap.dx * NC], in);
        });
        base[q] = in;
    }
}

// b0 + (v > th): a compare and an add-with-carry on x86 (v is never NaN here).
template <bool Vex>
[[gnu::always_inline]] inline std::uint32_t add_if_greater(std::uint32_t b0, float v, float th) {
#ifdef COMPDISP_PATTERNS_X86
    if constexpr (Vex)
        asm("vcomiss %[v], %[th]\n\tadc $0, %[b]" : [b] "+r"(b0) : [v] "x"(v), [th] "x"(th) : "cc");
    else
        asm("comiss %[v], %[th]\n\tadc $0, %[b]" : [b] "+r"(b0) : [v] "x"(v), [th] "x"(th) : "cc");
    return b0;
#else
    return b0 + (v > th ? 1u : 0u);
#endif
}

// One step of one chain: quantize base + carried error, keep the error and code,
// carry the same-row share of the error to the next pixel(s).
template <class K, bool Fma>
[[gnu::always_inline]] inline void chain_value(const Quantizer& q, const float* lv, const Quantizer::Cell* cells,
                                               float base, float& e_out, std::uint16_t& code_out, float& a,
                                               float& bcarry) {
    constexpr float w1 = same_row_weight<K>(1);
    constexpr float w2 = same_row_weight<K>(2);
    const float v = base + a;
    const Quantizer::Cell& cl = cells[q.cell_of(v)];
    const std::int32_t b0 = cl.b0;
    std::uint32_t b = add_if_greater<Fma>(static_cast<std::uint32_t>(b0), v, cl.th);
    if (b0 < 0) [[unlikely]]
        b = q.nearest_slow(v);
    const float e = v - lv[b];
    e_out = e;
    code_out = static_cast<std::uint16_t>(b);
    if constexpr (w2 != 0.0f) {
        a = madd<Fma>(w1, e, bcarry);
        bcarry = w2 * e;
    } else {
        a = w1 * e;
    }
}

// The serpentine chain: one chain per channel, so its latency is the speed
// limit. The pre-pass already found bc = nearest(c) for c, the pixel's value
// without the error carried along the row; the carried error is small, so the
// chain only decides between bc-1, bc and bc+1 (two compares and two selects, no
// table lookup on the chain) and falls back to the full search when the value
// moved by two codes or more.
template <class K, bool Fma>
[[gnu::always_inline]] inline void chain_value_spec(const Quantizer& q, float c, std::uint32_t bc, float& e_out,
                                                    std::uint16_t& code_out, float& a, float& bcarry) {
    constexpr float w1 = same_row_weight<K>(1);
    constexpr float w2 = same_row_weight<K>(2);
    const Quantizer::Level& l = q.level_info[bc];
    const float v = c + a;
#ifdef COMPDISP_PATTERNS_X86
    const __m128 vv = _mm_set_ss(v);
    const __m128 up = _mm_cmpgt_ss(vv, _mm_load_ss(&l.up));
    const __m128 down = _mm_cmple_ss(vv, _mm_load_ss(&l.down));
    const __m128 e_at = _mm_sub_ss(vv, _mm_load_ss(&l.at));
    const __m128 e_up = _mm_sub_ss(vv, _mm_load_ss(&l.above));
    const __m128 e_down = _mm_sub_ss(vv, _mm_load_ss(&l.below));
    __m128 ev = _mm_or_ps(_mm_and_ps(up, e_up), _mm_andnot_ps(up, e_at));
    ev = _mm_or_ps(_mm_and_ps(down, e_down), _mm_andnot_ps(down, ev));
    float e = _mm_cvtss_f32(ev);
    std::uint32_t b = bc - static_cast<std::uint32_t>(_mm_cvtsi128_si32(_mm_castps_si128(up))) +
                      static_cast<std::uint32_t>(_mm_cvtsi128_si32(_mm_castps_si128(down)));
#else
    const bool up = v > l.up, down = v <= l.down;
    float e = v - (up ? l.above : down ? l.below : l.at);
    std::uint32_t b = bc + (up ? 1u : 0u) - (down ? 1u : 0u);
#endif
    if (v > l.up2 || v <= l.down2) [[unlikely]] {
        b = q.nearest_slow(v);
        e = v - q.level[b];
    }
    e_out = e;
    code_out = static_cast<std::uint16_t>(b);
    if constexpr (w2 != 0.0f) {
        a = madd<Fma>(w1, e, bcarry);
        bcarry = w2 * e;
    } else {
        a = w1 * e;
    }
}

// Raster order: rows y0 .. y0+R-1, left to right, channels 0 .. NC-1 (all of
// them). Row r runs block j - 2r at block step j, so it reads only finished
// errors of the rows above; within a block step the R x NC chains are interleaved
// pixel by pixel for instruction-level parallelism (a chain step is a table
// lookup and a subtraction away from the next). Per block and row, a pre-pass
// gathers target and diffused error into `base`, the chains write errors and codes
// into staging arrays (one index for all rows), and a post-pass copies them out.
// `prev` (may be null) is the preceding stripe with `prev_rows` rows; `mine` is
// published after every block step.
template <class K, int NC, int R, bool Fma>
[[gnu::always_inline]] inline void stripe_impl(const EdImage& im, ErrorRing& ring, int y0, const Progress* prev,
                                               int prev_rows, Progress* mine) {
    const int w = im.w;
    const int nblocks = (w + kBlock - 1) / kBlock;
    const int nsteps = nblocks + 2 * (R - 1);
    const int prev_total = nblocks + 2 * (prev_rows - 1);
    const Quantizer& q = *im.q;
    const float* const lv = q.level.data();
    const Quantizer::Cell* const cells = q.cells.data();
    constexpr int kVals = kBlock * NC;
    constexpr int RI = R < interleave_rows<NC>() ? R : interleave_rows<NC>();
    static_assert(R % RI == 0);

    alignas(64) float base[R][kVals];
    alignas(64) float est[R][kVals];
    alignas(64) std::uint16_t cst[R][kVals];
    float carry_a[R * NC] = {}, carry_b[R * NC] = {};
    const float* trow[R];
    float* erow[R];
    std::uint16_t* orow[R];
    const float* e1[R];
    const float* e2[R];
    for (int r = 0; r < R; ++r) {
        const int y = y0 + r;
        trow[r] = im.target + static_cast<std::size_t>(y) * w * NC;
        orow[r] = im.out + static_cast<std::size_t>(y) * w * NC;
        erow[r] = ring.row(y);
        e1[r] = ring.row_in(y - 1);
        e2[r] = ring.row_in(y - 2);
    }

    int known = 0;  // steps of `prev` known to be complete
    for (int j = 0; j < nsteps; ++j) {
        if (prev) {
            const int need = std::min(j + 2 * prev_rows + kSlack, prev_total);
            if (known < need) known = wait_for(*prev, need);
            // The leader's last rows are complete up to block j + kSlack + 1: prefetch
            // the block that row 0 (and row 1, for two-row kernels) reads in kSlack steps.
            const int blk = j + kSlack + 1;
            if (blk < nblocks) {
                const char* a = reinterpret_cast<const char*>(e1[0] + static_cast<std::ptrdiff_t>(blk) * kVals);
                const char* b = reinterpret_cast<const char*>(e2[0] + static_cast<std::ptrdiff_t>(blk) * kVals);
                for (int o = 0; o < kVals * 4; o += 64) {
                    __builtin_prefetch(a + o, 0, 3);
                    __builtin_prefetch(b + o, 0, 3);
                }
            }
        }
        int len[R], p0[R];
        for (int r = 0; r < R; ++r) {
            const int blk = j - 2 * r;
            len[r] = 0;
            p0[r] = 0;
            if (blk < 0 || blk >= nblocks) continue;
            p0[r] = blk * kBlock;
            len[r] = std::min(kBlock, w - p0[r]);
            // Software prefetch: every row streams its own target and output, more
            // streams than the hardware prefetchers follow.
            const int ahead = std::min(p0[r] + kPrefetchBlocks * kBlock, w - 1);
            const char* tp = reinterpret_cast<const char*>(trow[r] + static_cast<std::ptrdiff_t>(ahead) * NC);
            const char* opf = reinterpret_cast<const char*>(orow[r] + static_cast<std::ptrdiff_t>(ahead) * NC);
            for (int b = 0; b < kVals * 4; b += 64) __builtin_prefetch(tp + b, 0, 3);
            for (int b = 0; b < kVals * 2; b += 64) __builtin_prefetch(opf + b, 1, 3);
            prepass<K, NC, Fma>(im, trow[r], e1[r], e2[r], p0[r], len[r], base[r]);
        }
        // The chains, pixel by pixel, in groups of RI interleaved rows (more chains
        // than that run out of registers); full blocks skip the per-row guards. A
        // group's carries live in registers while it runs.
        for (int g = 0; g < R / RI; ++g) {
            float ca[RI * NC], cb[RI * NC];
            std::copy_n(carry_a + g * RI * NC, RI * NC, ca);
            std::copy_n(carry_b + g * RI * NC, RI * NC, cb);
            const int* glen = len + g * RI;
            float(*gbase)[kVals] = base + g * RI;
            float(*gest)[kVals] = est + g * RI;
            std::uint16_t(*gcst)[kVals] = cst + g * RI;
            int gmax = 0;
            bool gfull = true;
            for (int r = 0; r < RI; ++r) gmax = std::max(gmax, glen[r]), gfull = gfull && glen[r] == kBlock;
            auto chains = [&](auto guarded) HOT_LAMBDA {
                for (int i = 0, m = 0; i < gmax; ++i, m += NC) {
                    unroll<RI>([&](auto rc) HOT_LAMBDA {
                        constexpr int r = decltype(rc)::value;
                        if (decltype(guarded)::value && i >= glen[r]) return;
                        unroll<NC>([&](auto ch) HOT_LAMBDA {
                            constexpr int c = decltype(ch)::value;
                            chain_value<K, Fma>(q, lv, cells, gbase[r][m + c], gest[r][m + c], gcst[r][m + c],
                                                ca[r * NC + c], cb[r * NC + c]);
                        });
                    });
                }
            };
            if (gfull)
                chains(std::false_type{});
            else if (gmax > 0)
                chains(std::true_type{});
            std::copy_n(ca, RI * NC, carry_a + g * RI * NC);
            std::copy_n(cb, RI * NC, carry_b + g * RI * NC);
        }
        // Post-pass: errors into the ring, codes into the output.
        for (int r = 0; r < R; ++r) {
            if (len[r] <= 0) continue;
            float* ed = erow[r] + static_cast<std::ptrdiff_t>(p0[r]) * NC;
            std::uint16_t* od = orow[r] + static_cast<std::ptrdiff_t>(p0[r]) * NC;
            if (len[r] == kBlock) {  // constant size: inlined vector moves, no library call
                std::memcpy(ed, est[r], sizeof(est[r]));
                std::memcpy(od, cst[r], sizeof(cst[r]));
            } else {
                const std::size_t n = static_cast<std::size_t>(static_cast<unsigned>(len[r])) * NC;
                std::copy_n(est[r], n, ed);
                std::copy_n(cst[r], n, od);
            }
        }
        if (mine) mine->steps.store(j + 1, std::memory_order_release);
    }
}

// One serpentine row (scan direction S; the row above scans the other way),
// software-pipelined: iteration i computes the input (target plus the error from
// the rows above) and its nearest level for pixel i + kLead, and runs the chain
// step of pixel i, so the chain never waits for its inputs and the out-of-order
// core overlaps their latency with the chain's.
constexpr int kLead = 32;
template <class K, int NC, int S, bool Fma>
[[gnu::always_inline]] inline void serpentine_row_impl(const EdImage& im, ErrorRing& ring, int y, int c0) {
    constexpr auto taps = kTapsBelow<K>;
    constexpr float inv = 1.0f / static_cast<float>(K::den);
    constexpr int kSlots = 2 * kLead;  // a power of two
    const int w = im.w;
    const std::ptrdiff_t cs = im.c;
    const Quantizer& q = *im.q;
    const float tlo = im.tlo, thi = im.thi;
    const float* trow = im.target + static_cast<std::size_t>(y) * w * im.c + c0;
    std::uint16_t* orow = im.out + static_cast<std::size_t>(y) * w * im.c + c0;
    float* erow = ring.row(y);
    const float* e1 = ring.row_in(y - 1);  // scans -S
    const float* e2 = ring.row_in(y - 2);  // scans S
    alignas(64) float cbuf[kSlots][NC];
    alignas(64) std::uint32_t bbuf[kSlots][NC];
    auto input = [&](int i) HOT_LAMBDA {  // pixel i in scan order -> slot i
        const int px = S > 0 ? i : w - 1 - i;
        const int slot = i & (kSlots - 1);
        unroll<NC>([&](auto ch) HOT_LAMBDA {
            constexpr int c = decltype(ch)::value;
            float t = trow[px * cs + c];
            t = t > tlo ? t : tlo;  // NaN -> tlo
            t = t < thi ? t : thi;
            const std::ptrdiff_t qi = static_cast<std::ptrdiff_t>(px) * NC + c;
            float in = t;
            unroll<static_cast<int>(taps.size())>([&](auto ti) HOT_LAMBDA {
                constexpr TapI tap = taps[ti.value];
                constexpr float wt = static_cast<float>(tap.num) * inv;
                if constexpr (tap.dy == 1)
                    in = madd<Fma>(wt, e1[qi + tap.dx * NC * S], in);  // the row above scans -S
                else
                    in = madd<Fma>(wt, e2[qi - tap.dx * NC * S], in);
            });
            cbuf[slot][c] = in;
            bbuf[slot][c] = q.nearest(in);
        });
    };
    float carry_a[NC] = {}, carry_b[NC] = {};
    for (int i = 0; i < std::min(kLead, w); ++i) input(i);
    int px = S > 0 ? 0 : w - 1;
    for (int i = 0; i < w; ++i, px += S) {
        if (i + kLead < w) input(i + kLead);
        if ((i & 3) == 0) {
            const int ahead = std::clamp(px + S * (kLead + 64), 0, w - 1);
            __builtin_prefetch(trow + static_cast<std::ptrdiff_t>(ahead) * cs, 0, 3);
            __builtin_prefetch(orow + static_cast<std::ptrdiff_t>(ahead) * cs, 1, 3);
        }
        const int slot = i & (kSlots - 1);
        unroll<NC>([&](auto ch) HOT_LAMBDA {
            constexpr int c = decltype(ch)::value;
            chain_value_spec<K, Fma>(q, cbuf[slot][c], bbuf[slot][c], erow[static_cast<std::ptrdiff_t>(px) * NC + c],
                                     orow[px * cs + c], carry_a[c], carry_b[c]);
        });
    }
}

// Entry points, one per instruction set: the same code, compiled twice.
template <class K, int NC, int R>
void stripe_base(const EdImage& im, ErrorRing& ring, int y0, const Progress* prev, int prev_rows, Progress* mine) {
    stripe_impl<K, NC, R, false>(im, ring, y0, prev, prev_rows, mine);
}
template <class K, int NC, int S>
void serpentine_row_base(const EdImage& im, ErrorRing& ring, int y, int c0) {
    serpentine_row_impl<K, NC, S, false>(im, ring, y, c0);
}
#ifdef COMPDISP_PATTERNS_X86
template <class K, int NC, int R>
[[gnu::target("avx2,fma,bmi,bmi2")]] void stripe_avx2(const EdImage& im, ErrorRing& ring, int y0,
                                                       const Progress* prev, int prev_rows, Progress* mine) {
    stripe_impl<K, NC, R, true>(im, ring, y0, prev, prev_rows, mine);
}
template <class K, int NC, int S>
[[gnu::target("avx2,fma,bmi,bmi2")]] void serpentine_row_avx2(const EdImage& im, ErrorRing& ring, int y, int c0) {
    serpentine_row_impl<K, NC, S, true>(im, ring, y, c0);
}
// The AVX2 forms where core::simd_level() allows them (its avx2 set includes the
// BMI1/BMI2 and FMA these targets use); asked per call, so a test's limit applies.
#ifndef COMPDISP_PATTERNS_LEAN
bool use_avx2() { return core::simd_enabled(core::SimdLevel::avx2); }
#endif
#endif

using StripeFn = void (*)(const EdImage&, ErrorRing&, int, const Progress*, int, Progress*);
using RowFn = void (*)(const EdImage&, ErrorRing&, int, int);

template <class K, int NC, int R>
StripeFn stripe_fn() {
#if defined(COMPDISP_PATTERNS_X86) && !defined(COMPDISP_PATTERNS_LEAN)
    if (use_avx2()) return &stripe_avx2<K, NC, R>;
#endif
    return &stripe_base<K, NC, R>;
}

template <class K, int NC, int S>
RowFn serpentine_row_fn() {
#if defined(COMPDISP_PATTERNS_X86) && !defined(COMPDISP_PATTERNS_LEAN)
    if (use_avx2()) return &serpentine_row_avx2<K, NC, S>;
#endif
    return &serpentine_row_base<K, NC, S>;
}



// Rows per raster stripe: groups of interleaved rows; one row in R crosses
// between threads.
template <int NC>
constexpr int raster_rows() {
    return interleave_rows<NC>() * kStripeGroups;
}

// Raster: stripes of rows claimed in order by the workers; stripe i waits on stripe
// i-1 through its progress counter. Claiming in order means stripe i-1 is always
// running or done, whatever the number of threads OpenMP actually provides.
template <class K, int NC>
void diffuse_raster(const EdImage& im) {
    constexpr int R = raster_rows<NC>();
    struct Item {
        int y0, rows;
    };
    std::vector<Item> items;
    int y = 0;
    for (; y + R <= im.h; y += R) items.push_back({y, R});
    for (; y < im.h; ++y) items.push_back({y, 1});
    // Small images are not worth waking threads for.
    const bool small = static_cast<std::int64_t>(im.w) * im.h * im.c < (std::int64_t{1} << 16);
    const int workers = small ? 1 : std::max(1, std::min<int>(thread_count(), static_cast<int>(items.size())));
    // Rows in flight: at most `workers` consecutive stripes, plus the two rows above
    // them (and more than 4, which selects the reused storage).
    int ring_rows = 8;
    while (ring_rows < (workers + 1) * R + 4) ring_rows *= 2;
    ErrorRing ring(im.w, NC, ring_rows);
    std::vector<Progress> progress(items.size());
    std::atomic<std::size_t> next{0};
    const StripeFn full = stripe_fn<K, NC, R>();
    const StripeFn single = stripe_fn<K, NC, 1>();
    auto worker = [&](std::int64_t) {
        for (;;) {
            const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
            if (i >= items.size()) break;
            const Progress* prev = i > 0 ? &progress[i - 1] : nullptr;
            const int prev_rows = i > 0 ? items[i - 1].rows : 1;
            (items[i].rows == R ? full : single)(im, ring, items[i].y0, prev, prev_rows, &progress[i]);
        }
    };
    if (workers == 1)
        worker(0);
    else
        parallel_for(0, workers, worker);
}

// Serpentine: one sequential chain per channel; channel groups run in parallel.
template <class K, int NC>
void diffuse_serpentine_group(const EdImage& im, int c0) {
    ErrorRing ring(im.w, NC, 4);
    const RowFn fwd = serpentine_row_fn<K, NC, +1>();
    const RowFn bwd = serpentine_row_fn<K, NC, -1>();
    for (int y = 0; y < im.h; ++y) ((y & 1) ? bwd : fwd)(im, ring, y, c0);
}

template <class K>
void diffuse_serpentine(const EdImage& im) {
    const bool small = static_cast<std::int64_t>(im.w) * im.h * im.c < (std::int64_t{1} << 16);
    const int groups = small ? 1 : std::max(1, std::min(thread_count(), im.c));
    std::vector<std::pair<int, int>> g;  // (first channel, count), as even as possible
    for (int k = 0, c = 0; k < groups; ++k) {
        const int n = (im.c - c) / (groups - k);
        g.emplace_back(c, n);
        c += n;
    }
    auto run_group = [&](std::int64_t k) {
        const auto [c0, n] = g[static_cast<std::size_t>(k)];
        switch (n) {
            case 1: diffuse_serpentine_group<K, 1>(im, c0); break;
            case 2: diffuse_serpentine_group<K, 2>(im, c0); break;
            case 3: diffuse_serpentine_group<K, 3>(im, c0); break;
            default: diffuse_serpentine_group<K, 4>(im, c0); break;
        }
    };
    if (g.size() == 1)
        run_group(0);
    else
        parallel_for(0, static_cast<std::int64_t>(g.size()), run_group);
}

// ---------------------------------------------------------------------------------
// Raster order with rows across AVX-512 lanes. A stripe of 16 rows runs as one
// vector chain: at step t, lane r holds value q = t - S·r of row y0 + r (values
// are interleaved channels, q = x·NC + c). Row r receives error from row r-1 at
// values up to q + NC·(largest leftward tap), which lane r-1 finished S - NC·that
// steps earlier; S is the smallest skew for which every such value is done, so
// the 16 rows of a step are independent. Their errors are kept in three short
// histories of step vectors: as computed, shifted up one lane and shifted up two
// lanes (the taps onto the next row and the row after), with the previous
// stripe's last two rows shifted into the free lanes. Every tap is then one load
// and one multiply-add, in the same order as the scalar code, so the codes are
// bit for bit those of the scalar AVX2 path (a test checks this).
//
// Gathers cost about a cycle per element on current x86 cores, more than the
// whole scalar step, so the nearest level is found without them: a cubic per
// octave of the value (coefficients picked by the exponent from 32-entry
// in-register tables) predicts the code to within one, and two comparisons with
// the midpoints around the prediction (256-entry in-register lookups) give the
// exact code; a level table lookup gives its error. The prediction is verified
// when the tables are built (at every midpoint, so the result is exact for
// every value); a level table it cannot cover (more than 256 levels, or levels
// whose inverse the cubics do not follow) uses the scalar path.
#if defined(COMPDISP_PATTERNS_X86) && !defined(COMPDISP_PATTERNS_LEAN)
namespace lanes {

constexpr int kLanes = 16;
constexpr int kHist = 64;     // steps of error history kept (a power of two)
constexpr int kOctaves = 32;  // octaves of the value the code prediction covers
constexpr int kMaxLevels = 256;

// The lane kernel needs the avx512 level plus VBMI (its byte permutes).
bool cpu_has_avx512() {
    return core::cpu_simd_level() >= core::SimdLevel::avx512 && core::cpu_has(core::CpuFeature::avx512vbmi);
}
// The level allows it now (COMPDISP_NO_AVX512 or a test's limit select the scalar AVX2 path).
bool use_avx512() { return cpu_has_avx512() && core::simd_enabled(core::SimdLevel::avx512); }

// The code prediction and the tables the vector quantizer looks up.
struct FastQuantizer {
    bool ok = false;
    bool one_compare = false;  // a quadratic within a half: b = j0 + (v > mid[j0]); else a cubic within one
    int levels = 0;
    int exp_base = 0;  // octave index = exponent - exp_base
    float vmin = 0, vmax = 0;
    alignas(64) float mid_lo[kMaxLevels] = {};  // mid[j - 1] (-inf for j = 0)
    alignas(64) float mid_hi[kMaxLevels] = {};  // mid[j] (+inf for the last code)
    alignas(64) float level[kMaxLevels] = {};
    alignas(64) float coef[4][kOctaves] = {};  // cubic in the mantissa m in [1, 2), per octave

    // The scalar twin of the vector prediction (same operations, same rounding).
    int predict(float v) const {
        const float c = std::min(std::max(v, vmin), vmax);
        const int e = std::ilogb(c);
        const int o = e - exp_base;
        const float m = std::ldexp(c, -e);
        const float u = std::fma(std::fma(std::fma(coef[3][o], m, coef[2][o]), m, coef[1][o]), m, coef[0][o]);
        const int j = static_cast<int>(u);  // truncation, as cvttps
        return std::clamp(j, 0, levels - 1);
    }

    explicit FastQuantizer(const Quantizer& q) {
        const int nl = static_cast<int>(q.level.size());
        if (nl > kMaxLevels || nl < 2) return;
        levels = nl;
        vmax = q.level.back();
        const int e_top = std::ilogb(vmax);
        exp_base = e_top - (kOctaves - 1);
        if (exp_base < -125 || e_top > 126) return;  // the kernel reads exponents from normal floats' bits
        vmin = std::ldexp(1.0f, exp_base);
        if (!(q.mid[0] >= vmin)) return;  // codes below the covered range
        const float inf = std::numeric_limits<float>::infinity();
        for (int j = 0; j < nl; ++j) {
            level[j] = q.level[static_cast<std::size_t>(j)];
            mid_lo[j] = j == 0 ? -inf : q.mid[static_cast<std::size_t>(j - 1)];
            mid_hi[j] = j == nl - 1 ? inf : q.mid[static_cast<std::size_t>(j)];
        }
        // Smooth responses (gamma, sRGB, PQ; measured ones with steps off by up to
        // ~20%) take a quadratic within half a code: one comparison. Rougher ones a
        // cubic within one code: two comparisons. (A cubic within half a code was
        // never needed where a quadratic was not enough.)
        fit(q, -0.5, 2);
        one_compare = verify(q, 0, 1);
        if (!one_compare) {
            fit(q, 0.0, 3);
            ok = verify(q, -1, 1);
        } else {
            ok = true;
        }
    }

    // Fits per-octave polynomials of `degree` (2 or 3) to the code curve shifted by `offset`.
    void fit(const Quantizer& q, double offset, int degree) {
        const int n = degree + 1;  // unknowns
        const int nl = levels;
        // The function fitted: the code as a piecewise-linear function of the value
        // through (mid_j, j + 1), so that its integer part is the nearest code.
        auto code_curve = [&](double v) {
            const auto& md = q.mid;
            if (v <= md[0]) return std::max(0.0, v / md[0]) + offset;
            const auto it = std::upper_bound(md.begin(), md.end(), static_cast<float>(v));
            const auto j = static_cast<std::size_t>(it - md.begin());  // md[j-1] < v <= md[j]
            if (j >= md.size()) return static_cast<double>(nl) - 0.5 + offset;
            const double a = md[j - 1], b = md[j];
            return static_cast<double>(j) + (b > a ? (v - a) / (b - a) : 0.0) + offset;
        };
        for (int o = 0; o < kOctaves; ++o) {
            const double lo = std::ldexp(1.0, exp_base + o);
            const double hi = std::min(2.0 * lo, static_cast<double>(vmax));
            // Least squares over samples of the octave, in the mantissa m = v / lo.
            double ata[4][4] = {}, atb[4] = {};
            constexpr int kSamples = 256;
            for (int i = 0; i <= kSamples; ++i) {
                const double v = lo + (hi - lo) * i / kSamples;
                const double m = v / lo, g = code_curve(v);
                const double p[4] = {1.0, m, m * m, m * m * m};
                for (int r = 0; r < 4; ++r) {
                    atb[r] += p[r] * g;
                    for (int c = 0; c < 4; ++c) ata[r][c] += p[r] * p[c];
                }
            }
            double x[4] = {};
            if (hi - lo < 1e-12 * lo) {  // the top octave holds only vmax
                x[0] = code_curve(hi);
            } else {
                for (int r = 0; r < n; ++r) ata[r][r] += 1e-12;  // regularize (near-constant octaves)
                for (int c = 0; c < n; ++c) {  // Gaussian elimination with partial pivoting
                    int piv = c;
                    for (int r = c + 1; r < n; ++r)
                        if (std::abs(ata[r][c]) > std::abs(ata[piv][c])) piv = r;
                    std::swap(ata[c], ata[piv]);
                    std::swap(atb[c], atb[piv]);
                    for (int r = c + 1; r < n; ++r) {
                        const double f = ata[r][c] / ata[c][c];
                        for (int k = c; k < n; ++k) ata[r][k] -= f * ata[c][k];
                        atb[r] -= f * atb[c];
                    }
                }
                for (int r = n - 1; r >= 0; --r) {
                    double sum = atb[r];
                    for (int k = r + 1; k < n; ++k) sum -= ata[r][k] * x[k];
                    x[r] = sum / ata[r][r];
                }
            }
            for (int k = 0; k < 4; ++k) coef[k][o] = static_cast<float>(x[k]);
        }
    }

    // The prediction j0 must leave the nearest code b in [j0 + below, j0 + above]
    // for every value. Within an octave the prediction must be non-decreasing (checked
    // densely with a margin); then b is constant between midpoints and the
    // prediction monotone, so checking both sides of every midpoint and the
    // octave ends covers every value.
    bool verify(const Quantizer& q, int below, int above) const {
        auto covers = [&](float v) {
            const int b = static_cast<int>(q.nearest(std::min(std::max(v, vmin), vmax)));
            const int j0 = predict(v);
            return b >= j0 + below && b <= j0 + above;
        };
        if (!covers(vmin) || !covers(-1.0f) || !covers(vmax) || !covers(2.0f * vmax)) return false;
        if (q.nearest(vmin) != 0) return false;  // values below vmin all have code 0
        for (int o = 0; o < kOctaves; ++o) {
            const float lo = std::ldexp(1.0f, exp_base + o);
            if (lo > vmax) break;
            const float top = std::min(std::nextafter(2.0f * lo, 0.0f), vmax);
            if (!covers(lo) || !covers(top)) return false;
            float prev = -std::numeric_limits<float>::infinity();
            constexpr int kDense = 4096;
            for (int i = 0; i <= kDense; ++i) {
                const float v = std::min(lo + (top - lo) * static_cast<float>(i) / kDense, top);
                const float m = std::ldexp(v, -std::ilogb(v));
                const float u = std::fma(std::fma(std::fma(coef[3][o], m, coef[2][o]), m, coef[1][o]), m, coef[0][o]);
                if (u < prev - 1e-3f) return false;
                // The vector kernel uses trunc(u) as a table index without clamping it.
                if (!(u > -0.99f && u < static_cast<float>(levels) - 0.01f)) return false;
                prev = u;
            }
        }
        for (std::size_t j = 0; j < q.mid.size(); ++j) {
            const float m = q.mid[j];
            if (m < vmin || m > vmax) continue;
            if (!covers(m) || !covers(std::nextafter(m, std::numeric_limits<float>::infinity()))) return false;
        }
        return true;
    }
};

// A row of errors with zero padding on both sides: the previous stripe's last rows.
struct BoundaryRow {
    std::vector<float> data;
    int front = 0;
    float* at(int q) { return data.data() + front + q; }
    const float* at(int q) const { return data.data() + front + q; }
};

struct StripeIo {
    const BoundaryRow* above1 = nullptr;  // row y0 - 1 (zeros for the first stripe)
    const BoundaryRow* above2 = nullptr;  // row y0 - 2
    BoundaryRow* last1 = nullptr;         // row y0 + 15, for the next stripe (null for the last)
    BoundaryRow* last2 = nullptr;         // row y0 + 14
    const Progress* prev = nullptr;
    int prev_steps = 0;
    Progress* mine = nullptr;
};

template <class K, int DY>
constexpr int max_left_tap() {  // largest -dx among the taps onto row y + DY (0 if none)
    int m = 0;
    for (const TapI& t : K::taps)
        if (t.dy == DY) m = std::max(m, -t.dx);
    return m;
}
template <class K>
constexpr bool has_row2() {
    for (const TapI& t : K::taps)
        if (t.dy == 2) return true;
    return false;
}
// The skew: row r-1 must be past the values row r reads from it, and by at least
// NC steps, so that those errors are as old as the same-row error (NC steps):
// then the NC channel chains of a lane are independent and run interleaved.
template <class K, int NC>
constexpr int skew() {
    const int s1 = NC * max_left_tap<K, 1>() + NC;
    const int s2 = (NC * max_left_tap<K, 2>() + NC + 1) / 2;  // row r needs row r-2, two skews back
    return std::max(s1, s2);
}
template <class K, int NC>
constexpr int steps_of(int w) {
    const int total = w * NC + (kLanes - 1) * skew<K, NC>();
    return (total + kLanes - 1) / kLanes * kLanes;
}

// The stripe kernel and the lambdas in it are AVX-512 code: a target pragma,
// because a lambda does not inherit its enclosing function's target attribute.
// Only functions defined in this region are affected; the dispatcher is not.
#pragma GCC push_options
#pragma GCC target("avx512f,avx512bw,avx512vl,avx512dq,avx512vbmi,avx2,fma,bmi2")
// GCC 12's AVX-512 headers start some intrinsics from _mm512_undefined_ps(),
// which -Wmaybe-uninitialized reports once they are inlined here.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"

template <int N, class F>
[[gnu::always_inline]] inline void unroll512(F&& f) {
    [&]<int... I>(std::integer_sequence<int, I...>) HOT_LAMBDA { (f(std::integral_constant<int, I>{}), ...); }(
        std::make_integer_sequence<int, N>{});
}

[[gnu::always_inline]] inline void transpose16(__m512 (&r)[16]) {
    __m512 t[16], u[16];
    for (int i = 0; i < 16; i += 2) {
        t[i] = _mm512_unpacklo_ps(r[i], r[i + 1]);
        t[i + 1] = _mm512_unpackhi_ps(r[i], r[i + 1]);
    }
    for (int i = 0; i < 16; i += 4) {  // u[i + c] holds column 4j + c of rows i..i+3 in 128-bit lane j
        u[i] = _mm512_shuffle_ps(t[i], t[i + 2], 0x44);
        u[i + 1] = _mm512_shuffle_ps(t[i], t[i + 2], 0xEE);
        u[i + 2] = _mm512_shuffle_ps(t[i + 1], t[i + 3], 0x44);
        u[i + 3] = _mm512_shuffle_ps(t[i + 1], t[i + 3], 0xEE);
    }
    for (int h = 0; h < 16; h += 8)
        for (int c = 0; c < 4; ++c) {
            t[h + c] = _mm512_shuffle_f32x4(u[h + c], u[h + 4 + c], 0x88);      // columns c, 8 + c
            t[h + 4 + c] = _mm512_shuffle_f32x4(u[h + c], u[h + 4 + c], 0xDD);  // columns 4 + c, 12 + c
        }
    for (int c = 0; c < 8; ++c) {
        r[c] = _mm512_shuffle_f32x4(t[c], t[8 + c], 0x88);
        r[8 + c] = _mm512_shuffle_f32x4(t[c], t[8 + c], 0xDD);
    }
}

// table[idx] for idx in [0, 256): eight two-register permutes and a blend tree.
struct LutMasks {
    __mmask16 b5, b6, b7;
};
[[gnu::always_inline]] inline LutMasks lut_masks(__m512i idx) {
    return {_mm512_test_epi32_mask(idx, _mm512_set1_epi32(32)), _mm512_test_epi32_mask(idx, _mm512_set1_epi32(64)),
            _mm512_test_epi32_mask(idx, _mm512_set1_epi32(128))};
}
[[gnu::always_inline]] inline __m512 lut256(const float* table, __m512i idx, LutMasks m) {
    __m512 r[8];
    for (int k = 0; k < 8; ++k)
        r[k] = _mm512_permutex2var_ps(_mm512_load_ps(table + 32 * k), idx, _mm512_load_ps(table + 32 * k + 16));
    for (int k = 0; k < 8; k += 2) r[k] = _mm512_mask_blend_ps(m.b5, r[k], r[k + 1]);
    r[0] = _mm512_mask_blend_ps(m.b6, r[0], r[2]);
    r[4] = _mm512_mask_blend_ps(m.b6, r[4], r[6]);
    return _mm512_mask_blend_ps(m.b7, r[0], r[4]);
}
[[gnu::always_inline]] inline __m512 lut32(const float* table, __m512i idx) {
    return _mm512_permutex2var_ps(_mm512_load_ps(table), idx, _mm512_load_ps(table + 16));
}

template <class K, int NC, bool kOneCompare>
void stripe(const EdImage& im, const FastQuantizer& fq, int y0, int rows, const StripeIo& io) {
    constexpr int S = skew<K, NC>();
    constexpr bool kRow2 = has_row2<K>();
    constexpr float inv = 1.0f / static_cast<float>(K::den);
    constexpr float w1 = same_row_weight<K>(1), w2 = same_row_weight<K>(2);
    constexpr auto taps = kTapsBelow<K>;
    static_assert(2 * S + 2 * NC < kHist, "history too short for the kernel");
    const int L = im.w * NC;
    const int nsteps = steps_of<K, NC>(im.w);

    const float* trow[kLanes];
    std::uint16_t* orow[kLanes];
    alignas(64) int first[kLanes], last[kLanes];  // lane r is active for steps [first, last)
    for (int r = 0; r < kLanes; ++r) {
        const bool valid = r < rows;
        const int y = y0 + (valid ? r : 0);
        trow[r] = im.target + static_cast<std::size_t>(y) * static_cast<std::size_t>(L);
        orow[r] = im.out + static_cast<std::size_t>(y) * static_cast<std::size_t>(L);
        first[r] = valid ? S * r : 0;
        last[r] = valid ? S * r + L : 0;
    }
    const __m512i vfirst = _mm512_load_si512(first), vlast = _mm512_load_si512(last);
    const __m512i shift1 = _mm512_setr_epi32(0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14);
    const __m512i shift2 = _mm512_setr_epi32(0, 0, 0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13);
    const __m512 vtlo = _mm512_set1_ps(im.tlo), vthi = _mm512_set1_ps(im.thi);
    const __m512 vmin = _mm512_set1_ps(fq.vmin), vmax = _mm512_set1_ps(fq.vmax);
    const __m512i vexp_base = _mm512_set1_epi32(fq.exp_base + 127);  // biased
    const __m512i vmant_mask = _mm512_set1_epi32(0x007FFFFF), vone_bits = _mm512_set1_epi32(0x3F800000);
    const __m512i one = _mm512_set1_epi32(1);

    alignas(64) float hist0[kHist][kLanes] = {};  // errors as computed
    alignas(64) float hist1[kHist][kLanes] = {};  // lane r: row r-1's error (lane 0: row y0-1)
    alignas(64) float hist2[kHist][kLanes] = {};  // lane r: row r-2's error (lanes 0, 1: rows y0-2, y0-1)
    int known = 0;

    // The byte transpose: byte 16 i + k of rows 4j..4j+3 (row 4j + i, step k) is
    // byte 16 (k % 4) + 4j + i of cq[k / 4]; bit 6 of an index picks the second
    // register of a pair (cq[1] for steps 4..7, cq[3] for 12..15).
    __m512i byte_transpose[4];
    for (int j = 0; j < 4; ++j) {
        alignas(64) std::uint8_t idx[64];
        for (int p = 0; p < 64; ++p) {
            const int i = p / 16, k = p % 16;
            idx[p] = static_cast<std::uint8_t>(((k / 4) & 1) * 64 + 16 * (k % 4) + 4 * j + i);
        }
        byte_transpose[j] = _mm512_load_si512(idx);
    }
    constexpr __mmask64 steps_8_to_15 = 0xFF00FF00FF00FF00ull;

    // One block of 16 steps. Interior blocks (every lane inside its row for all
    // 16 steps, the bulk of a 4K row) take plain loads and stores and skip the
    // per-lane masks; the edge blocks handle rows' starts and ends.
    auto block = [&](const int t0, auto interior_tag) HOT_LAMBDA {
        constexpr bool kInterior = decltype(interior_tag)::value;
        // Targets of the 16 lanes for these 16 steps: lane r reads values
        // [t0 - S r, t0 - S r + 16) of its row; transposed into step vectors.
        __m512 tin[kLanes];
        for (int r = 0; r < kLanes; ++r) {
            const int q0 = t0 - S * r;
            if constexpr (kInterior) {
                tin[r] = _mm512_loadu_ps(trow[r] + q0);
                _mm_prefetch(reinterpret_cast<const char*>(trow[r] + q0 + 512), _MM_HINT_T0);
                continue;
            }
            if (r >= rows || q0 >= L || q0 + kLanes <= 0) {
                tin[r] = _mm512_setzero_ps();
                continue;
            }
            const int lo = std::max(0, -q0), hi = std::min(kLanes, L - q0);  // valid k in [lo, hi)
            const auto mask = static_cast<__mmask16>(((1u << hi) - 1u) & ~((1u << lo) - 1u));
            if (q0 >= 0) {
                tin[r] = _mm512_maskz_loadu_ps(mask, trow[r] + q0);
                _mm_prefetch(reinterpret_cast<const char*>(trow[r] + q0 + 512), _MM_HINT_T0);
            } else {
                tin[r] = _mm512_maskz_expandloadu_ps(mask, trow[r]);  // lanes lo.. take row values 0..
            }
        }
        transpose16(tin);

        alignas(64) std::uint8_t codes[kLanes][kLanes];  // [step][lane]: codes fit a byte (<= 256 levels)
        for (int k = 0; k < kLanes; ++k) {
            const int t = t0 + k;
            // The scalar pre-pass: the clamped target plus the taps from the rows above.
            __m512 in = _mm512_min_ps(_mm512_max_ps(tin[k], vtlo), vthi);  // NaN -> tlo
            unroll512<static_cast<int>(taps.size())>([&](auto ti) HOT_LAMBDA {
                constexpr TapI tap = taps[ti.value];
                const __m512 wt = _mm512_set1_ps(static_cast<float>(tap.num) * inv);
                const float* h = (tap.dy == 1 ? hist1 : hist2)[(t - tap.dy * S - tap.dx * NC) & (kHist - 1)];
                in = _mm512_fmadd_ps(wt, _mm512_load_ps(h), in);
            });
            // The carried same-row error, as the scalar chain forms it.
            const __m512 e1 = _mm512_load_ps(hist0[(t - NC) & (kHist - 1)]);
            __m512 a;
            if constexpr (w2 != 0.0f)
                a = _mm512_fmadd_ps(_mm512_set1_ps(w1), e1,
                                    _mm512_mul_ps(_mm512_set1_ps(w2), _mm512_load_ps(hist0[(t - 2 * NC) & (kHist - 1)])));
            else
                a = _mm512_mul_ps(_mm512_set1_ps(w1), e1);
            const __m512 v = _mm512_add_ps(in, a);

            // Nearest level: predict (within half a code or one), then compare with one or two midpoints.
            // The tables come from memory at every step: vpermt2ps overwrites its first
            // table operand, so a table kept in a register costs a register copy (an
            // FP-pipe slot) per permute, a load does not. The empty asm hides that the
            // pointer is the same each step, so the compiler cannot hoist the loads.
            // Measured: ~9% less time per step (FS, one thread). Kernels with many taps
            // (Jarvis-Judice-Ninke, Stucki: ten onto the rows below) are load-bound
            // instead and keep the compiler's choice (5% slower with the loads).
            const FastQuantizer* tq = &fq;
            if constexpr (taps.size() <= 4) asm("" : "+r"(tq));
            const __m512 c = _mm512_min_ps(_mm512_max_ps(v, vmin), vmax);
            // c is a positive normal float: its exponent and mantissa straight from the bits.
            const __m512i cbits = _mm512_castps_si512(c);
            const __m512i oct = _mm512_sub_epi32(_mm512_srli_epi32(cbits, 23), vexp_base);
            const __m512 m = _mm512_castsi512_ps(_mm512_ternarylogic_epi32(cbits, vmant_mask, vone_bits, 0xEA));  // (A & B) | C
            __m512 u;
            if constexpr (kOneCompare)  // a quadratic: coef[3] is zero
                u = lut32(tq->coef[2], oct);
            else
                u = _mm512_fmadd_ps(lut32(tq->coef[3], oct), m, lut32(tq->coef[2], oct));
            u = _mm512_fmadd_ps(u, m, lut32(tq->coef[1], oct));
            u = _mm512_fmadd_ps(u, m, lut32(tq->coef[0], oct));
            // trunc(u) is within [0, levels - 1] for every value (verified with the tables).
            const __m512i j0 = _mm512_cvttps_epi32(u);
            const LutMasks mj = lut_masks(j0);
            const __mmask16 above_hi = _mm512_cmp_ps_mask(v, lut256(tq->mid_hi, j0, mj), _CMP_GT_OQ);
            __m512i b = j0;
            if constexpr (!kOneCompare) {
                const __mmask16 above_lo = _mm512_cmp_ps_mask(v, lut256(tq->mid_lo, j0, mj), _CMP_GT_OQ);
                b = _mm512_mask_sub_epi32(b, ~above_lo, b, one);
            }
            b = _mm512_mask_add_epi32(b, above_hi, b, one);
            __m512 e = _mm512_sub_ps(v, lut256(tq->level, b, lut_masks(b)));
            if constexpr (!kInterior) {  // lanes outside their row keep zero error (the image's border)
                const __m512i vt = _mm512_set1_epi32(t);
                const __mmask16 active = _mm512_cmple_epi32_mask(vfirst, vt) & _mm512_cmpgt_epi32_mask(vlast, vt);
                e = _mm512_maskz_mov_ps(active, e);
            }
            _mm512_store_ps(hist0[t & (kHist - 1)], e);
            const __m512 s1 = _mm512_mask_mov_ps(_mm512_permutexvar_ps(shift1, e), 0x1,
                                                 _mm512_set1_ps(*io.above1->at(t + S)));
            _mm512_store_ps(hist1[t & (kHist - 1)], s1);
            if constexpr (kRow2) {
                __m512 s2 = _mm512_permutexvar_ps(shift2, e);
                s2 = _mm512_mask_mov_ps(s2, 0x1, _mm512_set1_ps(*io.above2->at(t + 2 * S)));
                s2 = _mm512_mask_mov_ps(s2, 0x2, _mm512_set1_ps(*io.above1->at(t + S)));
                _mm512_store_ps(hist2[t & (kHist - 1)], s2);
            }
            _mm_store_si128(reinterpret_cast<__m128i*>(codes[k]), _mm512_cvtepi32_epi8(b));
        }

        // Codes back to rows: a 16 x 16 byte transpose. cq[j] holds steps 4j..4j+3
        // (16 lanes each); row r's 16 codes gather from all four, two at a time.
        __m512i cq[4];
        for (int j = 0; j < 4; ++j) cq[j] = _mm512_load_si512(codes[4 * j]);
        alignas(64) std::uint8_t row_bytes[kLanes][kLanes];  // [lane][step]
        for (int j = 0; j < 4; ++j) {  // rows 4j..4j+3, 16 steps each
            const __m512i lo = _mm512_permutex2var_epi8(cq[0], byte_transpose[j], cq[1]);  // steps 0..7
            const __m512i hi = _mm512_permutex2var_epi8(cq[2], byte_transpose[j], cq[3]);  // steps 8..15
            _mm512_store_si512(row_bytes[4 * j], _mm512_mask_blend_epi8(steps_8_to_15, lo, hi));
        }
        for (int r = 0; r < rows; ++r) {
            const int q0 = t0 - S * r;
            const __m128i row_codes = _mm_load_si128(reinterpret_cast<const __m128i*>(row_bytes[r]));
            if constexpr (kInterior) {
                _mm256_storeu_si256(reinterpret_cast<__m256i*>(orow[r] + q0), _mm256_cvtepu8_epi16(row_codes));
                continue;
            }
            if (q0 >= L || q0 + kLanes <= 0) continue;
            const int lo = std::max(0, -q0), hi = std::min(kLanes, L - q0);
            const auto mask = static_cast<__mmask16>(((1u << hi) - 1u) & ~((1u << lo) - 1u));
            __m512i ci = _mm512_cvtepu8_epi32(row_codes);
            if (q0 >= 0) {
                _mm256_mask_storeu_epi16(orow[r] + q0, mask, _mm512_cvtepi32_epi16(ci));
            } else {  // move the valid lanes to the front, store them at the row start
                ci = _mm512_maskz_compress_epi32(mask, ci);
                _mm256_mask_storeu_epi16(orow[r], static_cast<__mmask16>((1u << (hi - lo)) - 1u),
                                         _mm512_cvtepi32_epi16(ci));
            }
        }
        // The stripe's last two rows, for the next stripe.
        if (io.last1) {
            for (int k = 0; k < kLanes; ++k) {
                const int t = t0 + k;
                const float* h = hist0[t & (kHist - 1)];
                const int q15 = t - S * (kLanes - 1), q14 = t - S * (kLanes - 2);
                if (kInterior || (q15 >= 0 && q15 < L)) *io.last1->at(q15) = h[kLanes - 1];
                if (kInterior || (q14 >= 0 && q14 < L)) *io.last2->at(q14) = h[kLanes - 2];
            }
        }
    };

    // Blocks whose 16 steps keep every lane inside its row: t0 >= first_interior (lane 15 has
    // started) and t0 + 16 <= L (lane 0 has not ended).
    const int first_interior = (S * (kLanes - 1) + kLanes - 1) / kLanes * kLanes;
    const bool full = rows == kLanes;
    for (int t0 = 0; t0 < nsteps; t0 += kLanes) {
        if (io.prev) {  // rows above: values up to t0 + 15 + 2S of the previous stripe's last rows
            const int need = std::min(t0 + kLanes + kLanes * S + 2 * kLanes, io.prev_steps);
            if (known < need) known = wait_for(*io.prev, need);
        }
        if (t0 == 0) {
            // Steps before the first one: lanes 0 and 1 still read the rows above
            // through them (values 0 .. 2S of those rows), so put them in.
            for (int t = -kHist; t < 0; ++t) {
                hist1[t & (kHist - 1)][0] = *io.above1->at(t + S);
                hist2[t & (kHist - 1)][0] = *io.above2->at(t + 2 * S);
                hist2[t & (kHist - 1)][1] = *io.above1->at(t + S);
            }
        }
        if (full && t0 >= first_interior && t0 + kLanes <= L)
            block(t0, std::true_type{});
        else
            block(t0, std::false_type{});
        if (io.mine) io.mine->steps.store(t0 + kLanes, std::memory_order_release);
    }
}

#pragma GCC diagnostic pop
#pragma GCC pop_options

// Stripes of 16 rows claimed in order by the workers; stripe i reads stripe
// i-1's last rows as they are published. Boundary rows live in a ring of
// workers + 2 pairs: stripe i + workers + 2 can only start once stripe i + 2 has
// finished, and by then stripe i + 1 has read all of stripe i's rows.
template <class K, int NC>
void diffuse(const EdImage& im, const FastQuantizer& fq) {
    const int nstripes = (im.h + kLanes - 1) / kLanes;
    const int steps = steps_of<K, NC>(im.w);
    const bool small = static_cast<std::int64_t>(im.w) * im.h * im.c < (std::int64_t{1} << 16);
    const int workers = small ? 1 : std::max(1, std::min(thread_count(), nstripes));
    // Boundary rows are read at values -kHist .. steps + 2 S.
    const int front = kHist + 2 * NC + 2 * skew<K, NC>() + kLanes;
    auto make_row = [&] {
        BoundaryRow b;
        b.data.assign(static_cast<std::size_t>(front + steps + 2 * skew<K, NC>() + 2 * kLanes), 0.0f);
        b.front = front;
        return b;
    };
    const BoundaryRow zero = make_row();
    const auto nbuf = static_cast<std::size_t>(workers + 2);
    std::vector<BoundaryRow> last1(nbuf), last2(nbuf);
    for (std::size_t i = 0; i < nbuf; ++i) last1[i] = make_row(), last2[i] = make_row();
    std::vector<Progress> progress(static_cast<std::size_t>(nstripes));
    std::atomic<int> next{0};
    auto worker = [&](std::int64_t) {
        for (;;) {
            const int i = next.fetch_add(1, std::memory_order_relaxed);
            if (i >= nstripes) break;
            StripeIo io;
            const auto mine = static_cast<std::size_t>(i) % nbuf, prev = (static_cast<std::size_t>(i) + nbuf - 1) % nbuf;
            io.above1 = i > 0 ? &last1[prev] : &zero;
            io.above2 = i > 0 ? &last2[prev] : &zero;
            if (i + 1 < nstripes) io.last1 = &last1[mine], io.last2 = &last2[mine];
            io.prev = i > 0 ? &progress[static_cast<std::size_t>(i - 1)] : nullptr;
            io.prev_steps = steps;
            io.mine = &progress[static_cast<std::size_t>(i)];
            const int rows = std::min(kLanes, im.h - i * kLanes);
            if (fq.one_compare)
                stripe<K, NC, true>(im, fq, i * kLanes, rows, io);
            else
                stripe<K, NC, false>(im, fq, i * kLanes, rows, io);
        }
    };
    if (workers == 1)
        worker(0);
    else
        parallel_for(0, workers, worker);
}

}  // namespace lanes
#endif

#if defined(COMPDISP_PATTERNS_X86) && !defined(COMPDISP_PATTERNS_LEAN)
#define COMPDISP_ED_LANES 1
#endif

// The quantizers of one set of levels. Built once and kept: a video calls
// error_diffuse every frame with the same panel levels, and fitting and verifying
// the lane kernel's prediction takes ~3 ms on one core, a tenth of a 4K frame.
struct Quantizers {
    std::vector<float> levels;
    Quantizer q;
#ifdef COMPDISP_ED_LANES
    std::optional<lanes::FastQuantizer> fast;  // where the CPU has AVX-512 and the prediction verifies
#endif
    explicit Quantizers(std::span<const float> lv) : levels(lv.begin(), lv.end()), q(lv) {
#ifdef COMPDISP_ED_LANES
        if (lanes::cpu_has_avx512()) {
            fast.emplace(q);
            if (!fast->ok) fast.reset();
        }
#endif
    }
};

// The few most recently used level sets (a process drives one or two panels).
std::shared_ptr<const Quantizers> quantizers_for(std::span<const float> levels) {
    constexpr std::size_t kKept = 4;
    static std::mutex mutex;
    static std::vector<std::shared_ptr<const Quantizers>> recent;  // most recent first
    const std::lock_guard lock(mutex);
    for (std::size_t i = 0; i < recent.size(); ++i) {
        if (std::ranges::equal(recent[i]->levels, levels)) {
            std::rotate(recent.begin(), recent.begin() + static_cast<std::ptrdiff_t>(i),
                        recent.begin() + static_cast<std::ptrdiff_t>(i) + 1);
            return recent.front();
        }
    }
    recent.insert(recent.begin(), std::make_shared<const Quantizers>(levels));
    if (recent.size() > kKept) recent.pop_back();
    return recent.front();
}

template <class K>
void diffuse_with(const EdImage& im, const Quantizers& qs, bool serpentine) {
    if (serpentine) {
        diffuse_serpentine<K>(im);
        return;
    }
#ifdef COMPDISP_ED_LANES
    // The AVX-512 lane kernel reproduces the AVX2 scalar path bit for bit, so it
    // is used only where that path would run (COMPDISP_NO_AVX512 forces the latter).
    if (use_avx2() && lanes::use_avx512() && qs.fast) {
        switch (im.c) {
            case 1: lanes::diffuse<K, 1>(im, *qs.fast); break;
            case 3: lanes::diffuse<K, 3>(im, *qs.fast); break;
            default: lanes::diffuse<K, 4>(im, *qs.fast); break;
        }
        return;
    }
#else
    (void)qs;
#endif
    switch (im.c) {
        case 1: diffuse_raster<K, 1>(im); break;
        case 3: diffuse_raster<K, 3>(im); break;
        default: diffuse_raster<K, 4>(im); break;
    }
}

void validate_levels(std::span<const float> levels) {
    bool ok = levels.size() >= 2 && std::isfinite(levels.front()) && levels.front() >= 0.0f;
    for (std::size_t i = 1; ok && i < levels.size(); ++i)
        ok = std::isfinite(levels[i]) && levels[i] >= levels[i - 1];
    ok = ok && levels.back() > levels.front();
    if (!ok)
        throw_user_error("", "levels", "ascending finite levels with levels.front() >= 0 and levels.back() > levels.front()",
                         fmt::format("{} levels from {} to {}", levels.size(), levels.empty() ? 0.0f : levels.front(),
                                     levels.empty() ? 0.0f : levels.back()),
                         "error diffusion needs the panel's levels in ascending order");
}

}  // namespace

std::vector<std::string> diffusion_kernel_names() {
    return {"floyd-steinberg", "sierra-lite", "jarvis-judice-ninke", "stucki", "atkinson"};
}

DiffusionKernel diffusion_kernel_from_name(const std::string& name) {
    static const std::pair<const char*, DiffusionKernel> table[] = {
        {"floyd-steinberg", DiffusionKernel::floyd_steinberg},
        {"sierra-lite", DiffusionKernel::sierra_lite},
        {"jarvis-judice-ninke", DiffusionKernel::jarvis_judice_ninke},
        {"stucki", DiffusionKernel::stucki},
        {"atkinson", DiffusionKernel::atkinson}};
    for (const auto& [n, k] : table)
        if (name == n) return k;
    throw_user_error("", "kernel", "floyd-steinberg, sierra-lite, jarvis-judice-ninke, stucki, atkinson", name,
                     "unknown error-diffusion kernel");
}

std::vector<DiffusionTap> diffusion_kernel_taps(DiffusionKernel kernel) {
    switch (kernel) {
        case DiffusionKernel::floyd_steinberg: return taps_of<FloydSteinberg>();
        case DiffusionKernel::sierra_lite: return taps_of<SierraLite>();
        case DiffusionKernel::jarvis_judice_ninke: return taps_of<JarvisJudiceNinke>();
        case DiffusionKernel::stucki: return taps_of<Stucki>();
        case DiffusionKernel::atkinson: return taps_of<Atkinson>();
    }
    CD_ASSERT(false, "unknown diffusion kernel {}", static_cast<int>(kernel));
    return {};
}

std::string error_diffusion_path(std::span<const float> levels, bool serpentine) {
    validate_levels(levels);
#if defined(COMPDISP_PATTERNS_X86) && !defined(COMPDISP_PATTERNS_LEAN)
    if (!use_avx2()) return "baseline";
    if (!serpentine && lanes::use_avx512()) {
        const auto qs = quantizers_for(levels);
        if (qs->fast) return qs->fast->one_compare ? "avx512-lanes" : "avx512-lanes-2cmp";
    }
    return "avx2";
#else
    (void)serpentine;
    return "baseline";
#endif
}

void error_diffuse(const Image& target, std::span<const float> levels, const ErrorDiffusionParams& params,
                   CodeImage& out) {
    validate_levels(levels);
    if (out.value_count() == 0 && target.value_count() != 0 && std::has_single_bit(levels.size()) &&
        levels.size() <= 65536)
        out = CodeImage(target.width(), target.height(), target.channels(), std::countr_zero(levels.size()));
    CD_ASSERT(out.width() == target.width() && out.height() == target.height() && out.channels() == target.channels(),
              "error_diffuse: output {}x{}x{} for target {}x{}x{}", out.width(), out.height(), out.channels(),
              target.width(), target.height(), target.channels());
    CD_ASSERT(out.bits() >= 1 && out.bits() <= 16 && (std::size_t{1} << out.bits()) == levels.size(),
              "error_diffuse: {} levels for a {}-bit output", levels.size(), out.bits());
    if (target.value_count() == 0) return;
    CD_ASSERT(target.channels() == 1 || target.channels() == 3 || target.channels() == 4, "{} channels",
              target.channels());

    const auto qs = quantizers_for(levels);
    EdImage im;
    im.w = target.width();
    im.h = target.height();
    im.c = target.channels();
    im.target = target.data();
    im.out = out.data();
    im.q = &qs->q;
    im.tlo = levels.front();
    im.thi = levels.back();
    switch (params.kernel) {
        case DiffusionKernel::floyd_steinberg: diffuse_with<FloydSteinberg>(im, *qs, params.serpentine); break;
        case DiffusionKernel::sierra_lite: diffuse_with<SierraLite>(im, *qs, params.serpentine); break;
        case DiffusionKernel::jarvis_judice_ninke: diffuse_with<JarvisJudiceNinke>(im, *qs, params.serpentine); break;
        case DiffusionKernel::stucki: diffuse_with<Stucki>(im, *qs, params.serpentine); break;
        case DiffusionKernel::atkinson: diffuse_with<Atkinson>(im, *qs, params.serpentine); break;
    }
}
}  // namespace compdisp::bitdepth
