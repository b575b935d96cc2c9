// The ray geometry of a layered light field display (DESIGN §2.3). Rays are
// parametrized at the display plane by position x (pixel centres of the view
// grid, pitch p) and direction v = tan θ; the layer at depth z (mm, positive
// towards the viewer) is sampled at x + z·v with bilinear interpolation, zero
// outside the layer. For one view v is constant, so the samples on a layer are
// the view's pixel grid shifted by the constant offset z·v / p: every operator
// is, per view and layer, a shifted bilinear blend with constant weights, and
// its adjoint is the blend with the opposite shift (a gather, no scatter).
#pragma once

#include <vector>

#include "core/image.h"

namespace compdisp::lightfield {

// A sample at (i + ax + fx, j + ay + fy): integer offsets and the bilinear weights.
struct Shift {
    int ax = 0, ay = 0;
    float wx0 = 1, wx1 = 0;  // weights of columns i+ax and i+ax+1
    float wy0 = 1, wy1 = 0;  // weights of rows j+ay and j+ay+1
};
Shift make_shift(double dx, double dy);
// The adjoint's shift: the same weights on the mirrored taps.
Shift opposite(const Shift& s);

// A plane of `width` floats per row whose rows [row_begin, row_end) are stored
// from `data` on, and whose values outside `valid` read as zero.
struct PlaneRef {
    const float* data = nullptr;
    int width = 0;
    int row_begin = 0;  // the row stored at data
    Rect valid;         // columns [x, x+width), rows [y, y+height) that hold values
    const float* row(int r) const { return data + std::ptrdiff_t(r - row_begin) * width; }
};

// dst[i] += w0·S(i + a) + w1·S(i + a + 1) for i in [i0, i1), S(t) = src[t]
// for lo <= t < hi and 0 elsewhere. The streaming kernel behind every operator.
void blend_row_add(float* dst, int i0, int i1, const float* src, int lo, int hi, int a, float w0, float w1);

// dst[i] += bilinear sample of `src` at (i, j) + shift, for i in [i0, i1).
void sample_row_add(float* dst, int i0, int i1, int j, const PlaneRef& src, const Shift& s);
// dst[i] = the same sample (no read of dst).
void sample_row_set(float* dst, int i0, int i1, int j, const PlaneRef& src, const Shift& s);

struct ViewDirection {
    double vx = 0, vy = 0;  // tan θx, tan θy
};

class RayGeometry {
public:
    RayGeometry() = default;
    // Views: any list of directions; layers at depths_mm; pixels of pitch_mm.
    // `pad`: the layers extend `pad` pixels beyond the views on every side, so
    // only the rays of [pad, width - pad) x [pad, height - pad) exist (the
    // display's layers are width x height, its views (width - 2 pad) x
    // (height - 2 pad)); border rays of oblique views then still hit the layers.
    RayGeometry(int width, int height, double pitch_mm, std::vector<ViewDirection> views,
                std::vector<double> depths_mm, int pad = 0);
    // The views of a rows x cols grid evenly spaced over the field of view
    // (tan θ from -tan(fov/2) to +tan(fov/2), row-major, row 0 on top).
    static std::vector<ViewDirection> grid_views(int rows, int cols, double fov_x_deg, double fov_y_deg);

    int width() const { return width_; }
    int height() const { return height_; }
    std::size_t plane_size() const { return std::size_t(width_) * height_; }
    int view_count() const { return int(views_.size()); }
    int layer_count() const { return int(depths_.size()); }
    double pitch_mm() const { return pitch_; }
    const std::vector<double>& depths_mm() const { return depths_; }
    const ViewDirection& view(int v) const { return views_[v]; }
    const std::vector<ViewDirection>& views() const { return views_; }
    const Shift& shift(int v, int k) const { return shifts_[std::size_t(v) * depths_.size() + k]; }
    // Offset in layer pixels of the sample of layer k in view v.
    double offset_x(int v, int k) const { return depths_[k] * views_[v].vx / pitch_; }
    double offset_y(int v, int k) const { return depths_[k] * views_[v].vy / pitch_; }
    // The rays of view v whose bilinear taps lie inside every layer (and
    // inside the views' window when padded).
    const Rect& valid(int v) const { return valid_[v]; }
    // Number of valid rays over all views.
    std::size_t valid_rays() const;
    int pad() const { return pad_; }

private:
    int width_ = 0, height_ = 0;
    double pitch_ = 1;
    int pad_ = 0;
    std::vector<ViewDirection> views_;
    std::vector<double> depths_;
    std::vector<Shift> shifts_;
    std::vector<Rect> valid_;
};

}  // namespace compdisp::lightfield
