#include "displays/perceptual/family.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/limits.h"
#include "core/parallel.h"
#include "displays/perceptual/content.h"
#include "perception/metrics.h"
#include "perception/observer.h"
#include "perception/pu21.h"
#include "displays/tonemap/family.h"
#include "tonemap/glare.h"

namespace compdisp::perceptual {

namespace fs = std::filesystem;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

// Relative linear light -> cd/m² on the panel.
Image to_nits(const Image& rel, const PanelSpec& panel) {
    Image out = rel;
    const float span = float(panel.peak_nits - panel.black_nits), black = float(panel.black_nits);
    for (float& v : out.values()) v = black + span * v;
    out.set_nits_per_unit(1.0f);
    return out;
}

Image to_relative(const Image& nits, const PanelSpec& panel) {
    Image out = nits;
    const double span = panel.peak_nits - panel.black_nits;
    for (float& v : out.values()) v = float((double(v) - panel.black_nits) / span);
    out.set_nits_per_unit(std::nullopt);
    return out;
}

Image crop_margin(const Image& img, int margin) {
    return img.crop({margin, margin, img.width() - 2 * margin, img.height() - 2 * margin});
}

// The eye's optics alone on the target grid.
Image eye_blur(const Image& img, const PursuitSetup& s) {
    PursuitSetup still{img.width(), img.height(), 1, 1, 0, 0, s.eye_sigma_target_px};
    RetinalOperator eye(still);
    Image out(img.width(), img.height(), 1);
    eye.apply(img.values(), out.values());
    return out;
}

ObserverParams observer(const PerceptualJob& p, bool pursuit) {
    ObserverParams o;
    const int f = p.resolution.factor;
    o.pixels_per_degree = p.viewer.pixels_per_degree * f;  // on the target's grid
    o.psf_sigma_arcmin = p.viewer.psf_sigma_arcmin;
    o.spatial_pooling = p.viewer.psf_sigma_arcmin > 0;
    o.pursuit_px_per_frame = pursuit ? p.resolution.vx * f : 0.0;
    o.pursuit_y_px_per_frame = pursuit ? p.resolution.vy * f : 0.0;
    return o;
}

Image preview(const Image& nits, const PanelSpec& panel) {
    Image rel = to_relative(nits, panel);
    for (float& v : rel.values()) v = std::clamp(v, 0.0f, 1.0f);
    return from_linear(rel, Encoding::srgb);
}

std::string metric_cell(const Metrics& m, const char* key, int digits = 4) {
    return m.contains(key) ? format_number(m[key].get<double>(), digits) : "–";
}

}  // namespace

PursuitSetup pursuit_setup(const PerceptualJob& p, int target_width, int target_height) {
    const auto& r = p.resolution;
    PursuitSetup s;
    s.factor = r.factor;
    s.panel_width = target_width / r.factor;
    s.panel_height = target_height / r.factor;
    s.subframes = r.subframes(p.panel);
    s.vx = r.vx, s.vy = r.vy;
    // The observer's blur in target pixels: sigma_arcmin / 60 * ppd(target grid).
    s.eye_sigma_target_px = p.viewer.psf_sigma_arcmin / 60.0 * p.viewer.pixels_per_degree * r.factor;
    return s;
}

Image decode_panel(const CodeImage& codes, const PanelSpec& panel) {
    Image out(codes.width(), codes.height(), codes.channels());
    const double max = double(codes.max_code());
    for (std::size_t i = 0; i < out.value_count(); ++i) out.data()[i] = float(std::pow(codes.data()[i] / max, panel.gamma));
    return out;
}

CodeImage encode_panel(const Image& linear, const PanelSpec& panel) {
    Image drive = linear;
    for (float& v : drive.values()) v = float(std::pow(std::clamp(double(v), 0.0, 1.0), 1.0 / panel.gamma));
    return quantize(drive, panel.bits);
}

std::string resolution_description(const std::string& builtin, int width, int height) {
    return fmt::format(R"({{"type": "perceptual", "method": "apparent_resolution",
  "panel": {{"width": {}, "height": {}, "bits": 8, "peak_nits": 200, "black_nits": 0.2, "gamma": 2.2, "refresh_hz": 120}},
  "viewer": {{"pixels_per_degree": 60, "pursuit": true}},
  "apparent_resolution": {{"content_hz": 40, "velocity_px_per_frame": [10, 10], "factor": 2, "builtin": "{}",
                          "iterations": 40}}}})",
                       width, height, builtin);
}

