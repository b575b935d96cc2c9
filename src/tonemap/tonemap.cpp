#include "tonemap/tonemap.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/parallel.h"
#include "perception/metrics.h"
#include "tonemap/fastmath.h"
#include "tonemap/kernels.h"

namespace compdisp::tonemap {

namespace {
using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

constexpr float kLog10Of2 = 0.301029996f;
constexpr float kLog2Of10 = 3.32192809f;

template <class F>
void for_each_pixel(const float* s, float* d, std::size_t n, F&& f) {
    for (std::size_t i = 0; i < n; ++i) f(s + 3 * i, d + 3 * i);
}
}  // namespace

float LogCurveTable::operator()(float nits) const {
    if (!(nits > 0.0f)) return at_zero;
    const float f = (fast::log2(nits) - float(kLo)) * float(kPerStop);
    if (f <= 0.0f) return values.front();
    if (f >= float(kCount - 1)) return values.back();
    const int i = int(f);
    const float t = f - float(i);
    return values[std::size_t(i)] + (values[std::size_t(i) + 1] - values[std::size_t(i)]) * t;
}

void require_valid_scene(const Image& scene, const std::string& source) {
    if (scene.empty())
        throw_user_error(source, "image size", "at least 1x1 pixels", fmt::format("{}x{}", scene.width(), scene.height()),
                         "empty image");
    if (scene.channels() != 1 && scene.channels() != 3 && scene.channels() != 4)
        throw_user_error(source, "channels", "1 (grey), 3 (RGB) or 4 (RGBA)", std::to_string(scene.channels()),
                         "unsupported channel count");
    // The first offending value, found in parallel chunks and reduced in order.
    const std::size_t n = scene.value_count();
    const std::int64_t chunks = std::int64_t(std::min<std::size_t>(64, n));
    std::vector<std::size_t> first(std::size_t(chunks), n);
    const float* v = scene.data();
    const int ch = scene.channels();
    parallel_for(0, chunks, [&](std::int64_t k) {
        const std::size_t b = n * std::size_t(k) / std::size_t(chunks), e = n * std::size_t(k + 1) / std::size_t(chunks);
        // A branch-free pass first (NaN fails v >= 0, infinity fails v <= max); the
        // scalar search runs only in a chunk that has a bad value.
        bool ok = true;
        if (ch != 4)
            for (std::size_t i = b; i < e; ++i) ok &= v[i] >= 0.0f && v[i] <= std::numeric_limits<float>::max();
        if (ok && ch != 4) return;
        for (std::size_t i = b; i < e; ++i) {
            if (ch == 4 && i % 4 == 3) continue;  // alpha is not light
            if (!(v[i] >= 0.0f) || !std::isfinite(v[i])) {
                first[std::size_t(k)] = i;
                return;
            }
        }
    });
    const std::size_t bad = *std::min_element(first.begin(), first.end());
    if (bad == n) return;
    const std::size_t pixel = bad / std::size_t(ch);
    const int x = int(pixel % std::size_t(scene.width())), y = int(pixel / std::size_t(scene.width()));
    const float value = v[bad];
    const char* what = std::isnan(value) ? "NaN luminance" : std::isinf(value) ? "infinite luminance" : "negative luminance";
    throw_user_error(source, fmt::format("pixel ({}, {}) channel {}", x, y, bad % std::size_t(ch)),
                     "finite values >= 0 (linear light, cd/m²)", fmt::format("{:.6g}", value), what);
}

Image to_rgb(const Image& img) {
    if (img.channels() == 3) return img;
    Image out(img.width(), img.height(), 3);
    out.set_nits_per_unit(img.nits_per_unit());
    const int ch = img.channels();
    const float* s = img.data();
    float* d = out.data();
    parallel_for_chunks(0, std::int64_t(img.pixel_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i)
            for (int c = 0; c < 3; ++c) d[3 * i + c] = ch == 1 ? s[i] : s[i * ch + c];
    });
    return out;
}

