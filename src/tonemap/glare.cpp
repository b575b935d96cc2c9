#include "tonemap/glare.h"

#include <algorithm>
#include <cmath>
#include <complex>
#include <numbers>
#include <random>

#include <fmt/format.h>
#include <unsupported/Eigen/FFT>

#include "core/error.h"

namespace compdisp::tonemap {

namespace {

using Complex = std::complex<double>;

// In-place 2D FFT of a rows x cols grid (row-major), rows then columns.
void fft2(std::vector<Complex>& data, int cols, int rows, bool inverse) {
    Eigen::FFT<double> fft;
    std::vector<Complex> in(std::size_t(std::max(cols, rows))), out;
    for (int y = 0; y < rows; ++y) {
        in.assign(data.begin() + std::ptrdiff_t(y) * cols, data.begin() + std::ptrdiff_t(y + 1) * cols);
        inverse ? fft.inv(out, in) : fft.fwd(out, in);
        std::copy(out.begin(), out.end(), data.begin() + std::ptrdiff_t(y) * cols);
    }
    in.resize(std::size_t(rows));
    for (int x = 0; x < cols; ++x) {
        for (int y = 0; y < rows; ++y) in[std::size_t(y)] = data[std::size_t(y) * std::size_t(cols) + std::size_t(x)];
        inverse ? fft.inv(out, in) : fft.fwd(out, in);
        for (int y = 0; y < rows; ++y) data[std::size_t(y) * std::size_t(cols) + std::size_t(x)] = out[std::size_t(y)];
    }
}

int next_pow2(int n) {
    int p = 1;
    while (p < n) p *= 2;
    return p;
}

// The aperture on an N x N grid over a window of twice the pupil's diameter
// (so that |F{A}|², the Fourier transform of A's autocorrelation, is sampled
// without wrap-around): pupil disk, lens fibres, particles.
std::vector<Complex> aperture(const GlareParams& g) {
    const int n = g.grid;
    const double radius = n / 4.0;  // pupil radius in samples: diameter = half the window
    std::vector<Complex> a(std::size_t(n) * std::size_t(n), 0.0);
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            const double dx = x + 0.5 - n / 2.0, dy = y + 0.5 - n / 2.0, r = std::hypot(dx, dy);
            if (r > radius) continue;
            double t = 1.0;
            if (g.fibres > 0 && r > 1.0) {
                // Distance (samples, along the arc) to the nearest radial fibre line.
                const double step = 2 * std::numbers::pi / g.fibres;
                const double phi = std::atan2(dy, dx) + std::numbers::pi;
                const double off = std::abs(phi - step * std::round(phi / step));
                if (off * r < 0.5) t = g.fibre_transmittance;
            }
            a[std::size_t(y) * std::size_t(n) + std::size_t(x)] = t;
        }
    // Opaque particles: discs of 1 to 3 samples radius inside the pupil.
    std::mt19937 rng(g.seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0), size(1.0, 3.0);
    for (int p = 0; p < g.particles; ++p) {
        double px, py;
        do px = u(rng), py = u(rng);
        while (px * px + py * py > 1.0);
        px = n / 2.0 + px * radius, py = n / 2.0 + py * radius;
        const double pr = size(rng);
        for (int y = int(py - pr) - 1; y <= int(py + pr) + 1; ++y)
            for (int x = int(px - pr) - 1; x <= int(px + pr) + 1; ++x)
                if (x >= 0 && y >= 0 && x < n && y < n && std::hypot(x + 0.5 - px, y + 0.5 - py) <= pr)
                    a[std::size_t(y) * std::size_t(n) + std::size_t(x)] = 0.0;
    }
    return a;
}

}  // namespace