std::string glare_description(int width, int height) {
    return fmt::format(R"({{"type": "perceptual", "method": "glare",
  "tonemap": {{"display": {{"preset": "lcd"}}, "operator": {{"name": "reinhard"}}, "width": {}, "height": {}}},
  "glare": {{"threshold": 1.0, "strength": 1.0, "pupil_mm": 4.0, "grid": 256}}}})",
                       width, height);
}

std::string countershading_description(int width, int height) {
    return fmt::format(R"({{"type": "perceptual", "method": "countershading",
  "tonemap": {{"display": {{"preset": "lcd"}}, "operator": {{"name": "reinhard"}}, "width": {}, "height": {}}},
  "countershading": {{"strength": 1.0, "halo_limit_jnd": 1.0, "lowest_cpd": 0.5}}}})",
                       width, height);
}

namespace {

double luma(const float* p) { return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2]; }

// Pixels within `r` (a square) of a set pixel, by running sums along rows then columns.
std::vector<char> dilate(const std::vector<char>& mask, int w, int h, int r) {
    std::vector<int> rows(mask.size(), 0);
    for (int y = 0; y < h; ++y) {
        std::vector<int> prefix(std::size_t(w) + 1, 0);
        for (int x = 0; x < w; ++x) prefix[std::size_t(x) + 1] = prefix[std::size_t(x)] + mask[std::size_t(y) * std::size_t(w) + std::size_t(x)];
        for (int x = 0; x < w; ++x)
            rows[std::size_t(y) * std::size_t(w) + std::size_t(x)] =
                prefix[std::size_t(std::min(w, x + r + 1))] - prefix[std::size_t(std::max(0, x - r))];
    }
    std::vector<char> out(mask.size(), 0);
    for (int x = 0; x < w; ++x) {
        std::vector<int> prefix(std::size_t(h) + 1, 0);
        for (int y = 0; y < h; ++y) prefix[std::size_t(y) + 1] = prefix[std::size_t(y)] + (rows[std::size_t(y) * std::size_t(w) + std::size_t(x)] > 0);
        for (int y = 0; y < h; ++y)
            out[std::size_t(y) * std::size_t(w) + std::size_t(x)] =
                prefix[std::size_t(std::min(h, y + r + 1))] - prefix[std::size_t(std::max(0, y - r))] > 0;
    }
    return out;
}

}  // namespace

GlareMeasures measure_glare(const Image& scene, const Image& appearance, const Image& plain, const PerceptualJob& p) {
    GlareMeasures m;
    const int w = scene.width(), h = scene.height();
    const double limit = p.glare.threshold * p.mapping.display.max_nits();
    std::vector<char> high(scene.pixel_count(), 0);
    Image shown_highlights(w, h, 3);  // the plain mapping's highlights alone, cd/m²
    for (std::size_t i = 0; i < scene.pixel_count(); ++i)
        if (luma(scene.data() + 3 * i) > limit) {
            high[i] = 1, ++m.highlight_pixels;
            for (int c = 0; c < 3; ++c) shown_highlights.data()[3 * i + std::size_t(c)] = plain.data()[3 * i + std::size_t(c)];
        }
    if (m.highlight_pixels == 0) return m;
    const tonemap::GlarePsf psf = tonemap::eye_psf(p.glare, p.mapping.display.pixels_per_degree);
    const std::vector<char> near = dilate(high, w, h, psf.radius);
    // The eye's own glare of what the display shows of the highlights.
    const Image own = tonemap::scatter_light(shown_highlights, psf);
    double own_sum = 0, painted_sum = 0, change = 0;
    std::size_t changed = 0;
    for (std::size_t i = 0; i < scene.pixel_count(); ++i) {
        if (!near[i] || high[i]) continue;
        ++m.surround_pixels;
        own_sum += luma(own.data() + 3 * i);
        const double ya = luma(appearance.data() + 3 * i), yp = luma(plain.data() + 3 * i);
        painted_sum += ya - yp;
        const double d = std::abs(pu21_encode(ya) - pu21_encode(yp));
        change += d;
        changed += d > 1.0;
    }
    if (m.surround_pixels == 0) return m;
    m.equivalent_ratio = 1.0 + (own_sum > 0 ? painted_sum / own_sum : 0.0);
    m.brightness_gain = std::cbrt(m.equivalent_ratio) - 1.0;
    m.surround_pu21_change = change / double(m.surround_pixels);
    m.surround_changed_fraction = double(changed) / double(m.surround_pixels);
    return m;
}

