#include "perception/observer.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include "core/color.h"
#include "core/parallel.h"
#include "perception/filter.h"

namespace compdisp {

namespace {

void require_positive(double v, const char* field) {
    if (!(std::isfinite(v) && v > 0))
        throw_user_error("", field, "a finite number > 0", fmt::format("{}", v), "must be positive");
}

// Non-empty span of non-empty images of one shape.
void require_subframes(std::span<const Image> subframes) {
    if (subframes.empty())
        throw_user_error("", "subframes", "at least one sub-frame", "0 sub-frames", "no sub-frames given");
    const Image& first = subframes.front();
    if (first.empty())
        throw_user_error("", "subframes[0]", "a non-empty image", "0x0", "empty sub-frame");
    for (std::size_t k = 1; k < subframes.size(); ++k)
        if (!subframes[k].same_shape(first))
            throw_user_error("", fmt::format("subframes[{}]", k),
                             fmt::format("{}x{}x{} (the shape of subframes[0])", first.width(), first.height(),
                                         first.channels()),
                             fmt::format("{}x{}x{}", subframes[k].width(), subframes[k].height(),
                                         subframes[k].channels()),
                             "sub-frames differ in shape");
}

// Luminance of one interleaved pixel: grey as is, RGB(A) by the Rec.709 Y row.
struct Luma {
    std::array<double, 3> w = luminance_weights(Primaries::rec709);
    int channels = 1;
    double operator()(const float* p) const {
        return channels == 1 ? double(p[0]) : w[0] * p[0] + w[1] * p[1] + w[2] * p[2];
    }
};


std::vector<float> psf_kernel(double psf_sigma_arcmin, double ppd) {
    const double sigma_px = psf_sigma_arcmin / 60.0 * ppd;
    return gaussian_kernel(sigma_px, int(std::ceil(3.0 * sigma_px)));
}

// One luminance plane (1-channel image) per sub-frame, blurred by the eye's PSF.
std::vector<Image> pooled_luminance(std::span<const Image> subframes, std::span<const float> kernel) {
    std::vector<Image> out;
    out.reserve(subframes.size());
    Image y(subframes.front().width(), subframes.front().height(), 1);
    for (const Image& s : subframes) {
        const Luma luma{luminance_weights(Primaries::rec709), s.channels()};
        const int ch = s.channels();
        parallel_for_chunks(0, std::int64_t(s.pixel_count()), 1 << 15, [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) y.data()[i] = float(luma(s.data() + i * ch));
        });
        out.push_back(convolve_separable(y, kernel, kernel));
    }
    return out;
}

}  // namespace

std::vector<double> subframe_weights(int count, double refresh_hz, const ObserverParams& p) {
    if (count < 1)
        throw_user_error("", "subframes", "at least one sub-frame", fmt::format("{}", count), "no sub-frames given");
    require_positive(refresh_hz, "refresh_hz");
    std::vector<double> w(std::size_t(count), 1.0 / count);
    if (p.filter == TemporalFilter::box) return w;
    require_positive(p.tau_s, "tau_s");
    // Sub-frame k covers [k dt, (k+1) dt) of the period T = K dt. The response at
    // t = T to it, summed over all earlier periods, is
    //   sum_m int_{k dt}^{(k+1) dt} e^{-(T - t + m T)/tau} / tau dt
    //   = e^{-(K-1-k) a} (1 - e^{-a}) / (1 - e^{-K a}),  a = dt / tau.
    const double a = 1.0 / (refresh_hz * p.tau_s);
    const double scale = -std::expm1(-a) / -std::expm1(-count * a);
    double sum = 0;
    for (int k = 0; k < count; ++k) sum += w[std::size_t(k)] = std::exp(-(count - 1 - k) * a) * scale;
    CD_ASSERT(std::abs(sum - 1.0) < 1e-9, "exponential sub-frame weights sum to {}", sum);
    for (double& v : w) v /= sum;  // remove the last rounding
    return w;
}

