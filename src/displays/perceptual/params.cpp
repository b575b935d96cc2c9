#include "displays/perceptual/params.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::perceptual {

std::string method_name(Method m) {
    switch (m) {
        case Method::apparent_resolution: return "apparent_resolution";
        case Method::glare: return "glare";
        case Method::countershading: return "countershading";
    }
    return "?";
}

std::vector<std::string> method_names() { return {"apparent_resolution", "glare", "countershading"}; }

Method method_from_name(const std::string& name, const std::string& file, const std::string& field) {
    for (Method m : {Method::apparent_resolution, Method::glare, Method::countershading})
        if (method_name(m) == name) return m;
    throw_user_error(file, field, "one of " + fmt::format("{}", fmt::join(method_names(), ", ")), "\"" + name + "\"",
                     "unknown perceptual method");
}

std::string variant_name(ResolutionVariant v) {
    switch (v) {
        case ResolutionVariant::subframes: return "apparent_resolution";
        case ResolutionVariant::lanczos: return "lanczos";
        case ResolutionVariant::sharpened: return "sharpened";
    }
    return "?";
}

std::string variant_name(CountershadingVariant v) {
    switch (v) {
        case CountershadingVariant::countershading: return "countershading";
        case CountershadingVariant::unsharp: return "unsharp";
        case CountershadingVariant::tonemapped: return "tonemapped";
    }
    return "?";
}

int ApparentResolutionParams::subframes(const PanelSpec& p) const {
    return std::max(1, int(std::lround(p.refresh_hz / content_hz)));
}

namespace {

PanelSpec parse_panel(const ConfigNode& n) {
    PanelSpec p;
    p.width = n.integer("width", p.width, 8, 8192);
    p.height = n.integer("height", p.height, 8, 8192);
    p.bits = n.integer("bits", p.bits, 1, 16);
    p.peak_nits = n.number("peak_nits", p.peak_nits, {0.0, 1e5, true});
    p.black_nits = n.number("black_nits", p.black_nits, {0.0, 1e5});
    if (!(p.black_nits < p.peak_nits))
        n.fail("black_nits", fmt::format("less than peak_nits ({})", p.peak_nits), fmt::format("{}", p.black_nits),
               "value out of range");
    p.gamma = n.number("gamma", p.gamma, {0.1, 10.0});
    p.refresh_hz = n.number("refresh_hz", p.refresh_hz, {0.0, 2000.0, true});
    return p;
}

ViewerSpec parse_viewer(const ConfigNode& n) {
    ViewerSpec v;
    v.pixels_per_degree = n.number("pixels_per_degree", v.pixels_per_degree, {1.0, 1000.0});
    v.psf_sigma_arcmin = n.number("psf_sigma_arcmin", v.psf_sigma_arcmin, {0.0, 30.0});
    v.pursuit = n.boolean("pursuit", v.pursuit);
    return v;
}

ApparentResolutionParams parse_resolution(const ConfigNode& n) {
    ApparentResolutionParams r;
    const std::string v = n.string("variant", "apparent_resolution", {"apparent_resolution", "lanczos", "sharpened"});
    r.variant = v == "lanczos" ? ResolutionVariant::lanczos
                : v == "sharpened" ? ResolutionVariant::sharpened
                                   : ResolutionVariant::subframes;
    r.content_hz = n.number("content_hz", r.content_hz, {0.0, 1000.0, true});
    const auto vel = n.numbers("velocity_px_per_frame", {r.vx, r.vy}, 2, {-1e5, 1e5});
    r.vx = vel[0], r.vy = vel[1];
    r.factor = n.integer("factor", r.factor, 2, 4);
    r.builtin = n.string("builtin", r.builtin, {"text", "texture"});
    r.iterations = n.integer("iterations", r.iterations, 1, 1000);
    const ConfigNode s = n.child("sharpen");
    r.sharpen_amount = s.number("amount", r.sharpen_amount, {0.0, 10.0});
    r.sharpen_sigma_px = s.number("sigma_px", r.sharpen_sigma_px, {0.1, 20.0});
    return r;
}

}  // namespace