Family::Params Family::parse(const ConfigNode& root) { return parse_job(root); }
void Family::validate(const Params& p) { validate_job(p); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "perceptual";
        i.summary = "perceptual display tricks measured by the observer: apparent resolution under pursuit, the glare "
                    "illusion, countershading";
        i.input = "apparent_resolution: the high-resolution target (factor x the panel), default the built-in text chart; "
                  "glare, countershading: an HDR image in cd/m², default the built-in HDR scene";
        i.display = "perceptual description (JSON, \"type\": \"perceptual\"); default: a 192x108 8-bit 120 Hz panel";
        i.default_display = R"({"type": "perceptual"})";
        i.methods = {{"apparent_resolution",
                      "Didyk et al. 2010: sub-frames solved for a tracking eye (baselines: lanczos, sharpened)"},
                     {"glare", "Yoshida 2008 / Ritschel 2009: the eye's glare painted around clipped highlights "
                               "(baseline: tonemapped)"},
                     {"countershading", "Krawczyk et al. 2007: Cornsweet profiles restore the contrast tone mapping "
                                        "removed, bounded by a visual detection model (baselines: unsharp, tonemapped)"}};
        i.flags = {{"--velocity", "content velocity [vx, vy] in panel px per content frame (shorthand for --set "
                                  "/apparent_resolution/velocity_px_per_frame=[VX,VY])",
                    "/apparent_resolution/velocity_px_per_frame"},
                   {"--refresh", "panel refresh rate in Hz (shorthand for --set /panel/refresh_hz=HZ)", "/panel/refresh_hz"}};
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) {
    const Method m = method_from_name(canonical_name(method), "", "-m/--method");
    if (m == p.method) return;
    const PanelSpec panel = p.panel;
    const ViewerSpec viewer = p.viewer;
    const std::string source = p.source;
    p = PerceptualJob{};
    p.method = m;
    p.panel = panel, p.viewer = viewer, p.source = source;
    p.glare.enabled = m == Method::glare;  // the glare method's own variant paints it (parse_job does the same)
    p.countershading.enabled = m == Method::countershading;
}

