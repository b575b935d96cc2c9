#include <algorithm>
#include "displays/bitdepth/params.h"

#include <cmath>

#include "core/color.h"
#include "core/error.h"
#include "core/named_table.h"

namespace compdisp::bitdepth {

double PanelEotf::luminance(double v) const {
    if (kind == Kind::gog) return GainGammaOffset::luminance(v);
    v = std::clamp(v, 0.0, 1.0);
    return (peak_nits - black_nits) * double(srgb_to_linear(float(v))) + black_nits + reflected_nits();
}

namespace {

constexpr Named<Method> kMethods[] = {
    {Method::rounding, "rounding"},
    {Method::temporal, "temporal"},
    {Method::spatial, "spatial"},
    {Method::spatio_temporal, "spatio_temporal"},
    {Method::bayer, "bayer"},
    {Method::blue_noise, "blue_noise"},
    {Method::error_diffusion, "error_diffusion"},
    {Method::white_noise, "white_noise"},
    {Method::frc, "frc"},
    {Method::temporal_blue_noise, "temporal_blue_noise"},
    {Method::spatiotemporal_blue_noise, "spatiotemporal_blue_noise"},
};
}  // namespace

std::vector<std::string> method_names() { return names_of<Method>(kMethods); }

std::string method_name(Method m) { return name_of<Method>(kMethods, m); }

Method method_from_name(const std::string& name, const std::string& file, const std::string& field) {
    // Method names are snake_case; the kebab-case of earlier descriptions is accepted.
    std::string canonical = name;
    std::replace(canonical.begin(), canonical.end(), '-', '_');
    return value_of<Method>(kMethods, canonical, file, field, "unknown method");
}

int BitDepthDisplay::subframes_per_frame() const { return int(std::lround(refresh_hz / content_hz)); }

BitDepthDisplay parse_display(const ConfigNode& root) {
    BitDepthDisplay d;
    d.source = root.source();
    root.string("type", "bitdepth", {"bitdepth"});
    root.string("name", "");  // free-form label
    const ConfigNode panel = root.child("panel");
    d.panel_bits = panel.integer("bits", d.panel_bits, 2, 12);
    d.refresh_hz = panel.number("refresh_hz", d.refresh_hz, {1.0, 2000.0});
    const ConfigNode eotf = panel.child("eotf");
    const std::string kind = eotf.string("type", "gog", {"gog", "srgb"});
    d.eotf.kind = kind == "srgb" ? PanelEotf::Kind::srgb : PanelEotf::Kind::gog;
    d.eotf.peak_nits = eotf.number("peak_nits", d.eotf.peak_nits, {0.1, 10000.0});
    d.eotf.black_nits = eotf.number("black_nits", d.eotf.black_nits, {0.0, 1000.0});
    d.eotf.gamma = eotf.number("gamma", d.eotf.gamma, {1.0, 4.0});
    d.eotf.ambient_lux = eotf.number("ambient_lux", d.eotf.ambient_lux, {0.0, 100000.0});
    d.eotf.reflectivity = eotf.number("reflectivity", d.eotf.reflectivity, {0.0, 1.0});
    if (!(d.eotf.black_nits < d.eotf.peak_nits))
        eotf.fail("black_nits", fmt::format("below peak_nits ({})", d.eotf.peak_nits), fmt::format("{}", d.eotf.black_nits),
                  "black level must be below the peak");

    const ConfigNode content = root.child("content");
    d.content_bits = content.integer("bits", d.content_bits, 2, 16);
    d.content_hz = content.number("frame_rate_hz", d.content_hz, {0.1, 1000.0});

    const ConfigNode viewer = root.child("viewer");
    d.pixels_per_degree = viewer.number("pixels_per_degree", d.pixels_per_degree, {1.0, 1000.0});
    d.observer.filter = viewer.string("temporal_filter", d.observer.filter, {"box", "exponential"});
    d.observer.tau_ms = viewer.number("tau_ms", d.observer.tau_ms, {0.0, 1000.0});
    d.observer.pursuit_px_per_frame = viewer.number("pursuit_px_per_frame", d.observer.pursuit_px_per_frame, {0.0, 256.0});

    const ConfigNode m = root.child("method");
    MethodParams& p = d.method;
    p.method = method_from_name(m.string("name", method_name(p.method)), d.source, m.path_of("name"));
    p.window = m.integer("window", p.window, 1, 8);
    p.temporal_levels = m.integer("temporal_levels", p.temporal_levels, 1, 16);
    p.bayer_size = m.integer("bayer_size", p.bayer_size, 2, 16);
    if ((p.bayer_size & (p.bayer_size - 1)) != 0)
        m.fail("bayer_size", "2, 4, 8 or 16", std::to_string(p.bayer_size), "Bayer matrices have power-of-two sizes");
    p.mask_size = m.integer("mask_size", p.mask_size, 16, 128);
    p.mask_phases = m.integer("mask_phases", p.mask_phases, 2, 64);
    p.phases = m.integer("phases", p.phases, 1, 8);
    p.kernel = m.string("kernel", p.kernel,
                        {"floyd-steinberg", "sierra-lite", "jarvis-judice-ninke", "stucki", "atkinson"});
    p.serpentine = m.boolean("serpentine", p.serpentine);
    p.seed = unsigned(m.integer("seed", int(p.seed), 0, 1 << 30));
    return d;
}

void validate(const BitDepthDisplay& d) {
    const std::string& f = d.source;
    if (d.panel_bits < 2 || d.panel_bits > 12)
        throw_user_error(f, "/panel/bits", "an integer in [2, 12]", std::to_string(d.panel_bits), "panel bit depth out of range");
    if (d.content_bits <= d.panel_bits || d.content_bits > 16)
        throw_user_error(f, "/content/bits", fmt::format("an integer in [{}, 16] (more bits than the panel's {})",
                                                         d.panel_bits + 1, d.panel_bits),
                         std::to_string(d.content_bits), "the content must have more bits than the panel");
    if (d.refresh_hz < d.content_hz)
        throw_user_error(f, "/panel/refresh_hz", fmt::format("at least the content frame rate, {} Hz", d.content_hz),
                         fmt::format("{} Hz", d.refresh_hz), "refresh rate lower than the content frame rate");
    const double ratio = d.refresh_hz / d.content_hz;
    if (std::abs(ratio - std::round(ratio)) > 1e-6)
        throw_user_error(f, "/panel/refresh_hz", fmt::format("a whole multiple of the content frame rate {} Hz", d.content_hz),
                         fmt::format("{} Hz ({:.4g} sub-frames per frame)", d.refresh_hz, ratio),
                         "sub-frames per content frame must be a whole number");
    if (d.subframes_per_frame() > 256)
        throw_user_error(f, "/panel/refresh_hz", "at most 256 sub-frames per content frame",
                         std::to_string(d.subframes_per_frame()), "too many sub-frames per content frame");
}

Json to_json(const BitDepthDisplay& d) {
    const MethodParams& p = d.method;
    Json m = {{"name", method_name(p.method)}};
    switch (p.method) {
        case Method::spatial: m["window"] = p.window; break;
        case Method::spatio_temporal: m["window"] = p.window; m["temporal_levels"] = p.temporal_levels; break;
        case Method::bayer: m["bayer_size"] = p.bayer_size; break;
        case Method::blue_noise: m["mask_size"] = p.mask_size; m["seed"] = p.seed; break;
        case Method::temporal_blue_noise: m["mask_size"] = p.mask_size; m["phases"] = p.phases; m["seed"] = p.seed; break;
        case Method::spatiotemporal_blue_noise:
            m["mask_size"] = p.mask_size; m["mask_phases"] = p.mask_phases; m["seed"] = p.seed; break;
        case Method::error_diffusion: m["kernel"] = p.kernel; m["serpentine"] = p.serpentine; break;
        case Method::white_noise: m["seed"] = p.seed; break;
        default: break;
    }
    return {{"type", "bitdepth"},
            {"panel", {{"bits", d.panel_bits}, {"refresh_hz", d.refresh_hz},
                       {"eotf", {{"type", d.eotf.kind == PanelEotf::Kind::srgb ? "srgb" : "gog"},
                                 {"peak_nits", d.eotf.peak_nits}, {"black_nits", d.eotf.black_nits},
                                 {"gamma", d.eotf.gamma}, {"ambient_lux", d.eotf.ambient_lux},
                                 {"reflectivity", d.eotf.reflectivity}}}}},
            {"content", {{"bits", d.content_bits}, {"frame_rate_hz", d.content_hz}}},
            {"viewer", {{"pixels_per_degree", d.pixels_per_degree}, {"temporal_filter", d.observer.filter},
                        {"tau_ms", d.observer.tau_ms}, {"pursuit_px_per_frame", d.observer.pursuit_px_per_frame}}},
            {"method", m}};
}

}  // namespace compdisp::bitdepth
