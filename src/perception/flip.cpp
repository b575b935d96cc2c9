// LDR-FLIP (Andersson et al., HPG 2020). Two pipelines on the same pair:
//
//  colour:  sRGB -> linear RGB -> XYZ -> YCxCz; each opponent channel filtered
//           with its contrast-sensitivity kernel (a sum of Gaussians); back to
//           linear RGB, clamped to the unit cube; CIELAB with the Hunt
//           adjustment; HyAB distance, raised to qc and remapped to [0, 1].
//  feature: the normalized achromatic channel (Y / Y_white) filtered with the
//           first and second derivative of a Gaussian (edges and points); the
//           larger difference of the two response magnitudes, scaled and
//           raised to qf.
//  final:   colour_error ^ (1 - feature_error).
//
// Every 2-D kernel in FLIP is separable (a Gaussian, or a derivative of one
// times a Gaussian), so everything runs as a horizontal pass (stage 1: decode a
// row, filter it into 7 planes per image) followed by a vertical pass that also
// does the per-pixel maths (stage 2). All kernels are symmetric or
// antisymmetric, and each pass is written around its centre tap so that a
// constant signal goes through a smoothing kernel unchanged and through a
// derivative kernel to exactly 0, as the kernels' normalization says it should.
#include "perception/flip.h"

#include <algorithm>
#include <array>
#include <limits>
#include <tuple>
#include <bit>
#include <cmath>
#include <cstdint>
#include <memory>
#include <numbers>
#include <vector>

#include <fmt/format.h>

#include "core/color.h"
#include "core/parallel.h"
#include "perception/filter.h"