std::string Family::label(const Params& p) {
    switch (p.method) {
        case Method::apparent_resolution: return variant_name(p.resolution.variant);
        case Method::glare: return p.glare_variant == GlareVariant::glare ? "glare" : "tonemapped";
        case Method::countershading: return variant_name(p.countershading_variant);
    }
    return method_name(p.method);
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    std::vector<Params> set;
    if (p.method == Method::apparent_resolution)
        for (ResolutionVariant v : {ResolutionVariant::subframes, ResolutionVariant::lanczos, ResolutionVariant::sharpened}) {
            Params q = p;
            q.resolution.variant = v;
            set.push_back(std::move(q));
        }
    if (p.method == Method::glare)
        for (GlareVariant v : {GlareVariant::glare, GlareVariant::tonemapped}) {
            Params q = p;
            q.glare_variant = v;
            set.push_back(std::move(q));
        }
    if (p.method == Method::countershading)
        for (CountershadingVariant v :
             {CountershadingVariant::countershading, CountershadingVariant::unsharp, CountershadingVariant::tonemapped}) {
            Params q = p;
            q.countershading_variant = v;
            set.push_back(std::move(q));
        }
    return set;
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    Content c;
    if (maps_hdr(p.method)) {
        if (!request.path) {
            require_within_limit(Limit::image_values, std::uint64_t(p.mapping.width) * std::uint64_t(p.mapping.height) * 3,
                                 p.source, "/tonemap/width x /tonemap/height x 3 (the built-in HDR scene)");
            c.scene = tonemap::demo_scene(p.mapping.width, p.mapping.height);
            c.label = "built-in HDR scene (procedural, 10^-2 .. 10^4 cd/m²)";
        } else {
            tonemap::LoadedScene s = tonemap::load_scene(*request.path, p.mapping.content_scale, request.options);
            c.scene = std::move(s.scene);
            c.label = std::move(s.label);
        }
        return c;
    }
    const auto& r = p.resolution;
    if (!request.path) {
        const int w = p.panel.width * r.factor, h = p.panel.height * r.factor;
        // K sub-frames and a few target-sized planes: refuse a size the machine cannot hold.
        require_within_limit(Limit::image_values, std::uint64_t(w) * std::uint64_t(h) * std::uint64_t(r.subframes(p.panel) + 4),
                             p.source, "/panel/width x /panel/height x factor² (the built-in target and its sub-frames)");
        c.target = r.builtin == "texture" ? fine_texture(w, h) : text_chart(w, h);
        c.label = r.builtin == "texture" ? "built-in fine texture" : "built-in text chart";
    } else {
        ReadOptions read;
        read.encoding = request.options.encoding;
        Image img = read_image(*request.path, nullptr, read);
        if (img.encoding() != Encoding::linear) img = to_linear(img);
        img = luminance(img);
        if (img.nits_per_unit())  // an absolute file: relative to the panel's range
            for (float& v : img.values()) v = float((v * *img.nits_per_unit() - p.panel.black_nits) / (p.panel.peak_nits - p.panel.black_nits));
        img.set_nits_per_unit(std::nullopt);
        if (img.width() % r.factor || img.height() % r.factor || img.width() < 8 * r.factor || img.height() < 8 * r.factor)
            throw_user_error(request.path->string(), "image size",
                             fmt::format("a multiple of /apparent_resolution/factor ({}) in each axis, at least {} "
                                         "pixels (the panel is the image / factor)",
                                         r.factor, 8 * r.factor),
                             fmt::format("{}x{}", img.width(), img.height()), "target size does not fit the panel");
        for (float& v : img.values()) v = std::clamp(v, 0.0f, 1.0f);
        c.target = std::move(img);
        c.label = request.path->filename().string();
    }
    const PursuitSetup s = pursuit_setup(p, c.target.width(), c.target.height());
    if (std::abs(r.vx) > s.panel_width || std::abs(r.vy) > s.panel_height)
        throw_user_error(p.source, "/apparent_resolution/velocity_px_per_frame",
                         fmt::format("at most the panel per content frame: |vx| <= {}, |vy| <= {}", s.panel_width,
                                     s.panel_height),
                         fmt::format("[{}, {}]", r.vx, r.vy), "velocity moves more than the panel per frame");
    if (2 * s.margin() >= std::min(c.target.width(), c.target.height()))
        throw_user_error(p.source, "/apparent_resolution/velocity_px_per_frame",
                         fmt::format("a motion that leaves part of the {}x{} panel in view for a whole frame "
                                     "(margin {} target px each side)",
                                     s.panel_width, s.panel_height, s.margin()),
                         fmt::format("[{}, {}]", r.vx, r.vy), "velocity too large for the panel");
    return c;
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    const auto t0 = std::chrono::steady_clock::now();
    Signals s;
    s.method = p.method;
    s.label = label(p);
    if (maps_hdr(p.method)) {
        // The operator alone, then the variant's addition (if any) to it.
        tonemap::OperatorParams op = p.mapping.op;
        op.glare.enabled = false;
        op.countershading.enabled = false;
        s.plain = tonemap::tonemap(content.scene, op, p.mapping.display);
        const bool glare = p.method == Method::glare && p.glare_variant == GlareVariant::glare;
        const bool shading = p.method == Method::countershading &&
                             p.countershading_variant != CountershadingVariant::tonemapped;
        if (glare) op.glare = p.glare;
        if (shading) {
            op.countershading = p.countershading;
            op.countershading.mode = p.countershading_variant == CountershadingVariant::unsharp
                                         ? tonemap::CountershadingMode::unsharp
                                         : tonemap::CountershadingMode::adaptive;
        }
        s.mapped = glare || shading ? tonemap::tonemap(content.scene, op, p.mapping.display) : s.plain;
        s.generate_ms = ms_since(t0);
        return s;
    }
    const PursuitSetup g = pursuit_setup(p, content.target.width(), content.target.height());
    // Sub-frame k shows the content displaced by (shift_x(k), shift_y(k)) target pixels.
    std::vector<Image> lanczos;
    for (int k = 0; k < g.subframes; ++k) {
        Image f = lanczos_downsample(content.target, g.factor, g.shift_x(k), g.shift_y(k));
        for (float& v : f.values()) v = std::clamp(v, 0.0f, 1.0f);
        lanczos.push_back(std::move(f));
    }
    std::vector<Image> frames;
    switch (p.resolution.variant) {
        case ResolutionVariant::lanczos: frames = std::move(lanczos); break;
        case ResolutionVariant::sharpened:
            for (const Image& f : lanczos) frames.push_back(unsharp(f, p.resolution.sharpen_sigma_px, p.resolution.sharpen_amount));
            break;
        case ResolutionVariant::subframes:
            frames = solve_subframes(content.target, g, std::move(lanczos), p.resolution.iterations, &s.solve);
            break;
    }
    for (const Image& f : frames) s.subframes.push_back(encode_panel(f, p.panel));
    s.generate_ms = ms_since(t0);
    return s;
}