void integrate_subframes_into(std::span<const Image> subframes, double refresh_hz, const ObserverParams& p,
                              Image& dst) {
    require_subframes(subframes);
    require_positive(refresh_hz, "refresh_hz");
    require_positive(p.pixels_per_degree, "pixels_per_degree");
    if (!std::isfinite(p.pursuit_px_per_frame))
        throw_user_error("", "pursuit_px_per_frame", "a finite number", fmt::format("{}", p.pursuit_px_per_frame),
                         "pursuit speed must be finite");
    if (p.spatial_pooling) require_positive(p.psf_sigma_arcmin, "psf_sigma_arcmin");
    const Image& first = subframes.front();
    CD_ASSERT(dst.same_shape(first), "integrate_subframes_into: destination must have the sub-frames' shape");
    if (!std::isfinite(p.pursuit_y_px_per_frame))
        throw_user_error("", "pursuit_y_px_per_frame", "a finite number", fmt::format("{}", p.pursuit_y_px_per_frame),
                         "pursuit speed must be finite");
    if (p.pursuit_y_px_per_frame != 0.0) {
        // Vertical pursuit: sample each sub-frame at rows y + d_k first (linear
        // interpolation, edge rows repeated), then the horizontal path below.
        const int n_sub = int(subframes.size()), h = first.height();
        std::vector<Image> shifted;
        shifted.reserve(subframes.size());
        for (int k = 0; k < n_sub; ++k) {
            const Image& src = subframes[std::size_t(k)];
            const double d = p.pursuit_y_px_per_frame * k / n_sub, n = std::floor(d), f = d - n;
            CD_ASSERT(std::abs(n) < 1e9, "pursuit shift {} px out of range", d);
            Image out(src.width(), h, src.channels(), 0.0f, src.encoding());
            out.set_nits_per_unit(src.nits_per_unit());
            const std::size_t len = std::size_t(src.width()) * std::size_t(src.channels());
            parallel_for(0, h, [&](std::int64_t y) {
                const float* r0 = src.row(std::clamp(int(y) + int(n), 0, h - 1));
                const float* r1 = src.row(std::clamp(int(y) + int(n) + 1, 0, h - 1));
                float* o = out.row(int(y));
                for (std::size_t i = 0; i < len; ++i) o[i] = float((1.0 - f) * r0[i] + f * r1[i]);
            });
            shifted.push_back(std::move(out));
        }
        ObserverParams horizontal = p;
        horizontal.pursuit_y_px_per_frame = 0.0;
        integrate_subframes_into(shifted, refresh_hz, horizontal, dst);
        return;
    }

    const int count = int(subframes.size());
    const auto weights = subframe_weights(count, refresh_hz, p);
    // Sub-frame k on the retina: retinal(x) = subframe(x + d_k), d_k = v k / K,
    // split into a whole-pixel offset n_k and a fraction f_k in [0, 1).
    std::vector<int> offset(static_cast<std::size_t>(count));
    std::vector<double> frac(static_cast<std::size_t>(count));
    for (int k = 0; k < count; ++k) {
        const double d = p.pursuit_px_per_frame * k / count;
        const double n = std::floor(d);
        CD_ASSERT(std::abs(n) < 1e9, "pursuit shift {} px out of range", d);
        offset[std::size_t(k)] = int(n);
        frac[std::size_t(k)] = d - n;
    }

    const int w = first.width(), h = first.height(), ch = first.channels();
    const std::size_t row_len = std::size_t(w) * ch;

    // The temporal sum of source row y (in double), rounded to float into `o`.
    auto temporal_row = [&](int y, std::vector<double>& acc, float* o) {
        std::fill(acc.begin(), acc.end(), 0.0);
        for (int k = 0; k < count; ++k) {
            const float* src = subframes[std::size_t(k)].row(y);
            const double wk = weights[std::size_t(k)];
            const int n = offset[std::size_t(k)];
            const double b = wk * frac[std::size_t(k)], a = wk - b;
            // Pixels whose two taps x+n and x+n+1 both lie inside the row.
            const int lo = std::clamp(-n, 0, w), hi = std::clamp(w - 1 - n, lo, w);
            auto edge = [&](int x) {
                const float* p0 = src + std::size_t(std::clamp(x + n, 0, w - 1)) * ch;
                const float* p1 = src + std::size_t(std::clamp(x + n + 1, 0, w - 1)) * ch;
                for (int c = 0; c < ch; ++c) acc[std::size_t(x) * ch + c] += a * p0[c] + b * p1[c];
            };
            for (int x = 0; x < lo; ++x) edge(x);
            // acc[i] += a src[i + n ch] + b src[i + (n + 1) ch], indices kept inside the row.
            const std::ptrdiff_t s0 = std::ptrdiff_t(n) * ch, s1 = s0 + ch;
            const std::ptrdiff_t i0 = std::ptrdiff_t(lo) * ch, i1 = std::ptrdiff_t(hi) * ch;
            if (b == 0.0) {
                for (std::ptrdiff_t i = i0; i < i1; ++i) acc[std::size_t(i)] += a * src[i + s0];
            } else {
                for (std::ptrdiff_t i = i0; i < i1; ++i) acc[std::size_t(i)] += a * src[i + s0] + b * src[i + s1];
            }
            for (int x = hi; x < w; ++x) edge(x);
        }
        for (std::size_t i = 0; i < row_len; ++i) o[i] = float(acc[i]);
    };

    // The optical blur is fused with the temporal sum: each thread takes a band
    // of output rows and walks it in blocks, keeping the horizontally blurred
    // temporal sums of the block plus `r` rows either side (edge rows repeated),
    // then runs the vertical pass. This is the same arithmetic, in the same
    // order, as convolve_separable on the unblurred percept, without two
    // image-sized temporaries.
    const std::vector<float> kernel =
        p.spatial_pooling ? psf_kernel(p.psf_sigma_arcmin, p.pixels_per_degree) : std::vector<float>{};
    const int r = int(kernel.size() / 2);
    const int block = std::max(32, 4 * r);  // rows per block: at most 1.5x rows recomputed
    const int bands = std::max(1, std::min(thread_count(), h));
    parallel_for(0, bands, [&](std::int64_t band) {
        const int y_begin = int(band * h / bands), y_end = int((band + 1) * h / bands);
        std::vector<double> acc(row_len);
        if (kernel.empty()) {
            for (int y = y_begin; y < y_end; ++y) temporal_row(y, acc, dst.row(y));
            return;
        }
        const int kn = int(kernel.size());
        std::vector<float> plain(row_len), blurred(std::size_t(block + 2 * r) * row_len);
        for (int y0 = y_begin; y0 < y_end; y0 += block) {
            const int y1 = std::min(y0 + block, y_end);
            for (int i = 0; i < y1 - y0 + 2 * r; ++i) {
                temporal_row(std::clamp(y0 - r + i, 0, h - 1), acc, plain.data());
                float* out = blurred.data() + std::size_t(i) * row_len;
                for (int x = 0; x < w; ++x) {
                    const bool interior = x - r >= 0 && x + r < w;
                    for (int c = 0; c < ch; ++c) {
                        float sum = 0;
                        if (interior) {
                            const float* q = plain.data() + std::size_t(x - r) * ch + c;
                            for (int k = 0; k < kn; ++k) sum += kernel[std::size_t(k)] * q[std::size_t(k) * ch];
                        } else {
                            for (int k = -r; k <= r; ++k)
                                sum += kernel[std::size_t(k + r)] * plain[std::size_t(std::clamp(x + k, 0, w - 1)) * ch + c];
                        }
                        out[std::size_t(x) * ch + c] = sum;
                    }
                }
            }
            for (int y = y0; y < y1; ++y) {
                float* o = dst.row(y);
                std::fill(o, o + row_len, 0.0f);
                for (int k = -r; k <= r; ++k) {
                    const float* in = blurred.data() + std::size_t(y - y0 + r + k) * row_len;
                    const float wk = kernel[std::size_t(k + r)];
                    for (std::size_t i = 0; i < row_len; ++i) o[i] += wk * in[i];
                }
            }
        }
    });
}