GlareParams parse_glare(const ConfigNode& n) {
    GlareParams g;
    g.enabled = n.boolean("enabled", g.enabled);
    g.threshold = n.number("threshold", g.threshold, {0.1, 1e4});
    g.strength = n.number("strength", g.strength, {0.0, 100.0});
    g.pupil_mm = n.number("pupil_mm", g.pupil_mm, {1.0, 9.0});
    g.fibres = n.integer("fibres", g.fibres, 0, 1000);
    g.fibre_transmittance = n.number("fibre_transmittance", g.fibre_transmittance, {0.0, 1.0});
    g.particles = n.integer("particles", g.particles, 0, 100000);
    g.seed = unsigned(n.integer("seed", int(g.seed), 0, 1 << 30));
    g.grid = n.integer("grid", g.grid, 64, 1024);
    if (g.grid & (g.grid - 1)) n.fail("grid", "a power of two in [64, 1024]", std::to_string(g.grid), "value out of range");
    return g;
}

Json to_json(const GlareParams& g) {
    return {{"enabled", g.enabled}, {"threshold", g.threshold}, {"strength", g.strength}, {"pupil_mm", g.pupil_mm},
            {"fibres", g.fibres}, {"fibre_transmittance", g.fibre_transmittance}, {"particles", g.particles},
            {"seed", g.seed}, {"grid", g.grid}};
}

GlarePsf eye_psf(const GlareParams& g, double ppd) {
    const int n = g.grid;
    std::vector<Complex> field = aperture(g);
    fft2(field, n, n, false);
    std::vector<double> intensity(field.size());
    for (std::size_t i = 0; i < field.size(); ++i) intensity[i] = std::norm(field[i]);
    // Frequency index k (after the shift to -n/2 .. n/2-1) is the angle k lambda / L, L = 2 pupil diameters.
    const double window_m = 2.0 * g.pupil_mm * 1e-3;
    const double deg = 180.0 / std::numbers::pi;
    constexpr int kWavelengths = 12;
    const double lambda_max = 700e-9;
    GlarePsf psf;
    psf.radius = int(std::floor((n / 2.0 - 1) * lambda_max / window_m * deg * ppd));
    const int side = 2 * psf.radius + 1;
    for (auto& ch : psf.rgb) ch.assign(std::size_t(side) * std::size_t(side), 0.0f);
    std::array<std::vector<double>, 3> acc;
    for (auto& ch : acc) ch.assign(std::size_t(side) * std::size_t(side), 0.0);
    const std::array<double, 3> centre = {600e-9, 550e-9, 450e-9}, width = {40e-9, 40e-9, 30e-9};
    for (int w = 0; w < kWavelengths; ++w) {
        const double lambda = 400e-9 + 300e-9 * (w + 0.5) / kWavelengths;
        const double px_per_index = lambda / window_m * deg * ppd;  // display pixels per frequency index
        std::array<double, 3> weight;
        for (int c = 0; c < 3; ++c) weight[std::size_t(c)] = std::exp(-0.5 * std::pow((lambda - centre[std::size_t(c)]) / width[std::size_t(c)], 2));
        for (int v = 0; v < n; ++v)
            for (int u = 0; u < n; ++u) {
                if (u == n / 2 || v == n / 2) continue;  // -n/2 has no +n/2 partner: keep the PSF symmetric
                const int ku = u < n / 2 ? u : u - n, kv = v < n / 2 ? v : v - n;
                const int bx = int(std::lround(ku * px_per_index)), by = int(std::lround(kv * px_per_index));
                if (bx * bx + by * by > psf.radius * psf.radius) continue;  // a disc, not the grid's square
                const double e = intensity[std::size_t(v) * std::size_t(n) + std::size_t(u)];
                const std::size_t at = std::size_t(by + psf.radius) * std::size_t(side) + std::size_t(bx + psf.radius);
                for (int c = 0; c < 3; ++c) acc[std::size_t(c)][at] += weight[std::size_t(c)] * e;
            }
    }
    double core = 0;
    for (int c = 0; c < 3; ++c) {
        double sum = 0;
        for (double v : acc[std::size_t(c)]) sum += v;
        CD_ASSERT(sum > 0, "eye_psf: empty PSF");
        for (std::size_t i = 0; i < acc[std::size_t(c)].size(); ++i) psf.rgb[std::size_t(c)][i] = float(acc[std::size_t(c)][i] / sum);
        core += psf.at(c, 0, 0) / 3.0;
    }
    psf.core_fraction = core;
    return psf;
}