PerceptualJob parse_job(const ConfigNode& root) {
    PerceptualJob job;
    job.source = root.source();
    root.string("type", "perceptual", {"perceptual"});
    root.string("name", "");
    job.method = method_from_name(root.string("method", "apparent_resolution"), root.source(), root.path_of("method"));
    job.panel = parse_panel(root.child("panel"));
    job.viewer = parse_viewer(root.child("viewer"));
    // Only the chosen method's block is read: another method's block is an unknown key.
    if (job.method == Method::apparent_resolution) job.resolution = parse_resolution(root.child("apparent_resolution"));
    if (maps_hdr(job.method)) {
        const ConfigNode m = root.child("tonemap");
        job.mapping.display = tonemap::parse_display(m.child("display"));
        job.mapping.op = tonemap::parse_operator(m.child("operator"));
        if (m.has("scale")) job.mapping.content_scale = m.number("scale", 1.0, {0.0, 1e9, true});
        job.mapping.width = m.integer("width", job.mapping.width, 16, 8192);
        job.mapping.height = m.integer("height", job.mapping.height, 16, 8192);
    }
    if (job.method == Method::glare) {
        job.glare = tonemap::parse_glare(root.child("glare"));
        job.glare.enabled = true;
        job.glare_variant = root.child("glare").string("variant", "glare", {"glare", "tonemapped"}) == "tonemapped"
                                ? GlareVariant::tonemapped
                                : GlareVariant::glare;
    }
    if (job.method == Method::countershading) {
        const ConfigNode c = root.child("countershading");
        if (c.has("mode"))  // the variant picks the mode here, and --compare-all runs both
            c.fail("mode", "no \"mode\" here: \"variant\" is countershading, unsharp or tonemapped",
                   c.raw("mode")->dump(), "unknown key");
        job.countershading = tonemap::parse_countershading(c);
        job.countershading.enabled = true;
        const std::string v = c.string("variant", "countershading", {"countershading", "unsharp", "tonemapped"});
        job.countershading_variant = v == "unsharp"      ? CountershadingVariant::unsharp
                                     : v == "tonemapped" ? CountershadingVariant::tonemapped
                                                         : CountershadingVariant::countershading;
    }
    return job;
}

void validate_job(const PerceptualJob& job) {
    const auto& r = job.resolution;
    const auto& p = job.panel;
    if (maps_hdr(job.method)) tonemap::validate(job.mapping.display);
    if (job.method == Method::apparent_resolution) {
        if (p.refresh_hz < r.content_hz)
            throw_user_error(job.source, "/panel/refresh_hz",
                             fmt::format("at least the content rate /apparent_resolution/content_hz ({} Hz)", r.content_hz),
                             fmt::format("{} Hz", p.refresh_hz), "refresh rate below the content rate");
        const double k = p.refresh_hz / r.content_hz;
        if (std::abs(k - std::round(k)) > 1e-6)
            throw_user_error(job.source, "/panel/refresh_hz",
                             fmt::format("a whole multiple of /apparent_resolution/content_hz ({} Hz): one content "
                                         "frame is a whole number of sub-frames",
                                         r.content_hz),
                             fmt::format("{} Hz ({:.3g} sub-frames)", p.refresh_hz, k), "sub-frames do not divide the frame");
        if (std::abs(r.vx) > p.width || std::abs(r.vy) > p.height)
            throw_user_error(job.source, "/apparent_resolution/velocity_px_per_frame",
                             fmt::format("at most the panel per content frame: |vx| <= {} (width), |vy| <= {} (height)",
                                         p.width, p.height),
                             fmt::format("[{}, {}]", r.vx, r.vy), "velocity moves more than the panel per frame");
    }
}

Json to_json(const PerceptualJob& job) {
    const auto& p = job.panel;
    const auto& r = job.resolution;
    Json j = {{"type", "perceptual"},
              {"method", method_name(job.method)},
              {"panel", {{"width", p.width}, {"height", p.height}, {"bits", p.bits}, {"peak_nits", p.peak_nits},
                         {"black_nits", p.black_nits}, {"gamma", p.gamma}, {"refresh_hz", p.refresh_hz}}},
              {"viewer", {{"pixels_per_degree", job.viewer.pixels_per_degree},
                          {"psf_sigma_arcmin", job.viewer.psf_sigma_arcmin}, {"pursuit", job.viewer.pursuit}}}};
    if (maps_hdr(job.method))
        j["tonemap"] = {{"display", {{"peak_nits", job.mapping.display.model.peak_nits},
                                     {"black_nits", job.mapping.display.model.black_nits},
                                     {"gamma", job.mapping.display.model.gamma},
                                     {"bits", job.mapping.display.bits},
                                     {"pixels_per_degree", job.mapping.display.pixels_per_degree}}},
                        {"operator", tonemap::to_json(job.mapping.op)}};
    if (job.method == Method::countershading) {
        j["countershading"] = tonemap::to_json(job.countershading);
        j["countershading"].erase("enabled");
        j["countershading"].erase("mode");
        j["countershading"]["variant"] = variant_name(job.countershading_variant);
    }
    if (job.method == Method::glare) {
        j["glare"] = tonemap::to_json(job.glare);
        j["glare"]["variant"] = job.glare_variant == GlareVariant::glare ? "glare" : "tonemapped";
    }
    if (job.method == Method::apparent_resolution)
        j["apparent_resolution"] = {{"variant", variant_name(r.variant)}, {"content_hz", r.content_hz},
                                    {"velocity_px_per_frame", {r.vx, r.vy}}, {"factor", r.factor},
                                    {"builtin", r.builtin}, {"iterations", r.iterations},
                                    {"sharpen", {{"amount", r.sharpen_amount}, {"sigma_px", r.sharpen_sigma_px}}}};
    return j;
}

}  // namespace compdisp::perceptual
