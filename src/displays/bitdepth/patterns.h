// Threshold patterns for ordered and noise dithering: rivals of spatio-temporal
// mixing (docs/bitdepth.md; error diffusion is in error_diffusion.h). Every ordered method is
// "show code b+1 where the fraction f > threshold(x, y, phase)", so a pattern is
// a small periodic volume of thresholds in (0, 1).
#pragma once

#include <cstdint>
#include <filesystem>
#include <optional>
#include <span>
#include <string>
#include <vector>

#include "core/quantize.h"

namespace compdisp::bitdepth {

// width x height x phases thresholds, each (rank + 0.5) / count within a phase,
// periodic in x, y and phase. Stored as 16-bit fixed point: t16 = round(t * 65536),
// so that the generator compares a 16-bit fraction with a 16-bit threshold (a phase
// of 65536 values, e.g. a 256x256 mask, stores t16 = rank so that all stay distinct).
// Layout: phase-major, then row-major, so row16(y, phase) is width() contiguous values.
// A default-constructed map is empty (0 x 0 x 0); the accessors require a non-empty map.
class ThresholdMap {
public:
    ThresholdMap() = default;
    ThresholdMap(int width, int height, int phases);

    int width() const { return width_; }
    int height() const { return height_; }
    int phases() const { return phases_; }
    float at(int x, int y, int phase) const;            // wraps all three coordinates
    std::uint16_t at16(int x, int y, int phase) const;  // the same in 16-bit fixed point
    const std::uint16_t* row16(int y, int phase) const;  // width() values, y and phase wrapped
    void set_rank(int x, int y, int phase, int rank, int count);  // t = (rank + 0.5) / count
    void set16(int x, int y, int phase, std::uint16_t t16);       // raw 16-bit threshold
    bool operator==(const ThresholdMap&) const = default;

private:
    int width_ = 0, height_ = 0, phases_ = 0;
    std::vector<std::uint16_t> t16_;
};

// Recursive Bayer matrix, n a power of two in [2, 16]; one phase. Index matrix
// M2 = [[0, 2], [3, 1]] (row y, column x) and M2n(x, y) = 4 Mn(x mod n, y mod n) + M2(x / n, y / n).
// Throws UserError (field "bayer_size") for other n.
ThresholdMap bayer_map(int n);

// Void-and-cluster blue noise (Ulichney 1993): size x size (2, 4 or any size in
// [8, 256]; field "blue_noise_size"), toroidal Gaussian energy sigma 1.5,
// deterministic for a seed (bit for bit on one machine). Results are cached in
// memory and on disk (`cache_dir`, default $XDG_CACHE_HOME/compdisp or
// ~/.cache/compdisp; files are written atomically and validated on read, a corrupt
// or mismatched file is regenerated; the cache is skipped silently when not writable).
ThresholdMap blue_noise_map(int size = 64, unsigned seed = 1,
                            std::optional<std::filesystem::path> cache_dir = std::nullopt);

// One blue-noise mask over 8 phases: rotated by 90 degrees each phase, mirrored
// after four (libplacebo's temporal dither). phases in [1, 8] (field "temporal_phases");
// the mask must be square with one phase (field "mask"). With N the size, phase p
// reads the mask at T_p(x, y), libplacebo's dither_rot matrix applied to pixel centres:
//   p: 0 (x, y)   1 (y, N-1-x)   2 (N-1-x, N-1-y)   3 (N-1-y, x)
//      4 (x, N-1-y)   5 (N-1-y, N-1-x)   6 (N-1-x, y)   7 (y, x)
// i.e. for p >= 4 the lookup's y is mirrored first, then rotated like p - 4.
ThresholdMap temporal_blue_noise_map(const ThresholdMap& mask, int phases = 8);

// Spatiotemporal blue noise (Wolfe et al. 2022): size x size x depth, blue in
// space in every phase and blue along time at every pixel. size in [16, 128]
// (field "stbn_size"), depth in [2, 64] (field "stbn_depth"). Void and cluster over
// the x-y-t torus with the paper's energy: a 2-D Gaussian (sigma 1.9) between voxels
// of the same phase plus a 1-D Gaussian (sigma 1.9) between voxels of the same pixel;
// ranks are then renumbered within each phase. Cached like blue_noise_map.
ThresholdMap spatiotemporal_blue_noise_map(int size = 64, int depth = 16, unsigned seed = 1,
                                           std::optional<std::filesystem::path> cache_dir = std::nullopt);

// Drops the in-memory cache of blue_noise_map / spatiotemporal_blue_noise_map (the disk
// cache stays), so that the next call reads the disk cache or regenerates.
void clear_pattern_memory_cache();

}  // namespace compdisp::bitdepth
