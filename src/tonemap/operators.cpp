#include "tonemap/operators.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"

namespace compdisp::tonemap {

namespace {
struct NamedOperator {
    Operator op;
    const char* name;
};
constexpr NamedOperator kOperators[] = {
    {Operator::display_adaptive, "display_adaptive"},
    {Operator::bt2390, "bt2390"},
    {Operator::reinhard, "reinhard"},
    {Operator::aces, "aces"},
    {Operator::hable, "hable"},
    {Operator::agx, "agx"},
    {Operator::khronos_pbr_neutral, "khronos_pbr_neutral"},
};
}  // namespace

std::vector<std::string> operator_names() {
    std::vector<std::string> v;
    for (const auto& o : kOperators) v.emplace_back(o.name);
    return v;
}

std::string operator_name(Operator op) {
    for (const auto& o : kOperators)
        if (o.op == op) return o.name;
    return "?";
}

Operator operator_from_name(const std::string& name, const std::string& file, const std::string& field) {
    for (const auto& o : kOperators)
        if (name == o.name) return o.op;
    std::string list;
    for (const auto& n : operator_names()) list += (list.empty() ? "" : ", ") + n;
    throw_user_error(file, field, list, "\"" + name + "\"", "unknown tone-mapping operator");
}

std::string OperatorParams::label() const {
    if (countershading.enabled) {
        OperatorParams plain = *this;
        plain.countershading.enabled = false;
        return plain.label() + (countershading.mode == CountershadingMode::adaptive ? " + countershading" : " + unsharp mask");
    }
    if (glare.enabled) {
        OperatorParams plain = *this;
        plain.glare.enabled = false;
        return plain.label() + " + glare";
    }
    switch (op) {
        case Operator::reinhard: return "reinhard (" + reinhard_variant + ")";
        case Operator::aces: return "aces (" + aces_fit + ")";
        case Operator::bt2390: return bt2390_apply == "rgb" ? "bt2390" : "bt2390 (" + bt2390_apply + ")";
        default: return operator_name(op);
    }
}

OperatorParams parse_operator(const ConfigNode& node) {
    OperatorParams p;
    p.op = operator_from_name(node.string("name", operator_name(p.op)), node.source(), node.path_of("name"));
    if (node.has("glare")) p.glare = parse_glare(node.child("glare"));
    if (node.has("countershading")) p.countershading = parse_countershading(node.child("countershading"));
    // Only the chosen operator's keys are read, so another operator's key is
    // reported as unknown rather than silently ignored.
    switch (p.op) {
        case Operator::reinhard:
        case Operator::aces:
        case Operator::hable:
        case Operator::agx:
        case Operator::khronos_pbr_neutral: {
            const ConfigNode e = node.child("exposure");
            p.exposure.mode =
                e.string("mode", "auto", {"auto", "fixed"}) == "fixed" ? Exposure::Mode::fixed : Exposure::Mode::automatic;
            p.exposure.key = e.number("key", p.exposure.key, {1e-4, 10.0});
            p.exposure.nits = e.number("nits", p.exposure.nits, {1e-6, 1e7});
            break;
        }
        default: break;
    }
    switch (p.op) {
        case Operator::reinhard:
            p.reinhard_variant = node.string("variant", p.reinhard_variant, {"global", "extended"});
            p.reinhard_white = node.number("white", p.reinhard_white, Range::at_least(0.0));
            break;
        case Operator::aces: p.aces_fit = node.string("variant", p.aces_fit, {"narkowicz", "hill"}); break;
        case Operator::hable:
            p.hable_exposure_bias = node.number("exposure_bias", p.hable_exposure_bias, {0.0, 1000.0, true});
            p.hable_white = node.number("white", p.hable_white, {0.0, 1e6, true});
            break;
        case Operator::bt2390:
            p.bt2390_source_peak_nits = node.number("source_peak_nits", p.bt2390_source_peak_nits, {0.0, 10000.0});
            p.bt2390_source_black_nits = node.number("source_black_nits", p.bt2390_source_black_nits, {0.0, 100.0});
            p.bt2390_apply = node.string("apply", p.bt2390_apply, {"rgb", "luminance"});
            if (p.bt2390_source_peak_nits > 0 && p.bt2390_source_peak_nits <= p.bt2390_source_black_nits)
                node.fail("source_peak_nits", fmt::format("above source_black_nits ({})", p.bt2390_source_black_nits),
                          fmt::format("{}", p.bt2390_source_peak_nits), "the source peak must be above the source black");
            break;
        case Operator::display_adaptive: {
            DisplayAdaptiveParams& a = p.adaptive;
            a.contrast_enhancement = node.number("contrast_enhancement", a.contrast_enhancement, {0.0, 10.0, true});
            a.saturation = node.number("saturation", a.saturation, {0.0, 2.0});
            a.white_nits = node.number("white_nits", a.white_nits, {0.0, 1e8});
            a.scene_adaptation_nits = node.number("scene_adaptation_nits", a.scene_adaptation_nits, {0.0, 1e6});
            a.node_spacing = node.number("node_spacing", a.node_spacing, {0.02, 0.5});
            a.max_iterations = node.integer("max_iterations", a.max_iterations, 1, 1000);
            break;
        }
        default: break;
    }
    return p;
}

Json to_json(const OperatorParams& p) {
    Json j = {{"name", operator_name(p.op)}};
    const bool relative = p.op == Operator::reinhard || p.op == Operator::aces || p.op == Operator::hable ||
                          p.op == Operator::agx || p.op == Operator::khronos_pbr_neutral;
    if (relative)
        j["exposure"] = p.exposure.mode == Exposure::Mode::automatic
                            ? Json{{"mode", "auto"}, {"key", p.exposure.key}}
                            : Json{{"mode", "fixed"}, {"nits", p.exposure.nits}};
    switch (p.op) {
        case Operator::reinhard: j["variant"] = p.reinhard_variant; j["white"] = p.reinhard_white; break;
        case Operator::aces: j["variant"] = p.aces_fit; break;
        case Operator::hable: j["exposure_bias"] = p.hable_exposure_bias; j["white"] = p.hable_white; break;
        case Operator::bt2390:
            j["source_peak_nits"] = p.bt2390_source_peak_nits;
            j["source_black_nits"] = p.bt2390_source_black_nits;
            j["apply"] = p.bt2390_apply;
            break;
        case Operator::display_adaptive:
            j["contrast_enhancement"] = p.adaptive.contrast_enhancement;
            j["saturation"] = p.adaptive.saturation;
            j["white_nits"] = p.adaptive.white_nits;
            j["scene_adaptation_nits"] = p.adaptive.scene_adaptation_nits;
            j["node_spacing"] = p.adaptive.node_spacing;
            j["max_iterations"] = p.adaptive.max_iterations;
            break;
        default: break;
    }
    if (p.glare.enabled) j["glare"] = to_json(p.glare);
    if (p.countershading.enabled) j["countershading"] = to_json(p.countershading);
    return j;
}

std::vector<OperatorParams> comparison_set(const OperatorParams& chosen) {
    std::vector<OperatorParams> set;
    auto add = [&](OperatorParams p) {
        if (p.label() == chosen.label()) p = chosen;
        set.push_back(p);
    };
    OperatorParams p;
    for (Operator op : {Operator::display_adaptive, Operator::bt2390}) {
        p = {};
        p.op = op;
        add(p);
    }
    for (const char* v : {"global", "extended"}) {
        p = {};
        p.op = Operator::reinhard;
        p.reinhard_variant = v;
        add(p);
    }
    for (const char* v : {"narkowicz", "hill"}) {
        p = {};
        p.op = Operator::aces;
        p.aces_fit = v;
        add(p);
    }
    for (Operator op : {Operator::hable, Operator::agx, Operator::khronos_pbr_neutral}) {
        p = {};
        p.op = op;
        add(p);
    }
    bool found = false;
    for (const auto& s : set) found = found || s.label() == chosen.label();
    if (!found) set.push_back(chosen);
    return set;
}

namespace curves {

double reinhard(double l) { return l / (1.0 + l); }

double reinhard_extended(double l, double white) { return l * (1.0 + l / (white * white)) / (1.0 + l); }

double aces_narkowicz(double x) {
    const double y = x * (2.51 * x + 0.03) / (x * (2.43 * x + 0.59) + 0.14);
    return std::clamp(y, 0.0, 1.0);
}

namespace {
using Vec3 = std::array<double, 3>;
// Row-major 3x3 times a column vector.
Vec3 mul(const double (&m)[9], const Vec3& v) {
    return {m[0] * v[0] + m[1] * v[1] + m[2] * v[2], m[3] * v[0] + m[4] * v[1] + m[5] * v[2],
            m[6] * v[0] + m[7] * v[1] + m[8] * v[2]};
}
// Stephen Hill's fit (BakingLab ACES.hlsl): sRGB -> XYZ -> D65 to D60 -> AP1 -> RRT_SAT, ...
constexpr double kHillInput[9] = {0.59719, 0.35458, 0.04823, 0.07600, 0.90834, 0.01566, 0.02840, 0.13383, 0.83777};
// ... and ODT_SAT -> XYZ -> D60 to D65 -> sRGB.
constexpr double kHillOutput[9] = {1.60475, -0.53108, -0.07367, -0.10208, 1.10813, -0.00605, -0.00327, -0.07276, 1.07602};
// AgX inset ("AgX base") and its inverse, Rec.709 (Wrensch's minimal AgX, from Sobotka's Blender config).
constexpr double kAgxInset[9] = {0.842479062253094, 0.0784335999999992, 0.0792237451477643,
                                 0.0423282422610123, 0.878468636469772, 0.0791661274605434,
                                 0.0423756549057051, 0.0784336, 0.879142973793104};
constexpr double kAgxOutset[9] = {1.19687900512017, -0.0980208811401368, -0.0990297440797205,
                                  -0.0528968517574562, 1.15190312990417, -0.0989611768448433,
                                  -0.0529716355144438, -0.0980434501171241, 1.15107367264116};
constexpr double kAgxMinEv = -12.47393, kAgxMaxEv = 4.026069;
}  // namespace

Vec3 aces_hill(const Vec3& rgb) {
    Vec3 v = mul(kHillInput, rgb);
    for (double& c : v) c = (c * (c + 0.0245786) - 0.000090537) / (c * (0.983729 * c + 0.4329510) + 0.238081);
    Vec3 out = mul(kHillOutput, v);
    for (double& c : out) c = std::clamp(c, 0.0, 1.0);
    return out;
}

double hable_partial(double x) {
    constexpr double A = 0.15, B = 0.50, C = 0.10, D = 0.20, E = 0.02, F = 0.30;
    return ((x * (A * x + C * B) + D * E) / (x * (A * x + B) + D * F)) - E / F;
}

double hable(double x, double exposure_bias, double white) {
    return std::clamp(hable_partial(exposure_bias * x) / hable_partial(white), 0.0, 1.0);
}

Vec3 agx(const Vec3& rgb) {
    Vec3 v = mul(kAgxInset, rgb);
    for (double& c : v) {
        // Log2 encoding over [min_ev, max_ev] around middle grey, then the
        // published 6th-order polynomial fit of the AgX sigmoid.
        const double e = std::clamp(std::log2(std::max(c, 1e-10)), kAgxMinEv, kAgxMaxEv);
        const double t = (e - kAgxMinEv) / (kAgxMaxEv - kAgxMinEv);
        const double t2 = t * t, t4 = t2 * t2;
        c = 15.5 * t4 * t2 - 40.14 * t4 * t + 31.96 * t4 - 6.868 * t2 * t + 0.4298 * t2 + 0.1191 * t - 0.00232;
    }
    Vec3 out = mul(kAgxOutset, v);
    // The sigmoid's output is display-encoded; AgX's reference EOTF is a 2.2 power.
    for (double& c : out) c = std::pow(std::clamp(c, 0.0, 1.0), 2.2);
    return out;
}

Vec3 khronos_pbr_neutral(const Vec3& rgb) {
    constexpr double kF90 = 0.04, kStart = 0.8 - kF90, kDesaturation = 0.15;
    const double x = std::min({rgb[0], rgb[1], rgb[2]});
    const double offset = x < 2 * kF90 ? x - x * x / (4 * kF90) : kF90;
    Vec3 c{rgb[0] - offset, rgb[1] - offset, rgb[2] - offset};
    const double peak = std::max({c[0], c[1], c[2]});
    if (peak <= kStart) return c;
    const double d = 1.0 - kStart;
    const double new_peak = 1.0 - d * d / (peak + d - kStart);
    const double g = 1.0 / (kDesaturation * (peak - new_peak) + 1.0);
    for (double& v : c) v = v * (new_peak / peak) * g + new_peak * (1.0 - g);
    return c;
}

Bt2390::Bt2390(double source_black, double source_peak, double target_min, double target_max) {
    pq_black_ = pq_inverse_eotf(source_black);
    pq_range_ = pq_inverse_eotf(source_peak) - pq_black_;
    CD_ASSERT(pq_range_ > 0, "BT.2390: empty source range [{}, {}]", source_black, source_peak);
    min_lum_ = (pq_inverse_eotf(target_min) - pq_black_) / pq_range_;
    max_lum_ = (pq_inverse_eotf(target_max) - pq_black_) / pq_range_;
    ks_ = 1.5 * max_lum_ - 0.5;
}

double Bt2390::operator()(double nits) const {
    const double e1 = std::clamp((pq_inverse_eotf(std::max(nits, 0.0)) - pq_black_) / pq_range_, 0.0, 1.0);
    double e2 = e1;
    if (ks_ < 1.0 && e1 >= ks_) {
        // Hermite spline from (KS, KS) with slope 1 to (1, maxLum) with slope 0.
        const double t = (e1 - ks_) / (1.0 - ks_), t2 = t * t, t3 = t2 * t;
        e2 = (2 * t3 - 3 * t2 + 1) * ks_ + (t3 - 2 * t2 + t) * (1.0 - ks_) + (-2 * t3 + 3 * t2) * max_lum_;
    }
    e2 = std::min(e2, std::max(max_lum_, 0.0));
    const double e3 = e2 + std::max(min_lum_, 0.0) * std::pow(1.0 - e2, 4.0);
    return pq_eotf(e3 * pq_range_ + pq_black_);
}

}  // namespace curves

}  // namespace compdisp::tonemap
