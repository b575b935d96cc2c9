#include "tonemap/family.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "core/test_patterns.h"
#include "displays/registry.h"
#include "tonemap/tonemap.h"

namespace compdisp::tonemap {

namespace fs = std::filesystem;

TonemapJob parse_job(const ConfigNode& root) {
    TonemapJob job;
    job.source = root.source();
    root.string("type", "tonemap", {"tonemap"});
    root.string("name", "");  // free-form label
    job.display = parse_display(root.child("display"));
    job.op = parse_operator(root.child("operator"));
    const ConfigNode content = root.child("content");
    if (content.has("scale")) job.content_scale = content.number("scale", 1.0, {0.0, 1e9, true});
    job.compare = root.boolean("compare", job.compare);
    return job;
}

Image demo_scene(int width, int height) {
    const Image base = smooth_scene_image(width, height);
    Image out(width, height, 3);
    out.set_nits_per_unit(1.0f);
    const auto w = luminance_weights(Primaries::rec709);
    const float aspect = float(width) / float(std::max(height, 1));
    // Highlights: a sun in the sky and glints on the spheres (centre u, v, radius, cd/m²).
    struct Light { float u, v, r, nits; };
    const Light lights[] = {{0.86f, 0.14f, 0.035f, 10000.0f}, {0.22f, 0.55f, 0.012f, 4000.0f},
                            {0.58f, 0.50f, 0.009f, 2500.0f}, {0.78f, 0.69f, 0.006f, 1500.0f}};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const float* p = base.pixel(x, y);
            const double lum = std::max(w[0] * p[0] + w[1] * p[1] + w[2] * p[2], 1e-4);
            // Base luminance 10^-2 .. 10^3 cd/m²: the scene's own luminance, stretched in log.
            const double target = std::pow(10.0, -2.0 + 5.0 * std::clamp(lum / 0.72, 0.0, 1.0));
            double k = target / lum;
            const float u = (float(x) + 0.5f) / float(width), v = (float(y) + 0.5f) / float(height);
            double boost = 0;
            for (const auto& l : lights) {
                const float dx = (u - l.u) * aspect, dy = v - l.v;
                const float d = std::sqrt(dx * dx + dy * dy) / l.r;
                if (d < 1.0f) boost = std::max(boost, double(l.nits) * (1.0 - 0.5 * double(d * d)));
            }
            for (int c = 0; c < 3; ++c) {
                double val = double(p[c]) * k;
                if (boost > 0) val = std::max(val, boost * (c == 2 ? 0.92 : 1.0));  // warm-white light
                out.at(x, y, c) = float(val);
            }
        }
    return out;
}

