#include "displays/hdr/backlight.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>

#include <immintrin.h>

#include "core/cpu_dispatch.h"
#include "core/error.h"
#include "core/parallel.h"

namespace compdisp::hdr {

int default_simulation_cell(const HdrDisplay& d) {
    if (d.simulation.grid_px > 0) return d.simulation.grid_px;
    const double pitch = std::min(d.backlight.layout.pitch_x, d.backlight.layout.pitch_y);
    return std::max(1, int(std::lround(pitch / 8.0)));
}

int default_solver_cell(const HdrDisplay& d) {
    const double pitch = std::min(d.backlight.layout.pitch_x, d.backlight.layout.pitch_y);
    return std::max(default_simulation_cell(d), std::max(1, int(std::lround(pitch / 2.0))));
}

BacklightModel::BacklightModel(const HdrDisplay& display, int cell)
    : display_(&display), cell_(cell), panel_width_(display.lcd.width), panel_height_(display.lcd.height) {
    CD_ASSERT(cell >= 1, "grid cell {}", cell);
    gw_ = (panel_width_ + cell - 1) / cell;
    gh_ = (panel_height_ + cell - 1) / cell;
    const Psf& psf = display.backlight.psf;
    separable_ = psf.separable();
    const auto& layout = display.backlight.layout;

    // PSF scale: all LEDs at full drive give the peak luminance at the panel centre.
    double centre = 0;
    for (const auto& led : layout.leds) centre += psf.profile(0.5 * panel_width_ - led.x, 0.5 * panel_height_ - led.y);
    CD_ASSERT(centre > 0, "no LED reaches the panel centre");
    scale_ = display.backlight.peak_nits / centre;

    const double r = psf.radius_px;
    for (const auto& led : layout.leds) {
        // Cells whose centre lies within the PSF support.
        LedTable t{};
        const int x0 = std::max(0, int(std::ceil((led.x - r) / cell - 0.5)));
        const int x1 = std::min(gw_ - 1, int(std::floor((led.x + r) / cell - 0.5)));
        const int y0 = std::max(0, int(std::ceil((led.y - r) / cell - 0.5)));
        const int y1 = std::min(gh_ - 1, int(std::floor((led.y + r) / cell - 0.5)));
        t.gx0 = x0;
        t.gy0 = y0;
        t.nx = std::max(0, x1 - x0 + 1);
        t.ny = std::max(0, y1 - y0 + 1);
        if (separable_) {
            // exp(-(dx² + dy²)/2s²) = exp(-dx²/2s²) exp(-dy²/2s²); the circular support is
            // dropped (values beyond it are below the 1e-3 cut-off anyway).
            const double s2 = 2 * psf.sigma_px * psf.sigma_px;
            t.wx = weights_.size();
            for (int i = 0; i < t.nx; ++i) {
                const double dx = (x0 + i + 0.5) * cell - led.x;
                weights_.push_back(float(std::exp(-dx * dx / s2) * scale_));
            }
            t.wy = weights_.size();
            for (int j = 0; j < t.ny; ++j) {
                const double dy = (y0 + j + 0.5) * cell - led.y;
                weights_.push_back(float(std::exp(-dy * dy / s2)));
            }
        } else {
            t.wx = weights_.size();
            t.wy = 0;
            for (int j = 0; j < t.ny; ++j)
                for (int i = 0; i < t.nx; ++i)
                    weights_.push_back(float(psf.profile((x0 + i + 0.5) * cell - led.x, (y0 + j + 0.5) * cell - led.y) * scale_));
        }
        leds_.push_back(t);
        work_ += std::size_t(t.nx) * std::size_t(t.ny);
        max_rows_ = std::max(max_rows_, t.ny);
    }

    columns_.i0.resize(std::size_t(panel_width_));
    columns_.fx.resize(std::size_t(panel_width_));
    // Pixels outside the outermost cell centres (the half cell at each edge) are
    // extrapolated linearly from the last two cells: the backlight falls off steeply
    // at the panel edges, and holding it constant there would overstate it.
    for (int x = 0; x < panel_width_; ++x) {
        const double u = (x + 0.5) / cell - 0.5;
        const int i0 = std::clamp(int(std::floor(u)), 0, std::max(gw_ - 2, 0));
        columns_.i0[std::size_t(x)] = i0;
        columns_.fx[std::size_t(x)] = gw_ > 1 ? float(u - i0) : 0.0f;
    }
}

double BacklightModel::exact(double x, double y, std::span<const float> drive) const {
    const auto& leds = display_->backlight.layout.leds;
    CD_ASSERT(drive.size() == leds.size(), "drive size {} for {} LEDs", drive.size(), leds.size());
    const Psf& psf = display_->backlight.psf;
    double sum = 0;
    for (std::size_t i = 0; i < leds.size(); ++i)
        if (drive[i] != 0) sum += drive[i] * psf.profile(x - leds[i].x, y - leds[i].y);
    return sum * scale_;
}

// One LED's weights added to a run of n grid cells, row[k] += a * w[k], 8 at a time with
// a masked tail (masked lanes are neither read nor written: the cells past the run may
// belong to another thread's band). The same product and sum per cell as the scalar
// loop (no FMA): the same bits.
[[gnu::target("avx2")]] static void add_scaled_avx2(float* row, const float* w, float a, int n) {
    const __m256 av = _mm256_set1_ps(a);
    int k = 0;
    for (; k + 8 <= n; k += 8)
        _mm256_storeu_ps(row + k, _mm256_add_ps(_mm256_loadu_ps(row + k), _mm256_mul_ps(av, _mm256_loadu_ps(w + k))));
    if (k < n) {
        const __m256i mask = _mm256_cmpgt_epi32(_mm256_set1_epi32(n - k), _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7));
        const __m256 r = _mm256_maskload_ps(row + k, mask), wv = _mm256_maskload_ps(w + k, mask);
        _mm256_maskstore_ps(row + k, mask, _mm256_add_ps(r, _mm256_mul_ps(av, wv)));
    }
}