Image scatter_light(const Image& rgb, const GlarePsf& psf) {
    CD_ASSERT(rgb.channels() == 3, "scatter_light: RGB");
    const int w = rgb.width(), h = rgb.height();
    const int r = psf.radius, pw = next_pow2(w + 2 * r), ph = next_pow2(h + 2 * r);
    Image out(w, h, 3);
    for (int c = 0; c < 3; ++c) {
        std::vector<Complex> img(std::size_t(pw) * std::size_t(ph), 0.0), ker(img.size(), 0.0);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) img[std::size_t(y) * std::size_t(pw) + std::size_t(x)] = rgb.at(x, y, c);
        // The PSF less its centre (the pixel shows its own light), wrapped around (0, 0).
        for (int dy = -r; dy <= r; ++dy)
            for (int dx = -r; dx <= r; ++dx)
                if (dx || dy) ker[std::size_t((dy + ph) % ph) * std::size_t(pw) + std::size_t((dx + pw) % pw)] = psf.at(c, dx, dy);
        fft2(img, pw, ph, false);
        fft2(ker, pw, ph, false);
        for (std::size_t i = 0; i < img.size(); ++i) img[i] *= ker[i];
        fft2(img, pw, ph, true);  // Eigen's inverse is scaled by 1/n
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x)
                out.at(x, y, c) = float(std::max(0.0, img[std::size_t(y) * std::size_t(pw) + std::size_t(x)].real()));
    }
    return out;
}

GlareStats add_glare(const Image& scene, Image& relative, double peak_nits, double black_nits, double ppd,
                     const GlareParams& g) {
    CD_ASSERT(scene.channels() == 3 && relative.channels() == 3 && scene.width() == relative.width() &&
                  scene.height() == relative.height(),
              "add_glare: RGB images of one size");
    GlareStats st;
    if (!g.enabled || g.strength <= 0) return st;
    const int w = scene.width(), h = scene.height();
    const double span = peak_nits - black_nits, limit = g.threshold * peak_nits;
    // The excess each highlight pixel could not show, display-relative.
    std::array<std::vector<double>, 3> excess;
    for (auto& e : excess) e.assign(std::size_t(w) * std::size_t(h), 0.0);
    for (std::size_t i = 0; i < scene.pixel_count(); ++i) {
        const float* s = scene.data() + 3 * i;
        const double y = 0.2126 * s[0] + 0.7152 * s[1] + 0.0722 * s[2];
        if (y <= limit) continue;
        ++st.highlight_pixels;
        for (int c = 0; c < 3; ++c) {
            const double shown = black_nits + span * relative.data()[3 * i + std::size_t(c)];
            excess[std::size_t(c)][i] = std::max(0.0, (double(s[c]) - shown) / span);
        }
    }
    if (st.highlight_pixels == 0) return st;
    Image ex(w, h, 3);
    for (std::size_t i = 0; i < ex.pixel_count(); ++i)
        for (int c = 0; c < 3; ++c) ex.data()[3 * i + std::size_t(c)] = float(excess[std::size_t(c)][i]);
    const Image glare = scatter_light(ex, eye_psf(g, ppd));
    for (std::size_t i = 0; i < glare.value_count(); ++i) {
        float& v = relative.data()[i];
        const double before = v;
        v = float(std::min(1.0, before + g.strength * double(glare.data()[i])));
        st.max_added = std::max(st.max_added, double(v) - before);
        st.added_energy += double(v) - before;
    }
    return st;
}

}  // namespace compdisp::tonemap