namespace {

std::string file_stem(const std::string& label) {
    std::string s;
    for (char c : label) {
        if (c == ' ' || c == '(') {
            if (!s.empty() && s.back() != '_') s += '_';
        } else if (c != ')') {
            s += c;
        }
    }
    return s;
}

// An 8-bit sRGB preview of what the viewer sees, relative to the display's brightest.
Image preview(const Image& appearance, double max_nits) {
    Image p(appearance.width(), appearance.height(), 3);
    const float inv = float(1.0 / max_nits);
    for (std::size_t i = 0; i < p.value_count(); ++i) p.data()[i] = std::clamp(appearance.data()[i] * inv, 0.0f, 1.0f);
    return from_linear(p, Encoding::srgb);
}

std::string display_text(const TonemapDisplay& d) {
    return fmt::format("Display{}: gain-gamma-offset, peak {} cd/m², black {} cd/m², gamma {}, {} lux ambient on a "
                       "screen of reflectivity {} (reflected {:.3g} cd/m²): the viewer sees {:.3g} to {:.4g} cd/m² "
                       "({:.0f}:1), {}-bit codes, {} pixels per degree. pfstmo_mantiuk08 equivalent: -d {}.",
                       d.preset.empty() ? "" : " (preset " + d.preset + ")", d.model.peak_nits, d.model.black_nits,
                       d.model.gamma, d.model.ambient_lux, d.model.reflectivity, d.model.reflected_nits(), d.min_nits(),
                       d.max_nits(), d.max_nits() / d.min_nits(), d.bits, d.pixels_per_degree, pfstmo_display_function(d));
}

struct ComparedOperator {
    OperatorParams params;
    Evaluation eval;
    double ms = 0;
    std::vector<ToneCurveSample> curve;
    std::string figure;
};

Plot curve_plot(const std::string& title, const std::vector<ComparedOperator>& ops, const TonemapDisplay& d) {
    Plot p{title, "scene luminance (cd/m²)", "displayed luminance (cd/m², emitted + reflected)", {}, true, true};
    for (const auto& o : ops) {
        PlotSeries s{o.params.label(), {}, {}};
        for (const auto& c : o.curve) {
            s.x.push_back(c.scene_nits);
            s.y.push_back(c.display_nits);
        }
        p.series.push_back(std::move(s));
    }
    // The display's range, for reference.
    if (!ops.empty() && !ops.front().curve.empty()) {
        const double lo = ops.front().curve.front().scene_nits, hi = ops.front().curve.back().scene_nits;
        p.series.push_back({"display max", {lo, hi}, {d.max_nits(), d.max_nits()}});
        p.series.push_back({"display min", {lo, hi}, {d.min_nits(), d.min_nits()}});
    }
    return p;
}

Table comparison_table(const std::vector<ComparedOperator>& ops, const std::string& chosen) {
    Table t;
    t.header = {"operator", "PU21-PSNR (dB)", "PU21-SSIM", "contrast distortion (JND)", "clipped white", "clipped black",
                "time (ms)"};
    for (const auto& o : ops) {
        const std::string label = o.params.label();
        t.rows.push_back({label == chosen ? label + " (chosen)" : label, format_number(o.eval.pu21_psnr, 4),
                          format_number(o.eval.pu21_ssim, 4), format_number(o.eval.contrast_distortion, 4),
                          fmt::format("{:.2f}%", 100.0 * o.eval.clipped_white),
                          fmt::format("{:.2f}%", 100.0 * o.eval.clipped_black), format_number(o.ms, 3)});
    }
    return t;
}

// Runs `job` on `scene`: writes codes and appearance under signals_dir /
// perceived_dir (prefix `rel` for report paths) and fills `section`.
void tonemap_section(const TonemapJob& job, const Image& scene, const std::string& content_label, const fs::path& root,
                     const std::string& rel, ReportSection& section, const ProgressCallback& progress) {
    const fs::path signals = root / "signals" / rel, perceived = root / "perceived" / rel;
    fs::create_directories(signals);
    fs::create_directories(perceived);
    const std::string sig_rel = (fs::path("signals") / rel).generic_string();
    const std::string per_rel = (fs::path("perceived") / rel).generic_string();
    auto path_in = [](const std::string& dir, const std::string& name) { return dir.back() == '/' ? dir + name : dir + "/" + name; };

    const TonemapResult r = tonemap(scene, job.op, job.display);
    write_png(signals / "tonemapped.png", r.codes);
    write_exr(perceived / "appearance.exr", r.appearance);
    write_png(perceived / "appearance.png", preview(r.appearance, job.display.max_nits()), 8);
    const Evaluation eval = evaluate(scene, r);
    const SceneStats& st = r.op.stats;
    if (progress) progress("tonemap " + job.op.label(), job.compare ? 0.1 : 1.0);

    section.paragraph(fmt::format("Content: {} ({}x{}), scene luminance {:.3g} to {:.4g} cd/m² (log average {:.3g}).",
                                  content_label, scene.width(), scene.height(), st.min_positive_nits, st.max_nits,
                                  st.log_average_nits));
    section.paragraph(display_text(job.display));
    section.paragraph(fmt::format(
        "Operator {}: {:.1f} ms for the frame ({:.1f} ms analysis, {:.1f} ms mapping and encoding, {} threads). "
        "Appearance against the scene: PU21-PSNR {:.2f} dB, PU21-SSIM {:.4f}, visible contrast distortion {:.3f} JND.",
        job.op.label(), r.total_ms(), r.analysis_ms, r.mapping_ms, thread_count(), eval.pu21_psnr,
        eval.pu21_ssim, eval.contrast_distortion));
    if (job.op.op == Operator::display_adaptive)
        section.paragraph(fmt::format("Tone curve: {} segment rises under {} contrast terms, {} outer iterations{} "
                                      "({} active-set steps).",
                                      r.op.curve.variables, r.op.curve.equations, r.op.curve.iterations,
                                      r.op.curve.converged ? "" : " (iteration limit reached)", r.op.curve.qp_iterations));
    section.figures({{path_in(sig_rel, "tonemapped.png"), "signals/tonemapped.png: display code values"},
                     {path_in(per_rel, "appearance.png"), "what the viewer sees (display + reflections), relative to its maximum"}});
    Json& data = section.data();
    data["content"] = Json{{"label", content_label}, {"width", scene.width()}, {"height", scene.height()}};
    data["display"] = to_json(job.display);
    data["operator"] = to_json(job.op);
    data["derived"] = r.op.info;
    data["timing_ms"] = Json{{"analysis", r.analysis_ms}, {"mapping_and_encoding", r.mapping_ms},
                             {"total", r.total_ms()}, {"threads", thread_count()}};
    data["metrics"] = to_json(eval);
    data["metrics_note"] = "scene (cd/m²) against the appearance (display + reflection, cd/m²): PU21-PSNR over RGB and "
                           "PU21-SSIM on luminance (peak 256), contrast distortion = RMS difference of Mantiuk'08 "
                           "contrast responses (CSF at each image's local background) over all pixels and bands";

    const double lo = std::max(st.min_positive_nits, 1e-4), hi = std::max(st.max_nits, lo * 10);
    std::vector<ComparedOperator> ops;
    if (!job.compare) {
        ops.push_back({job.op, eval, r.total_ms(), tone_curve_samples(r.op, lo, hi), ""});
    } else {
        const auto set = comparison_set(job.op);
        fs::create_directories(perceived / "compare");
        for (std::size_t i = 0; i < set.size(); ++i) {
            const TonemapResult ri = set[i].label() == job.op.label() ? r : tonemap(scene, set[i], job.display);
            const Evaluation ei = set[i].label() == job.op.label() ? eval : evaluate(scene, ri);
            const std::string stem = file_stem(set[i].label());
            write_png(perceived / "compare" / (stem + ".png"), preview(ri.appearance, job.display.max_nits()), 8);
            ops.push_back({set[i], ei, ri.total_ms(), tone_curve_samples(ri.op, lo, hi),
                           path_in(per_rel, "compare/" + stem + ".png")});
            if (progress) progress("tonemap compare", 0.1 + 0.9 * double(i + 1) / double(set.size()));
        }
    }
    section.plot(curve_plot("Tone curves on grey (log-log)", ops, job.display));
    section.table(comparison_table(ops, job.op.label()));
    if (job.compare) {
        std::vector<Figure> figs;
        for (const auto& o : ops) figs.push_back({o.figure, o.params.label()});
        // Rows of at most five pictures.
        for (std::size_t i = 0; i < figs.size(); i += 5)
            section.figures(std::vector<Figure>(figs.begin() + std::ptrdiff_t(i),
                                                figs.begin() + std::ptrdiff_t(std::min(i + 5, figs.size()))));
        Json cmp = Json::object();
        for (const auto& o : ops)
            cmp[o.params.label()] = {{"metrics", to_json(o.eval)}, {"time_ms", o.ms}, {"params", to_json(o.params)}};
        data["comparison"] = cmp;
    }
    Json curve = Json::array();
    for (const auto& c : tone_curve_samples(r.op, lo, hi, 33)) curve.push_back({c.scene_nits, c.display_nits});
    data["tone_curve"] = curve;
}

}  // namespace

