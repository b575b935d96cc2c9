#include "displays/lightfield/backlight.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "solvers/loops.h"

namespace compdisp::lightfield {

BacklightLayout make_backlight_layout(int n, int width, int height, double depth_mm, double fov_x_deg,
                                      double fov_y_deg) {
    CD_ASSERT(n >= 1 && n <= width && n <= height, "backlight cells of {} pixels on {}x{} layers", n, width, height);
    BacklightLayout l;
    l.n = n;
    l.cells_x = width / n;
    l.cells_y = height / n;
    l.depth_mm = depth_mm;
    l.fov_x_deg = fov_x_deg;
    l.fov_y_deg = fov_y_deg;
    return l;
}

namespace {

// The two direction samples around slope `v` and the weight of the second.
void direction_taps(double v, int n, double fov_deg, int& d0, int& d1, float& w0, float& w1) {
    const double half = std::tan(fov_deg * 0.5 * std::numbers::pi / 180.0);
    double u = half > 0 ? (v + half) / (2.0 * half) * double(n - 1) : 0.5 * double(n - 1);
    u = std::clamp(u, 0.0, double(n - 1));
    d0 = std::min(int(std::floor(u)), n - 2);
    d1 = d0 + 1;
    w1 = float(u - double(d0));
    w0 = 1.0f - w1;
}

// The cell whose n pixels (centres c·n .. c·n + n - 1) contain position p.
int cell_of(double p, int n, int cells) {
    return std::clamp(int(std::floor((p + 0.5) / double(n))), 0, cells - 1);
}

}  // namespace

BacklightGeometry::BacklightGeometry(const RayGeometry& g, const BacklightLayout& layout) : g_(g), layout_(layout) {
    const int W = g.width(), H = g.height(), V = g.view_count(), n = layout.n;
    CD_ASSERT(layout.cells_x >= 1 && layout.cells_y >= 1 && n >= 2, "backlight layout");
    taps_.resize(std::size_t(V));
    cell_x_.resize(std::size_t(V) * W);
    cell_y_.resize(std::size_t(V) * H);
    for (int v = 0; v < V; ++v) {
        Taps& t = taps_[std::size_t(v)];
        direction_taps(g.view(v).vx, n, layout.fov_x_deg, t.dx0, t.dx1, t.wx0, t.wx1);
        direction_taps(g.view(v).vy, n, layout.fov_y_deg, t.dy0, t.dy1, t.wy0, t.wy1);
        const double ox = layout.depth_mm * g.view(v).vx / g.pitch_mm();
        const double oy = layout.depth_mm * g.view(v).vy / g.pitch_mm();
        for (int i = 0; i < W; ++i) cell_x_[std::size_t(v) * W + i] = cell_of(i + ox, n, layout.cells_x);
        for (int j = 0; j < H; ++j) cell_y_[std::size_t(v) * H + j] = cell_of(j + oy, n, layout.cells_y);
    }
}

namespace {
template <bool Multiply>
inline void backlight_row(const BacklightGeometry& b, const float* bl, int v, int j, int c0, int c1, float* row) {
    const BacklightLayout& l = b.layout();
    const BacklightGeometry::Taps& t = b.taps(v);
    const int IW = l.image_width(), Cx = l.cells_x, Cy = l.cells_y;
    const int cy = b.cell_y(v, j);
    const float* r00 = bl + std::size_t(t.dy0 * Cy + cy) * IW + std::size_t(t.dx0) * Cx;
    const float* r01 = bl + std::size_t(t.dy0 * Cy + cy) * IW + std::size_t(t.dx1) * Cx;
    const float* r10 = bl + std::size_t(t.dy1 * Cy + cy) * IW + std::size_t(t.dx0) * Cx;
    const float* r11 = bl + std::size_t(t.dy1 * Cy + cy) * IW + std::size_t(t.dx1) * Cx;
    const float a00 = t.wy0 * t.wx0, a01 = t.wy0 * t.wx1, a10 = t.wy1 * t.wx0, a11 = t.wy1 * t.wx1;
    const int* cx = b.cells_x(v);
    for (int i = c0; i < c1; ++i) {
        const int c = cx[i];
        const float e = a00 * r00[c] + a01 * r01[c] + a10 * r10[c] + a11 * r11[c];
        if constexpr (Multiply) row[i] *= e;
        else row[i] = e;
    }
}
}  // namespace

void BacklightGeometry::sample_row(const float* backlight, int v, int j, int c0, int c1, float* row) const {
    backlight_row<false>(*this, backlight, v, j, c0, c1, row);
}
void BacklightGeometry::multiply_row(const float* backlight, int v, int j, int c0, int c1, float* row) const {
    backlight_row<true>(*this, backlight, v, j, c0, c1, row);
}

void BacklightOperator::apply(std::span<const float> x, std::span<float> y) const {
    CD_ASSERT(x.size() == cols() && y.size() == rows(), "backlight operator sizes");
    const RayGeometry& g = b_.rays();
    const int H = g.height(), W = g.width();
    parallel_for(0, std::int64_t(g.view_count()) * H, [&](std::int64_t row) {
        const int v = int(row / H), j = int(row % H);
        float* out = y.data() + std::size_t(row) * W;
        std::fill(out, out + W, 0.0f);
        const Rect& r = g.valid(v);
        if (j < r.y || j >= r.y + r.height) return;
        b_.sample_row(x.data(), v, j, r.x, r.x + r.width, out);
    });
}

void BacklightOperator::apply_adjoint(std::span<const float> y, std::span<float> x) const {
    CD_ASSERT(x.size() == cols() && y.size() == rows(), "backlight operator sizes");
    const RayGeometry& g = b_.rays();
    const BacklightLayout& l = b_.layout();
    const int W = g.width(), IW = l.image_width(), Cx = l.cells_x, Cy = l.cells_y;
    std::fill(x.begin(), x.end(), 0.0f);
    // One row of cells at a time: every ray reading it writes only the image
    // rows dy·Cy + cy, so the threads never share an output value. Per view
    // the rays of a cell are summed first, then split over the four direction taps.
    parallel_for(0, Cy, [&](std::int64_t cyi) {
        const int cy = int(cyi);
        std::vector<double> cell_sum(static_cast<std::size_t>(Cx));
        for (int v = 0; v < g.view_count(); ++v) {
            const Rect& r = g.valid(v);
            std::fill(cell_sum.begin(), cell_sum.end(), 0.0);
            bool any = false;
            const int* cx = b_.cells_x(v);
            for (int j = r.y; j < r.y + r.height; ++j) {
                if (b_.cell_y(v, j) != cy) continue;
                any = true;
                const float* yr = y.data() + std::size_t(v) * g.plane_size() + std::size_t(j) * W;
                for (int i = r.x; i < r.x + r.width; ++i) cell_sum[std::size_t(cx[i])] += double(yr[i]);
            }
            if (!any) continue;
            const BacklightGeometry::Taps& t = b_.taps(v);
            const int dys[2] = {t.dy0, t.dy1}, dxs[2] = {t.dx0, t.dx1};
            const float wys[2] = {t.wy0, t.wy1}, wxs[2] = {t.wx0, t.wx1};
            for (int a = 0; a < 2; ++a)
                for (int c = 0; c < 2; ++c) {
                    const float w = wys[a] * wxs[c];
                    if (w == 0.0f) continue;
                    float* out = x.data() + std::size_t(dys[a] * Cy + cy) * IW + std::size_t(dxs[c]) * Cx;
                    for (int k = 0; k < Cx; ++k) out[k] += float(double(w) * cell_sum[std::size_t(k)]);
                }
        }
    });
}

BacklitFactorModel::BacklitFactorModel(const BacklightGeometry& b, int frames, std::span<const float> target)
    : b_(b), frames_(frames), target_(target), backlight_op_(b) {
    const RayGeometry& g = b.rays();
    CD_ASSERT(target.size() == std::size_t(g.view_count()) * g.plane_size(), "backlit model target size");
    for (int k = 0; k < g.layer_count(); ++k) layer_ops_.emplace_back(g, k);
}

double BacklitFactorModel::rows_pass(const solvers::Factors& f, float scale, int k) const {
    const RayGeometry& g = b_.rays();
    const int W = g.width(), H = g.height(), K = g.layer_count(), M = frames_;
    CD_ASSERT(f.frames == M && f.factors == K + 1, "factors {}x{} for a backlit model of {}x{}", f.frames, f.factors, M,
              K + 1);
    const std::int64_t total = std::int64_t(g.view_count()) * H;
    std::vector<double> err(std::size_t(total), 0.0);
    const float inv_m = 1.0f / float(M);
    solvers::for_rows(total, std::int64_t(W) * (K + 1) * M, 8, [&](std::int64_t rb, std::int64_t re) {
        std::vector<float> sample(static_cast<std::size_t>(W)), tmp(static_cast<std::size_t>(W)), q(std::size_t(M) * W), model(static_cast<std::size_t>(W));
        for (std::int64_t row = rb; row < re; ++row) {
            const int v = int(row / H), j = int(row % H);
            const Rect& r = g.valid(v);
            const std::size_t off = std::size_t(row) * W;
            const bool inside = j >= r.y && j < r.y + r.height && r.width > 0;
            if (k >= 0)
                for (int m = 0; m < M; ++m) {
                    float* n = yn_[std::size_t(m)].data() + off;
                    float* d = yd_[std::size_t(m)].data() + off;
                    if (!inside) {
                        std::fill(n, n + W, 0.0f), std::fill(d, d + W, 0.0f);
                        continue;
                    }
                    std::fill(n, n + r.x, 0.0f), std::fill(n + r.x + r.width, n + W, 0.0f);
                    std::fill(d, d + r.x, 0.0f), std::fill(d + r.x + r.width, d + W, 0.0f);
                }
            if (!inside) continue;
            const int c0 = r.x, c1 = r.x + r.width;
            std::fill(model.begin() + c0, model.begin() + c1, 0.0f);
            for (int m = 0; m < M; ++m) {
                // Q_m = Π over the factors other than k; L̃ += Q_m · (factor k's sample).
                float* __restrict qm = q.data() + std::size_t(m) * W;
                std::fill(qm + c0, qm + c1, 1.0f);
                float* __restrict own = sample.data();
                std::fill(own + c0, own + c1, 1.0f);
                for (int l = 0; l <= K; ++l) {
                    float* dst = l == k ? own : qm;
                    if (l < K) {
                        float* __restrict tr = tmp.data();
                        sample_row_set(tr, c0, c1, j, {f.at(m, l).data(), W, 0, {0, 0, W, H}}, g.shift(v, l));
                        for (int i = c0; i < c1; ++i) dst[i] *= tr[i];
                    } else
                        b_.multiply_row(f.at(m, K).data(), v, j, c0, c1, dst);
                }
                float* __restrict mo = model.data();
                for (int i = c0; i < c1; ++i) mo[i] += qm[i] * own[i];
            }
            for (int i = c0; i < c1; ++i) model[std::size_t(i)] *= inv_m;
            const float* __restrict t = target_.data() + off;
            double e = 0;
            for (int i = c0; i < c1; ++i) {
                const float dd = scale * t[i] - model[std::size_t(i)];
                e += double(dd * dd);
            }
            err[std::size_t(row)] = e;
            if (k < 0) continue;
            for (int m = 0; m < M; ++m) {
                const float* __restrict qm = q.data() + std::size_t(m) * W;
                float* __restrict n = yn_[std::size_t(m)].data() + off;
                float* __restrict d = yd_[std::size_t(m)].data() + off;
                for (int i = c0; i < c1; ++i) {
                    n[i] = t[i] * qm[i];
                    d[i] = model[std::size_t(i)] * qm[i];
                }
            }
        }
    });
    double s = 0;
    for (double e : err) s += e;
    return s;
}

solvers::ResidualNorm BacklitFactorModel::update_terms(int k, const solvers::Factors& f, float target_scale,
                                                       std::vector<std::vector<float>>& numerator,
                                                       std::vector<std::vector<float>>& denominator) const {
    const RayGeometry& g = b_.rays();
    const int M = frames_, K = g.layer_count();
    CD_ASSERT(k >= 0 && k <= K && int(numerator.size()) == M && int(denominator.size()) == M, "backlit update terms");
    const std::size_t rays = target_.size();
    yn_.resize(std::size_t(M)), yd_.resize(std::size_t(M));
    for (int m = 0; m < M; ++m) yn_[std::size_t(m)].resize(rays), yd_[std::size_t(m)].resize(rays);
    const double err = rows_pass(f, target_scale, k);
    const solvers::LinearOperator& op =
        k == K ? static_cast<const solvers::LinearOperator&>(backlight_op_) : layer_ops_[std::size_t(k)];
    for (int m = 0; m < M; ++m) {
        numerator[std::size_t(m)].resize(factor_size(k));
        denominator[std::size_t(m)].resize(factor_size(k));
        op.apply_adjoint(yn_[std::size_t(m)], numerator[std::size_t(m)]);
        op.apply_adjoint(yd_[std::size_t(m)], denominator[std::size_t(m)]);
    }
    return {err, double(g.valid_rays())};
}

solvers::ResidualNorm BacklitFactorModel::error(const solvers::Factors& f, float target_scale) const {
    return {rows_pass(f, target_scale, -1), double(b_.rays().valid_rays())};
}

}  // namespace compdisp::lightfield