namespace compdisp {

namespace {

// --- constants of LDR-FLIP (paper §3; NVlabs/flip reference implementation) ---
constexpr double kQc = 0.7;   // colour-difference exponent
constexpr double kPc = 0.4;   // remap knee, as a fraction of cmax
constexpr double kPt = 0.95;  // remapped value at the knee
constexpr double kQf = 0.5;   // feature-difference exponent
constexpr double kW = 0.082;  // peak-to-trough width of the edge detector, degrees

// Contrast sensitivity of each opponent channel: a1 exp(-b1 f^2) + a2 exp(-b2 f^2)
// in frequency (f in cycles/degree), i.e. the spatial kernel
// a1 sqrt(pi/b1) exp(-pi^2 x^2/b1) + a2 sqrt(pi/b2) exp(-pi^2 x^2/b2), x in degrees.
// b2 = 1e-5 where a2 = 0 is the reference's placeholder; it only enters the radius.
struct CsfGaussians {
    double a1, b1, a2, b2;
};
constexpr CsfGaussians kCsfAchromatic{1.0, 0.0047, 0.0, 1e-5};
constexpr CsfGaussians kCsfRedGreen{1.0, 0.0053, 0.0, 1e-5};
constexpr CsfGaussians kCsfBlueYellow{34.1, 0.04, 13.5, 0.025};

// A symmetric (even) or antisymmetric (odd) kernel of radius r, stored as the
// taps at offsets +1..+r; the tap at -j is w[j-1] (even) or -w[j-1] (odd). An
// even kernel also carries the sum of all its taps (1 for a smoothing kernel, 0
// for the second-derivative detector); its centre tap is implied by that sum.
// Applied as a correlation: out[x] = sum_k tap[k] * in[x + k].
struct SymKernel {
    bool odd = false;
    float sum = 1.0f;
    std::vector<float> w;
    int radius() const { return int(w.size()); }
};

// A normalized sampled Gaussian as an even kernel.
SymKernel smoothing_kernel(double sigma, int radius) {
    const std::vector<float> g = gaussian_kernel(sigma, radius);
    SymKernel k;
    k.w.assign(g.begin() + radius + 1, g.end());
    return k;
}

// sum_{x=-r..r} exp(-x^2 / (2 sigma^2)): the unnormalized mass of a 1-D sampled Gaussian.
double gaussian_mass(double sigma, int radius) {
    double s = 0;
    for (int x = -radius; x <= radius; ++x) s += std::exp(-0.5 * x * x / (sigma * sigma));
    return s;
}

struct ChannelFilter {
    // One separable Gaussian, or (blue-yellow) two mixed as alpha*G1 + (1-alpha)*G2,
    // each G normalized, alpha chosen so the mixture equals the reference's
    // sum-of-Gaussians kernel normalized over the whole 2-D grid.
    SymKernel g1, g2;
    bool two = false;
    float alpha = 1.0f;
};

ChannelFilter make_csf_filter(const CsfGaussians& c, double ppd, int radius) {
    // exp(-pi^2 (x/ppd)^2 / b) is a Gaussian of sigma = ppd * sqrt(b / (2 pi^2)) pixels.
    constexpr double pi2 = std::numbers::pi * std::numbers::pi;
    const double s1 = ppd * std::sqrt(c.b1 / (2 * pi2));
    ChannelFilter f;
    f.g1 = smoothing_kernel(s1, radius);
    if (c.a2 != 0.0) {
        const double s2 = ppd * std::sqrt(c.b2 / (2 * pi2));
        f.g2 = smoothing_kernel(s2, radius);
        f.two = true;
        // The 2-D term i sums to a_i sqrt(pi/b_i) * mass_i^2 over the grid.
        const double m1 = gaussian_mass(s1, radius), m2 = gaussian_mass(s2, radius);
        const double w1 = c.a1 * std::sqrt(std::numbers::pi / c.b1) * m1 * m1;
        const double w2 = c.a2 * std::sqrt(std::numbers::pi / c.b2) * m2 * m2;
        f.alpha = float(w1 / (w1 + w2));
    }
    return f;
}

struct FeatureFilters {
    SymKernel gauss, edge, point;
};

// The edge (first derivative) and point (second derivative) detectors of the
// reference: along one axis -x g(x) or (x^2/sigma^2 - 1) g(x), positive taps
// scaled to sum to 1 and negative taps to -1; along the other axis g normalized
// to sum 1 (which is the reference's 2-D normalization, factored).
FeatureFilters make_feature_filters(double ppd) {
    const double sigma = 0.5 * kW * ppd;
    const int r = int(std::ceil(3 * sigma));
    FeatureFilters f;
    f.gauss = smoothing_kernel(sigma, r);

    std::vector<double> d1(r), d2(r);
    double d1_pos = 0, d2_pos = 0, d2_neg = 1.0;  // the centre tap of d2 is -g(0) = -1
    for (int j = 1; j <= r; ++j) {
        const double g = std::exp(-0.5 * j * j / (sigma * sigma));
        d1[j - 1] = -j * g;              // tap at +j; the tap at -j is +j g, the positive one
        d1_pos += j * g;                 // the positive half, one side
        d2[j - 1] = (j * j / (sigma * sigma) - 1) * g;
        (d2[j - 1] > 0 ? d2_pos : d2_neg) += 2 * std::abs(d2[j - 1]);
    }
    CD_ASSERT(d1_pos > 0 && d2_pos > 0, "FLIP feature kernels degenerate at sigma {}", sigma);
    f.edge.odd = true;
    f.point.sum = 0.0f;
    for (int j = 0; j < r; ++j) {
        f.edge.w.push_back(float(d1[j] / d1_pos));
        f.point.w.push_back(float(d2[j] / (d2[j] > 0 ? d2_pos : d2_neg)));
    }
    return f;
}

// A 1-channel float plane for intermediate results; left uninitialized, since
// every value is written before it is read.
class Plane {
public:
    Plane(int w, int h) : w_(w), h_(h), v_(new float[std::size_t(w) * std::size_t(h)]) {}
    int width() const { return w_; }
    int height() const { return h_; }
    float* row(int y) { return v_.get() + std::size_t(y) * std::size_t(w_); }
    const float* row(int y) const { return v_.get() + std::size_t(y) * std::size_t(w_); }

private:
    int w_, h_;
    std::unique_ptr<float[]> v_;
};

// out[x] = sum_k tap[k] * c[x + k] for x in [0, n); c must be readable on [-r, n + r).
void filter_line(const float* c, int n, const SymKernel& k, float* __restrict out) {
    const int r = k.radius();
    if (k.odd) {
        for (int x = 0; x < n; ++x) out[x] = 0.0f;
        for (int j = 1; j <= r; ++j) {
            const float wj = k.w[j - 1];
            for (int x = 0; x < n; ++x) out[x] += wj * (c[x + j] - c[x - j]);
        }
    } else {
        for (int x = 0; x < n; ++x) out[x] = k.sum * c[x];
        for (int j = 1; j <= r; ++j) {
            const float wj = k.w[j - 1];
            for (int x = 0; x < n; ++x) out[x] += wj * ((c[x + j] - c[x]) + (c[x - j] - c[x]));
        }
    }
}

// Vertical counterpart: row y of `plane` filtered along columns, edges repeated.
void filter_column(const Plane& plane, int y, const SymKernel& k, float* __restrict out) {
    const int n = plane.width(), h = plane.height(), r = k.radius();
    const float* c = plane.row(y);
    if (k.odd) {
        for (int x = 0; x < n; ++x) out[x] = 0.0f;
        for (int j = 1; j <= r; ++j) {
            const float wj = k.w[j - 1];
            const float* up = plane.row(std::max(y - j, 0));
            const float* dn = plane.row(std::min(y + j, h - 1));
            for (int x = 0; x < n; ++x) out[x] += wj * (dn[x] - up[x]);
        }
    } else {
        for (int x = 0; x < n; ++x) out[x] = k.sum * c[x];
        for (int j = 1; j <= r; ++j) {
            const float wj = k.w[j - 1];
            const float* up = plane.row(std::max(y - j, 0));
            const float* dn = plane.row(std::min(y + j, h - 1));
            for (int x = 0; x < n; ++x) out[x] += wj * ((dn[x] - c[x]) + (up[x] - c[x]));
        }
    }
}

// --- colour spaces ---
struct ColourSpace {
    float m[9];     // linear RGB -> XYZ
    float minv[9];  // XYZ -> linear RGB
    float white[3];      // XYZ of RGB (1, 1, 1)
    float inv_white[3];
};

ColourSpace make_colour_space() {
    const auto m = rgb_to_xyz_matrix(Primaries::rec709);
    const auto minv = xyz_to_rgb_matrix(Primaries::rec709);
    ColourSpace cs{};
    for (int i = 0; i < 9; ++i) cs.m[i] = float(m[i]), cs.minv[i] = float(minv[i]);
    for (int i = 0; i < 3; ++i) {
        const double w = m[3 * i] + m[3 * i + 1] + m[3 * i + 2];
        cs.white[i] = float(w);
        cs.inv_white[i] = float(1.0 / w);
    }
    return cs;
}

template <class T>
void mul3(const T* m, const T* v, T* out) {
    for (int i = 0; i < 3; ++i) out[i] = m[3 * i] * v[0] + m[3 * i + 1] * v[1] + m[3 * i + 2] * v[2];
}

// Cube root of a positive normal float: an exponent-thirding first guess (within
// about 4%) refined by two Halley steps (cubic convergence) in double, so the
// result is within 1 ulp (and cube_root(1) == 1); about twice as fast as
// std::cbrt, which otherwise is a large share of the per-pixel cost.
float cube_root(float x) {
    double y = std::bit_cast<float>(std::bit_cast<std::uint32_t>(x) / 3u + 0x2a5137a0u);
    const double xd = x;
    for (int i = 0; i < 2; ++i) {
        const double y3 = y * y * y;
        y *= (y3 + 2.0 * xd) / (2.0 * y3 + xd);
    }
    return float(y);
}
double cube_root(double x) { return std::cbrt(x); }

// CIELAB's companding function of a white-normalized tristimulus value.
template <class T>
T lab_f(T t) {
    constexpr T delta = T(6) / T(29);
    return t > delta * delta * delta ? cube_root(t) : t / (3 * delta * delta) + T(4) / T(29);
}

// Linear RGB -> Hunt-adjusted CIELAB (a*, b* scaled by L*/100).
template <class T>
void hunt_lab(const T* m, const T* inv_white, const T* rgb, T* out) {
    T xyz[3];
    mul3(m, rgb, xyz);
    const T fx = lab_f(xyz[0] * inv_white[0]), fy = lab_f(xyz[1] * inv_white[1]),
            fz = lab_f(xyz[2] * inv_white[2]);
    const T L = 116 * fy - 16;
    out[0] = L;
    out[1] = T(0.01) * L * 500 * (fx - fy);
    out[2] = T(0.01) * L * 200 * (fy - fz);
}

template <class T>
T hyab(const T* a, const T* b) {
    const T dl = a[0] - b[0], da = a[1] - b[1], db = a[2] - b[2];
    return std::abs(dl) + std::sqrt(da * da + db * db);
}

// cmax: HyAB between Hunt-adjusted pure green and pure blue, raised to qc.
double colour_cmax() {
    const auto m = rgb_to_xyz_matrix(Primaries::rec709);
    double inv_white[3];
    for (int i = 0; i < 3; ++i) inv_white[i] = 1.0 / (m[3 * i] + m[3 * i + 1] + m[3 * i + 2]);
    const double green[3] = {0, 1, 0}, blue[3] = {0, 0, 1};
    double lg[3], lb[3];
    hunt_lab(m.data(), inv_white, green, lg);
    hunt_lab(m.data(), inv_white, blue, lb);
    return std::pow(hyab(lg, lb), kQc);
}

// --- input decoding ---
// Most sRGB images come from 8-bit files, whose values are exactly k/255; those
// are decoded by table (the same srgb_to_linear values, without the pow).
struct Srgb8Table {
    float lin[256];
    Srgb8Table() {
        for (int k = 0; k < 256; ++k) lin[k] = srgb_to_linear(float(k) / 255.0f);
    }
    float decode(float v) const {  // v in [0, 1]
        const int k = int(v * 255.0f + 0.5f);
        return float(k) / 255.0f == v ? lin[k] : srgb_to_linear(v);
    }
};

// Reads pixel x of row y as linear RGB in [0, 1]. sRGB values are clamped to the
// code range and decoded; linear values are clamped, which is what encoding them
// to sRGB and decoding again amounts to (up to rounding). Grey is read as R = G = B.
struct Decoder {
    const Image& img;
    bool srgb;
    const Srgb8Table& table;