LoadedScene load_scene(const fs::path& path, std::optional<double> scale, const ContentOptions& content) {
    ImageFileInfo info;
    ReadOptions read;
    read.encoding = content.encoding;
    Image img = read_image(path, &info, read);
    // An integer file is light only through an absolute encoding (PQ, cd/m²).
    const bool absolute_codes = content.encoding && content.encoding->kind == TransferSpec::Kind::pq;
    if (!info.is_float && !absolute_codes)
        throw_user_error(path.string(), "pixel format", "a floating-point HDR file (OpenEXR, Radiance HDR, PFM) in cd/m², or an integer PQ file (encoding pq)",
                         fmt::format("{} with {}-bit integer samples", info.format, info.bits_per_sample),
                         "tone mapping needs scene-referred linear light");
    if (img.encoding() != Encoding::linear) img = to_linear(img);
    const double s = scale ? *scale : img.nits_per_unit() ? double(*img.nits_per_unit()) : 1.0;
    LoadedScene r;
    r.clean = clean_hdr_values(img, content.negative, content.negative_tolerance, path.string());
    require_valid_scene(img, path.string());
    if (s != 1.0)
        for (float& v : img.values()) v = float(double(v) * s);
    r.label = path.filename().string() + (s != 1.0 ? fmt::format(" × {} cd/m² per unit", s) : "");
    r.scene = to_rgb(img);
    return r;
}

