#include "tonemap/display_adaptive.h"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <memory>

#include "core/color.h"
#include "core/error.h"
#include "core/parallel.h"
#include "tonemap/fastmath.h"
#include "tonemap/kernels.h"
#include "tonemap/qp.h"

namespace compdisp::tonemap {

namespace {
constexpr double kMinLuminance = 1e-8;  // pfstmo's MIN_PHVAL: the darkest value taken into the log domain
constexpr double kMaxLuminance = 1e8;
constexpr double kContrastThreshold = 0.0043;  // approximate discrimination threshold, log10 units
constexpr double kContrastRange = 0.7;         // contrasts beyond ±0.7 log10 are not counted
constexpr float kKernel[5] = {0.05f, 0.25f, 0.4f, 0.25f, 0.05f};
constexpr float kLog10Of2 = 0.301029996f;
constexpr float kLog2Of10 = 3.32192809f;

int mirror(int l, int n) {
    if (l < 0) l = -l;
    if (l >= n) l = 2 * n - 2 - l;
    return std::clamp(l, 0, n - 1);
}
}  // namespace

double daly_csf(double rho, double nits, double viewing_distance_m) {
    if (rho <= 0.0) return 0.0;
    constexpr double kPeakGain = 250.0, kEps = 0.9, kImageArea = 1.0;  // 1 deg² field
    const double l = std::max(nits, 1e-10);
    const double a = 0.801 * std::pow(1.0 + 0.7 / l, -0.2);
    const double b = 0.3 * std::pow(1.0 + 100.0 / l, 0.15);
    auto s = [&](double r) {
        const double b1 = b * kEps * r;
        return std::pow(std::pow(3.23 * std::pow(r * r * kImageArea, -0.3), 5.0) + 1.0, -0.2) * a * kEps * r *
               std::exp(-b1) * std::sqrt(1.0 + 0.06 * std::exp(b1));
    };
    // Accommodation at the viewing distance shifts the curve (Daly's r_a; on-axis, eccentricity 0).
    const double r_a = 0.856 * std::pow(viewing_distance_m, 0.14);
    return kPeakGain * std::min(s(rho), s(rho / r_a));
}

double contrast_transducer(double g, double sensitivity) {
    const double w = std::pow(10.0, std::abs(g)) - 1.0;
    const double sc = sensitivity * w;
    const double r = 3.291 * (std::cbrt(1.0 + sc * sc * sc) - 1.0) / (0.2599 * std::pow(3.433 + sc, 0.8));
    return g < 0 ? -r : r;
}

std::vector<double> band_frequencies(double ppd) {
    std::vector<double> f;
    for (int k = 0; k < 8; ++k) {
        const double b = 0.5 * ppd / double(1 << k);
        f.push_back(b);
        if (b <= 3.0) break;
    }
    return f;
}

namespace {
// Horizontal pass of image rows [ra, rb); `in` and `out` point at row `base`.
void blur_rows(const float* in, float* out, int w, int base, int ra, int rb, int step) {
    const float k0 = kKernel[0], k1 = kKernel[1], k2 = kKernel[2];
    const int lo = std::min(2 * step, w), hi = std::max(lo, w - 2 * step);
    for (int r = ra; r < rb; ++r) {
        const float* s = in + std::size_t(r - base) * std::size_t(w);
        float* d = out + std::size_t(r - base) * std::size_t(w);
        auto edge = [&](int c) {
            d[c] = k0 * (s[mirror(c - 2 * step, w)] + s[mirror(c + 2 * step, w)]) +
                   k1 * (s[mirror(c - step, w)] + s[mirror(c + step, w)]) + k2 * s[c];
        };
        for (int c = 0; c < lo; ++c) edge(c);
        kernels::blur_row_interior(s, d, lo, hi, step);
        for (int c = hi; c < w; ++c) edge(c);
    }
}
// Vertical pass for image rows [ra, rb) of an image of height h, mirrored at
// its borders; `in` and `out` point at row `base` and hold every row referenced.
void blur_columns(const float* in, float* out, int w, int h, int base, int ra, int rb, int step) {
    auto row = [&](int r) { return in + std::size_t(mirror(r, h) - base) * std::size_t(w); };
    for (int r = ra; r < rb; ++r)
        kernels::blur_column_row(row(r - 2 * step), row(r - step), row(r), row(r + step), row(r + 2 * step),
                                 out + std::size_t(r - base) * std::size_t(w), std::size_t(w));
}
}  // namespace

void pyramid_blur(const float* in, float* out, float* tmp, int w, int h, int step) {
    parallel_for(0, h, [&](std::int64_t r) { blur_rows(in, tmp, w, 0, int(r), int(r) + 1, step); });
    parallel_for(0, h, [&](std::int64_t r) { blur_columns(tmp, out, w, h, 0, int(r), int(r) + 1, step); });
}

ContrastStatistics contrast_statistics(const float* lum, int w, int h, double ppd, double delta, float min_positive) {
    CD_ASSERT(w > 0 && h > 0, "contrast statistics of an empty image");
    ContrastStatistics st;
    st.delta = delta;
    st.l_min = -8.0;
    st.x_count = int(std::lround(16.0 / delta)) + 1;
    const int half = int(std::lround(kContrastRange / delta));
    st.g_count = 2 * half + 1;
    st.band_cpd = band_frequencies(ppd);
    const int bands = st.bands();
    st.counts.assign(std::size_t(bands) * std::size_t(st.g_count) * std::size_t(st.x_count), 0.0);

    const std::size_t n = std::size_t(w) * std::size_t(h);
    // The darkest positive value stands in for zeros (log of 0).
    if (min_positive < 0.0f) {
        const int chunks = std::clamp(h, 1, 64);
        auto chunk_min = std::vector<float>(std::size_t(chunks), float(kMaxLuminance));
        parallel_for(0, chunks, [&](std::int64_t k) {
            const std::size_t b = n * std::size_t(k) / std::size_t(chunks), e = n * std::size_t(k + 1) / std::size_t(chunks);
            float m = float(kMaxLuminance);
            for (std::size_t i = b; i < e; ++i) m = lum[i] > 0.0f && lum[i] < m ? lum[i] : m;
            chunk_min[std::size_t(k)] = m;
        });
        min_positive = *std::min_element(chunk_min.begin(), chunk_min.end());
    }
    const float min_val = min_positive > 0.0f && min_positive < float(kMaxLuminance) ? std::max(min_positive, float(kMinLuminance)) : float(kMinLuminance);

    // One parallel region for the whole pyramid: each band of rows carries the
    // halo that later levels need (2·2^k rows per level k) and recomputes it,
    // so threads never wait for each other between levels.
    const int gx = st.g_count * st.x_count;
    const int parts = std::max(1, std::min(thread_count(), h));
    auto reach = std::vector<int>(std::size_t(bands)), in_reach = std::vector<int>(std::size_t(bands));  // rows beyond a band
    for (int f = bands - 1, r = 0; f >= 0; --f) {
        reach[std::size_t(f)] = r;
        r += 2 * (1 << f);
        in_reach[std::size_t(f)] = r;
    }
    std::vector<std::uint32_t> hist(std::size_t(parts) * std::size_t(bands) * std::size_t(gx), 0u);
    const float inv_delta = float(1.0 / delta), x_origin = float(-st.l_min / delta) + 0.5f, g_origin = float(half) + 0.5f;
    const kernels::BinParams bins{inv_delta, x_origin, g_origin, float(kContrastThreshold), float(delta / 2),
                                  st.x_count, st.g_count, half};
    parallel_for(0, parts, [&](std::int64_t k) {
        const int r0 = int(std::int64_t(h) * k / parts), r1 = int(std::int64_t(h) * (k + 1) / parts);
        const int wa = std::max(0, r0 - in_reach[0]), wb = std::min(h, r1 + in_reach[0]);
        const std::size_t m = std::size_t(wb - wa) * std::size_t(w);
        // Scratch planes, written before they are read (no zero fill).
        std::unique_ptr<float[]> high_buf(new float[m]), low_buf(new float[m]), tmp_buf(new float[m]);
        float* high = high_buf.get();
        float* low = low_buf.get();
        float* tmp = tmp_buf.get();
        kernels::log10_clamped(lum + std::size_t(wa) * std::size_t(w), high, m, min_val, float(kMaxLuminance));
        for (int f = 0; f < bands; ++f) {
            const int step = 1 << f;
            blur_rows(high, tmp, w, wa, std::max(0, r0 - in_reach[std::size_t(f)]), std::min(h, r1 + in_reach[std::size_t(f)]), step);
            blur_columns(tmp, low, w, h, wa, std::max(0, r0 - reach[std::size_t(f)]), std::min(h, r1 + reach[std::size_t(f)]), step);
            std::uint32_t* hk = hist.data() + (std::size_t(k) * std::size_t(bands) + std::size_t(f)) * std::size_t(gx);
            const std::size_t off = std::size_t(r0 - wa) * std::size_t(w);
            kernels::bin_contrasts(bins, high + off, low + off, std::size_t(r1 - r0) * std::size_t(w), hk);
            std::swap(high, low);
        }
    });
    for (int band = 0; band < bands; ++band) {
        for (int k = 0; k < parts; ++k) {
            const std::uint32_t* hk = hist.data() + (std::size_t(k) * std::size_t(bands) + std::size_t(band)) * std::size_t(gx);
            for (int gi = 0; gi < st.g_count; ++gi)
                for (int xi = 0; xi < st.x_count; ++xi)
                    st.at(xi, gi, band) += hk[std::size_t(gi) * std::size_t(st.x_count) + std::size_t(xi)];
        }
        for (int xi = 0; xi < st.x_count; ++xi) {
            // A flat field with no contrast at all would leave its level out of the
            // problem; a token pair of threshold contrasts keeps it in.
            if (st.at(xi, half, band) == 0) continue;
            bool gradient = false;
            for (int gi = 0; gi < st.g_count && !gradient; ++gi) gradient = gi != half && st.at(xi, gi, band) != 0;
            if (!gradient) {
                st.at(xi, half + 1, band) += 1;
                st.at(xi, half - 1, band) += 1;
            }
        }
        for (int gi = 0; gi < st.g_count; ++gi)
            if (gi != half)
                for (int xi = 0; xi < st.x_count; ++xi) st.total += st.at(xi, gi, band);
    }
    return st;
}

double ToneCurve::map_log(double lx) const {
    if (x.empty()) return 0.0;
    const double d = x.size() > 1 ? x[1] - x[0] : 1.0;
    const double f = (lx - x.front()) / d;
    if (f <= 0) return y.front();
    if (f >= double(x.size() - 1)) return y.back();
    const std::size_t i = std::size_t(f);
    const double t = f - double(i);
    return y[i] + (y[i + 1] - y[i]) * t;
}

namespace {
struct Equation {
    int from, to;        // nodes: the contrast spans segments [from, to)
    int var_begin, var_end;  // the variables of those segments, inclusive
    int band, back;      // frequency band and background node (display sensitivity)
    double target;       // the scene's contrast response
    double weight;       // how often the contrast occurs
};

// Node values of the curve for rises x: the top node at the display maximum,
// merged segments sharing their variable's rise evenly (pfstmo's compute_y).
void curve_from_rises(const Eigen::VectorXd& x, const std::vector<int>& skip, double log_min, double range,
                      std::vector<double>& y) {
    const int nodes = int(skip.size()) + 1;
    y.assign(std::size_t(nodes), 0.0);
    double cy = log_min + range - x.sum(), dy = 0.0;
    for (int i = 0; i < nodes - 1; ++i) {
        if (skip[std::size_t(i)] != -1) {
            int j = i + 1;
            while (j < nodes - 1 && skip[std::size_t(j)] == -1) ++j;
            if (j == nodes - 1) {  // the last variable: its rise ends the curve
                dy = 0.0;
                y[std::size_t(i)] = cy;
                cy += x[skip[std::size_t(i)]];
                continue;
            }
            dy = x[skip[std::size_t(i)]] / double(j - i);
        }
        y[std::size_t(i)] = cy;
        cy += dy;
    }
    y[std::size_t(nodes - 1)] = cy;
}
}  // namespace

ToneCurve optimize_tone_curve(const ContrastStatistics& st, const TonemapDisplay& display, const DisplayAdaptiveParams& p) {
    const int X = st.x_count, half = (st.g_count - 1) / 2, bands = st.bands();
    const double log_min = std::log10(display.min_nits()), log_max = std::log10(display.max_nits());
    const double range = log_max - log_min;
    const double vd = display.viewing_distance_m;
    ToneCurve tc;
    tc.x.resize(std::size_t(X));
    for (int i = 0; i < X; ++i) tc.x[std::size_t(i)] = st.x(i);

    // Display-side sensitivity per band, tabulated on the nodes and interpolated in log luminance.
    std::vector<double> csf_lut(std::size_t(bands) * std::size_t(X));
    for (int f = 0; f < bands; ++f)
        for (int i = 0; i < X; ++i)
            csf_lut[std::size_t(f) * std::size_t(X) + std::size_t(i)] = daly_csf(st.band_cpd[std::size_t(f)], std::pow(10.0, st.x(i)), vd);
    auto display_csf = [&](int f, double ylog) {
        const double fi = (ylog - st.l_min) / st.delta;
        const double* lut = csf_lut.data() + std::size_t(f) * std::size_t(X);
        if (fi <= 0) return lut[0];
        if (fi >= X - 1) return lut[X - 1];
        const int i = int(fi);
        return lut[i] + (lut[i + 1] - lut[i]) * (fi - i);
    };
    auto scene_csf = [&](int f, int node) {
        const double adapt = p.scene_adaptation_nits > 0 ? p.scene_adaptation_nits : std::pow(10.0, st.x(node));
        return daly_csf(st.band_cpd[std::size_t(f)], adapt, vd);
    };

    // The contrast terms: every (background, contrast, band) bin that occurs.
    std::vector<Equation> eqs;
    std::vector<char> used(std::size_t(X - 1), 0);
    int lo_seg = X - 1, hi_seg = 0;
    for (int f = 0; f < bands; ++f) {
        const double s_fixed = p.scene_adaptation_nits > 0 ? scene_csf(f, 0) : 0.0;
        for (int i = 0; i < X; ++i)
            for (int j = std::max(0, i - half); j <= std::min(X - 1, i + half); ++j) {
                const double count = st.at(i, j - i + half, f);
                if (i == j || count == 0) continue;
                const int from = std::min(i, j), to = std::max(i, j);
                for (int l = from; l < to; ++l) used[std::size_t(l)] = 1;
                lo_seg = std::min(lo_seg, from);
                hi_seg = std::max(hi_seg, to - 1);
                const double s = p.scene_adaptation_nits > 0 ? s_fixed : scene_csf(f, i);
                eqs.push_back({from, to, 0, 0, f, i,
                               contrast_transducer((st.x(to) - st.x(from)) * p.contrast_enhancement, s), count});
            }
    }
    int white_i = -1;
    if (p.white_nits > 0) {
        const double wl = std::log10(p.white_nits);
        white_i = 0;
        for (int i = X - 1; i >= 0; --i)
            if (st.x(i) <= wl) {
                white_i = i;
                break;
            }
        white_i = std::min(white_i, X - 2);
        used[std::size_t(white_i)] = 1;
        lo_seg = std::min(lo_seg, white_i);
        hi_seg = std::max(hi_seg, white_i);
    }
    if (eqs.empty() && white_i < 0) {
        // Nothing to preserve (cannot happen for a real image, see the token
        // contrasts above): show everything at the middle of the display range.
        tc.y.assign(std::size_t(X), 0.5 * (log_min + log_max));
        tc.converged = true;
        return tc;
    }

    // Variables: each used segment, and one per run of unused segments
    // between used ones (a "framework" gap), merged segments sharing it.
    std::vector<int> skip(std::size_t(X - 1), -1);
    int vars = 0;
    for (int l = 0; l < X - 1; ++l) {
        if (l < lo_seg || l > hi_seg) continue;
        if (!used[std::size_t(l)] && l > 0 && !used[std::size_t(l - 1)]) continue;
        skip[std::size_t(l)] = vars++;
    }
    const double anchor_weight = st.total * 0.1;  // strength of white and framework anchoring (pfstmo)
    if (white_i >= 0) eqs.push_back({white_i, X - 1, 0, 0, 0, white_i, 0.0, anchor_weight});
    // Gaps with no contrast across them keep the contrast between their ends.
    for (int i = lo_seg; i <= hi_seg; ++i) {
        if (used[std::size_t(i)]) continue;
        int to = i + 1;
        while (!used[std::size_t(to)]) ++to;
        const double s = scene_csf(bands - 1, p.scene_adaptation_nits > 0 ? 0 : i);
        eqs.push_back({i, to, 0, 0, bands - 1, to, contrast_transducer((st.x(to) - st.x(i)) * p.contrast_enhancement, s),
                       anchor_weight});
        i = to;
    }
    for (auto& e : eqs) {
        e.var_begin = -1;
        for (int l = e.from; l < e.to; ++l) {
            if (skip[std::size_t(l)] < 0) continue;
            if (e.var_begin < 0) e.var_begin = skip[std::size_t(l)];
            e.var_end = skip[std::size_t(l)];
        }
        CD_ASSERT(e.var_begin >= 0, "tone curve: a contrast term without variables ({}..{})", e.from, e.to);
    }
    tc.variables = vars;
    tc.equations = int(eqs.size());

    const int L = vars;
    Eigen::VectorXd x = Eigen::VectorXd::Constant(L, range / double(L));
    std::vector<double> prefix(std::size_t(L) + 1), fdiff(std::size_t(L) + 1);
    Eigen::MatrixXd R(L, L), H(L, L);
    Eigen::VectorXd fvec(L);
    const ToneCurveQp qp;
    curve_from_rises(x, skip, log_min, range, tc.y);
    const double min_delta = st.delta / 10.0;
    for (int it = 0; it < p.max_iterations; ++it) {
        tc.iterations = it + 1;
        prefix[0] = 0;
        for (int v = 0; v < L; ++v) prefix[std::size_t(v) + 1] = prefix[std::size_t(v)] + x[v];
        R.setZero();
        std::fill(fdiff.begin(), fdiff.end(), 0.0);
        for (const auto& e : eqs) {
            const double ax = prefix[std::size_t(e.var_end) + 1] - prefix[std::size_t(e.var_begin)];
            const double denom = std::abs(ax) < 1e-4 ? 1.0 : ax;
            // Linearized transducer: T(A x) ≈ K · A x at the current curve.
            const double k = contrast_transducer(ax, display_csf(e.band, tc.y[std::size_t(e.back)])) / denom;
            R(e.var_begin, e.var_end) += e.weight * k * k;
            const double c = -e.weight * k * e.target;
            fdiff[std::size_t(e.var_begin)] += c;
            fdiff[std::size_t(e.var_end) + 1] -= c;
        }
        // H(p, q) = Σ over terms whose variable range covers both p and q:
        // a 2-D prefix (over begin) / suffix (over end) sum of R.
        for (int a = 0; a < L; ++a)
            for (int b = L - 1; b >= a; --b) {
                double v = R(a, b);
                if (a > 0) v += H(a - 1, b);
                if (b + 1 < L) v += H(a, b + 1);
                if (a > 0 && b + 1 < L) v -= H(a - 1, b + 1);
                H(a, b) = v;
            }
        for (int a = 0; a < L; ++a)
            for (int b = 0; b < a; ++b) H(a, b) = H(b, a);
        double run = 0;
        for (int v = 0; v < L; ++v) {
            run += fdiff[std::size_t(v)];
            fvec[v] = run;
        }
        const QpResult r = qp.solve(H, fvec, range, &x);
        tc.qp_iterations += r.iterations;
        const double change = (r.x - x).cwiseAbs().maxCoeff();
        x = r.x;
        curve_from_rises(x, skip, log_min, range, tc.y);
        if (change <= min_delta) {
            tc.converged = true;
            break;
        }
    }
    // The objective at the result, with the exact (not linearized) transducer.
    prefix[0] = 0;
    for (int v = 0; v < L; ++v) prefix[std::size_t(v) + 1] = prefix[std::size_t(v)] + x[v];
    double obj = 0;
    for (const auto& e : eqs) {
        const double ax = prefix[std::size_t(e.var_end) + 1] - prefix[std::size_t(e.var_begin)];
        const double d = contrast_transducer(ax, display_csf(e.band, tc.y[std::size_t(e.back)])) - e.target;
        obj += e.weight * d * d;
    }
    tc.objective = obj;
    return tc;
}

CurveLut curve_lut(const ToneCurve& curve, double saturation) {
    const int X = int(curve.x.size());
    CD_ASSERT(X >= 2, "tone curve with {} nodes", X);
    CurveLut lut;
    lut.out_nits.resize(std::size_t(X));
    lut.exponent.resize(std::size_t(X));
    for (int i = 0; i < X; ++i) {
        lut.out_nits[std::size_t(i)] = float(std::pow(10.0, curve.y[std::size_t(i)]));
        if (i + 1 < X) {
            const double c = std::max((curve.y[std::size_t(i) + 1] - curve.y[std::size_t(i)]) /
                                          (curve.x[std::size_t(i) + 1] - curve.x[std::size_t(i)]),
                                      0.0);
            constexpr double k1 = 1.48, k2 = 0.82;
            const double ck = std::pow(c, k2);
            lut.exponent[std::size_t(i)] = float((1.0 + k1) * ck / (1.0 + k1 * ck) * saturation);
        }
    }
    lut.exponent[std::size_t(X) - 1] = 1.0f;  // as pfstmo: no correction beyond the last node
    lut.x0 = float(curve.x[0]);
    lut.inv_dx = float(1.0 / (curve.x[1] - curve.x[0]));
    return lut;
}

void apply_tone_curve(const CurveLut& lut, const TonemapDisplay& display, const float* rgb, float* relative,
                      std::size_t pixels) {
    const auto w = luminance_weights(Primaries::rec709);
    const kernels::CurveTables t{lut.out_nits.data(), lut.exponent.data(), int(lut.out_nits.size()), lut.x0, lut.inv_dx,
                                 float(w[0]), float(w[1]), float(w[2]), float(display.min_nits()),
                                 float(1.0 / (display.model.peak_nits - display.model.black_nits))};
    kernels::apply_curve(t, rgb, relative, pixels);
}

void apply_tone_curve(const Image& scene, const ToneCurve& curve, const TonemapDisplay& display, double saturation,
                      Image& relative) {
    CD_ASSERT(scene.channels() == 3 && relative.same_shape(scene), "apply_tone_curve: RGB images of one size");
    const CurveLut lut = curve_lut(curve, saturation);
    const float* src = scene.data();
    float* dst = relative.data();
    parallel_for_chunks(0, std::int64_t(scene.pixel_count()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        apply_tone_curve(lut, display, src + b * 3, dst + b * 3, std::size_t(e - b));
    });
}

}  // namespace compdisp::tonemap