    void operator()(int x, int y, float* rgb) const {
        const float* p = img.pixel(x, y);
        for (int c = 0; c < 3; ++c) {
            const float v = std::clamp(p[img.channels() == 1 ? 0 : c], 0.0f, 1.0f);
            rgb[c] = srgb ? table.decode(v) : v;
        }
    }
};

Decoder make_decoder(const Image& img, const char* name) {
    if (img.channels() != 1 && img.channels() != 3 && img.channels() != 4)
        throw_user_error(name, "channels", "1, 3 or 4", fmt::format("{}", img.channels()),
                         "FLIP needs a grey, RGB or RGBA image");
    if (img.encoding() != Encoding::srgb && img.encoding() != Encoding::linear)
        throw_user_error(name, "encoding", "srgb or linear", to_string(img.encoding()),
                         "LDR-FLIP compares display-referred images in [0, 1]; tone-map HDR images first");
    static const Srgb8Table table;
    return Decoder{img, img.encoding() == Encoding::srgb, table};
}

struct Kernels {
    ChannelFilter csf[3];  // Y, Cx, Cz
    FeatureFilters feat;
    int pad = 0;           // the largest horizontal radius
};

// The horizontally filtered planes of one image.
struct Planes {
    Plane y, cx, cz1, cz2;  // colour: CSF pass along rows (cz2: the second blue-yellow Gaussian)
    Plane gauss, edge, point;  // feature: Gaussian / edge / point along rows, on Y/Y_white
    Planes(int w, int h, bool two_cz)
        : y(w, h), cx(w, h), cz1(w, h), cz2(two_cz ? w : 0, two_cz ? h : 0), gauss(w, h), edge(w, h), point(w, h) {}
};

// Stage 1: decode each row to YCxCz, filter it along the row into the planes.
void horizontal_pass(const Decoder& dec, const ColourSpace& cs, const Kernels& k, Planes& out) {
    const int w = dec.img.width(), h = dec.img.height(), pad = k.pad;
    parallel_for_chunks(0, h, 8, [&](std::int64_t y0, std::int64_t y1) {
        const std::size_t len = std::size_t(w) + 2 * std::size_t(pad);
        std::vector<float> bufY(len), bufCx(len), bufCz(len), bufN(len);
        float* lines[4] = {bufY.data() + pad, bufCx.data() + pad, bufCz.data() + pad, bufN.data() + pad};
        for (int y = int(y0); y < int(y1); ++y) {
            for (int x = 0; x < w; ++x) {
                float rgb[3], xyz[3];
                dec(x, y, rgb);
                mul3(cs.m, rgb, xyz);
                const float X = xyz[0] * cs.inv_white[0], Y = xyz[1] * cs.inv_white[1],
                            Z = xyz[2] * cs.inv_white[2];
                lines[0][x] = 116.0f * Y - 16.0f;
                lines[1][x] = 500.0f * (X - Y);
                lines[2][x] = 200.0f * (Y - Z);
                // The reference's (Y_ycxcz + 16) / 116: luminance relative to white.
                lines[3][x] = (lines[0][x] + 16.0f) / 116.0f;
            }
            for (float* line : lines)
                for (int i = 1; i <= pad; ++i) line[-i] = line[0], line[w - 1 + i] = line[w - 1];
            filter_line(lines[0], w, k.csf[0].g1, out.y.row(y));
            filter_line(lines[1], w, k.csf[1].g1, out.cx.row(y));
            filter_line(lines[2], w, k.csf[2].g1, out.cz1.row(y));
            if (k.csf[2].two) filter_line(lines[2], w, k.csf[2].g2, out.cz2.row(y));
            filter_line(lines[3], w, k.feat.gauss, out.gauss.row(y));
            filter_line(lines[3], w, k.feat.edge, out.edge.row(y));
            filter_line(lines[3], w, k.feat.point, out.point.row(y));
        }
    });
}

// Per-row results of stage 2's vertical filtering for one image.
struct Columns {
    std::vector<float> y, cx, cz1, cz2, ex, ey, px, py;
    explicit Columns(int w) : y(w), cx(w), cz1(w), cz2(w), ex(w), ey(w), px(w), py(w) {}