void run(const std::optional<Config>& description, const std::optional<fs::path>& content, const RunOptions& options,
         OutputDir& out, Report& report, const ProgressCallback& progress) {
    TonemapJob job;
    if (description) job = parse_job(description->root());
    if (options.preset) {
        const std::string source = job.display.source;
        job.display = preset_display(*options.preset, "", "--preset");
        job.display.source = source;
    }
    if (options.op) {
        const OperatorParams keep = job.op;
        job.op = OperatorParams{};
        job.op.op = operator_from_name(*options.op, "", "--operator");
        if (keep.op == job.op.op) job.op = keep;
    }
    if (options.compare) job.compare = *options.compare;
    std::optional<double> scale = job.content_scale;
    if (options.scale) {
        if (!(*options.scale > 0) || !std::isfinite(*options.scale))
            throw_user_error("", "--scale", "a positive number (cd/m² per unit of the file)", fmt::format("{}", *options.scale),
                             "bad luminance scale");
        scale = options.scale;
    }
    validate(job.display);
    LoadedScene loaded{content ? Image() : demo_scene(960, 540), "built-in HDR scene (procedural)", {}};
    if (content) loaded = load_scene(*content, scale, options.content);
    ReportSection& section = report.add_section("Tone mapping: " + job.op.label() + " on " + loaded.label);
    tonemap_section(job, loaded.scene, loaded.label, out.root(), "", section, progress);
    if (loaded.clean.clamped > 0) section.data()["content_cleaning"] = loaded.clean.to_json();
}

void demo(DemoContext& ctx) {
    const int w = ctx.quick ? 192 : 960, h = ctx.quick ? 108 : 540;
    const Image scene = demo_scene(w, h);
    const std::vector<std::string> presets =
        ctx.quick ? std::vector<std::string>{"lcd_office", "lcd_bright"} : preset_names();
    for (const auto& preset : presets) {
        TonemapJob job;
        job.display = preset_display(preset);
        job.display.source = "built-in preset " + preset;
        ReportSection& section = ctx.report.add_section("Tone mapping for the " + preset + " display (display-adaptive vs global operators)");
        tonemap_section(job, scene, "built-in HDR scene (procedural, 10^-2 .. 10^4 cd/m²)", ctx.output.root(),
                        "tonemap/" + preset, section, ctx.progress);
    }
}

void register_family() {
    FamilyRegistry::instance().add(
        {"tonemap", "HDR content onto a display: display-adaptive tone mapping and global operators",
         [](const RunContext& ctx) { run(ctx.display, ctx.content, RunOptions{}, ctx.output, ctx.report, ctx.progress); },
         [](DemoContext& ctx) { demo(ctx); }});
}

}  // namespace compdisp::tonemap