Image integrate_subframes(std::span<const Image> subframes, double refresh_hz, const ObserverParams& p) {
    require_subframes(subframes);
    const Image& first = subframes.front();
    Image dst(first.width(), first.height(), first.channels(), 0.0f, first.encoding());
    dst.set_nits_per_unit(first.nits_per_unit());
    integrate_subframes_into(subframes, refresh_hz, p, dst);
    return dst;
}

std::vector<double> column_mean_luminance(const Image& img) {
    if (img.empty()) throw_user_error("", "image", "a non-empty image", "0x0", "empty image");
    const int w = img.width(), h = img.height(), ch = img.channels();
    const Luma luma{luminance_weights(Primaries::rec709), ch};
    std::vector<double> out(std::size_t(w), 0.0);
    parallel_for_chunks(0, w, 64, [&](std::int64_t x0, std::int64_t x1) {
        for (int y = 0; y < h; ++y) {
            const float* row = img.row(y);
            for (std::int64_t x = x0; x < x1; ++x) out[std::size_t(x)] += luma(row + x * ch);
        }
        for (std::int64_t x = x0; x < x1; ++x) out[std::size_t(x)] /= h;
    });
    return out;
}

int count_distinct_levels(std::span<const double> profile, double min_step) {
    if (profile.empty())
        throw_user_error("", "profile", "at least one sample", "0 samples", "empty ramp profile");
    if (!(std::isfinite(min_step) && min_step >= 0))
        throw_user_error("", "min_step", "a finite number >= 0", fmt::format("{}", min_step),
                         "step threshold must not be negative");
    for (std::size_t i = 0; i < profile.size(); ++i)
        if (!std::isfinite(profile[i]))
            throw_user_error("", fmt::format("profile[{}]", i), "a finite number", fmt::format("{}", profile[i]),
                             "ramp profile is not finite");
    int levels = 1;
    double start = profile[0];  // the value at which the current level started
    for (double v : profile.subspan(1))
        if (v - start > min_step) {
            ++levels;
            start = v;
        }
    return levels;
}