void BacklightModel::splat_rows(std::span<const float> drive, std::span<float> grid, int r0, int r1) const {
    splat_rows(drive, grid, r0, r1, core::simd_enabled(core::SimdLevel::avx2));
}

void BacklightModel::splat_portable(std::span<const float> drive, std::span<float> grid) const { splat_rows(drive, grid, 0, gh_, false); }

void BacklightModel::splat_rows(std::span<const float> drive, std::span<float> grid, int r0, int r1, bool avx2) const {
    CD_ASSERT(drive.size() == leds_.size() && grid.size() == grid_size() && r0 >= 0 && r1 <= gh_, "splat sizes");
    std::fill(grid.begin() + std::ptrdiff_t(r0) * gw_, grid.begin() + std::ptrdiff_t(r1) * gw_, 0.0f);
    for (std::size_t i = 0; i < leds_.size(); ++i) {
        const float d = drive[i];
        const LedTable& t = leds_[i];
        if (d == 0.0f || t.gy0 >= r1 || t.gy0 + t.ny <= r0) continue;
        const int j0 = std::max(r0, t.gy0), j1 = std::min(r1, t.gy0 + t.ny);
        for (int j = j0; j < j1; ++j) {
            float* __restrict row = grid.data() + std::size_t(j) * std::size_t(gw_) + t.gx0;
            const float* w = separable_ ? weights_.data() + t.wx : weights_.data() + t.wx + std::size_t(j - t.gy0) * std::size_t(t.nx);
            const float a = separable_ ? d * weights_[t.wy + std::size_t(j - t.gy0)] : d;
            if (avx2) add_scaled_avx2(row, w, a, t.nx);
            else
                for (int k = 0; k < t.nx; ++k) row[k] += a * w[k];
        }
    }
}

void BacklightModel::splat(std::span<const float> drive, std::span<float> grid) const {
    CD_ASSERT(drive.size() == leds_.size() && grid.size() == grid_size(), "splat sizes");
    // Bands of grid rows per task; every LED touching a band adds its rows there,
    // in LED order, so the sums do not depend on the thread count.
    const int band = std::max(4, gh_ / (4 * std::max(1, thread_count())));
    const int bands = (gh_ + band - 1) / band;
    auto body = [&](std::int64_t b) {
        const int r0 = int(b) * band;
        splat_rows(drive, grid, r0, std::min(gh_, r0 + band));
    };
    // Small splats run on the calling thread: a parallel region would cost more than the work.
    if (work_ < kParallelWork) {
        for (int b = 0; b < bands; ++b) body(b);
    } else {
        parallel_for(0, bands, body);
    }
}


