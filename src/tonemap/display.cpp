#include "tonemap/display.h"

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::tonemap {

namespace {
struct Preset {
    const char* name;
    GainGammaOffset model;
};
// {peak, black, gamma, ambient lux, reflectivity}, as GainGammaOffset orders them.
constexpr Preset kPresets[] = {
    {"lcd_office", {100.0, 0.8, 2.2, 400.0, 0.01}},
    {"lcd", {200.0, 0.8, 2.2, 60.0, 0.01}},
    {"lcd_bright", {500.0, 0.5, 2.6, 10.0, 0.01}},
    {"crt", {80.0, 1.0, 2.2, 60.0, 0.02}},
};

std::string preset_list() {
    std::string s;
    for (const auto& p : kPresets) s += (s.empty() ? "" : ", ") + std::string(p.name);
    return s;
}
}  // namespace

std::vector<std::string> preset_names() {
    std::vector<std::string> v;
    for (const auto& p : kPresets) v.emplace_back(p.name);
    return v;
}

TonemapDisplay preset_display(const std::string& name, const std::string& file, const std::string& field) {
    for (const auto& p : kPresets) {
        if (name == p.name) {
            TonemapDisplay d;
            d.model = p.model;
            d.preset = name;
            return d;
        }
    }
    throw_user_error(file, field, preset_list(), "\"" + name + "\"", "unknown display preset");
}

TonemapDisplay parse_display(const ConfigNode& node) {
    TonemapDisplay d;
    if (node.has("preset")) d = preset_display(node.require_string("preset"), node.source(), node.path_of("preset"));
    d.source = node.source();
    GainGammaOffset& m = d.model;
    m.peak_nits = node.number("peak_nits", m.peak_nits, Range::positive());
    m.black_nits = node.number("black_nits", m.black_nits, Range::at_least(0.0));
    m.gamma = node.number("gamma", m.gamma, {1.0, 4.0});
    m.ambient_lux = node.number("ambient_lux", m.ambient_lux, {0.0, 200000.0});
    m.reflectivity = node.number("reflectivity", m.reflectivity, {0.0, 1.0});
    d.bits = node.integer("bits", d.bits, 1, 16);
    d.pixels_per_degree = node.number("pixels_per_degree", d.pixels_per_degree, {1.0, 1000.0});
    d.viewing_distance_m = node.number("viewing_distance_m", d.viewing_distance_m, {0.05, 100.0});
    validate(d, node.path());
    return d;
}

void validate(const TonemapDisplay& d, const std::string& field_prefix) {
    const std::string prefix = field_prefix == "/" ? "" : field_prefix;
    if (!(d.model.peak_nits > 0.0) || !std::isfinite(d.model.peak_nits))
        throw_user_error(d.source, prefix + "/peak_nits", "a positive luminance in cd/m²", fmt::format("{}", d.model.peak_nits),
                         "the display's peak luminance must be positive");
    if (!(d.model.black_nits >= 0.0))
        throw_user_error(d.source, prefix + "/black_nits", "a luminance >= 0 cd/m²", fmt::format("{}", d.model.black_nits),
                         "negative black level");
    if (!(d.model.black_nits < d.model.peak_nits))
        throw_user_error(d.source, prefix + "/black_nits", fmt::format("below peak_nits ({} cd/m²)", d.model.peak_nits),
                         fmt::format("{}", d.model.black_nits), "the black level must be below the peak");
}

Json to_json(const TonemapDisplay& d) {
    Json j = {{"peak_nits", d.model.peak_nits},
              {"black_nits", d.model.black_nits},
              {"gamma", d.model.gamma},
              {"ambient_lux", d.model.ambient_lux},
              {"reflectivity", d.model.reflectivity},
              {"reflected_nits", d.model.reflected_nits()},
              {"min_nits", d.min_nits()},
              {"max_nits", d.max_nits()},
              {"bits", d.bits},
              {"pixels_per_degree", d.pixels_per_degree},
              {"viewing_distance_m", d.viewing_distance_m}};
    if (!d.preset.empty()) j["preset"] = d.preset;
    return j;
}

std::string pfstmo_display_function(const TonemapDisplay& d) {
    return fmt::format("g={}:l={}:b={}:k={}:a={}", d.model.gamma, d.model.peak_nits, d.model.black_nits,
                       d.model.reflectivity, d.model.ambient_lux);
}

}  // namespace compdisp::tonemap
