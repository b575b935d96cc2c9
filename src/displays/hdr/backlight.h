// The LED backlight as light on the diffuser: B(x) = sum_i led_i * PSF(x - x_i),
// evaluated on a reduced-resolution grid of cells (cell centres at
// ((i + 0.5) * cell, (j + 0.5) * cell) panel pixels) and bilinearly upsampled
// to the panel. Each LED's PSF is tabulated once per display at the cell
// centres it reaches (separable PSFs as two 1-D tables), so splatting a frame's
// LED values is a few multiply-adds per LED and cell and needs no
// transcendental function.
#pragma once

#include <cstdint>
#include <span>
#include <vector>

#include "displays/hdr/params.h"

namespace compdisp::hdr {

class BacklightModel {
public:
    // cell: grid cell size in panel pixels (>= 1).
    BacklightModel(const HdrDisplay& display, int cell);

    int cell() const { return cell_; }
    int grid_width() const { return gw_; }
    int grid_height() const { return gh_; }
    std::size_t grid_size() const { return std::size_t(gw_) * std::size_t(gh_); }
    int led_count() const { return int(leds_.size()); }
    // cd/m² at the panel centre per unit PSF profile: all LEDs at 1 give the peak there.
    double psf_scale() const { return scale_; }

    // grid = sum_i drive_i * PSF_i at the cell centres, in cd/m² (drive relative, [0, 1]).
    void splat(std::span<const float> drive, std::span<float> grid) const;
    // The same for grid rows [r0, r1) only (they are cleared first): bands of rows
    // can be splatted by different threads, each with the LEDs in the same order.
    void splat_rows(std::span<const float> drive, std::span<float> grid, int r0, int r1) const;
    // out_i = sum over the cells of LED i's footprint of PSF_i(cell) * field(cell) (the transpose of splat).
    void gather(std::span<const float> field, std::span<float> out) const;
    // The same for LEDs [begin, end) only, on the calling thread (out holds every LED):
    // ranges of LEDs can be gathered by different threads, each sum as in gather().
    void gather_leds(std::span<const float> field, std::span<float> out, int begin, int end) const;
    // Whether gather runs the AVX2 form (separable PSF, footprints of at most 16 grid
    // rows, an AVX2 CPU), and the portable form on its own: the two give the same bits.
    bool gather_vectorized() const;
    void gather_portable(std::span<const float> field, std::span<float> out) const;
    // splat() with the portable row loop (the AVX2 one gives the same bits).
    void splat_portable(std::span<const float> drive, std::span<float> grid) const;
    // The same light evaluated exactly at one panel point, summing over every LED.
    double exact(double x, double y, std::span<const float> drive) const;
    // Bilinear value of a grid field at a panel point.
    float sample(std::span<const float> grid, double x, double y) const;

    // Bilinear upsampling to panel pixels, row by row: the horizontal weights of
    // every panel column (precomputed), and the vertical interpolation of one row.
    struct Columns {
        std::vector<std::int32_t> i0;  // left grid column
        std::vector<float> fx;         // weight of the right one
    };
    const Columns& columns() const { return columns_; }
    // The grid interpolated vertically at panel row y (grid_width values).
    void vertical_row(std::span<const float> grid, int y, float* out) const;
    // Full-resolution backlight (cd/m²), one channel, by the same interpolation.
    void upsample(std::span<const float> grid, int width, int height, float* out) const;

private:
    struct LedTable {
        int gx0, gy0, nx, ny;  // footprint on the grid
        std::size_t wx, wy;    // offsets into weights_ (separable) or w2 (nx*ny, non-separable)
    };
    const HdrDisplay* display_;
    int cell_, gw_, gh_;
    bool separable_;
    double scale_ = 1.0;
    std::vector<LedTable> leds_;
    std::vector<float> weights_;
    Columns columns_;
    int panel_width_, panel_height_;
    std::size_t work_ = 0;  // multiply-adds of one splat
    int max_rows_ = 0;      // the most grid rows of one LED's footprint
    void splat_rows(std::span<const float> drive, std::span<float> grid, int r0, int r1, bool avx2) const;
    void gather_leds_portable(std::span<const float> field, std::span<float> out, int begin, int end) const;
    void gather_leds_avx2(std::span<const float> field, std::span<float> out, int begin, int end) const;
    // Splats and gathers of more multiply-adds than this run on all threads; the
    // solver grid's (~0.4 M for 2202 LEDs) stay on the calling thread.
    static constexpr std::size_t kParallelWork = std::size_t(1) << 21;
};

// The default cell sizes: the simulation grid at about 1/8 of the smaller LED
// pitch, the solver grid at about 1/2 (docs/hdr.md, "Accuracy of the reduced grid").
int default_simulation_cell(const HdrDisplay& d);
int default_solver_cell(const HdrDisplay& d);

}  // namespace compdisp::hdr
