#include "core/content_options.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <limits>

#include "core/codecs/oiio_plugin.h"
#include "core/color.h"

namespace compdisp {

// --- transfer ---

std::string encoding_choices() { return "linear, srgb, gamma:G (G in (0, 10], e.g. gamma:2.2), pq, hlg"; }

TransferSpec parse_encoding(const std::string& text, const std::string& file, const std::string& field) {
    using K = TransferSpec::Kind;
    if (text == "linear") return {K::linear};
    if (text == "srgb") return {K::srgb};
    if (text == "pq") return {K::pq};
    if (text == "hlg") return {K::hlg};
    if (text.rfind("gamma", 0) == 0) {
        std::string num = text.substr(5);
        if (!num.empty() && num[0] == ':') num = num.substr(1);
        double g = 0;
        const auto [end, ec] = std::from_chars(num.data(), num.data() + num.size(), g);
        if (!num.empty() && ec == std::errc() && end == num.data() + num.size() && std::isfinite(g) && g > 0 && g <= 10)
            return {K::gamma, g};
    }
    throw_user_error(file, field, encoding_choices(), text.empty() ? "nothing" : text, "unknown encoding");
}

std::string to_string(const TransferSpec& t) {
    switch (t.kind) {
        case TransferSpec::Kind::linear: return "linear";
        case TransferSpec::Kind::srgb: return "srgb";
        case TransferSpec::Kind::gamma: return fmt::format("gamma:{}", t.gamma);
        case TransferSpec::Kind::pq: return "pq";
        case TransferSpec::Kind::hlg: return "hlg";
    }
    return "srgb";
}

void apply_encoding(Image& img, const TransferSpec& t) {
    switch (t.kind) {
        case TransferSpec::Kind::linear: img.set_encoding(Encoding::linear); return;
        case TransferSpec::Kind::srgb: img.set_encoding(Encoding::srgb); return;
        case TransferSpec::Kind::pq: img.set_encoding(Encoding::pq); return;
        case TransferSpec::Kind::hlg: img.set_encoding(Encoding::hlg); return;
        case TransferSpec::Kind::gamma: break;
    }
    const int ch = img.channels();
    const float g = float(t.gamma);
    float* v = img.data();
    for (std::size_t i = 0; i < img.value_count(); ++i)
        if (!(ch == 4 && i % 4 == 3)) v[i] = gamma_decode(v[i], g);
    img.set_encoding(Encoding::linear);
}

// --- fit ---

std::string to_string(Fit f) {
    switch (f) {
        case Fit::refuse: return "refuse";
        case Fit::scale: return "scale";
        case Fit::crop: return "crop";
        case Fit::pad: return "pad";
    }
    return "refuse";
}

Fit parse_fit(const std::string& text, const std::string& file, const std::string& field) {
    for (Fit f : {Fit::refuse, Fit::scale, Fit::crop, Fit::pad})
        if (text == to_string(f)) return f;
    throw_user_error(file, field, "refuse, scale, crop, pad", text.empty() ? "nothing" : text, "unknown fit");
}

namespace {

// Lanczos-3 resampling of a linear-light image to w x h, ringing clipped at 0
// (and alpha to [0, 1]).
Image resample_linear(const Image& lin, int w, int h) {
    const int ch = lin.channels();
    Image out(w, h, ch, 0.0f, Encoding::linear);
    char error[512] = "";
    const bool ok = codecs::oiio_plugin().resize(lin.data(), lin.width(), lin.height(), ch, out.data(), w, h, error,
                                                 sizeof error);
    CD_ASSERT(ok, "resize failed: {}", error);
    float* v = out.data();
    for (std::size_t i = 0; i < out.value_count(); ++i) {
        v[i] = std::max(v[i], 0.0f);
        if (ch == 4 && i % 4 == 3) v[i] = std::min(v[i], 1.0f);
    }
    out.set_nits_per_unit(lin.nits_per_unit());
    return out;
}

// Resampled in linear light, returned in the input's encoding and metadata.
Image resample(const Image& img, int w, int h) {
    if (img.width() == w && img.height() == h) return img;
    Image out;
    if (img.encoding() == Encoding::linear) {
        out = resample_linear(img, w, h);
    } else {
        Image lin = to_linear(img);
        if (img.encoding() == Encoding::pq) lin.set_nits_per_unit(1.0f);
        out = from_linear(resample_linear(lin, w, h), img.encoding());
        for (float& v : out.values()) v = std::clamp(v, 0.0f, 1.0f);
    }
    out.set_encoding(img.encoding());
    out.set_nits_per_unit(img.nits_per_unit());
    return out;
}

int scaled(int n, double s) { return std::max(1, int(std::lround(double(n) * s))); }

}  // namespace

Image fit_image(const Image& img, int w, int h, Fit fit, const std::string& file, const std::string& target) {
    CD_ASSERT(w > 0 && h > 0 && !img.empty(), "fit_image to {}x{} of a {}x{} image", w, h, img.width(), img.height());
    if (img.width() == w && img.height() == h) return img;
    const double sx = double(w) / img.width(), sy = double(h) / img.height();
    switch (fit) {
        case Fit::refuse:
            throw_user_error(file, "size", fmt::format("{}x{} ({}), or --fit scale|crop|pad to fit the content", w, h, target),
                             fmt::format("{}x{}", img.width(), img.height()), "content size differs from the display");
        case Fit::scale: return resample(img, w, h);
        case Fit::crop: {
            const double s = std::max(sx, sy);
            const Image big = resample(img, std::max(w, scaled(img.width(), s)), std::max(h, scaled(img.height(), s)));
            Image out(big.view(Rect{(big.width() - w) / 2, (big.height() - h) / 2, w, h}), big.encoding());
            out.set_nits_per_unit(img.nits_per_unit());
            return out;
        }
        case Fit::pad: {
            const double s = std::min(sx, sy);
            const Image small = resample(img, std::min(w, scaled(img.width(), s)), std::min(h, scaled(img.height(), s)));
            Image out(w, h, img.channels(), 0.0f, img.encoding());
            out.set_nits_per_unit(img.nits_per_unit());
            const int ch = img.channels();
            if (ch == 4)
                for (std::size_t i = 3; i < out.value_count(); i += 4) out.data()[i] = 1.0f;
            const int x0 = (w - small.width()) / 2, y0 = (h - small.height()) / 2;
            for (int y = 0; y < small.height(); ++y)
                std::copy(small.row(y), small.row(y) + std::size_t(small.width()) * ch, out.pixel(x0, y0 + y));
            return out;
        }
    }
    CD_ASSERT(false, "unknown fit");
    return img;
}

// --- negatives ---

std::string to_string(NegativePolicy p) { return p == NegativePolicy::clamp ? "clamp" : "error"; }

NegativePolicy parse_negative_policy(const std::string& text, const std::string& file, const std::string& field) {
    if (text == "clamp") return NegativePolicy::clamp;
    if (text == "error") return NegativePolicy::error;
    throw_user_error(file, field, "clamp, error", text.empty() ? "nothing" : text, "unknown negative-value policy");
}

Json HdrCleanReport::to_json() const {
    return {{"negatives_clamped", clamped},
            {"most_negative", most_negative},
            {"peak", peak},
            {"negative_tolerance", tolerance_abs}};
}

HdrCleanReport clean_hdr_values(Image& img, NegativePolicy policy, double tolerance, const std::string& file) {
    CD_ASSERT(tolerance >= 0 && std::isfinite(tolerance), "negative tolerance {}", tolerance);
    const int ch = img.channels();
    float* v = img.data();
    const std::size_t n = img.value_count();
    auto where = [&](std::size_t i) {
        const std::size_t px = i / std::size_t(ch);
        return fmt::format("pixel ({}, {}) channel {}", px % std::size_t(img.width()), px / std::size_t(img.width()),
                           i % std::size_t(ch));
    };
    HdrCleanReport r;
    // Pass 1: non-finite values anywhere (alpha included), the peak and the
    // most negative colour value. Per pixel, in float, with no index
    // arithmetic in the loop: it runs on every frame read (a modulo per value
    // made it 6 % of a streamed tone-mapping run's CPU time).
    const int colour = ch == 4 ? 3 : ch;
    float peak = 0.0f, lowest = 0.0f;
    for (std::size_t i = 0; i < n; i += std::size_t(ch)) {
        const float* px = v + i;
        for (int c = 0; c < ch; ++c)
            if (!std::isfinite(px[c]))
                throw_user_error(file, where(i + std::size_t(c)), "finite values", fmt::format("{}", px[c]),
                                 std::isnan(px[c]) ? "NaN in the content" : "infinite value in the content");
        for (int c = 0; c < colour; ++c) {
            peak = std::max(peak, px[c]);
            lowest = std::min(lowest, px[c]);
        }
    }
    r.peak = peak;
    r.most_negative = lowest;
    if (r.most_negative == 0) return r;
    r.tolerance_abs = policy == NegativePolicy::clamp ? tolerance * r.peak : 0.0;
    const float limit = float(-r.tolerance_abs);
    // Pass 2: refuse the first value below the tolerance (any negative under error), else clamp and count.
    for (std::size_t i = 0; i < n; ++i) {
        if ((ch == 4 && i % 4 == 3) || !(v[i] < 0.0f)) continue;
        if (policy == NegativePolicy::error || v[i] < limit)
            throw_user_error(file, where(i),
                             policy == NegativePolicy::error
                                 ? std::string("values >= 0 (linear light; --negative error is set)")
                                 : fmt::format("values >= {:.6g} ({:g} x the peak {:.6g}; --negative error refuses any)",
                                               -r.tolerance_abs, tolerance, r.peak),
                             fmt::format("{:.6g}", v[i]), "negative luminance");
    }
    for (std::size_t i = 0; i < n; ++i) {
        if ((ch == 4 && i % 4 == 3) || !(v[i] < 0.0f)) continue;
        v[i] = 0.0f;
        ++r.clamped;
    }
    return r;
}

// --- scene fit ---

std::string to_string(SceneFit f) { return f == SceneFit::fit ? "fit" : "none"; }

SceneFit parse_scene_fit(const std::string& text, const std::string& file, const std::string& field) {
    if (text == "fit") return SceneFit::fit;
    if (text == "none") return SceneFit::none;
    throw_user_error(file, field, "fit, none", text.empty() ? "nothing" : text, "unknown scene fit");
}

}  // namespace compdisp
