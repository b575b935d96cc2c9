// Error diffusion in linear light (Floyd–Steinberg, Sierra-lite, Jarvis–Judice–
// Ninke, Stucki, Atkinson; raster or serpentine scan): a rival of spatio-temporal
// mixing (docs/bitdepth.md) that puts the quantization error of each value into
// its unvisited neighbours instead of into later sub-frames.
#pragma once

#include <span>
#include <string>
#include <vector>

#include "core/image.h"
#include "core/quantize.h"

namespace compdisp::bitdepth {

enum class DiffusionKernel { floyd_steinberg, sierra_lite, jarvis_judice_ninke, stucki, atkinson };
DiffusionKernel diffusion_kernel_from_name(const std::string& name);  // throws UserError listing names
std::vector<std::string> diffusion_kernel_names();

// The kernel for a left-to-right row: `weight` of a pixel's error goes to (x + dx, y + dy)
// (mirrored in dx on right-to-left rows). Weights sum to 1, except Atkinson's 6/8.
struct DiffusionTap {
    int dx, dy;
    float weight;
};
std::vector<DiffusionTap> diffusion_kernel_taps(DiffusionKernel kernel);

struct ErrorDiffusionParams {
    DiffusionKernel kernel = DiffusionKernel::floyd_steinberg;
    bool serpentine = false;  // alternate scan direction per row (one chain per channel: slower)
};

// Quantizes `target` (linear light, relative: 0 = the panel's black, 1 = its
// white, per channel) to panel codes by error diffusion in linear light: each
// value takes the code whose level (levels[c], ascending, levels.front() = 0,
// levels.back() = 1) is nearest to target + diffused error (a tie takes the lower
// code), and the difference is spread to unvisited neighbours with the kernel's
// weights; error that would leave the image is dropped. Target values are clamped
// to [levels.front(), levels.back()] first (NaN counts as levels.front()), which
// keeps the diffused error bounded. Channels are independent. out must have
// target's shape and bits with 2^bits == levels.size(); an empty out is allocated.
// Levels that are not ascending and finite, with levels.front() >= 0 and
// levels.back() > levels.front(), throw UserError (field "levels").
// Deterministic: the result does not depend on the thread count. Raster order runs
// rows as a multi-threaded wavefront; serpentine order is one sequential chain per
// channel (row y+1 starts where row y ends), so it parallelises over channels only.
void error_diffuse(const Image& target, std::span<const float> levels, const ErrorDiffusionParams& params,
                   CodeImage& out);

// The implementation error_diffuse picks for these levels on this machine:
// "avx512-lanes" (raster order, 16 rows per vector, up to 256 levels whose
// nearest code a per-octave quadratic predicts to within half a code; one
// comparison per value), "avx512-lanes-2cmp" (the same with a cubic that
// predicts to within one code; two comparisons), "avx2" (scalar chains compiled for AVX2; the same
// codes as the lane kernels), or "baseline" (x86-64-v2 or
// another architecture, without fused multiply-add: codes may differ in rare
// rounding cases). For benchmarks and tests.
std::string error_diffusion_path(std::span<const float> levels, bool serpentine);

}  // namespace compdisp::bitdepth
