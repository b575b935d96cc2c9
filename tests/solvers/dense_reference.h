// Brute-force dense references for the solver tests: the rays x layer-pixels
// matrix of a tiny layered display built straight from the geometry (x + z·v,
// bilinear taps), and the solvers' updates written as plain matrix loops.
#pragma once

#include <cmath>
#include <random>
#include <span>
#include <vector>

#include "displays/lightfield/geometry.h"
#include "solvers/linear_operator.h"

namespace compdisp::test_util {

struct Dense {
    std::size_t rows = 0, cols = 0;
    std::vector<double> a;  // row-major
    double& at(std::size_t r, std::size_t c) { return a[r * cols + c]; }
    double at(std::size_t r, std::size_t c) const { return a[r * cols + c]; }
    std::vector<double> mul(const std::vector<double>& x) const {
        std::vector<double> y(rows, 0.0);
        for (std::size_t r = 0; r < rows; ++r)
            for (std::size_t c = 0; c < cols; ++c) y[r] += at(r, c) * x[c];
        return y;
    }
    std::vector<double> mul_t(const std::vector<double>& y) const {
        std::vector<double> x(cols, 0.0);
        for (std::size_t r = 0; r < rows; ++r)
            for (std::size_t c = 0; c < cols; ++c) x[c] += at(r, c) * y[r];
        return x;
    }
};

// Ray (v, j, i) of a valid ray samples layer k at (i + z_k·vx/p, j + z_k·vy/p);
// every tap of a valid ray lies inside the layer. `only_layer` >= 0 builds P_k.
inline Dense dense_layer_matrix(const lightfield::RayGeometry& g, int only_layer = -1) {
    const int W = g.width(), H = g.height(), K = g.layer_count();
    const std::size_t plane = g.plane_size();
    Dense d;
    d.rows = std::size_t(g.view_count()) * plane;
    d.cols = (only_layer >= 0 ? 1 : std::size_t(K)) * plane;
    d.a.assign(d.rows * d.cols, 0.0);
    for (int v = 0; v < g.view_count(); ++v) {
        const Rect& r = g.valid(v);
        for (int j = r.y; j < r.y + r.height; ++j)
            for (int i = r.x; i < r.x + r.width; ++i)
                for (int k = 0; k < K; ++k) {
                    if (only_layer >= 0 && k != only_layer) continue;
                    const double sx = i + g.depths_mm()[k] * g.view(v).vx / g.pitch_mm();
                    const double sy = j + g.depths_mm()[k] * g.view(v).vy / g.pitch_mm();
                    const int x0 = int(std::floor(sx)), y0 = int(std::floor(sy));
                    const double fx = sx - x0, fy = sy - y0;
                    const std::size_t base = only_layer >= 0 ? 0 : std::size_t(k) * plane;
                    const std::size_t row = std::size_t(v) * plane + std::size_t(j) * W + i;
                    for (int ty = 0; ty < 2; ++ty)
                        for (int tx = 0; tx < 2; ++tx) {
                            const double w = (tx ? fx : 1 - fx) * (ty ? fy : 1 - fy);
                            if (w == 0) continue;
                            EXPECT_TRUE(x0 + tx >= 0 && x0 + tx < W && y0 + ty >= 0 && y0 + ty < H);
                            d.at(row, base + std::size_t(y0 + ty) * W + (x0 + tx)) += w;
                        }
                }
    }
    return d;
}

// A LinearOperator over a dense matrix (float in, float out).
class DenseOperator : public solvers::LinearOperator {
public:
    explicit DenseOperator(const Dense& d) : d_(d) {}
    std::size_t rows() const override { return d_.rows; }
    std::size_t cols() const override { return d_.cols; }
    void apply(std::span<const float> x, std::span<float> y) const override {
        const auto r = d_.mul(std::vector<double>(x.begin(), x.end()));
        for (std::size_t i = 0; i < r.size(); ++i) y[i] = float(r[i]);
    }
    void apply_adjoint(std::span<const float> y, std::span<float> x) const override {
        const auto r = d_.mul_t(std::vector<double>(y.begin(), y.end()));
        for (std::size_t i = 0; i < r.size(); ++i) x[i] = float(r[i]);
    }

private:
    const Dense& d_;
};

// A tiny display: 3x3 views of 9x7 pixels, 3 layers, shifts of up to ~1.6 pixels.
inline lightfield::RayGeometry tiny_geometry(int layers = 3, int views = 3) {
    std::vector<double> depths;
    for (int k = 0; k < layers; ++k) depths.push_back(layers == 1 ? 0.0 : -3.0 + 6.0 * k / (layers - 1));
    return lightfield::RayGeometry(9, 7, 0.2, lightfield::RayGeometry::grid_views(views, views, 6.0, 5.0), depths);
}

inline std::vector<float> random_vector(std::size_t n, unsigned seed, float lo, float hi) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(lo, hi);
    std::vector<float> v(n);
    for (auto& x : v) x = u(rng);
    return v;
}

}  // namespace compdisp::test_util