double csf_weighted_noise(const Image& perceived, const Image& reference, double ppd, double mean_nits,
                          const SpatialCsfParams& csf) {
    require_same_shape(perceived, reference, "perceived", "reference");
    if (perceived.empty()) throw_user_error("", "perceived", "a non-empty image", "0x0", "empty image");
    require_positive(ppd, "pixels_per_degree");
    require_positive(mean_nits, "mean_nits");
    const int w = perceived.width(), h = perceived.height(), ch = perceived.channels();
    const std::size_t n = perceived.pixel_count();
    const Luma luma{luminance_weights(Primaries::rec709), ch};

    // Error contrast less its mean.
    std::vector<double> c(n);
    parallel_for_chunks(0, std::int64_t(n), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i)
            c[std::size_t(i)] = (luma(perceived.data() + i * ch) - luma(reference.data() + i * ch)) / mean_nits;
    });
    const double mean = parallel_sum(n, [&](std::size_t i) { return c[i]; }) / double(n);
    parallel_for_chunks(0, std::int64_t(n), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) c[std::size_t(i)] -= mean;
    });

    // Band sigmas and centre frequencies (cycles/pixel).
    const double k_dog = std::sqrt(std::log(4.0) / 6.0) / std::numbers::pi;  // DoG(s, 2s) peaks at k_dog / s
    std::vector<double> sigma{0.5}, centre{0.5};
    const double max_sigma = std::min(w, h) / 4.0;
    for (;;) {
        const double next_centre = k_dog / sigma.back(), next_sigma = 2.0 * sigma.back();
        if (next_centre * ppd < 0.25 || next_sigma > max_sigma) break;
        centre.push_back(next_centre);
        sigma.push_back(next_sigma);
    }
    const std::size_t bands = sigma.size();
    std::vector<double> s(bands + 1);  // s[bands]: the residual
    for (std::size_t k = 0; k < bands; ++k) s[k] = spatial_csf(centre[k] * ppd, mean_nits, csf);
    s[bands] = spatial_csf(k_dog / sigma.back() * ppd, mean_nits, csf);

    // r = sum_k s_k (L_{k-1} - L_k) + s_res L_N = s_0 c + sum_k (s_{k+1} - s_k) L_k,
    // with the low-passes L_k built by cascading Gaussians.
    std::vector<double> r(n), cur = c, next(n);
    parallel_for_chunks(0, std::int64_t(n), 1 << 15, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) r[std::size_t(i)] = s[0] * c[std::size_t(i)];
    });
    double prev_sigma = 0.0;
    for (std::size_t k = 0; k < bands; ++k) {
        const double inc = std::sqrt(sigma[k] * sigma[k] - prev_sigma * prev_sigma);
        prev_sigma = sigma[k];
        const auto kernel = gaussian_kernel(inc, int(std::ceil(3.0 * inc)));
        convolve_plane(cur, next, w, h, kernel, kernel);
        std::swap(cur, next);
        const double gain = s[k + 1] - s[k];
        parallel_for_chunks(0, std::int64_t(n), 1 << 15, [&](std::int64_t b, std::int64_t e) {
            for (std::int64_t i = b; i < e; ++i) r[std::size_t(i)] += gain * cur[std::size_t(i)];
        });
    }
    const double mean_sq = parallel_sum(n, [&](std::size_t i) { return r[i] * r[i]; }) / double(n);
    return std::sqrt(2.0 * mean_sq);
}

