// The per-pixel loops of tone mapping, each compiled twice: for the x86-64-v2
// baseline and for AVX2 + FMA (8 floats per instruction), chosen once at run
// time (COMPDISP_NO_AVX2 set in the environment forces the baseline). They
// work on ranges so that callers split them with parallel_for_chunks.
#pragma once

#include <cstddef>
#include <cstdint>

namespace compdisp::tonemap::kernels {

bool use_avx2();

// out[i] = log10(clamp(in[i], lo, hi)).
void log10_clamped(const float* in, float* out, std::size_t n, float lo, float hi);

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
