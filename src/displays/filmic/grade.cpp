#include "displays/filmic/grade.h"

#include <algorithm>
#include <cmath>

#include "core/color.h"
#include "core/parallel.h"
#include "displays/filmic/math.h"
#include "tonemap/operators.h"

namespace compdisp::filmic {

namespace {

using M3 = std::array<double, 9>;

M3 mul(const M3& a, const M3& b) {
    M3 r{};
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            for (int k = 0; k < 3; ++k) r[std::size_t(3 * i + j)] += a[std::size_t(3 * i + k)] * b[std::size_t(3 * k + j)];
    return r;
}

std::array<double, 3> mul(const M3& m, const std::array<double, 3>& v) {
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}

std::array<double, 3> xyz_of(const std::array<double, 2>& xy) { return {xy[0] / xy[1], 1.0, (1 - xy[0] - xy[1]) / xy[1]}; }

// CIE 1960 (u, v) <-> (x, y): the tint moves the white along v, the green-magenta axis.
std::array<double, 2> with_tint(const std::array<double, 2>& xy, double tint) {
    const double d = -2 * xy[0] + 12 * xy[1] + 3;
    double u = 4 * xy[0] / d, v = 6 * xy[1] / d;
    v += 0.02 * tint;  // the correction adds magenta when the assumed illuminant is greener
    const double e = 2 * u - 8 * v + 4;
    return {3 * u / e, 2 * v / e};
}

const M3 kBradford{0.8951, 0.2664, -0.1614, -0.7502, 1.7135, 0.0367, 0.0389, -0.0685, 1.0296};
const M3 kBradfordInv{0.9869929, -0.1470543, 0.1599627, 0.4323053, 0.5183603, 0.0492912,
                      -0.0085287, 0.0400428, 0.9684867};

}  // namespace

std::array<double, 2> white_point_xy(double t) {
    const double t2 = t * t, t3 = t2 * t;
    if (t >= 4000) {
        // CIE daylight locus.
        const double x = t <= 7000 ? -4.6070e9 / t3 + 2.9678e6 / t2 + 0.09911e3 / t + 0.244063
                                   : -2.0064e9 / t3 + 1.9018e6 / t2 + 0.24748e3 / t + 0.237040;
        return {x, -3.0 * x * x + 2.870 * x - 0.275};
    }
    // Planckian locus (Kim et al. 2002), below the daylight locus's range.
    const double x = -0.2661239e9 / t3 - 0.2343589e6 / t2 + 0.8776956e3 / t + 0.179910;
    const double y = t <= 2222 ? -1.1063814 * x * x * x - 1.34811020 * x * x + 2.18555832 * x - 0.20219683
                               : -0.9549476 * x * x * x - 1.37418593 * x * x + 2.09137015 * x - 0.16748867;
    return {x, y};
}

std::array<double, 9> white_balance_matrix(double kelvin, double tint) {
    const auto src = mul(kBradford, xyz_of(with_tint(white_point_xy(kelvin), tint)));
    // The destination is the same locus at 6504 K, so the default (6504 K, no tint) is the identity.
    const auto dst = mul(kBradford, xyz_of(white_point_xy(6504.0)));
    const M3 gain{dst[0] / src[0], 0, 0, 0, dst[1] / src[1], 0, 0, 0, dst[2] / src[2]};
    const M3 cat = mul(kBradfordInv, mul(gain, kBradford));
    return mul(xyz_to_rgb_matrix(Primaries::rec709), mul(cat, rgb_to_xyz_matrix(Primaries::rec709)));
}

std::array<double, 3> apply_tone_curve(const std::array<double, 3>& c, const GradeParams& g) {
    namespace tc = tonemap::curves;
    auto each = [&](auto f) { return std::array<double, 3>{f(c[0]), f(c[1]), f(c[2])}; };
    switch (g.curve) {
        case ToneCurve::clamp: return each([](double x) { return std::clamp(x, 0.0, 1.0); });
        case ToneCurve::reinhard: return each([](double x) { return tc::reinhard(std::max(x, 0.0)); });
        case ToneCurve::reinhard_extended:
            return each([&](double x) { return std::min(tc::reinhard_extended(std::max(x, 0.0), g.reinhard_white), 1.0); });
        case ToneCurve::aces_narkowicz: return each([](double x) { return tc::aces_narkowicz(std::max(x, 0.0)); });
        case ToneCurve::aces_hill: return tc::aces_hill(c);
        case ToneCurve::hable:
            return each([&](double x) { return tc::hable(std::max(x, 0.0), g.hable_exposure_bias, g.hable_white); });
        case ToneCurve::agx: return tc::agx(c);
        case ToneCurve::khronos_pbr_neutral: return tc::khronos_pbr_neutral(c);
    }
    return c;
}

float encode_output(float l, const std::string& transfer) {
    l = std::clamp(l, 0.0f, 1.0f);
    return transfer == "bt1886" ? std::pow(l, 1.0f / 2.4f) : linear_to_srgb(l);
}

float decode_output(float e, const std::string& transfer) {
    e = std::clamp(e, 0.0f, 1.0f);
    return transfer == "bt1886" ? std::pow(e, 2.4f) : srgb_to_linear(e);
}

void tone_and_grade(Image& rgb, const GradeParams& g, const std::string& transfer) {
    M3 m = white_balance_matrix(g.white_balance_k, g.tint);
    const double gain = std::exp2(g.exposure_ev);
    for (double& v : m) v *= gain;
    const float s = float(g.saturation), k = float(g.lut_strength);
    parallel_for_chunks(0, std::int64_t(rgb.pixel_count()), 1 << 12, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            float* p = rgb.data() + 3 * i;
            const auto mapped = apply_tone_curve(mul(m, std::array<double, 3>{p[0], p[1], p[2]}), g);
            float c[3] = {float(mapped[0]), float(mapped[1]), float(mapped[2])};
            const float y = luma709(c);
            for (float& v : c) v = std::clamp(y + s * (v - y), 0.0f, 1.0f);
            if (g.lut) {
                const auto o = g.lut->apply({encode_output(c[0], transfer), encode_output(c[1], transfer),
                                             encode_output(c[2], transfer)});
                for (int ch = 0; ch < 3; ++ch) c[ch] += k * (decode_output(o[std::size_t(ch)], transfer) - c[ch]);
            }
            for (int ch = 0; ch < 3; ++ch) p[ch] = c[ch];
        }
    });
}