Family::Perceived Family::simulate(const Signals& s, const Params& p) {
    if (maps_hdr(p.method)) {
        Perceived q;
        q.appearance = s.mapped.appearance;
        q.plain_appearance = s.plain.appearance;
        return q;
    }
    const int f = p.resolution.factor;
    std::vector<Image> shown;  // each sub-frame on the target grid, cd/m²
    for (const CodeImage& c : s.subframes) shown.push_back(box_upsample(to_nits(decode_panel(c, p.panel), p.panel), f));
    Perceived q;
    q.tracking = integrate_subframes(shown, p.panel.refresh_hz, observer(p, true));
    q.fixation = integrate_subframes(shown, p.panel.refresh_hz, observer(p, false));
    // The retinal sub-frames of a tracking eye: sub-frame k alone, times K (the
    // observer weighs each by 1/K), so their differences are what flickers.
    const int k_count = int(shown.size());
    if (k_count > 1) {
        std::vector<Image> retinal;
        for (int k = 0; k < k_count; ++k) {
            std::vector<Image> one;
            for (int j = 0; j < k_count; ++j) one.push_back(j == k ? shown[std::size_t(j)] : Image(shown[0].width(), shown[0].height(), 1, 0.0f));
            Image r = integrate_subframes(one, p.panel.refresh_hz, observer(p, true));
            for (float& v : r.values()) v *= float(k_count);
            retinal.push_back(std::move(r));
        }
        double mean = 0;
        for (float v : q.tracking.values()) mean += v;
        mean = std::max(mean / double(q.tracking.value_count()), 1e-3);
        q.flicker_tracking = flicker_energy(retinal, p.panel.refresh_hz, mean);
    }
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode) {
    Metrics m = Json::object();
    if (p.method == Method::glare) {
        m["pu21_psnr"] = pu21_psnr(content.scene, q.appearance);
        const GlareMeasures g = measure_glare(content.scene, q.appearance, q.plain_appearance, p);
        m["highlight_pixels"] = double(g.highlight_pixels);
        m["equivalent_luminance_ratio"] = g.equivalent_ratio;
        m["brightness_gain"] = g.brightness_gain;
        m["surround_pu21_change"] = g.surround_pu21_change;
        m["surround_changed_fraction"] = g.surround_changed_fraction;
        if (mode == EvalMode::full) m["pu21_ssim"] = pu21_ssim(content.scene, q.appearance);
        return m;
    }
    if (p.method == Method::countershading) {
        // The contrast the viewer sees against the scene's (the display-adaptive
        // operator's visual model, about 1 per JND), and PU21 against the scene.
        m["contrast_distortion"] = tonemap::contrast_distortion(content.scene, q.appearance, p.mapping.display);
        m["contrast_distortion_tonemapped"] =
            tonemap::contrast_distortion(content.scene, q.plain_appearance, p.mapping.display);
        m["pu21_psnr"] = pu21_psnr(content.scene, q.appearance);
        if (mode == EvalMode::full) m["pu21_ssim"] = pu21_ssim(content.scene, q.appearance);
        return m;
    }
    const PursuitSetup g = pursuit_setup(p, content.target.width(), content.target.height());
    const int margin = g.margin();
    // A tracking eye: the content is still on the retina; only the optics blur it.
    const Image ref_tracking = to_nits(eye_blur(content.target, g), p.panel);
    // A fixating eye on an ideal (continuous-resolution) display: the content at each sub-frame time, averaged.
    Image moving(content.target.width(), content.target.height(), 1);
    {
        std::vector<Image> at_times;
        for (int k = 0; k < g.subframes; ++k) {
            // The content displaced by +shift: sample the target at x - shift (the lanczos convention).
            Image img = shift_image(content.target, -g.shift_x(k), -g.shift_y(k));
            at_times.push_back(std::move(img));
        }
        for (std::size_t i = 0; i < moving.value_count(); ++i) {
            double sum = 0;
            for (const Image& a : at_times) sum += a.data()[i];
            moving.data()[i] = float(sum / g.subframes);
        }
    }
    const Image ref_fixation = to_nits(eye_blur(moving, g), p.panel);
    const Image rt = crop_margin(to_relative(ref_tracking, p.panel), margin), qt = crop_margin(to_relative(q.tracking, p.panel), margin);
    m["tracking_psnr_db"] = psnr(rt, qt, 1.0);
    m["fixation_psnr_db"] = psnr(crop_margin(to_relative(ref_fixation, p.panel), margin),
                                 crop_margin(to_relative(q.fixation, p.panel), margin), 1.0);
    m["flicker_tracking"] = q.flicker_tracking;
    if (mode == EvalMode::full) {
        m["tracking_pu21_psnr"] = pu21_psnr(crop_margin(ref_tracking, margin), crop_margin(q.tracking, margin));
        m["tracking_ssim"] = ssim(rt, qt).mean;
    }
    return m;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    if (maps_hdr(p.method)) {
        const fs::path codes = files.signal("tonemapped.png");
        write_png(codes, s.mapped.codes);
        figs.push_back({files.relative(codes), "signals/tonemapped.png: display code values"});
        if (q) {
            write_exr(files.perceived("appearance.exr"), q->appearance);
            const fs::path png = files.perceived("appearance.png");
            Image prev(q->appearance.width(), q->appearance.height(), 3);
            const float inv = float(1.0 / p.mapping.display.max_nits());
            for (std::size_t i = 0; i < prev.value_count(); ++i) prev.data()[i] = std::clamp(q->appearance.data()[i] * inv, 0.0f, 1.0f);
            write_png(png, from_linear(prev, Encoding::srgb), 8);
            figs.push_back({files.relative(png), "what the viewer sees, relative to the display's maximum"});
        }
        return figs;
    }
    for (std::size_t k = 0; k < s.subframes.size(); ++k) {
        const fs::path f = files.signal(fmt::format("subframe_{}.png", k));
        write_png(f, s.subframes[k]);
        if (k == 0) figs.push_back({files.relative(f), fmt::format("signals/subframe_0.png: sub-frame 0 of {} ({}-bit codes)", s.subframes.size(), p.panel.bits)});
    }
    if (q) {
        write_exr(files.perceived("tracking.exr"), q->tracking, ExrPixelType::float32);
        write_exr(files.perceived("fixation.exr"), q->fixation, ExrPixelType::float32);
        const fs::path t = files.perceived("tracking.png"), fx = files.perceived("fixation.png");
        write_png(t, preview(q->tracking, p.panel), 8);
        write_png(fx, preview(q->fixation, p.panel), 8);
        figs.push_back({files.relative(t), "what a tracking eye sees (target grid)"});
        figs.push_back({files.relative(fx), "what a fixating eye sees (the failure case)"});
    }
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    Json d = Json::object();
    d["subframes"] = s.subframes.size();
    d["generate_ms"] = s.generate_ms;
    if (p.method == Method::glare) {
        d["operator"] = s.mapped.op.params.label();
        d["glare"] = Json{{"highlight_pixels", s.mapped.glare.highlight_pixels}, {"max_added", s.mapped.glare.max_added},
                          {"added_energy", s.mapped.glare.added_energy}};
        return d;
    }
    if (p.method == Method::countershading) {
        const tonemap::CountershadingStats& c = s.mapped.countershading;
        d["operator"] = s.mapped.op.params.label();
        d["countershading"] = Json{{"bands", c.bands},
                                   {"mean_abs_log10", c.mean_abs_log10},
                                   {"max_abs_log10", c.max_abs_log10},
                                   {"limited_fraction", c.limited_fraction},
                                   {"clipped_fraction", c.clipped_fraction}};
        return d;
    }
    if (p.resolution.variant == ResolutionVariant::subframes)
        d["solve"] = Json{{"iterations", s.solve.iterations}, {"initial_residual_db", s.solve.initial_db},
                          {"final_residual_db", s.solve.final_db}, {"step", s.solve.step}};
    return d;
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const MethodRun& own = run_of(summary, label(p));
    if (maps_hdr(p.method)) {
        std::string title, text;
        Table t;
        if (p.method == Method::glare) {
            title = "Glare illusion: " + own.method + " on " + content.label;
            text = fmt::format(
                "Scene {} ({}x{}) tone mapped by {} for a display of {:.4g} cd/m² at {} px/deg. Glare (Ritschel 2009 "
                "aperture: {} mm pupil, {} lens fibres, {} particles, {}² FFT) around pixels above {} x the display's "
                "maximum, strength {}. The brightness gain is a model's prediction (the painted over the eye's own "
                "scattered light in the surround, through Stevens' exponent 1/3); Yoshida et al. 2008 measured 20–35 %.",
                content.label, content.scene.width(), content.scene.height(), p.mapping.op.label(),
                p.mapping.display.max_nits(), p.mapping.display.pixels_per_degree, p.glare.pupil_mm, p.glare.fibres,
                p.glare.particles, p.glare.grid, p.glare.threshold, p.glare.strength);
            t.header = {"method", "PU21-PSNR (dB)", "brightness gain", "equivalent luminance ratio",
                        "surround PU21 change", "surround changed > 1 JND", "generate (ms)"};
            for (const auto& r : summary.runs)
                t.rows.push_back({r.method, metric_cell(r.metrics, "pu21_psnr"), metric_cell(r.metrics, "brightness_gain"),
                                  metric_cell(r.metrics, "equivalent_luminance_ratio"),
                                  metric_cell(r.metrics, "surround_pu21_change"),
                                  metric_cell(r.metrics, "surround_changed_fraction"),
                                  format_number(r.details["generate_ms"].get<double>(), 3)});
        } else {
            const tonemap::CountershadingParams& c = p.countershading;
            title = "Countershading: " + own.method + " on " + content.label;
            text = fmt::format(
                "Scene {} ({}x{}) tone mapped by {} for a display of {:.4g} cd/m² at {} px/deg. Countershading "
                "(Krawczyk 2007) adds, per band down to {} cpd, strength {} of the log contrast the operator removed, "
                "each band's profile bounded so that it changes the band's transducer response by at most {} JND "
                "(Daly's CSF at the shown background, masked by the shown band contrast). Unsharp masking: sigma {} "
                "px, amount {}, on log luminance. Contrast distortion: the RMS difference of the scene's and the "
                "viewer's band contrast responses (about 1 per JND; lower is better).",
                content.label, content.scene.width(), content.scene.height(), p.mapping.op.label(),
                p.mapping.display.max_nits(), p.mapping.display.pixels_per_degree, c.lowest_cpd, c.strength,
                c.halo_limit_jnd, c.unsharp_sigma_px, c.unsharp_amount);
            t.header = {"method", "contrast distortion", "PU21-PSNR (dB)", "PU21-SSIM", "mean |correction| (log10)",
                        "halo limit active", "clipped", "generate (ms)"};
            for (const auto& r : summary.runs) {
                const Json* cs = r.details.contains("countershading") ? &r.details["countershading"] : nullptr;
                t.rows.push_back({r.method, metric_cell(r.metrics, "contrast_distortion"),
                                  metric_cell(r.metrics, "pu21_psnr"), metric_cell(r.metrics, "pu21_ssim"),
                                  cs ? format_number((*cs)["mean_abs_log10"].get<double>(), 3) : "-",
                                  cs ? format_number((*cs)["limited_fraction"].get<double>(), 3) : "-",
                                  cs ? format_number((*cs)["clipped_fraction"].get<double>(), 3) : "-",
                                  format_number(r.details["generate_ms"].get<double>(), 3)});
            }
        }
        if (section.title() == "perceptual") section.set_title(title);
        section.paragraph(text);
        if (!summary.comparison) section.figures(own.figures);
        section.table(std::move(t));
        if (summary.comparison) {
            std::vector<Figure> figs;
            for (const auto& r : summary.runs)
                if (r.figures.size() > 1) figs.push_back({r.figures[1].file, r.method});
            section.figures(figs);
        }
        Json& data = section.data();
        data["content"] = Json{{"label", content.label}, {"width", content.scene.width()}, {"height", content.scene.height()}};
        data["display"] = to_json(p);
        put_run_data(data, own, summary);
        return;
    }
    const PursuitSetup g = pursuit_setup(p, content.target.width(), content.target.height());
    if (section.title() == "perceptual")
        section.set_title("Apparent resolution: " + own.method + " on " + content.label);
    section.paragraph(fmt::format(
        "Target {} ({}x{}) on a {}x{} panel ({}-bit, gamma {}, {}–{} cd/m²) at {} Hz: {} sub-frames per {} Hz content "
        "frame, content moving [{}, {}] panel px per frame ({:.3g}, {:.3g} px per sub-frame). Viewer: {} px/deg, eye "
        "blur sigma {} arcmin, pursuit {}. Metrics inside a margin of {} target px.",
        content.label, content.target.width(), content.target.height(), g.panel_width, g.panel_height, p.panel.bits,
        p.panel.gamma, p.panel.black_nits, p.panel.peak_nits, p.panel.refresh_hz, g.subframes, p.resolution.content_hz,
        p.resolution.vx, p.resolution.vy, p.resolution.vx / g.subframes, p.resolution.vy / g.subframes,
        p.viewer.pixels_per_degree, p.viewer.psf_sigma_arcmin, p.viewer.pursuit ? "on" : "off", g.margin()));
    if (!summary.comparison) section.figures(own.figures);
    Table t;
    t.header = {"method", "tracking PSNR (dB)", "tracking PU21-PSNR", "tracking SSIM", "fixation PSNR (dB)",
                "flicker (tracking)", "generate (ms)"};
    for (const auto& r : summary.runs)
        t.rows.push_back({r.method, metric_cell(r.metrics, "tracking_psnr_db"), metric_cell(r.metrics, "tracking_pu21_psnr"),
                          metric_cell(r.metrics, "tracking_ssim"), metric_cell(r.metrics, "fixation_psnr_db"),
                          metric_cell(r.metrics, "flicker_tracking"),
                          format_number(r.details["generate_ms"].get<double>(), 3)});
    section.table(std::move(t));
    if (summary.comparison) {
        std::vector<Figure> figs;
        for (const auto& r : summary.runs)
            if (r.figures.size() > 1) figs.push_back({r.figures[1].file, r.method + " (tracking eye)"});
        for (const auto& r : summary.runs)
            if (r.figures.size() > 2 && r.method == variant_name(ResolutionVariant::subframes))
                figs.push_back({r.figures[2].file, r.method + " (fixating eye: the failure case)"});
        section.figures(figs);
    }
    Json& data = section.data();
    data["content"] = Json{{"label", content.label}, {"width", content.target.width()}, {"height", content.target.height()}};
    data["display"] = to_json(p);
    put_run_data(data, own, summary);
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    std::vector<DemoCase> cases;
    auto add = [&](std::string title, std::string subdir, const std::string& description) {
        DemoCase c;
        c.title = std::move(title);
        c.subdir = "perceptual/" + subdir;
        const Config cfg = Config::parse(description, "built-in " + subdir);
        c.params = parse_job(cfg.root());
        c.content = load(ContentRequest{}, c.params);
        c.eval = quick ? EvalMode::fast : EvalMode::full;
        cases.push_back(std::move(c));
    };
    const int w = quick ? 96 : 256, h = quick ? 64 : 144;
    for (const std::string builtin : {"text", "texture"})
        add("Apparent resolution under pursuit (" + builtin + "): solved sub-frames vs Lanczos and sharpened",
            "apparent_resolution_" + builtin, resolution_description(builtin, w, h));
    const int sw = quick ? 192 : 480, sh = quick ? 108 : 270;
    add("Glare illusion around clipped highlights: tone mapping with and without the eye's glare", "glare",
        glare_description(sw, sh));
    add("Countershading: the contrast tone mapping removed, restored with Cornsweet profiles, beside unsharp masking",
        "countershading", countershading_description(sw, sh));
    return cases;
}

}  // namespace compdisp::perceptual