SceneStats scene_stats(const Image& scene) {
    Image y;
    return scan_scene(scene, y, nullptr);
}

SceneStats scan_scene(const Image& scene, Image& y, bool* valid) {
    CD_ASSERT(scene.channels() == 3, "scan_scene: RGB scene expected");
    if (y.width() != scene.width() || y.height() != scene.height() || y.channels() != 1)
        y = Image(scene.width(), scene.height(), 1);
    const auto w = luminance_weights(Primaries::rec709);
    const float wr = float(w[0]), wg = float(w[1]), wb = float(w[2]);
    const float* src = scene.data();
    float* v = y.data();
    const std::size_t n = y.value_count();
    const std::int64_t chunks = std::int64_t(std::min<std::size_t>(64, std::max<std::size_t>(n, 1)));
    auto mins = std::vector<float>(std::size_t(chunks)), maxs = std::vector<float>(std::size_t(chunks));
    auto logs = std::vector<double>(std::size_t(chunks));
    auto oks = std::vector<char>(std::size_t(chunks));
    // One pass: validity (NaN fails v >= 0, infinity fails v <= max), luminance,
    // its extremes and its log average (Reinhard et al.'s, offset for black pixels).
    parallel_for(0, chunks, [&](std::int64_t k) {
        const std::size_t b = n * std::size_t(k) / std::size_t(chunks), e = n * std::size_t(k + 1) / std::size_t(chunks);
        const kernels::ScanResult r = kernels::scan_rgb(src + 3 * b, v + b, e - b, wr, wg, wb);
        mins[std::size_t(k)] = r.min_positive;
        maxs[std::size_t(k)] = r.max;
        logs[std::size_t(k)] = r.log2_sum;
        oks[std::size_t(k)] = r.valid;
    });
    SceneStats s;
    s.max_nits = *std::max_element(maxs.begin(), maxs.end());
    const float lo = *std::min_element(mins.begin(), mins.end());
    s.min_positive_nits = lo == std::numeric_limits<float>::max() ? 0.0 : lo;
    double sum = 0;
    for (double l : logs) sum += l;
    s.log_average_nits = std::exp2(sum / double(std::max<std::size_t>(n, 1)));
    if (valid) *valid = std::all_of(oks.begin(), oks.end(), [](char c) { return c != 0; });
    return s;
}

namespace {
PreparedOperator prepare_with(const Image& scene, const Image& y, const SceneStats& stats, const OperatorParams& params,
                              const TonemapDisplay& display);
}

PreparedOperator prepare_operator(const Image& scene, const OperatorParams& params, const TonemapDisplay& display) {
    CD_ASSERT(scene.channels() == 3, "prepare_operator: RGB scene expected");
    Image y;
    const SceneStats stats = scan_scene(scene, y, nullptr);
    return prepare_with(scene, y, stats, params, display);
}

