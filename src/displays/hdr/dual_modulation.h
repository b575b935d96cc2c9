// Dual modulation, generate and simulate (docs/hdr.md):
//   target Y (cd/m²) -> LED drive values (one of the methods, on the solver grid)
//   -> backlight B = sum_i led_i PSF(x - x_i) (simulation grid, upsampled)
//   -> LCD T = clamp(Y / B, leak, 1) through the inverse LCD response, quantized
//   -> perceived Y_out = B (leak + (1 - leak) r(T_q)) + reflected ambient light.
#pragma once

#include <bit>
#include <cstdint>
#include <memory>
#include <vector>

#include "core/image.h"
#include "core/quantize.h"
#include "displays/hdr/backlight.h"
#include "displays/hdr/params.h"

namespace compdisp::hdr {

// The inverse LCD response and quantization: relative response u in [0, 1] ->
// the nearest code in code space (gamma: round(u^(1/gamma) * max); LUT: the
// LUT inverted by linear interpolation, then rounded), via a table indexed by
// the float's exponent and top mantissa bits and a short search between the
// exact code boundaries; for rows, a finer table with at most one boundary per
// bin (one lookup, one integer compare). Also the transmittance factor of every code.
class LcdEncoder {
public:
    explicit LcdEncoder(const LcdPanel& lcd);
    // u in [0, 1]; below 0 gives code 0, 1 and above the top code.
    std::uint16_t encode(float u) const {
        // The bin's lower-edge code, then a forward scan over the boundaries inside
        // the bin: bins are narrower than a code step for gamma panels of up to
        // bits + 1 mantissa bits, so the scan is one comparison in practice.
        if (!(u > 0.0f)) return 0;                                 // 0, negative, NaN
        if (u >= 1.0f) return std::uint16_t(max_code_);
        const std::uint32_t b = bits_of(u) >> shift_;
        int c = table_[(b > base_ ? b : base_) - base_];
        while (u >= threshold_[std::size_t(c)]) ++c;
        return std::uint16_t(c);
    }
    // encode() over a row, with the tables held in locals (the compiler cannot
    // prove that the code stores leave the tables alone). u must be in [0, 1].
    void encode_row(const float* __restrict u, int n, std::uint16_t* __restrict codes) const {
        if (!fine_.empty()) {
            const Fine f = fine();
            const std::uint32_t mask = (1u << f.shift) - 1u;
            for (int k = 0; k < n; ++k) codes[k] = f.encode(bits_of(u[k]), mask);
            return;
        }
        const float* thr = threshold_.data();
        const std::uint16_t* tab = table_.data();
        const int shift = shift_;
        const std::uint32_t base = base_;
        if (max_scan_ <= 2) {
            // At most two boundaries inside any bin: two branch-free steps.
            for (int k = 0; k < n; ++k) {
                const float v = u[k];
                const std::uint32_t b = bits_of(v) >> shift;
                int c = tab[(b > base ? b : base) - base];
                c += v >= thr[c];
                c += v >= thr[c];
                codes[k] = std::uint16_t(c);
            }
            return;
        }
        for (int k = 0; k < n; ++k) codes[k] = encode(u[k]);
    }
    // The single-step table, where it is small enough (at most 2^19 bins) and fine
    // enough (at most one code boundary per bin): per bin of the float's bits >> shift,
    // the code of the bin's lower edge (low 16 bits) and the low-bit offset of the one
    // boundary inside the bin (high 16 bits; 2^shift: none). The code of u in [0, 1] is
    // then c0 + (low bits >= offset), exactly: non-negative floats order as their bits.
    // Bin 0 also takes everything below the first bin, all of it under the first boundary.
    struct Fine {
        const std::uint32_t* entries;
        int shift;
        std::uint32_t base;
        std::uint16_t encode(std::uint32_t ubits, std::uint32_t mask) const {
            const std::uint32_t b = ubits >> shift;
            const std::uint32_t e = entries[(b > base ? b : base) - base];
            return std::uint16_t((e & 0xFFFFu) + ((ubits & mask) >= (e >> 16) ? 1u : 0u));
        }
    };
    bool has_fine() const { return !fine_.empty(); }
    Fine fine() const { return {fine_.data(), fine_shift_, fine_base_}; }
    // The pair table (the fused AVX2 pass): the single-step table on the coarsest bins
    // that still hold one boundary each, every entry followed by the transmittance of
    // its lower-edge code. Where a bin holds a boundary, the next bin's lower-edge code
    // is the code above it, so one 16-byte load at a bin gives the code entry and both
    // transmittances it can need: one lookup per value instead of two dependent ones.
    struct Pairs {
        const std::uint32_t* words;  // per bin: entry, transmittance bits; one spare pair
        int shift;
        std::uint32_t base;
        std::uint32_t bin(std::uint32_t ubits) const {
            const std::uint32_t b = ubits >> shift;
            return (b > base ? b : base) - base;
        }
        // The code of u in [0, 1] and its transmittance (what encode() and transmittance() give).
        std::uint16_t lookup(float u, float& transmittance) const {
            const std::uint32_t ubits = std::bit_cast<std::uint32_t>(u);
            const std::uint32_t* w = words + 2 * bin(ubits);
            const bool up = (ubits & ((1u << shift) - 1u)) >= (w[0] >> 16);
            transmittance = std::bit_cast<float>(w[up ? 3 : 1]);
            return std::uint16_t((w[0] & 0xFFFFu) + (up ? 1u : 0u));
        }
    };
    bool has_pairs() const { return !pairs_.empty(); }
    Pairs pairs() const { return {pairs_.data(), pairs_shift_, pairs_base_}; }
    // leak + (1 - leak) r(code), the LCD's transmittance factor.
    const std::vector<float>& transmittance() const { return transmittance_; }
    int max_code() const { return max_code_; }

private:
    int shift_ = 13;  // 23 - kept mantissa bits (bits + 1, within [10, 14])
    static constexpr float kMinU = 5.9604645e-08f;  // 2^-24: the lower edge of bin 1; bin 0 holds [0, kMinU]
    static std::uint32_t bits_of(float u) { return std::bit_cast<std::uint32_t>(u); }
    // The first code c in [lo, hi] with u < threshold_[c] (threshold_[c]: boundary between c and c + 1).
    // u must be >= 0 and at most 1 (NaN is not expected: the caller clamps).
    std::uint16_t search(int lo, int hi, float u) const {
        while (lo < hi) {
            const int mid = (lo + hi) >> 1;
            if (u < threshold_[std::size_t(mid)]) hi = mid;
            else lo = mid + 1;
        }
        return std::uint16_t(lo);
    }
    int max_code_;
    std::vector<float> threshold_;      // max_code_ boundaries, then +inf
    std::vector<float> transmittance_;  // per code
    std::vector<std::uint16_t> table_;  // per bin: the code of the bin's lower edge
    std::uint32_t base_ = 0;
    int max_scan_ = 0;  // most boundaries inside one bin
    std::vector<std::uint32_t> single_step_table(int shift, std::uint32_t& first) const;
    std::vector<std::uint32_t> fine_;  // the single-step table (empty where it does not fit)
    std::vector<std::uint32_t> pairs_;  // the pair table (empty where no bins fit)
    int pairs_shift_ = 0;
    std::uint32_t pairs_base_ = 0;
    int fine_shift_ = 0;
    std::uint32_t fine_base_ = 0;
};

// LED drive values of one frame: relative drive in [0, 1] per LED and channel
// (1 channel for white LEDs, 3 for RGB), their codes, and what the solve did.
struct LedFrame {
    int channels = 1;
    int leds = 0;
    std::vector<float> drive;         // channel-major: drive[c * leds + i]; after quantization: code / max
    std::vector<std::uint16_t> codes; // same layout
    int iterations = 0;               // solver iterations used
    double final_change_pu = 0;       // zerman2016: the last iteration's mean |ΔPU21|
    double power_watts = 0;
};

// Per-pixel counts of the LCD compensation (pixels, not values; a pixel counts
// when any of its channels does).
struct CompensationStats {
    std::size_t pixels = 0;
    std::size_t clipped_bright = 0;   // Y / B > 1: the backlight is too dim (LCD clipping)
    std::size_t raised_black = 0;     // Y / B < leak: the backlight is too bright (LCD cannot block)
    std::size_t clipped_any = 0;      // either of the two
    std::size_t above_peak = 0;       // content brighter than the display's peak (not the LCD's fault)
};

struct FrameResult {
    CodeImage lcd;              // LCD codes, one per target channel
    Image perceived;            // cd/m², same channels as the target
    std::vector<float> backlight_grid;  // simulation grid, cd/m², channel-major
    CompensationStats stats;
};

class DualModulation {
public:
    explicit DualModulation(const HdrDisplay& display);

