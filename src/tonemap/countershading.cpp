#include "tonemap/countershading.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <vector>

#include "core/color.h"
#include "core/error.h"
#include "core/parallel.h"
#include "perception/filter.h"
#include "tonemap/display_adaptive.h"

namespace compdisp::tonemap {

namespace {

constexpr float kMinNits = 1e-4f;  // stands in for zero luminance (log of 0)

std::vector<float> log10_plane(const Image& y) {
    std::vector<float> out(y.pixel_count());
    const float* v = y.data();
    parallel_for_chunks(0, std::int64_t(out.size()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) out[std::size_t(i)] = std::log10(std::max(v[i], kMinNits));
    });
    return out;
}

// Mantiuk's transducer depends on the contrast only through u = S W
// (W = 10^|G| - 1, S the sensitivity): tabulated once over log-spaced u, it
// answers "how much more log contrast raises the response by n units" with
// two look-ups.
class ResponseTable {
public:
    ResponseTable() {
        for (int i = 0; i < kCount; ++i) {
            const double u = std::pow(10.0, kLo + double(i) / kPerDecade);
            t_[std::size_t(i)] = contrast_transducer(std::log10(1.0 + u), 1.0);
        }
    }
    // T(|g|, s): the response of log10 contrast g at sensitivity s (>= 0).
    double transducer(double g, double s) const { return response(s * (std::pow(10.0, std::abs(double(g))) - 1.0)); }
    // The log10 contrast c >= 0 such that T(|g| + c, s) = T(|g|, s) + units.
    double step(double g, double s, double units) const {
        const double w0 = std::pow(10.0, std::abs(g)) - 1.0;
        const double target = response(s * w0) + units;
        const double w1 = inverse(target) / s;
        return std::max(0.0, std::log10(1.0 + w1) - std::abs(g));
    }

private:
    static constexpr int kLo = -4, kPerDecade = 64, kCount = 10 * kPerDecade + 1;  // u in [1e-4, 1e6]
    double response(double u) const {
        if (u <= 0.0) return 0.0;
        const double x = (std::log10(u) - kLo) * kPerDecade;
        if (x <= 0.0) return t_.front() * u / std::pow(10.0, kLo);
        if (x >= kCount - 1) return t_.back();
        const int i = int(x);
        return t_[std::size_t(i)] + (x - i) * (t_[std::size_t(i) + 1] - t_[std::size_t(i)]);
    }
    double inverse(double t) const {
        if (t <= t_.front()) return std::pow(10.0, kLo);
        if (t >= t_.back()) return std::pow(10.0, kLo + double(kCount - 1) / kPerDecade);
        const auto it = std::upper_bound(t_.begin(), t_.end(), t);
        const int i = int(it - t_.begin()) - 1;
        const double f = (t - t_[std::size_t(i)]) / (t_[std::size_t(i) + 1] - t_[std::size_t(i)]);
        return std::pow(10.0, kLo + (double(i) + f) / kPerDecade);
    }
    std::array<double, kCount> t_{};
};

const ResponseTable& response_table() {
    static const ResponseTable table;
    return table;
}

}  // namespace

std::string countershading_mode_name(CountershadingMode m) {
    return m == CountershadingMode::adaptive ? "adaptive" : "unsharp";
}

CountershadingParams parse_countershading(const ConfigNode& n) {
    CountershadingParams p;
    p.enabled = n.boolean("enabled", p.enabled);
    const std::string mode = n.string("mode", countershading_mode_name(p.mode), {"adaptive", "unsharp"});
    p.mode = mode == "adaptive" ? CountershadingMode::adaptive : CountershadingMode::unsharp;
    p.strength = n.number("strength", p.strength, {0.0, 2.0});
    p.halo_limit_jnd = n.number("halo_limit_jnd", p.halo_limit_jnd, {0.0, 20.0, true});
    p.lowest_cpd = n.number("lowest_cpd", p.lowest_cpd, {0.05, 30.0});
    p.unsharp_sigma_px = n.number("unsharp_sigma_px", p.unsharp_sigma_px, {0.0, 200.0, true});
    p.unsharp_amount = n.number("unsharp_amount", p.unsharp_amount, {0.0, 5.0});
    return p;
}

