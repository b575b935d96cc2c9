// The per-pixel loops of tone mapping, each compiled twice: for the x86-64-v2
// baseline and for AVX2 + FMA (8 floats per instruction), chosen per call by
// core::simd_level() (src/core/cpu_dispatch.h: COMPDISP_NO_AVX2 forces the baseline). They
// work on ranges so that callers split them with parallel_for_chunks.
#pragma once

#include <cstddef>
#include <cstdint>

namespace compdisp::tonemap::kernels {

// out[i] = log10(clamp(in[i], lo, hi)).
void log10_clamped(const float* in, float* out, std::size_t n, float lo, float hi);

// One tap row of the pyramid's 5-tap kernel [k0 k1 k2 k1 k0] at spacing
// `step`: out[x] = k0(a[x] + e[x]) + k1(b[x] + d[x]) + k2 c[x] for x in [0, n)
// (the vertical pass: five input rows); and the horizontal pass of one row
// for x in [lo, hi), which needs in[x ± 2·step] inside the row.
void blur_column_row(const float* a, const float* b, const float* c, const float* d, const float* e, float* out,
                     std::size_t n);
void blur_row_interior(const float* in, float* out, int lo, int hi, int step);

// Luminance of interleaved RGB (`pixels` of them) into y, with its smallest
// positive and largest value, the sum of log2(1e-4 + Y), and whether every
// channel is finite and >= 0.
struct ScanResult {
    float min_positive, max;
    double log2_sum;
    bool valid;
};
ScanResult scan_rgb(const float* rgb, float* y, std::size_t pixels, float wr, float wg, float wb);

// Contrast histogram of one band: for each pixel the background bin
// floor(low·inv_delta + x_origin) and the contrast bin
// floor((high − low)·inv_delta + g_origin), contrasts above `threshold` but
// below half a bin moved to the centre ± 1 bins; hist[g·x_count + x] counts.
struct BinParams {
    float inv_delta, x_origin, g_origin, threshold, half_bin;
    int x_count, g_count, centre;
};
void bin_contrasts(const BinParams& p, const float* high, const float* low, std::size_t n, std::uint32_t* hist);

// Display-adaptive mapping of interleaved RGB pixels to display-relative light.
struct CurveTables {
    const float* out_nits;  // displayed luminance at each node
    const float* exponent;  // colour-correction exponent at each node
    int nodes;
    float x0, inv_dx;       // log10 scene luminance of node 0, 1 / node spacing
    float wr, wg, wb;       // luminance weights
    float offset, inv_gain; // display min_nits and 1 / (peak - black)
};
void apply_curve(const CurveTables& t, const float* rgb, float* relative, std::size_t pixels);

// Inverse EOTF r^(1/gamma), quantization to [0, max_code], and the luminance
// `shown[code]` the display shows for each code.
void encode(const float* relative, std::uint16_t* codes, float* appearance, std::size_t n, float inv_gamma,
            float max_code, const float* shown);

}  // namespace compdisp::tonemap::kernels
