// What the view-dependent families (multiplanar, curved) share about their
// signals and reports: panel codes from linear light and back (sRGB at the
// panel's bit depth), sRGB previews, the run's GL context, table cells.
#pragma once

#include <algorithm>
#include <initializer_list>
#include <memory>
#include <string>
#include <vector>

#include <fmt/format.h>

#include "core/color.h"
#include "core/config.h"
#include "core/image.h"
#include "core/quantize.h"
#include "render/context.h"
#include "render/camera.h"
#include "render/scene.h"
#include "report/report.h"

namespace compdisp::view {

// Linear RGB -> panel codes: clamped to [0, 1], sRGB-encoded, quantized to `bits`.
inline CodeImage encode_signal(const Image& linear, int bits) {
    Image clamped = linear;
    for (auto& v : clamped.values()) v = std::clamp(v, 0.0f, 1.0f);
    return quantize(from_linear(clamped, Encoding::srgb), bits);
}
// What the panel shows of `codes`, in linear RGB.
inline Image decode_signal(const CodeImage& codes) { return to_linear(dequantize(codes, Encoding::srgb)); }
// An sRGB preview of linear RGB (clamped).
inline Image preview(const Image& linear) {
    Image c = linear;
    for (auto& v : c.values()) v = std::clamp(v, 0.0f, 1.0f);
    return from_linear(c, Encoding::srgb);
}
inline std::string fmt_eye(const render::Vec3& e) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", e.x(), e.y(), e.z()); }
// The run's GL context (a family's load() creates it; Content and Signals share it).
inline std::shared_ptr<render::GlContext> new_gl_context() {
    return std::shared_ptr<render::GlContext>(render::create_headless_context());
}
// What the view-dependent families load: the scene and the run's GL context
// (created by load(), shared with the Signals so that simulate draws with it).
struct SceneContent {
    std::shared_ptr<const render::Scene> scene;
    std::shared_ptr<render::GlContext> gl;
};
// A metric of `m` as a table cell, "-" when it was not computed (--eval fast).
inline std::string metric_cell(const Json& m, const std::string& key, int digits) {
    return m.contains(key) ? format_number(m[key].get<double>(), digits) : std::string("-");
}

// --compare-all: `p` once per method (the methods have no parameters of their own).
template <class Params, class Method>
std::vector<Params> each_method(const Params& p, std::initializer_list<Method> methods) {
    std::vector<Params> set;
    for (Method m : methods) {
        Params v = p;
        v.method = m;
        set.push_back(std::move(v));
    }
    return set;
}

}  // namespace compdisp::view