namespace {
PreparedOperator prepare_with(const Image& scene, const Image& y, const SceneStats& stats, const OperatorParams& params,
                              const TonemapDisplay& display) {
    (void)scene;
    PreparedOperator op;
    op.params = params;
    op.display = display;
    op.stats = stats;
    op.info["scene"] = {{"min_positive_nits", op.stats.min_positive_nits},
                        {"max_nits", op.stats.max_nits},
                        {"log_average_nits", op.stats.log_average_nits}};
    switch (params.op) {
        case Operator::display_adaptive: {
            const ContrastStatistics st = contrast_statistics(y.data(), y.width(), y.height(), display.pixels_per_degree,
                                                              params.adaptive.node_spacing, float(op.stats.min_positive_nits));
            op.curve = optimize_tone_curve(st, display, params.adaptive);
            op.curve_lut = curve_lut(op.curve, params.adaptive.saturation);
            op.info["tone_curve"] = {{"bands_cpd", st.band_cpd},
                                     {"variables", op.curve.variables},
                                     {"equations", op.curve.equations},
                                     {"iterations", op.curve.iterations},
                                     {"qp_iterations", op.curve.qp_iterations},
                                     {"converged", op.curve.converged},
                                     {"objective", op.curve.objective}};
            break;
        }
        case Operator::bt2390: {
            op.bt2390_source_black = params.bt2390_source_black_nits;
            double peak = params.bt2390_source_peak_nits > 0 ? params.bt2390_source_peak_nits : op.stats.max_nits;
            peak = std::min(std::max(peak, op.bt2390_source_black + 1e-3), kPqPeakNits);
            op.bt2390_source_peak = peak;
            const curves::Bt2390 eetf(op.bt2390_source_black, peak, display.min_nits(), display.max_nits());
            const double offset = display.min_nits(), gain = display.model.peak_nits - display.model.black_nits;
            // The EETF gives displayed luminance; as display-relative light:
            op.eetf_relative = LogCurveTable::build([&](double nits) { return (eetf(nits) - offset) / gain; });
            op.eetf_nits = LogCurveTable::build([&](double nits) { return eetf(nits); });
            op.info["bt2390"] = {{"source_black_nits", op.bt2390_source_black},
                                 {"source_peak_nits", peak},
                                 {"knee_start_pq", eetf.knee_start()},
                                 {"min_lum", eetf.min_lum()},
                                 {"max_lum", eetf.max_lum()}};
            break;
        }
        default: {
            const Exposure& e = params.exposure;
            op.exposure_scale = e.mode == Exposure::Mode::automatic ? e.key / op.stats.log_average_nits : 1.0 / e.nits;
            op.info["exposure_scale"] = op.exposure_scale;
            op.info["exposure_nits_of_1"] = 1.0 / op.exposure_scale;
            if (params.op == Operator::reinhard) {
                op.reinhard_white = params.reinhard_white > 0 ? params.reinhard_white
                                                              : std::max(op.stats.max_nits * op.exposure_scale, 1e-6);
                op.info["white"] = op.reinhard_white;
            }
            break;
        }
    }
    return op;
}

}  // namespace

void map_pixels(const PreparedOperator& op, const float* scene, float* rel, std::size_t n) {
    const OperatorParams& p = op.params;
    const TonemapDisplay& d = op.display;
    const auto w = luminance_weights(Primaries::rec709);
    const float wr = float(w[0]), wg = float(w[1]), wb = float(w[2]);
    const float scale = float(op.exposure_scale);
    auto clamp01 = [](float v) { return std::clamp(v, 0.0f, 1.0f); };
    switch (p.op) {
        case Operator::display_adaptive: apply_tone_curve(op.curve_lut, d, scene, rel, n); return;
        case Operator::bt2390: {
            const double offset = d.min_nits(), gain = d.model.peak_nits - d.model.black_nits;
            const LogCurveTable& lut = op.eetf_relative;
            if (p.bt2390_apply == "rgb") {
                for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                    for (int c = 0; c < 3; ++c) o[c] = clamp01(lut(s[c]));
                });
            } else {
                const LogCurveTable& lum = op.eetf_nits;
                for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                    const float y = wr * s[0] + wg * s[1] + wb * s[2];
                    const float k = y > 0.0f ? lum(y) / y : 0.0f;
                    for (int c = 0; c < 3; ++c)
                        o[c] = clamp01(float((double(s[c]) * k - offset) / gain));
                });
            }
            return;
        }
        case Operator::reinhard: {
            const double white = op.reinhard_white;
            const bool extended = p.reinhard_variant == "extended";
            for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                const double y = double(scale) * (wr * s[0] + wg * s[1] + wb * s[2]);
                const double yd = extended ? curves::reinhard_extended(y, white) : curves::reinhard(y);
                const double k = y > 0 ? yd / y : 0.0;
                for (int c = 0; c < 3; ++c) o[c] = clamp01(float(double(s[c]) * double(scale) * k));
            });
            return;
        }
        case Operator::aces:
            if (p.aces_fit == "narkowicz") {
                for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                    for (int c = 0; c < 3; ++c) o[c] = float(curves::aces_narkowicz(double(s[c] * scale)));
                });
            } else {
                for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                    const auto v = curves::aces_hill({double(s[0] * scale), double(s[1] * scale), double(s[2] * scale)});
                    for (int c = 0; c < 3; ++c) o[c] = float(v[std::size_t(c)]);
                });
            }
            return;
        case Operator::hable: {
            const double bias = p.hable_exposure_bias, white = p.hable_white;
            for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                for (int c = 0; c < 3; ++c) o[c] = float(curves::hable(double(s[c] * scale), bias, white));
            });
            return;
        }
        case Operator::agx:
            for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                const auto v = curves::agx({double(s[0] * scale), double(s[1] * scale), double(s[2] * scale)});
                for (int c = 0; c < 3; ++c) o[c] = clamp01(float(v[std::size_t(c)]));
            });
            return;
        case Operator::khronos_pbr_neutral:
            for_each_pixel(scene, rel, n, [&](const float* s, float* o) {
                const auto v = curves::khronos_pbr_neutral({double(s[0] * scale), double(s[1] * scale), double(s[2] * scale)});
                for (int c = 0; c < 3; ++c) o[c] = clamp01(float(v[std::size_t(c)]));
            });
            return;
    }
}