Json to_json(const CountershadingParams& p) {
    return {{"enabled", p.enabled},
            {"mode", countershading_mode_name(p.mode)},
            {"strength", p.strength},
            {"halo_limit_jnd", p.halo_limit_jnd},
            {"lowest_cpd", p.lowest_cpd},
            {"unsharp_sigma_px", p.unsharp_sigma_px},
            {"unsharp_amount", p.unsharp_amount}};
}

std::vector<double> countershading_bands(double ppd, double lowest_cpd) {
    std::vector<double> f;
    for (int k = 0; k < 10; ++k) {
        const double b = 0.5 * ppd / double(1 << k);
        if (b < lowest_cpd && !f.empty()) break;
        f.push_back(b);
    }
    return f;
}

Image countershading_correction(const Image& scene_y, const Image& shown_y, const TonemapDisplay& display,
                                const CountershadingParams& p, CountershadingStats* stats) {
    CD_ASSERT(scene_y.channels() == 1 && shown_y.channels() == 1 && scene_y.width() == shown_y.width() &&
                  scene_y.height() == shown_y.height(),
              "countershading: scene and shown luminance must be single planes of one size");
    const int w = shown_y.width(), h = shown_y.height();
    const std::size_t n = shown_y.pixel_count();
    Image correction(w, h, 1);
    float* c = correction.data();
    CountershadingStats st;
    const std::vector<float> shown = log10_plane(shown_y);

    if (p.mode == CountershadingMode::unsharp) {
        // log L + amount (log L - blur(log L)).
        Image plane(w, h, 1);
        std::copy(shown.begin(), shown.end(), plane.data());
        const int radius = int(std::ceil(3.0 * p.unsharp_sigma_px));
        const std::vector<float> k = gaussian_kernel(p.unsharp_sigma_px, radius);
        const Image blurred = convolve_separable(plane, k, k);
        for (std::size_t i = 0; i < n; ++i) c[i] = float(p.unsharp_amount) * (shown[i] - blurred.data()[i]);
    } else {
        const std::vector<double> bands = countershading_bands(display.pixels_per_degree, p.lowest_cpd);
        st.bands = int(bands.size());
        std::vector<float> gs = log10_plane(scene_y), gd = shown;  // G_k of scene and shown
        std::vector<float> ns(n), nd(n), tmp(n);                 // G_{k+1}
        std::size_t limited = 0;
        const ResponseTable& table = response_table();
        for (std::size_t k = 0; k < bands.size(); ++k) {
            const int step = 1 << k;
            pyramid_blur(gs.data(), ns.data(), tmp.data(), w, h, step);
            pyramid_blur(gd.data(), nd.data(), tmp.data(), w, h, step);
            // Daly's CSF of this band over log10 luminance [-8, 8] in 0.05 steps
            // (smooth there), read at the scene's and the shown background.
            std::array<double, 321> csf{};
            for (std::size_t i = 0; i < csf.size(); ++i)
                csf[i] = daly_csf(bands[k], std::pow(10.0, -8.0 + 0.05 * double(i)), display.viewing_distance_m);
            auto sensitivity = [&](float log_background) {
                const double x = std::clamp((double(log_background) + 8.0) / 0.05, 0.0, 320.0);
                const std::size_t i = std::min<std::size_t>(std::size_t(x), 319);
                return csf[i] + (x - double(i)) * (csf[i + 1] - csf[i]);
            };
            std::vector<std::size_t> limited_rows(std::size_t(h), 0);
            parallel_for(0, h, [&](std::int64_t y) {
                std::size_t cut = 0;
                for (int x = 0; x < w; ++x) {
                    const std::size_t i = std::size_t(y) * std::size_t(w) + std::size_t(x);
                    const float bs = gs[i] - ns[i], bd = gd[i] - nd[i];
                    if (bs * bd < 0.0f) continue;  // a reversed edge is not restored
                    // The response the scene's band has and the shown band lacks.
                    const double ss = sensitivity(ns[i]), sd = sensitivity(nd[i]);
                    const double lost = p.strength * (table.transducer(bs, ss) - table.transducer(bd, sd));
                    if (!(lost > 0.0)) continue;
                    if (lost > p.halo_limit_jnd) ++cut;
                    const double units = std::min(lost, p.halo_limit_jnd);
                    const float step_log = float(table.step(bd, sd, units));
                    c[i] += bs >= 0.0f ? step_log : -step_log;
                }
                limited_rows[std::size_t(y)] = cut;
            });
            for (std::size_t r : limited_rows) limited += r;
            gs.swap(ns);
            gd.swap(nd);
        }
        st.limited_fraction = double(limited) / double(std::max<std::size_t>(1, n * bands.size()));
    }
    double sum = 0, mx = 0;
    for (std::size_t i = 0; i < n; ++i) {
        sum += std::abs(c[i]);
        mx = std::max(mx, double(std::abs(c[i])));
    }
    st.mean_abs_log10 = sum / double(std::max<std::size_t>(1, n));
    st.max_abs_log10 = mx;
    if (stats) *stats = st;
    return correction;
}