double flicker_energy(std::span<const Image> subframes, double refresh_hz, double mean_nits,
                      const FlickerParams& p) {
    require_subframes(subframes);
    require_positive(refresh_hz, "refresh_hz");
    require_positive(mean_nits, "mean_nits");
    if (!(std::isfinite(p.pixels_per_degree) && p.pixels_per_degree >= 0))
        throw_user_error("", "pixels_per_degree", "0 (no pooling) or a finite number > 0",
                         fmt::format("{}", p.pixels_per_degree), "must not be negative");
    const int count = int(subframes.size());
    if (count == 1) return 0.0;
    const Image& first = subframes.front();
    const std::size_t n = first.pixel_count();
    const int ch = first.channels();

    // Harmonics j = 1 .. K/2: DFT tables and each harmonic's weight
    // S(f_j) · (amplitude factor) / mean_nits, so that the visible contrast is weight_j · |X_j|.
    const int harmonics = count / 2;
    std::vector<double> cos_t(std::size_t(harmonics) * count), sin_t(cos_t.size());
    std::vector<double> weight(static_cast<std::size_t>(harmonics));
    for (int j = 1; j <= harmonics; ++j) {
        for (int k = 0; k < count; ++k) {
            const double phase = 2.0 * std::numbers::pi * double(j) * k / count;
            cos_t[std::size_t(j - 1) * count + k] = std::cos(phase);
            sin_t[std::size_t(j - 1) * count + k] = std::sin(phase);
        }
        const double amplitude = (2 * j == count ? 1.0 : 2.0) / count;
        weight[std::size_t(j - 1)] = temporal_csf(j * refresh_hz / count, mean_nits, p.csf) * amplitude / mean_nits;
    }

    std::vector<Image> pooled;
    if (p.pixels_per_degree > 0) {
        require_positive(p.psf_sigma_arcmin, "psf_sigma_arcmin");
        pooled = pooled_luminance(subframes, psf_kernel(p.psf_sigma_arcmin, p.pixels_per_degree));
    }
    const Luma luma{luminance_weights(Primaries::rec709), ch};
    const std::int64_t grain = 1 << 14;
    const std::int64_t chunks = (std::int64_t(n) + grain - 1) / grain;
    std::vector<double> partial(std::size_t(chunks), 0.0);
    parallel_for(0, chunks, [&](std::int64_t chunk) {
        const std::size_t b = std::size_t(chunk * grain), e = std::min(n, std::size_t((chunk + 1) * grain));
        std::vector<double> lum(static_cast<std::size_t>(count));
        double sum = 0;
        for (std::size_t i = b; i < e; ++i) {
            for (int k = 0; k < count; ++k)
                lum[std::size_t(k)] = pooled.empty() ? luma(subframes[std::size_t(k)].data() + i * ch)
                                                     : double(pooled[std::size_t(k)].data()[i]);
            // Subtract the first sample: the harmonics j >= 1 do not change, and a
            // constant sequence gives exactly 0 instead of rounding noise.
            const double base = lum[0];
            for (double& v : lum) v -= base;
            for (int j = 0; j < harmonics; ++j) {
                const double* ct = cos_t.data() + std::size_t(j) * count;
                const double* st = sin_t.data() + std::size_t(j) * count;
                double re = 0, im = 0;
                for (int k = 0; k < count; ++k) {
                    re += lum[std::size_t(k)] * ct[k];
                    im += lum[std::size_t(k)] * st[k];
                }
                const double v = weight[std::size_t(j)];
                sum += v * v * (re * re + im * im);
            }
        }
        partial[std::size_t(chunk)] = sum;
    });
    double total = 0;
    for (double v : partial) total += v;  // fixed order: deterministic
    return total / double(n);
}

}  // namespace compdisp