    const HdrDisplay& display() const { return display_; }
    const BacklightModel& solver_model() const { return *solver_; }
    const BacklightModel& simulation_model() const { return *simulation_; }
    int led_channels() const { return display_.backlight.colour == LedBacklight::Colour::rgb ? 3 : 1; }

    // LED drive values for a target (cd/m², 1 or 3 channels) by `method`; not yet
    // quantized, power cap applied.
    LedFrame solve(const Image& target, const MethodParams& method) const;
    // Applies the power cap and quantizes drive values to the LED bit depth.
    void finalize(LedFrame& leds) const;
    // Electrical power of the given drives (W).
    double power(const LedFrame& leds) const;

    // The backlight of quantized LED values on the simulation grid (cd/m²), channel-major.
    std::vector<float> backlight_grid(const LedFrame& leds) const;
    // LCD compensation and the forward model in one pass over the frame.
    FrameResult compensate(const Image& target, const LedFrame& leds) const;
    // The same into `result`, reusing its buffers when their shapes fit (video, benchmarks).
    void compensate_into(const Image& target, const LedFrame& leds, FrameResult& result) const;
    // The forward model alone, from drive signals: LED codes and LCD codes -> cd/m².
    Image simulate(const LedFrame& leds, const CodeImage& lcd) const;
    // Full-resolution backlight of channel c (cd/m²), for previews and checks.
    Image backlight_image(const std::vector<float>& grid, int channel = 0) const;

private:
    HdrDisplay display_;
    std::unique_ptr<BacklightModel> solver_, simulation_;
    std::vector<float> full_on_;  // solver grid: the backlight with every LED at full drive
    LcdEncoder encoder_;
};

// The temporal filter on LED drive values for image sequences: exponential
// smoothing with the rise time constant where the drive goes up and the fall
// time constant where it goes down (docs/hdr.md, "Video").
void temporal_filter(const TemporalFilter& f, const std::vector<float>& previous, std::vector<float>& drive);

namespace detail {
// The solve pass's histogram of one cell row, exposed for its test: the samples
// (the even values of dv[0, n)) by octave of cd/m², added to sum[b] and count[b]
// (b < 24). Per octave, sample i goes into partial sum i mod 16 and the 16 are
// added by halves. The AVX-512 form (call only where core::cpu_simd_level() reaches avx512) gives the
// portable form's bits.
void cell_row_histogram(const float* dv, int n, float* sum, std::uint32_t* count);
void cell_row_histogram_avx512(const float* dv, int n, float* sum, std::uint32_t* count);
int octave_of(float v);
// out[i] = pu21_fast(in[i] * scale) for i < n; wide: the AVX-512 form where it
// applies (call only where core::cpu_simd_level() reaches avx512), the same bits.
void pu21_fast_row(const float* in, int n, float scale, float* out, bool wide);
}  // namespace detail

// Fast PU21 (banding_glare) of cd/m² through a table indexed by the float's bits, no logarithm (|error| < 0.01 PU).
float pu21_fast(float nits);

}  // namespace compdisp::hdr
