#include "displays/perceptual/apparent_resolution.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/parallel.h"
#include "perception/filter.h"
#include "solvers/projected_gradient.h"

namespace compdisp::perceptual {

namespace {

// parallel_for for planes worth the threads: small planes (tests, the quick
// demo) run on the calling thread, where a parallel region per row pass costs
// more than the pass on a loaded machine.
template <class Body>
void for_each(std::int64_t n, std::size_t work, Body&& body) {
    if (work < (std::size_t(1) << 17)) {
        for (std::int64_t i = 0; i < n; ++i) body(i);
    } else {
        parallel_for(0, n, body);
    }
}

// Linear interpolation taps of a shift: sample at i + d = i + n + f.
struct Shift {
    int n = 0;
    double f = 0;
    explicit Shift(double d) : n(int(std::floor(d))), f(d - std::floor(d)) {}
};

// Rows: dst(x, y) = (1 - f) src(clamp(x + n), y) + f src(clamp(x + n + 1), y);
// transpose: the same taps scattered.
void shift_x(const float* src, float* dst, int w, int h, double d, bool transpose) {
    const Shift s(d);
    for_each(h, std::size_t(w) * std::size_t(h), [&](std::int64_t y) {
        const float* in = src + std::size_t(y) * std::size_t(w);
        float* out = dst + std::size_t(y) * std::size_t(w);
        if (!transpose) {
            for (int x = 0; x < w; ++x)
                out[x] = float((1.0 - s.f) * in[std::clamp(x + s.n, 0, w - 1)] + s.f * in[std::clamp(x + s.n + 1, 0, w - 1)]);
        } else {
            std::fill(out, out + w, 0.0f);
            for (int x = 0; x < w; ++x) {
                out[std::clamp(x + s.n, 0, w - 1)] += float((1.0 - s.f) * in[x]);
                out[std::clamp(x + s.n + 1, 0, w - 1)] += float(s.f * in[x]);
            }
        }
    });
}

// Columns, the same.
void shift_y(const float* src, float* dst, int w, int h, double d, bool transpose) {
    const Shift s(d);
    if (!transpose) {
        for_each(h, std::size_t(w) * std::size_t(h), [&](std::int64_t y) {
            const float* r0 = src + std::size_t(std::clamp(int(y) + s.n, 0, h - 1)) * std::size_t(w);
            const float* r1 = src + std::size_t(std::clamp(int(y) + s.n + 1, 0, h - 1)) * std::size_t(w);
            float* out = dst + std::size_t(y) * std::size_t(w);
            for (int x = 0; x < w; ++x) out[x] = float((1.0 - s.f) * r0[x] + s.f * r1[x]);
        });
        return;
    }
    std::fill(dst, dst + std::size_t(w) * std::size_t(h), 0.0f);
    const int bands = std::max(1, std::min(thread_count(), w));
    for_each(bands, std::size_t(w) * std::size_t(h), [&](std::int64_t b) {
        const int x0 = int(b * w / bands), x1 = int((b + 1) * w / bands);
        for (int y = 0; y < h; ++y) {
            const float* in = src + std::size_t(y) * std::size_t(w);
            float* o0 = dst + std::size_t(std::clamp(y + s.n, 0, h - 1)) * std::size_t(w);
            float* o1 = dst + std::size_t(std::clamp(y + s.n + 1, 0, h - 1)) * std::size_t(w);
            for (int x = x0; x < x1; ++x) {
                o0[x] += float((1.0 - s.f) * in[x]);
                o1[x] += float(s.f * in[x]);
            }
        }
    });
}

// Separable convolution with repeated edges (as convolve_separable), and its transpose.
void blur(const float* src, float* dst, float* tmp, int w, int h, const std::vector<float>& k, bool transpose) {
    const int r = int(k.size() / 2);
    const std::size_t n = std::size_t(w) * std::size_t(h);
    if (!transpose) {
        for_each(h, std::size_t(w) * std::size_t(h), [&](std::int64_t y) {
            const float* in = src + std::size_t(y) * std::size_t(w);
            float* out = tmp + std::size_t(y) * std::size_t(w);
            for (int x = 0; x < w; ++x) {
                float sum = 0;
                for (int t = -r; t <= r; ++t) sum += k[std::size_t(t + r)] * in[std::clamp(x + t, 0, w - 1)];
                out[x] = sum;
            }
        });
        for_each(h, std::size_t(w) * std::size_t(h), [&](std::int64_t y) {
            float* out = dst + std::size_t(y) * std::size_t(w);
            std::fill(out, out + w, 0.0f);
            for (int t = -r; t <= r; ++t) {
                const float* in = tmp + std::size_t(std::clamp(int(y) + t, 0, h - 1)) * std::size_t(w);
                const float kt = k[std::size_t(t + r)];
                for (int x = 0; x < w; ++x) out[x] += kt * in[x];
            }
        });
        return;
    }
    // Transpose: columns first (scatter into rows), then rows.
    std::fill(tmp, tmp + n, 0.0f);
    const int bands = std::max(1, std::min(thread_count(), w));
    for_each(bands, std::size_t(w) * std::size_t(h), [&](std::int64_t b) {
        const int x0 = int(b * w / bands), x1 = int((b + 1) * w / bands);
        for (int y = 0; y < h; ++y) {
            const float* in = src + std::size_t(y) * std::size_t(w);
            for (int t = -r; t <= r; ++t) {
                float* out = tmp + std::size_t(std::clamp(y + t, 0, h - 1)) * std::size_t(w);
                const float kt = k[std::size_t(t + r)];
                for (int x = x0; x < x1; ++x) out[x] += kt * in[x];
            }
        }
    });
    for_each(h, std::size_t(w) * std::size_t(h), [&](std::int64_t y) {
        const float* in = tmp + std::size_t(y) * std::size_t(w);
        float* out = dst + std::size_t(y) * std::size_t(w);
        std::fill(out, out + w, 0.0f);
        for (int x = 0; x < w; ++x)
            for (int t = -r; t <= r; ++t) out[std::clamp(x + t, 0, w - 1)] += k[std::size_t(t + r)] * in[x];
    });
}

double lanczos3(double x) {
    x = std::abs(x);
    if (x < 1e-12) return 1.0;
    if (x >= 3.0) return 0.0;
    const double px = std::numbers::pi * x;
    return 3.0 * std::sin(px) * std::sin(px / 3.0) / (px * px);
}

// One axis of lanczos_downsample: `n_out` samples of each row of a w x h plane.
std::vector<float> resample_rows(const std::vector<float>& src, int w, int h, int n_out, int factor, double d) {
    std::vector<float> out(std::size_t(n_out) * std::size_t(h));
    const double support = 3.0 * factor;
    for_each(n_out, std::size_t(n_out) * std::size_t(h) * 6 * std::size_t(factor), [&](std::int64_t i) {
        const double c = (double(i) + 0.5) * factor - d;
        const int j0 = int(std::floor(c - support)), j1 = int(std::ceil(c + support));
        std::vector<double> wt;
        double sum = 0;
        for (int j = j0; j <= j1; ++j) sum += wt.emplace_back(lanczos3((j + 0.5 - c) / factor));
        for (int y = 0; y < h; ++y) {
            const float* row = src.data() + std::size_t(y) * std::size_t(w);
            double acc = 0;
            for (int j = j0; j <= j1; ++j) acc += wt[std::size_t(j - j0)] * row[std::clamp(j, 0, w - 1)];
            out[std::size_t(y) * std::size_t(n_out) + std::size_t(i)] = float(acc / sum);
        }
    });
    return out;
}

std::vector<float> transpose_plane(const std::vector<float>& src, int w, int h) {
    std::vector<float> out(src.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) out[std::size_t(x) * std::size_t(h) + std::size_t(y)] = src[std::size_t(y) * std::size_t(w) + std::size_t(x)];
    return out;
}

}  // namespace

int PursuitSetup::margin() const {
    double m = 0;
    for (int k = 0; k < subframes; ++k) m = std::max({m, std::abs(shift_x(k)), std::abs(shift_y(k))});
    return int(std::ceil(m)) + 1 + int(std::ceil(3.0 * eye_sigma_target_px));
}

RetinalOperator::RetinalOperator(PursuitSetup s) : s_(s) {
    CD_ASSERT(s_.panel_width > 0 && s_.panel_height > 0 && s_.factor >= 1 && s_.subframes >= 1,
              "RetinalOperator: bad setup");
    // The observer's line-spread function (observer.cpp psf_kernel): radius ceil(3 sigma).
    if (s_.eye_sigma_target_px > 0)
        kernel_ = gaussian_kernel(s_.eye_sigma_target_px, int(std::ceil(3.0 * s_.eye_sigma_target_px)));
}

std::size_t RetinalOperator::rows() const { return std::size_t(s_.target_width()) * std::size_t(s_.target_height()); }
std::size_t RetinalOperator::cols() const {
    return std::size_t(s_.subframes) * std::size_t(s_.panel_width) * std::size_t(s_.panel_height);
}

void RetinalOperator::apply(std::span<const float> x, std::span<float> y) const {
    CD_ASSERT(x.size() == cols() && y.size() == rows(), "RetinalOperator::apply: sizes");
    const int pw = s_.panel_width, ph = s_.panel_height, f = s_.factor, w = s_.target_width(), h = s_.target_height();
    const std::size_t n = rows(), plane = std::size_t(pw) * std::size_t(ph);
    std::vector<float> up(n), a(n), b(n);
    std::vector<double> acc(n, 0.0);
    for (int k = 0; k < s_.subframes; ++k) {
        const float* src = x.data() + std::size_t(k) * plane;
        for_each(h, n, [&](std::int64_t ty) {
            const float* row = src + std::size_t(ty / f) * std::size_t(pw);
            float* o = up.data() + std::size_t(ty) * std::size_t(w);
            for (int tx = 0; tx < w; ++tx) o[tx] = row[tx / f];
        });
        shift_y(up.data(), a.data(), w, h, s_.shift_y(k), false);
        shift_x(a.data(), b.data(), w, h, s_.shift_x(k), false);
        const double wk = 1.0 / s_.subframes;  // the observer's box filter
        for (std::size_t i = 0; i < n; ++i) acc[i] += wk * b[i];
    }
    for (std::size_t i = 0; i < n; ++i) a[i] = float(acc[i]);
    if (kernel_.empty())
        std::copy(a.begin(), a.end(), y.begin());
    else
        blur(a.data(), y.data(), b.data(), w, h, kernel_, false);
}

void RetinalOperator::apply_adjoint(std::span<const float> y, std::span<float> x) const {
    CD_ASSERT(x.size() == cols() && y.size() == rows(), "RetinalOperator::apply_adjoint: sizes");
    const int pw = s_.panel_width, ph = s_.panel_height, f = s_.factor, w = s_.target_width(), h = s_.target_height();
    const std::size_t n = rows(), plane = std::size_t(pw) * std::size_t(ph);
    std::vector<float> g(n), a(n), b(n);
    if (kernel_.empty())
        std::copy(y.begin(), y.end(), g.begin());
    else
        blur(y.data(), g.data(), a.data(), w, h, kernel_, true);
    const float wk = float(1.0 / s_.subframes);
    for (int k = 0; k < s_.subframes; ++k) {
        shift_x(g.data(), a.data(), w, h, s_.shift_x(k), true);
        shift_y(a.data(), b.data(), w, h, s_.shift_y(k), true);
        float* dst = x.data() + std::size_t(k) * plane;
        for_each(ph, n, [&](std::int64_t py) {
            for (int px = 0; px < pw; ++px) {
                double sum = 0;
                for (int j = 0; j < f; ++j)
                    for (int i = 0; i < f; ++i)
                        sum += b[(std::size_t(py) * f + j) * std::size_t(w) + std::size_t(px) * f + i];
                dst[std::size_t(py) * std::size_t(pw) + std::size_t(px)] = wk * float(sum);
            }
        });
    }
}

std::vector<float> interior_weights(int width, int height, int margin) {
    std::vector<float> w(std::size_t(width) * std::size_t(height), 0.0f);
    for (int y = margin; y < height - margin; ++y)
        for (int x = margin; x < width - margin; ++x) w[std::size_t(y) * std::size_t(width) + std::size_t(x)] = 1.0f;
    return w;
}

Image lanczos_downsample(const Image& target, int factor, double dx, double dy) {
    CD_ASSERT(target.channels() == 1 && factor >= 1, "lanczos_downsample: one channel");
    const int w = target.width(), h = target.height(), pw = w / factor, ph = h / factor;
    std::vector<float> src(target.values().begin(), target.values().end());
    std::vector<float> rows = resample_rows(src, w, h, pw, factor, dx);          // pw x h
    std::vector<float> cols = resample_rows(transpose_plane(rows, pw, h), h, pw, ph, factor, dy);  // ph x pw
    std::vector<float> out = transpose_plane(cols, ph, pw);                     // pw x ph
    Image img(pw, ph, 1);
    std::copy(out.begin(), out.end(), img.data());
    return img;
}

Image unsharp(const Image& img, double sigma_px, double amount) {
    const auto k = gaussian_kernel(sigma_px, int(std::ceil(3.0 * sigma_px)));
    const Image low = convolve_separable(img, k, k);
    Image out = img;
    for (std::size_t i = 0; i < out.value_count(); ++i)
        out.data()[i] = std::clamp(float(img.data()[i] + amount * (img.data()[i] - low.data()[i])), 0.0f, 1.0f);
    return out;
}

Image shift_image(const Image& img, double dx, double dy) {
    CD_ASSERT(img.channels() == 1, "shift_image: one channel");
    std::vector<float> tmp(img.value_count());
    Image out(img.width(), img.height(), 1);
    shift_y(img.data(), tmp.data(), img.width(), img.height(), dy, false);
    shift_x(tmp.data(), out.data(), img.width(), img.height(), dx, false);
    return out;
}

Image box_upsample(const Image& panel, int factor) {
    Image out(panel.width() * factor, panel.height() * factor, panel.channels(), 0.0f, panel.encoding());
    out.set_nits_per_unit(panel.nits_per_unit());
    const int ch = panel.channels();
    for (int y = 0; y < out.height(); ++y)
        for (int x = 0; x < out.width(); ++x)
            for (int c = 0; c < ch; ++c) out.at(x, y, c) = panel.at(x / factor, y / factor, c);
    return out;
}

std::vector<Image> solve_subframes(const Image& target, const PursuitSetup& s, std::vector<Image> initial,
                                   int iterations, SolveReport* report) {
    CD_ASSERT(target.channels() == 1 && target.width() == s.target_width() && target.height() == s.target_height(),
              "solve_subframes: target shape");
    CD_ASSERT(int(initial.size()) == s.subframes, "solve_subframes: {} initial sub-frames for K = {}", initial.size(),
              s.subframes);
    const RetinalOperator op(s);
    // The goal: the target as the eye's optics pass it (the content is still on a tracking retina).
    std::vector<float> b(op.rows());
    {
        PursuitSetup still = s;
        still.subframes = 1;
        still.vx = still.vy = 0;
        still.factor = 1;
        still.panel_width = s.target_width();
        still.panel_height = s.target_height();
        RetinalOperator eye(still);
        eye.apply(target.values(), b);
    }
    const std::size_t plane = std::size_t(s.panel_width) * std::size_t(s.panel_height);
    std::vector<float> x(op.cols());
    for (int k = 0; k < s.subframes; ++k) {
        const Image& f = initial[std::size_t(k)];
        CD_ASSERT(f.width() == s.panel_width && f.height() == s.panel_height && f.channels() == 1,
                  "solve_subframes: initial sub-frame shape");
        std::copy(f.values().begin(), f.values().end(), x.begin() + std::ptrdiff_t(std::size_t(k) * plane));
    }
    solvers::ProjectedGradient pg(op);
    pg.set_bounds(0.0f, 1.0f);
    pg.set_weights(interior_weights(s.target_width(), s.target_height(), s.margin()));
    solvers::SolveSettings settings;
    settings.max_iterations = iterations;
    settings.stage = "apparent resolution";
    pg.set_settings(settings);
    pg.solve(b, x);
    if (report) {
        report->iterations = pg.iterations();
        report->initial_db = pg.error().empty() ? 0 : pg.error().front();
        report->final_db = pg.error().empty() ? 0 : pg.error().back();
        report->step = pg.step();
    }
    std::vector<Image> out;
    for (int k = 0; k < s.subframes; ++k) {
        Image f(s.panel_width, s.panel_height, 1);
        std::copy(x.begin() + std::ptrdiff_t(std::size_t(k) * plane), x.begin() + std::ptrdiff_t(std::size_t(k + 1) * plane),
                  f.data());
        out.push_back(std::move(f));
    }
    return out;
}

}  // namespace compdisp::perceptual
