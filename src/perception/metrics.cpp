#include "perception/metrics.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/memory.h"
#include "core/parallel.h"
#include "perception/filter.h"
#include "perception/gsdf.h"
#include "perception/pu21.h"

namespace compdisp {

namespace {
void require_comparable(const Image& a, const Image& b) { require_same_shape(a, b, "reference", "test"); }

}  // namespace

double mse(const Image& a, const Image& b) {
    require_comparable(a, b);
    if (a.value_count() == 0) return 0.0;
    const float* x = a.data();
    const float* y = b.data();
    const double sum = parallel_sum(a.value_count(), [&](std::size_t i) {
        const double d = double(x[i]) - double(y[i]);
        return d * d;
    });
    return sum / double(a.value_count());
}

double psnr(const Image& a, const Image& b, double peak) {
    const double e = mse(a, b);
    if (e == 0.0) return std::numeric_limits<double>::infinity();
    return 10.0 * std::log10(peak * peak / e);
}

SsimResult ssim(const Image& a, const Image& b, const SsimParams& p) {
    require_comparable(a, b);
    const int w = a.width(), h = a.height(), ch = a.channels();
    const std::size_t n = a.pixel_count();
    const auto k = gaussian_kernel(p.sigma, p.radius);
    const double c1 = (p.k1 * p.dynamic_range) * (p.k1 * p.dynamic_range);
    const double c2 = (p.k2 * p.dynamic_range) * (p.k2 * p.dynamic_range);

    // Local moments in double: variances are differences of large, close
    // numbers (E[x²] − μ²), which float would round to noise for HDR-range values.
    using Plane = std::vector<double, LargeBufferAllocator<double>>;
    Plane x(n), y(n), xx(n), yy(n), xy(n), mx(n), my(n), sxx(n), syy(n), sxy(n);
    Plane score(n, 0.0);
    for (int c = 0; c < ch; ++c) {
        parallel_for_chunks(0, std::int64_t(n), 1 << 15, [&](std::int64_t s0, std::int64_t s1) {
            for (std::int64_t i = s0; i < s1; ++i) {
                x[i] = a.data()[i * ch + c];
                y[i] = b.data()[i * ch + c];
                xx[i] = x[i] * x[i];
                yy[i] = y[i] * y[i];
                xy[i] = x[i] * y[i];
            }
        });
        convolve_plane(x, mx, w, h, k, k);
        convolve_plane(y, my, w, h, k, k);
        convolve_plane(xx, sxx, w, h, k, k);
        convolve_plane(yy, syy, w, h, k, k);
        convolve_plane(xy, sxy, w, h, k, k);
        parallel_for_chunks(0, std::int64_t(n), 1 << 15, [&](std::int64_t s0, std::int64_t s1) {
            for (std::int64_t i = s0; i < s1; ++i) {
                const double ux = mx[i], uy = my[i];
                const double vx = sxx[i] - ux * ux, vy = syy[i] - uy * uy, cov = sxy[i] - ux * uy;
                score[i] += ((2 * ux * uy + c1) * (2 * cov + c2)) / ((ux * ux + uy * uy + c1) * (vx + vy + c2));
            }
        });
    }

    SsimResult r;
    r.map = Image(w, h, 1);
    for (std::size_t i = 0; i < n; ++i) r.map.data()[i] = float(score[i] / ch);
    // Mean over windows entirely inside the image.
    const int m = p.radius;
    const bool valid = w > 2 * m && h > 2 * m;
    const int x0 = valid ? m : 0, x1 = valid ? w - m : w, y0 = valid ? m : 0, y1 = valid ? h - m : h;
    double sum = 0;
    for (int row = y0; row < y1; ++row)
        for (int col = x0; col < x1; ++col) sum += score[std::size_t(row) * w + col];
    r.mean = (x1 > x0 && y1 > y0) ? sum / (double(x1 - x0) * double(y1 - y0) * ch) : 1.0;
    return r;
}

double pu21_psnr(const Image& ref, const Image& test, double peak) {
    require_comparable(ref, test);
    return psnr(pu21_encode(ref), pu21_encode(test), peak);
}

double pu21_ssim(const Image& ref, const Image& test) {
    require_comparable(ref, test);
    SsimParams p;
    p.dynamic_range = kPu21MetricPeak;
    return ssim(pu21_encode(luminance(ref)), pu21_encode(luminance(test)), p).mean;
}

double mean_jnd_difference(const Image& ref, const Image& test) {
    require_comparable(ref, test);
    const Image la = luminance(ref), lb = luminance(test);
    const double sum = parallel_sum(la.value_count(), [&](std::size_t i) {
        return std::abs(gsdf_jnd(la.data()[i]) - gsdf_jnd(lb.data()[i]));
    });
    return la.value_count() ? sum / double(la.value_count()) : 0.0;
}

std::vector<std::string> known_metrics() { return {"psnr", "ssim", "flip", "pu21-psnr", "pu21-ssim", "jnd"}; }

Image to_absolute(const Image& img, std::optional<double> peak_nits) {
    if (img.encoding() == Encoding::linear) {
        Image out = img;
        const double scale = peak_nits ? *peak_nits : img.nits_per_unit().value_or(1.0f);
        for (float& v : out.values()) v = float(v * scale);
        out.set_nits_per_unit(1.0f);
        return out;
    }
    if (img.encoding() == Encoding::pq || img.encoding() == Encoding::hlg) {
        Image lin = to_linear(img);
        return to_absolute(lin, img.encoding() == Encoding::hlg ? peak_nits.value_or(1000.0) : peak_nits);
    }
    // Display-encoded SDR content seen on a display of the given peak (the PU21 authors' SDR example).
    GainGammaOffset display;
    display.peak_nits = peak_nits.value_or(100.0);
    display.black_nits = display.peak_nits / 1000.0;
    display.gamma = 2.2;
    Image out = img;
    out.set_encoding(Encoding::linear);
    out.set_nits_per_unit(1.0f);
    for (float& v : out.values()) v = float(display.luminance(v));
    return out;
}

CompareResult compare_images(const Image& reference, const Image& test, const CompareOptions& o) {
    require_comparable(reference, test);
    CompareResult r;
    const bool linear = reference.encoding() == Encoding::linear;
    std::optional<Image> abs_ref, abs_test;
    auto absolute = [&] {
        if (!abs_ref) {
            abs_ref = to_absolute(reference, o.peak_nits);
            abs_test = to_absolute(test, o.peak_nits);
        }
    };
    for (const auto& name : o.metrics) {
        if (name == "psnr") {
            // Display-encoded values have peak 1; linear HDR values use the reference's maximum.
            double peak = 1.0;
            if (linear) {
                peak = 0.0;
                for (float v : reference.values()) peak = std::max(peak, double(v));
                if (peak <= 0) peak = 1.0;
            }
            r.metrics["psnr"] = psnr(reference, test, peak);
        } else if (name == "ssim") {
            r.metrics["ssim"] = ssim(reference, test).mean;
        } else if (name == "flip") {
            FlipParams fp;
            fp.pixels_per_degree = o.pixels_per_degree;
            FlipResult f = flip(reference, test, fp);
            r.metrics["flip"] = f.mean;
            r.flip_map = std::move(f.error_map);
        } else if (name == "pu21-psnr") {
            absolute();
            r.metrics["pu21-psnr"] = pu21_psnr(*abs_ref, *abs_test);
        } else if (name == "pu21-ssim") {
            absolute();
            r.metrics["pu21-ssim"] = pu21_ssim(*abs_ref, *abs_test);
        } else if (name == "jnd") {
            absolute();
            r.metrics["jnd"] = mean_jnd_difference(*abs_ref, *abs_test);
        } else {
            std::string list;
            for (const auto& k : known_metrics()) list += (list.empty() ? "" : ", ") + k;
            throw_user_error("", "--metric", list, name, "unknown metric");
        }
    }
    return r;
}

double masked_psnr(const Image& ref, const Image& test, const Image& mask) {
    require_same_shape(ref, test, "reference", "test");
    double mse = 0;
    std::size_t n = 0;
    for (int y = 0; y < ref.height(); ++y)
        for (int x = 0; x < ref.width(); ++x) {
            if (mask.at(x, y, 0) < 0.5f) continue;
            for (int c = 0; c < 3; ++c) {
                const double d = double(ref.at(x, y, c)) - test.at(x, y, c);
                mse += d * d;
            }
            n += 3;
        }
    if (!n) return 0.0;
    mse /= double(n);
    return mse <= 0 ? 100.0 : std::min(100.0, 10 * std::log10(1.0 / mse));
}

}  // namespace compdisp