Image grain_field(int width, int height, const GrainParams& g, int channels) {
    Image out(width, height, channels);
    const double cell = g.size_px;
    const std::uint64_t base = mix64((std::uint64_t(g.seed) << 32) ^ std::uint64_t(std::uint32_t(g.frame)));
    // A standard normal value per lattice point and channel (Box–Muller on two hashes),
    // computed once per lattice point rather than once per pixel that reads it.
    const int lw = int(std::floor((width - 1) / cell)) + 2, lh = int(std::floor((height - 1) / cell)) + 2;
    std::vector<float> lattice(std::size_t(lw) * std::size_t(lh) * std::size_t(channels));
    parallel_for(0, lh, [&](std::int64_t j) {
        for (int i = 0; i < lw; ++i)
            for (int c = 0; c < channels; ++c) {
                const std::uint64_t h = mix64(base ^ mix64((std::uint64_t(i) << 32) ^ std::uint64_t(j) ^
                                                           (std::uint64_t(c) << 61)));
                const double u1 = unit_from_hash(h), u2 = unit_from_hash(mix64(h));
                lattice[(std::size_t(j) * std::size_t(lw) + std::size_t(i)) * std::size_t(channels) + std::size_t(c)] =
                    float(std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2));
            }
    });
    auto at = [&](int i, int j, int c) {
        return lattice[(std::size_t(j) * std::size_t(lw) + std::size_t(i)) * std::size_t(channels) + std::size_t(c)];
    };
    parallel_for(0, height, [&](std::int64_t y) {
        for (int x = 0; x < width; ++x) {
            const double fx = x / cell, fy = double(y) / cell;
            const int i = int(std::floor(fx)), j = int(std::floor(fy));
            const double tx = fx - double(i), ty = fy - double(j);
            const double w[4] = {(1 - tx) * (1 - ty), tx * (1 - ty), (1 - tx) * ty, tx * ty};
            // Interpolation lowers the variance to Σw²; dividing by its root restores 1.
            const double norm = 1.0 / std::sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2] + w[3] * w[3]);
            for (int c = 0; c < channels; ++c) {
                const double n = w[0] * at(i, j, c) + w[1] * at(i + 1, j, c) + w[2] * at(i, j + 1, c) +
                                 w[3] * at(i + 1, j + 1, c);
                out.at(x, int(y), c) = float(n * norm);
            }
        }
    });
    return out;
}

void film_grain(Image& rgb, const GrainParams& g, const std::string& transfer) {
    const Image noise = grain_field(rgb.width(), rgb.height(), g, g.colored ? 3 : 1);
    const float k = float(g.intensity);
    parallel_for_chunks(0, std::int64_t(rgb.pixel_count()), 1 << 12, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            float* p = rgb.data() + 3 * i;
            for (int c = 0; c < 3; ++c) {
                const float n = noise.data()[g.colored ? 3 * i + c : i];
                const float enc = encode_output(p[c], transfer);
                const float out = std::clamp(enc + k * 4.0f * enc * (1.0f - enc) * n, 0.0f, 1.0f);
                p[c] = decode_output(out, transfer);
            }
        }
    });
}

}  // namespace compdisp::filmic