    void filter(const Planes& p, const Kernels& k, int row) {
        filter_column(p.y, row, k.csf[0].g1, y.data());
        filter_column(p.cx, row, k.csf[1].g1, cx.data());
        filter_column(p.cz1, row, k.csf[2].g1, cz1.data());
        if (k.csf[2].two) {
            filter_column(p.cz2, row, k.csf[2].g2, cz2.data());
            // alpha G1 + (1 - alpha) G2, written so that equal inputs give that value exactly
            const float a = k.csf[2].alpha;
            for (std::size_t x = 0; x < cz1.size(); ++x) cz1[x] = cz2[x] + a * (cz1[x] - cz2[x]);
        }
        filter_column(p.edge, row, k.feat.gauss, ex.data());
        filter_column(p.gauss, row, k.feat.edge, ey.data());
        filter_column(p.point, row, k.feat.gauss, px.data());
        filter_column(p.gauss, row, k.feat.point, py.data());
    }

    // Filtered YCxCz of pixel x -> clamped linear RGB -> Hunt-adjusted CIELAB.
    void lab(const ColourSpace& cs, int x, float* out) const {
        const float fy = (y[x] + 16.0f) / 116.0f;
        const float xyz[3] = {(fy + cx[x] / 500.0f) * cs.white[0], fy * cs.white[1], (fy - cz1[x] / 200.0f) * cs.white[2]};
        float rgb[3];
        mul3(cs.minv, xyz, rgb);
        for (float& v : rgb) v = std::clamp(v, 0.0f, 1.0f);
        hunt_lab(cs.m, cs.inv_white, rgb, out);
    }
};

}  // namespace

double pixels_per_degree(double distance_m, double width_m, int width_px) {
    if (!(distance_m > 0) || !std::isfinite(distance_m))
        throw_user_error("", "distance", "> 0 m", fmt::format("{}", distance_m), "viewing distance must be positive");
    if (!(width_m > 0) || !std::isfinite(width_m))
        throw_user_error("", "width", "> 0 m", fmt::format("{}", width_m), "display width must be positive");
    if (width_px <= 0)
        throw_user_error("", "width_px", "> 0", fmt::format("{}", width_px), "display width in pixels must be positive");
    return distance_m * (width_px / width_m) * std::numbers::pi / 180.0;
}

FlipResult flip(const Image& reference, const Image& test, const FlipParams& params) {
    require_same_shape(reference, test, "reference", "test");
    const double ppd = params.pixels_per_degree;
    if (!(ppd > 0) || !std::isfinite(ppd))
        throw_user_error("", "pixels_per_degree", "finite and > 0", fmt::format("{}", ppd),
                         "FLIP needs the viewer's pixels per degree");
    const Decoder ref_dec = make_decoder(reference, "reference");
    const Decoder test_dec = make_decoder(test, "test");
    require_finite(reference, "reference");
    require_finite(test, "test");
    const int w = reference.width(), h = reference.height();
    if (w == 0 || h == 0)
        throw_user_error("reference", "size", "at least 1x1", fmt::format("{}x{}", w, h), "image is empty");

    FlipResult result;
    result.error_map = Image(w, h, 1, 0.0f, Encoding::linear);

    Kernels k;
    {
        // One radius for all three CSF kernels, from the widest Gaussian of any channel.
        constexpr double pi2 = std::numbers::pi * std::numbers::pi;
        double bmax = 0;
        for (const auto& c : {kCsfAchromatic, kCsfRedGreen, kCsfBlueYellow}) bmax = std::max({bmax, c.b1, c.b2});
        const int r = int(std::ceil(3 * std::sqrt(bmax / (2 * pi2)) * ppd));
        k.csf[0] = make_csf_filter(kCsfAchromatic, ppd, r);
        k.csf[1] = make_csf_filter(kCsfRedGreen, ppd, r);
        k.csf[2] = make_csf_filter(kCsfBlueYellow, ppd, r);
        k.feat = make_feature_filters(ppd);
        k.pad = std::max(r, k.feat.gauss.radius());
    }
    const ColourSpace cs = make_colour_space();
    const float cmax = float(colour_cmax());
    const float pccmax = float(kPc) * cmax;

    Planes ref_planes(w, h, k.csf[2].two), test_planes(w, h, k.csf[2].two);
    horizontal_pass(ref_dec, cs, k, ref_planes);
    horizontal_pass(test_dec, cs, k, test_planes);

    // Stage 2: vertical passes, colour and feature differences, final error.
    std::vector<double> row_sums(h);
    const float inv_sqrt2 = float(1.0 / std::numbers::sqrt2);
    parallel_for_chunks(0, h, 8, [&](std::int64_t y0, std::int64_t y1) {
        Columns rc(w), tc(w);
        for (int y = int(y0); y < int(y1); ++y) {
            rc.filter(ref_planes, k, y);
            tc.filter(test_planes, k, y);
            float* out = result.error_map.row(y);
            double sum = 0;
            for (int x = 0; x < w; ++x) {
                float lr[3], lt[3];
                rc.lab(cs, x, lr);
                tc.lab(cs, x, lt);
                const float d = hyab(lr, lt);
                float dc = d == 0.0f ? 0.0f : std::pow(d, float(kQc));
                dc = dc < pccmax ? dc * (float(kPt) / pccmax)
                                 : float(kPt) + (dc - pccmax) / (cmax - pccmax) * (1.0f - float(kPt));
                // Green-blue is the largest HyAB distance in the unit RGB cube, so dc <= 1 and
                // (inputs in [0, 1]) df <= 1 hold up to rounding; the clamps keep that rounding
                // from leaving [0, 1] or making the exponent negative (0^negative = inf).
                dc = std::min(dc, 1.0f);

                const float edge_r = std::sqrt(rc.ex[x] * rc.ex[x] + rc.ey[x] * rc.ey[x]);
                const float edge_t = std::sqrt(tc.ex[x] * tc.ex[x] + tc.ey[x] * tc.ey[x]);
                const float point_r = std::sqrt(rc.px[x] * rc.px[x] + rc.py[x] * rc.py[x]);
                const float point_t = std::sqrt(tc.px[x] * tc.px[x] + tc.py[x] * tc.py[x]);
                static_assert(kQf == 0.5);  // x^qf as a square root
                const float df =
                    std::sqrt(inv_sqrt2 * std::max(std::abs(edge_r - edge_t), std::abs(point_r - point_t)));

                const float e = df == 0.0f ? dc : std::pow(dc, 1.0f - std::min(df, 1.0f));
                out[x] = e;
                sum += e;
            }
            row_sums[y] = sum;
        }
    });
    double total = 0;
    for (double s : row_sums) total += s;
    result.mean = total / (double(w) * h);
    return result;
}


// --- HDR-FLIP ---

namespace {

// Coefficients of the rational tone curve (k0 x² + k1 x + k2) / (k3 x² + k4 x + k5).
std::array<double, 6> tone_coefficients(HdrFlipToneCurve curve) {
    switch (curve) {
        case HdrFlipToneCurve::reinhard: return {0, 1, 0, 0, 1, 1};
        case HdrFlipToneCurve::hable: {
            // Hable's filmic curve ((x(Ax + CB) + DE) / (x(Ax + B) + DF) - E/F) over one
            // denominator, scaled so the white point W = 11.2 maps to 1, with the
            // exposure bias 2 folded in (as the HDR-FLIP paper specifies).
            const double A = 0.15, B = 0.50, C = 0.10, D = 0.20, E = 0.02, F = 0.30, W = 11.2;
            double k0 = A * F - A * E, k1 = C * B * F - B * E, k2 = 0, k3 = A * F, k4 = B * F, k5 = D * F * F;
            const double white_scale = (k3 * W * W + k4 * W + k5) / (k0 * W * W + k1 * W + k2);
            return {4 * k0 * white_scale, 2 * k1 * white_scale, k2 * white_scale, 4 * k3, 2 * k4, k5};
        }
        case HdrFlipToneCurve::aces:
        default:
            // Narkowicz's ACES fit with the 0.6 pre-exposure folded into the constants.
            return {0.6 * 0.6 * 2.51, 0.6 * 0.03, 0.0, 0.6 * 0.6 * 2.43, 0.6 * 0.59, 0.14};
    }
}

// The x at which the tone curve reaches t (the positive root of the quadratic).
double tone_curve_inverse(HdrFlipToneCurve curve, double t) {
    const auto k = tone_coefficients(curve);
    if (curve == HdrFlipToneCurve::reinhard) return t * k[5] / (k[1] - t * k[4]);
    const double c0 = (k[1] - k[4] * t) / (k[0] - k[3] * t);
    const double c1 = (k[2] - k[5] * t) / (k[0] - k[3] * t);
    return -0.5 * c0 + std::sqrt(0.25 * c0 * c0 - c1);
}

constexpr double kLumR = 0.2126, kLumG = 0.7152, kLumB = 0.0722;

// Linear RGB (grey expanded, negatives clamped to 0) of pixel i.
inline void linear_rgb(const Image& img, std::size_t i, float* rgb) {
    const float* p = img.data() + i * std::size_t(img.channels());
    for (int c = 0; c < 3; ++c) rgb[c] = std::max(0.0f, p[img.channels() == 1 ? 0 : c]);
}

// Exposure 2^e and the tone curve, sRGB-encoded: the LDR image LDR-FLIP sees.
Image exposed_ldr(const Image& img, double exposure, HdrFlipToneCurve curve) {
    const auto k = tone_coefficients(curve);
    const float scale = float(std::exp2(exposure));
    Image out(img.width(), img.height(), 3, 0.0f, Encoding::srgb);
    const std::size_t n = img.pixel_count();
    parallel_for_chunks(0, std::int64_t(n), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            float rgb[3];
            linear_rgb(img, std::size_t(i), rgb);
            float* o = out.data() + std::size_t(i) * 3;
            const double lum = scale * (kLumR * rgb[0] + kLumG * rgb[1] + kLumB * rgb[2]);
            for (int c = 0; c < 3; ++c) {
                const double x = double(scale) * rgb[c];
                double y;
                if (curve == HdrFlipToneCurve::reinhard) {
                    y = x / (1.0 + lum);
                } else {
                    const double den = (k[3] * x + k[4]) * x + k[5];
                    // A huge x overflows both; the curve's limit k0/k3 is below 1 only for
                    // curves that never reach white, so clamp as the reference does.
                    y = std::isfinite(den) ? ((k[0] * x + k[1]) * x + k[2]) / den : 1.0;
                }
                o[c] = linear_to_srgb(float(std::clamp(y, 0.0, 1.0)));
            }
        }
    });
    return out;
}