// The separable gather with AVX2 for footprints of at most 16 rows, on a transposed
// copy of the field (column-major, so that a footprint column's rows are adjacent):
// per footprint column k, the rows' running sums (two vectors, in registers) add
// w_x[k] * field, the same products added in the same order as the scalar loop's
// row_sums (the same bits; no FMA). Lanes past the footprint's rows read cells that
// are not used (the copy has 16 spare values at its end).
[[gnu::target("avx2")]] void BacklightModel::gather_leds_avx2(std::span<const float> field, std::span<float> out, int begin,
                                                              int end) const {
    static thread_local std::vector<float> transposed;
    const std::size_t gw = std::size_t(gw_), gh = std::size_t(gh_);
    transposed.resize(gw * gh + 16);
    for (std::size_t y = 0; y < gh; ++y)
        for (std::size_t x = 0; x < gw; ++x) transposed[x * gh + y] = field[y * gw + x];
    std::fill(transposed.end() - 16, transposed.end(), 0.0f);
    alignas(32) float row_sums[16];
    for (int i = begin; i < end; ++i) {
        const LedTable& t = leds_[std::size_t(i)];
        __m256 lo = _mm256_setzero_ps(), hi = _mm256_setzero_ps();
        const float* col = transposed.data() + std::size_t(t.gx0) * gh + std::size_t(t.gy0);
        const float* wx = weights_.data() + t.wx;
        for (int k = 0; k < t.nx; ++k, col += gh) {
            const __m256 w = _mm256_set1_ps(wx[k]);
            lo = _mm256_add_ps(lo, _mm256_mul_ps(w, _mm256_loadu_ps(col)));
            hi = _mm256_add_ps(hi, _mm256_mul_ps(w, _mm256_loadu_ps(col + 8)));
        }
        _mm256_store_ps(row_sums, lo);
        _mm256_store_ps(row_sums + 8, hi);
        double sum = 0;
        for (int j = 0; j < t.ny; ++j) sum += double(row_sums[j]) * weights_[t.wy + std::size_t(j)];
        out[std::size_t(i)] = float(sum);
    }
}

void BacklightModel::gather_leds(std::span<const float> field, std::span<float> out, int begin, int end) const {
    CD_ASSERT(out.size() == leds_.size() && field.size() == grid_size() && begin >= 0 && end <= led_count(), "gather sizes");
    if (gather_vectorized()) gather_leds_avx2(field, out, begin, end);
    else gather_leds_portable(field, out, begin, end);
}

bool BacklightModel::gather_vectorized() const {
    return separable_ && max_rows_ <= 16 && core::simd_enabled(core::SimdLevel::avx2);
}

void BacklightModel::gather_portable(std::span<const float> field, std::span<float> out) const {
    CD_ASSERT(out.size() == leds_.size() && field.size() == grid_size(), "gather sizes");
    gather_leds_portable(field, out, 0, led_count());
}

void BacklightModel::gather_leds_portable(std::span<const float> field, std::span<float> out, int begin, int end) const {
    const std::int64_t b = begin, e = end;
    constexpr int kMaxRows = 64;
    float row_sums[kMaxRows];
    for (std::int64_t i = b; i < e; ++i) {
        const LedTable& t = leds_[std::size_t(i)];
        double sum = 0;
        if (t.ny <= kMaxRows) {
            // The rows' dot products side by side (column outer, row inner): each row's
            // sum is added in the same order as one row at a time (the same bits), but
            // the rows' chains of dependent additions run in parallel instead of one
            // after another (the solver's 11-wide rows were latency-bound).
            const float* f0 = field.data() + std::size_t(t.gy0) * std::size_t(gw_) + t.gx0;
            const std::size_t stride = std::size_t(gw_);
            std::fill(row_sums, row_sums + t.ny, 0.0f);
            for (int k = 0; k < t.nx; ++k) {
                if (separable_) {
                    const float wk = weights_[t.wx + std::size_t(k)];
                    for (int j = 0; j < t.ny; ++j) row_sums[j] += wk * f0[std::size_t(j) * stride + std::size_t(k)];
                } else {
                    const float* w = weights_.data() + t.wx + std::size_t(k);
                    for (int j = 0; j < t.ny; ++j)
                        row_sums[j] += w[std::size_t(j) * std::size_t(t.nx)] * f0[std::size_t(j) * stride + std::size_t(k)];
                }
            }
            for (int j = 0; j < t.ny; ++j)
                sum += separable_ ? double(row_sums[j]) * weights_[t.wy + std::size_t(j)] : double(row_sums[j]);
            out[std::size_t(i)] = float(sum);
            continue;
        }
        for (int j = 0; j < t.ny; ++j) {
            const float* f = field.data() + std::size_t(t.gy0 + j) * std::size_t(gw_) + t.gx0;
            const float* w = separable_ ? weights_.data() + t.wx : weights_.data() + t.wx + std::size_t(j) * std::size_t(t.nx);
            float s = 0;
            for (int k = 0; k < t.nx; ++k) s += w[k] * f[k];
            sum += separable_ ? double(s) * weights_[t.wy + std::size_t(j)] : double(s);
        }
        out[std::size_t(i)] = float(sum);
    }
}