CountershadingStats add_countershading(const Image& scene_nits, Image& relative, const TonemapDisplay& display,
                                       const CountershadingParams& p) {
    CD_ASSERT(relative.channels() == 3 && scene_nits.channels() == 3 && scene_nits.width() == relative.width() &&
                  scene_nits.height() == relative.height(),
              "countershading: RGB scene and relative image of one size expected");
    const double lo = display.min_nits(), hi = display.max_nits();
    const Image rel_y = luminance(relative);
    Image shown_y(relative.width(), relative.height(), 1);
    for (std::size_t i = 0; i < shown_y.pixel_count(); ++i) shown_y.data()[i] = float(lo + (hi - lo) * rel_y.data()[i]);
    CountershadingStats st;
    const Image corr = countershading_correction(luminance(scene_nits), shown_y, display, p, &st);
    // New shown luminance -> relative luminance; colour ratios kept, clamped.
    float* rgb = relative.data();
    const float* cy = corr.data();
    const std::int64_t rows = relative.height(), w = relative.width();
    std::vector<std::size_t> clipped_rows(std::size_t(rows), 0);
    parallel_for(0, rows, [&](std::int64_t y) {
        std::size_t clipped_here = 0;
        for (std::int64_t x = 0; x < w; ++x) {
            const std::size_t i = std::size_t(y * w + x);
            const double target = shown_y.data()[i] * std::pow(10.0, double(cy[i]));
            const double r_new = (target - lo) / (hi - lo);
            const double r_old = rel_y.data()[i];
            bool clip = r_new < 0.0 || r_new > 1.0;
            float* px = rgb + 3 * i;
            if (r_old > 1e-6) {
                const float ratio = float(std::max(r_new, 0.0) / r_old);
                for (int ch = 0; ch < 3; ++ch) {
                    const float v = px[ch] * ratio;
                    clip = clip || v > 1.0f;
                    px[ch] = std::clamp(v, 0.0f, 1.0f);
                }
            } else {
                const float grey = float(std::clamp(r_new, 0.0, 1.0));
                for (int ch = 0; ch < 3; ++ch) px[ch] = grey;
            }
            clipped_here += clip;
        }
        clipped_rows[std::size_t(y)] = clipped_here;
    });
    std::size_t clipped = 0;
    for (std::size_t c : clipped_rows) clipped += c;
    st.clipped_fraction = double(clipped) / double(std::max<std::size_t>(1, shown_y.pixel_count()));
    return st;
}

}  // namespace compdisp::tonemap