void map_to_relative(const PreparedOperator& op, const Image& scene, Image& rel) {
    CD_ASSERT(scene.channels() == 3, "map_to_relative: RGB scene expected");
    if (!rel.same_shape(scene)) rel = Image(scene.width(), scene.height(), 3);
    const float* s = scene.data();
    float* r = rel.data();
    parallel_for_chunks(0, std::int64_t(scene.pixel_count()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        map_pixels(op, s + 3 * b, r + 3 * b, std::size_t(e - b));
    });
}

std::vector<float> displayed_luminance_table(const TonemapDisplay& d) {
    const int max_code = d.max_code();
    std::vector<float> shown(std::size_t(max_code) + 1);
    for (int k = 0; k <= max_code; ++k) shown[std::size_t(k)] = float(d.model.luminance(double(k) / max_code));
    return shown;
}

void encode_for_display(const Image& rel, const TonemapDisplay& d, CodeImage& codes, Image& appearance) {
    CD_ASSERT(rel.channels() == 3, "encode_for_display: RGB expected");
    if (codes.width() != rel.width() || codes.height() != rel.height() || codes.channels() != 3 || codes.bits() != d.bits)
        codes = CodeImage(rel.width(), rel.height(), 3, d.bits);
    if (&appearance != &rel && !appearance.same_shape(rel)) appearance = Image(rel.width(), rel.height(), 3);
    appearance.set_nits_per_unit(1.0f);
    const int max_code = d.max_code();
    const std::vector<float> shown = displayed_luminance_table(d);
    const float inv_gamma = float(1.0 / d.model.gamma), fmax = float(max_code);
    const float* r = rel.data();
    std::uint16_t* c = codes.data();
    float* a = appearance.data();
    parallel_for_chunks(0, std::int64_t(rel.value_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        kernels::encode(r + b, c + b, a + b, std::size_t(e - b), inv_gamma, fmax, shown.data());
    });
}