void require_hdr_input(const Image& img, const char* name) {
    if (img.channels() != 1 && img.channels() != 3 && img.channels() != 4)
        throw_user_error(name, "channels", "1, 3 or 4", fmt::format("{}", img.channels()),
                         "HDR-FLIP needs a grey, RGB or RGBA image");
    if (img.encoding() != Encoding::linear)
        throw_user_error(name, "encoding", "linear", to_string(img.encoding()),
                         "HDR-FLIP compares linear (scene- or display-referred) HDR images");
    require_finite(img, name);
}

}  // namespace

double hdr_flip_tone_curve(HdrFlipToneCurve curve, double x) {
    x = std::max(0.0, x);
    const auto k = tone_coefficients(curve);
    if (curve == HdrFlipToneCurve::reinhard) return std::clamp(x / (1.0 + x), 0.0, 1.0);  // grey: Y = x
    return std::clamp(((k[0] * x + k[1]) * x + k[2]) / ((k[3] * x + k[4]) * x + k[5]), 0.0, 1.0);
}

std::pair<double, double> hdr_flip_exposure_range(const Image& reference, HdrFlipToneCurve curve) {
    constexpr double t_max = 0.85, t_min = 0.85;
    const double x_max = tone_curve_inverse(curve, t_max), x_min = tone_curve_inverse(curve, t_min);
    const std::size_t n = reference.pixel_count();
    std::vector<float> lum(n);
    float smallest_positive = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < n; ++i) {
        float rgb[3];
        linear_rgb(reference, i, rgb);
        lum[i] = float(kLumR * rgb[0] + kLumG * rgb[1] + kLumB * rgb[2]);
        if (lum[i] > 0) smallest_positive = std::min(smallest_positive, lum[i]);
    }
    if (n == 0 || !std::isfinite(smallest_positive)) return {0.0, 0.0};  // all black: one neutral exposure
    const double y_hi = *std::max_element(lum.begin(), lum.end());
    // The median as numpy's percentile(50) computes it (mean of the middle two for even n).
    auto mid = lum.begin() + std::ptrdiff_t(n / 2);
    std::nth_element(lum.begin(), mid, lum.end());
    double y_median = *mid;
    if (n % 2 == 0) y_median = 0.5 * (y_median + *std::max_element(lum.begin(), mid));
    // A median of 0 (mostly black images) would give an infinite stop exposure; the
    // darkest lit pixel is the darkest level worth exposing for.
    const double y_lo = y_median > 0 ? y_median : double(smallest_positive);
    const double start = std::log2(x_max / y_hi);
    return {start, std::max(start, std::log2(x_min / y_lo))};
}