void BacklightModel::gather(std::span<const float> field, std::span<float> out) const {
    CD_ASSERT(out.size() == leds_.size() && field.size() == grid_size(), "gather sizes");
    if (work_ < kParallelWork) gather_leds(field, out, 0, led_count());
    else
        parallel_for_chunks(0, std::int64_t(leds_.size()), 64,
                            [&](std::int64_t b, std::int64_t e) { gather_leds(field, out, int(b), int(e)); });
}

float BacklightModel::sample(std::span<const float> grid, double x, double y) const {
    const double u = std::clamp(x / cell_ - 0.5, 0.0, double(gw_ - 1));
    const double v = std::clamp(y / cell_ - 0.5, 0.0, double(gh_ - 1));
    const int i0 = std::min(int(u), std::max(gw_ - 2, 0)), j0 = std::min(int(v), std::max(gh_ - 2, 0));
    const int i1 = std::min(i0 + 1, gw_ - 1), j1 = std::min(j0 + 1, gh_ - 1);
    const float fx = gw_ > 1 ? float(u - i0) : 0.0f, fy = gh_ > 1 ? float(v - j0) : 0.0f;
    auto at = [&](int i, int j) { return grid[std::size_t(j) * std::size_t(gw_) + std::size_t(i)]; };
    const float top = at(i0, j0) + (at(i1, j0) - at(i0, j0)) * fx;
    const float bot = at(i0, j1) + (at(i1, j1) - at(i0, j1)) * fx;
    return top + (bot - top) * fy;
}

void BacklightModel::vertical_row(std::span<const float> grid, int y, float* out) const {
    const double v = (y + 0.5) / cell_ - 0.5;  // linear extrapolation in the edge half-cells, as for columns
    const int j0 = std::clamp(int(std::floor(v)), 0, std::max(gh_ - 2, 0));
    const int j1 = std::min(j0 + 1, gh_ - 1);
    const float fy = gh_ > 1 ? float(v - j0) : 0.0f;
    const float* a = grid.data() + std::size_t(j0) * std::size_t(gw_);
    const float* b = grid.data() + std::size_t(j1) * std::size_t(gw_);
    for (int i = 0; i < gw_; ++i) out[i] = std::max(0.0f, a[i] + (b[i] - a[i]) * fy);
    // One spare value so that i0 + 1 is always readable (gw_ == 1).
    out[gw_] = out[gw_ - 1];
}

void BacklightModel::upsample(std::span<const float> grid, int width, int height, float* out) const {
    CD_ASSERT(width == panel_width_ && height == panel_height_, "upsample size");
    parallel_for_chunks(0, height, 16, [&](std::int64_t y0, std::int64_t y1) {
        std::vector<float> row(std::size_t(gw_) + 1);
        for (int y = int(y0); y < int(y1); ++y) {
            vertical_row(grid, y, row.data());
            float* o = out + std::size_t(y) * std::size_t(width);
            for (int x = 0; x < width; ++x) {
                const int i = columns_.i0[std::size_t(x)];
                o[x] = std::max(0.0f, row[std::size_t(i)] + (row[std::size_t(i) + 1] - row[std::size_t(i)]) * columns_.fx[std::size_t(x)]);
            }
        }
    });
}

}  // namespace compdisp::hdr