TonemapResult tonemap(const Image& scene_in, const OperatorParams& params, const TonemapDisplay& display) {
    validate(display);
    if (scene_in.channels() != 3) require_valid_scene(scene_in, "scene");
    const Image rgb_copy = scene_in.channels() == 3 ? Image() : to_rgb(scene_in);
    const Image& scene = scene_in.channels() == 3 ? scene_in : rgb_copy;
    TonemapResult r;
    auto t0 = Clock::now();
    Image y;
    bool valid = true;
    const SceneStats stats = scan_scene(scene, y, &valid);
    if (!valid) require_valid_scene(scene, "scene");  // names the first bad pixel
    r.op = prepare_with(scene, y, stats, params, display);
    r.analysis_ms = ms_since(t0);
    t0 = Clock::now();
    // One pass: each chunk is mapped into the appearance buffer as
    // display-relative light, then encoded in place (codes, and the luminance
    // each code shows), so the frame is read once and no thread waits between.
    r.codes = CodeImage(scene.width(), scene.height(), 3, display.bits);
    r.appearance = Image(scene.width(), scene.height(), 3);
    r.appearance.set_nits_per_unit(1.0f);
    if (params.glare.enabled || params.countershading.enabled) {
        // The glare illusion and countershading need the whole relative image
        // (the excess of every highlight spreads; the bands span many pixels),
        // so map, add them, then encode.
        Image rel;
        map_to_relative(r.op, scene, rel);
        if (params.countershading.enabled)
            r.countershading = add_countershading(scene, rel, display, params.countershading);
        if (params.glare.enabled)
            r.glare = add_glare(scene, rel, display.max_nits(), display.min_nits(), display.pixels_per_degree, params.glare);
        encode_for_display(rel, display, r.codes, r.appearance);
        r.mapping_ms = ms_since(t0);
        return r;
    }
    const std::vector<float> shown = displayed_luminance_table(display);
    const float inv_gamma = float(1.0 / display.model.gamma), fmax = float(display.max_code());
    const float* s = scene.data();
    float* a = r.appearance.data();
    std::uint16_t* c = r.codes.data();
    parallel_for_chunks(0, std::int64_t(scene.pixel_count()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        const std::size_t m = std::size_t(e - b);
        map_pixels(r.op, s + 3 * b, a + 3 * b, m);
        kernels::encode(a + 3 * b, c + 3 * b, a + 3 * b, 3 * m, inv_gamma, fmax, shown.data());
    });
    r.mapping_ms = ms_since(t0);
    return r;
}

std::vector<ToneCurveSample> tone_curve_samples(const PreparedOperator& op, double lo, double hi, int count) {
    lo = std::max(lo, 1e-6);
    hi = std::max(hi, lo * 1.0001);
    Image grey(count, 1, 3);
    for (int i = 0; i < count; ++i) {
        const double l = lo * std::pow(hi / lo, double(i) / double(std::max(count - 1, 1)));
        for (int c = 0; c < 3; ++c) grey.at(i, 0, c) = float(l);
    }
    Image rel;
    map_to_relative(op, grey, rel);
    const auto w = luminance_weights(Primaries::rec709);
    std::vector<ToneCurveSample> out;
    const double gain = op.display.model.peak_nits - op.display.model.black_nits;
    for (int i = 0; i < count; ++i) {
        const double r = w[0] * rel.at(i, 0, 0) + w[1] * rel.at(i, 0, 1) + w[2] * rel.at(i, 0, 2);
        out.push_back({double(grey.at(i, 0, 0)), op.display.min_nits() + gain * r});
    }
    return out;
}