HdrFlipResult hdr_flip(const Image& reference, const Image& test, const HdrFlipParams& params) {
    require_same_shape(reference, test, "reference", "test");
    require_hdr_input(reference, "reference");
    require_hdr_input(test, "test");
    HdrFlipResult r;
    if (params.start_exposure && params.stop_exposure) {
        r.start_exposure = *params.start_exposure;
        r.stop_exposure = *params.stop_exposure;
        if (!(r.stop_exposure >= r.start_exposure) || !std::isfinite(r.start_exposure) || !std::isfinite(r.stop_exposure))
            throw_user_error("", "stop_exposure", fmt::format("finite and >= start exposure {}", r.start_exposure),
                             fmt::format("{}", r.stop_exposure), "HDR-FLIP exposure range is empty");
    } else {
        std::tie(r.start_exposure, r.stop_exposure) = hdr_flip_exposure_range(reference, params.tone_curve);
    }
    r.exposures = params.exposures > 0 ? params.exposures
                                       : std::max(2, int(std::ceil(r.stop_exposure - r.start_exposure)));
    const double step = (r.stop_exposure - r.start_exposure) / std::max(r.exposures - 1, 1);
    FlipParams fp;
    fp.pixels_per_degree = params.pixels_per_degree;
    for (int i = 0; i < r.exposures; ++i) {
        const double e = r.start_exposure + i * step;
        FlipResult f = flip(exposed_ldr(reference, e, params.tone_curve), exposed_ldr(test, e, params.tone_curve), fp);
        if (i == 0) {
            r.error_map = std::move(f.error_map);
            continue;
        }
        float* m = r.error_map.data();
        const float* v = f.error_map.data();
        for (std::size_t k = 0; k < r.error_map.value_count(); ++k) m[k] = std::max(m[k], v[k]);
    }
    double sum = 0;
    for (float v : r.error_map.values()) sum += v;
    r.mean = r.error_map.value_count() ? sum / double(r.error_map.value_count()) : 0.0;
    return r;
}

}  // namespace compdisp