double contrast_distortion(const Image& scene, const Image& appearance, const TonemapDisplay& display,
                           double scene_adaptation_nits) {
    require_same_shape(scene, appearance, "scene", "appearance");
    const int w = scene.width(), h = scene.height();
    const std::size_t n = scene.pixel_count();
    auto log_lum = [&](const Image& img) {
        const Image y = luminance(img);
        std::vector<float> l(n);
        for (std::size_t i = 0; i < n; ++i) l[i] = std::log10(std::clamp(y.data()[i], 1e-8f, 1e8f));
        return l;
    };
    std::vector<float> hs = log_lum(scene), hd = log_lum(appearance), ls(n), ld(n), tmp(n);
    const std::vector<double> bands = band_frequencies(display.pixels_per_degree);
    // Sensitivity per band over log10 luminance [-8, 8] (0.05 steps), and the
    // transducer as a function of u = S·W alone, over log2 u in [-24, 40].
    constexpr int kCsfCount = 321;
    constexpr double kTLo = -24, kTPerStop = 32;
    constexpr int kTCount = int((40 - kTLo) * kTPerStop) + 1;
    auto tau = std::vector<float>(std::size_t(kTCount));
    for (int i = 0; i < kTCount; ++i) {
        const double u = std::exp2(kTLo + i / kTPerStop);
        tau[std::size_t(i)] = float(3.291 * (std::cbrt(1.0 + u * u * u) - 1.0) / (0.2599 * std::pow(3.433 + u, 0.8)));
    }
    auto transducer = [&](float g, float s) {
        const float wv = fast::exp2(std::abs(g) * kLog2Of10) - 1.0f;
        const float u = s * wv;
        if (!(u > 0.0f)) return 0.0f;
        const float f = (fast::log2(u) - float(kTLo)) * float(kTPerStop);
        float t;
        if (f <= 0.0f) t = 0.0f;
        else if (f >= float(kTCount - 1)) t = tau.back();
        else {
            const int i = int(f);
            t = tau[std::size_t(i)] + (tau[std::size_t(i) + 1] - tau[std::size_t(i)]) * (f - float(i));
        }
        return g < 0 ? -t : t;
    };
    double total = 0;
    for (std::size_t b = 0; b < bands.size(); ++b) {
        auto csf = std::vector<float>(std::size_t(kCsfCount));
        for (int i = 0; i < kCsfCount; ++i)
            csf[std::size_t(i)] = float(daly_csf(bands[b], std::pow(10.0, -8.0 + 0.05 * i), display.viewing_distance_m));
        auto csf_at = [&](float l) {
            const float f = (l + 8.0f) * 20.0f;
            if (f <= 0.0f) return csf.front();
            if (f >= float(kCsfCount - 1)) return csf.back();
            const int i = int(f);
            return csf[std::size_t(i)] + (csf[std::size_t(i) + 1] - csf[std::size_t(i)]) * (f - float(i));
        };
        const float s_fixed = scene_adaptation_nits > 0
                                  ? float(daly_csf(bands[b], scene_adaptation_nits, display.viewing_distance_m))
                                  : 0.0f;
        const int step = 1 << b;
        pyramid_blur(hs.data(), ls.data(), tmp.data(), w, h, step);
        pyramid_blur(hd.data(), ld.data(), tmp.data(), w, h, step);
        total += parallel_sum(n, [&](std::size_t i) {
            const float ss = scene_adaptation_nits > 0 ? s_fixed : csf_at(ls[i]);
            const float rs = transducer(hs[i] - ls[i], ss);
            const float rd = transducer(hd[i] - ld[i], csf_at(ld[i]));
            return double(rd - rs) * double(rd - rs);
        });
        std::swap(hs, ls);
        std::swap(hd, ld);
    }
    return std::sqrt(total / (double(n) * double(bands.size())));
}

Evaluation evaluate(const Image& scene_in, const TonemapResult& r) {
    const Image scene = to_rgb(scene_in);
    Evaluation e;
    e.pu21_psnr = pu21_psnr(scene, r.appearance);
    e.pu21_ssim = pu21_ssim(scene, r.appearance);
    e.contrast_distortion = contrast_distortion(scene, r.appearance, r.op.display);
    const std::uint16_t* c = r.codes.data();
    const std::uint16_t top = std::uint16_t(r.codes.max_code());
    const std::size_t n = std::size_t(r.codes.width()) * std::size_t(r.codes.height());
    const double white = parallel_sum(n, [&](std::size_t i) {
        return c[3 * i] == top && c[3 * i + 1] == top && c[3 * i + 2] == top ? 1.0 : 0.0;
    });
    const double black = parallel_sum(n, [&](std::size_t i) {
        return c[3 * i] == 0 && c[3 * i + 1] == 0 && c[3 * i + 2] == 0 ? 1.0 : 0.0;
    });
    e.clipped_white = white / double(n);
    e.clipped_black = black / double(n);
    return e;
}

Json to_json(const Evaluation& e) {
    return {{"pu21_psnr", e.pu21_psnr},
            {"pu21_ssim", e.pu21_ssim},
            {"contrast_distortion", e.contrast_distortion},
            {"clipped_white", e.clipped_white},
            {"clipped_black", e.clipped_black}};
}

}  // namespace compdisp::tonemap
