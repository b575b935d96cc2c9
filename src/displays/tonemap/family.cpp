#include "displays/tonemap/family.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "core/test_patterns.h"
#include "framework/registry.h"
#include "perception/metrics.h"
#include "perception/pu21.h"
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
    // "compare" was the report's comparison of every operator; it is now the
    // command line's --compare-all, as for every family.
    if (root.boolean("compare", false))
        root.fail("compare", "false (or no key); compare every operator with --compare-all", "true",
                  "moved to the command line");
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

// The tone curve of a run's operator on grey, from details(): [[scene, display], ...].
PlotSeries curve_series(const MethodRun& r) {
    PlotSeries s{r.method, {}, {}};
    for (const auto& c : r.details["tone_curve"]) {
        s.x.push_back(c[0].get<double>());
        s.y.push_back(c[1].get<double>());
    }
    return s;
}

std::string metric_cell(const Metrics& m, const char* key, int digits, bool percent = false) {
    if (!m.contains(key)) return "–";
    const double v = m[key].get<double>();
    return percent ? fmt::format("{:.2f}%", 100.0 * v) : format_number(v, digits);
}

// The tone curve is sampled over the scene's own range.
std::pair<double, double> curve_range(const SceneStats& st) {
    const double lo = std::max(st.min_positive_nits, 1e-4);
    return {lo, std::max(st.max_nits, lo * 10)};
}

}  // namespace

LoadedScene load_scene(const fs::path& path, std::optional<double> scale, const ContentOptions& content) {
    ImageFileInfo info;
    ReadOptions read;
    read.encoding = content.encoding;
    Image img = read_image(path, &info, read);
    // An integer file is light only through an absolute encoding (PQ, cd/m²).
    // (--encoding pq, or a video whose PQ transfer tag read_image honoured: core/video.h)
    const bool absolute_codes =
        (content.encoding && content.encoding->kind == TransferSpec::Kind::pq) || img.encoding() == Encoding::pq;
    if (!info.is_float && !absolute_codes)
        throw_user_error(path.string(), "pixel format",
                         "a floating-point HDR file (OpenEXR, Radiance HDR, PFM) in cd/m², or an integer PQ file "
                         "(--encoding pq)",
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

std::string Family::label(const Params& p) { return p.op.label(); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "tonemap";
        i.summary = "HDR content onto a display: display-adaptive tone mapping and global operators";
        i.input = "HDR image in cd/m² (OpenEXR, Radiance HDR, PFM); default: the built-in HDR scene";
        i.display = "tone-mapping description (JSON, \"type\": \"tonemap\"); default: pfstmo's \"lcd\" display";
        i.default_display = R"({"type": "tonemap"})";
        const std::vector<std::pair<Operator, const char*>> ops = {
            {Operator::display_adaptive, "Mantiuk, Daly, Kerofsky 2008: least visible contrast distortion (default)"},
            {Operator::bt2390, "ITU-R BT.2390 EETF: the HDR mastering roll-off"},
            {Operator::reinhard, "Reinhard 2002, global or extended (white point)"},
            {Operator::aces, "ACES filmic fits (Narkowicz, Hill)"},
            {Operator::hable, "Hable's Uncharted 2 curve"},
            {Operator::agx, "AgX (Blender 4)"},
            {Operator::khronos_pbr_neutral, "Khronos PBR Neutral"}};
        for (const auto& [op, text] : ops) i.methods.push_back({operator_name(op), text});
        i.presets = preset_names();
        i.flags = {{"--preset", "A predefined display: " + join_names(preset_names()) +
                                    " (shorthand for --set /display/preset=NAME)",
                    "/display/preset"},
                   {"--scale", "cd/m² per unit of the input file (shorthand for --set /content/scale=S)", "/content/scale"}};
        return i;
    }();
    return info;
}

Family::Params Family::parse(const ConfigNode& root) { return parse_job(root); }

void Family::set_method(Params& p, const std::string& method) {
    const Operator op = operator_from_name(method, "", "-m/--method");
    if (op == p.op.op) return;  // keep the description's parameters for its own operator
    p.op = OperatorParams{};
    p.op.op = op;
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    std::vector<Params> set;
    for (const auto& op : comparison_set(p.op)) {
        Params v = p;
        v.op = op;
        set.push_back(std::move(v));
    }
    return set;
}

void Family::validate(const Params& p) {
    tonemap::validate(p.display);
    if (p.content_scale && !(*p.content_scale > 0 && std::isfinite(*p.content_scale)))
        throw_user_error(p.source, "/content/scale", "a positive number (cd/m² per unit of the file)",
                         fmt::format("{}", *p.content_scale), "bad luminance scale");
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    Content c;
    if (!request.path) {
        c.label = "built-in HDR scene (procedural)";
        c.scene = demo_scene(960, 540);
        return c;
    }
    LoadedScene loaded = load_scene(*request.path, p.content_scale, request.options);
    c.scene = std::move(loaded.scene);
    c.label = std::move(loaded.label);
    c.cleaning = loaded.clean;
    return c;
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    TonemapResult r = tonemap(content.scene, p.op, p.display);
    return {std::move(r.op), std::move(r.codes), r.analysis_ms, r.mapping_ms};
}

Family::Perceived Family::simulate(const Signals& s, const Params& p) {
    Perceived q{Image(s.codes.width(), s.codes.height(), s.codes.channels())};
    q.appearance.set_nits_per_unit(1.0f);
    const std::vector<float> shown = displayed_luminance_table(p.display);
    const std::uint16_t* c = s.codes.data();
    float* a = q.appearance.data();
    parallel_for_chunks(0, std::int64_t(q.appearance.value_count()), 1 << 16, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) a[i] = shown[c[i]];
    });
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode) {
    const Image& scene = content.scene;
    Metrics m = Json::object();
    m["pu21_psnr"] = pu21_psnr(scene, q.appearance);
    if (mode == EvalMode::full) {
        m["pu21_ssim"] = pu21_ssim(scene, q.appearance);
        m["contrast_distortion"] = contrast_distortion(scene, q.appearance, p.display);
    }
    // Clipping: every channel at the darkest or brightest luminance the display shows.
    const std::vector<float> shown = displayed_luminance_table(p.display);
    const float lo = shown.front(), hi = shown.back();
    const float* a = q.appearance.data();
    const std::size_t n = q.appearance.pixel_count();
    m["clipped_white"] = parallel_sum(n, [&](std::size_t i) {
                             return a[3 * i] == hi && a[3 * i + 1] == hi && a[3 * i + 2] == hi ? 1.0 : 0.0;
                         }) / double(n);
    m["clipped_black"] = parallel_sum(n, [&](std::size_t i) {
                             return a[3 * i] == lo && a[3 * i + 1] == lo && a[3 * i + 2] == lo ? 1.0 : 0.0;
                         }) / double(n);
    return m;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    const fs::path codes = files.signal("tonemapped.png");
    write_png(codes, s.codes);
    std::vector<Figure> figs{{files.relative(codes), "signals/tonemapped.png: display code values"}};
    if (q) {
        write_exr(files.perceived("appearance.exr"), q->appearance);
        const fs::path png = files.perceived("appearance.png");
        write_png(png, preview(q->appearance, p.display.max_nits()), 8);
        figs.push_back({files.relative(png), "what the viewer sees (display + reflections), relative to its maximum"});
    }
    return figs;
}

Json Family::details(const Signals& s, const Params&) {
    Json d = Json::object();
    d["derived"] = s.op.info;
    d["operator"] = to_json(s.op.params);
    d["timing_ms"] = Json{{"analysis", s.analysis_ms}, {"mapping_and_encoding", s.mapping_ms},
                          {"total", s.analysis_ms + s.mapping_ms}, {"threads", thread_count()}};
    const auto [lo, hi] = curve_range(s.op.stats);
    Json curve = Json::array();
    for (const auto& c : tone_curve_samples(s.op, lo, hi, 33)) curve.push_back({c.scene_nits, c.display_nits});
    d["tone_curve"] = curve;
    const SceneStats& st = s.op.stats;
    d["scene"] = Json{{"min_positive_nits", st.min_positive_nits}, {"max_nits", st.max_nits},
                      {"log_average_nits", st.log_average_nits}};
    if (s.op.params.op == Operator::display_adaptive)
        d["curve_solve"] = Json{{"variables", s.op.curve.variables}, {"equations", s.op.curve.equations},
                                {"iterations", s.op.curve.iterations}, {"converged", s.op.curve.converged},
                                {"qp_iterations", s.op.curve.qp_iterations}};
    return d;
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const MethodRun& chosen = summary.runs.front();
    const auto chosen_it = std::find_if(summary.runs.begin(), summary.runs.end(),
                                        [&](const MethodRun& r) { return r.method == p.op.label(); });
    const MethodRun& own = chosen_it == summary.runs.end() ? chosen : *chosen_it;
    if (section.title() == "tonemap") section.set_title("Tone mapping: " + p.op.label() + " on " + content.label);
    const Json& scene = own.details["scene"];
    section.paragraph(fmt::format("Content: {} ({}x{}), scene luminance {:.3g} to {:.4g} cd/m² (log average {:.3g}).",
                                  content.label, content.scene.width(), content.scene.height(),
                                  scene["min_positive_nits"].get<double>(), scene["max_nits"].get<double>(),
                                  scene["log_average_nits"].get<double>()));
    section.paragraph(display_text(p.display));
    const Json& t = own.details["timing_ms"];
    std::string text = fmt::format("Operator {}: {:.1f} ms for the frame ({:.1f} ms analysis, {:.1f} ms mapping and "
                                   "encoding, {} threads).",
                                   own.method, t["total"].get<double>(), t["analysis"].get<double>(),
                                   t["mapping_and_encoding"].get<double>(), thread_count());
    if (own.metrics.contains("pu21_psnr"))
        text += fmt::format(" Appearance against the scene: PU21-PSNR {:.2f} dB", own.metrics["pu21_psnr"].get<double>());
    if (own.metrics.contains("pu21_ssim"))
        text += fmt::format(", PU21-SSIM {:.4f}, visible contrast distortion {:.3f} JND",
                            own.metrics["pu21_ssim"].get<double>(), own.metrics["contrast_distortion"].get<double>());
    section.paragraph(text + (own.metrics.empty() ? " Not evaluated (--eval none)." : "."));
    if (own.details.contains("curve_solve")) {
        const Json& c = own.details["curve_solve"];
        section.paragraph(fmt::format("Tone curve: {} segment rises under {} contrast terms, {} outer iterations{} "
                                      "({} active-set steps).",
                                      c["variables"].get<int>(), c["equations"].get<int>(), c["iterations"].get<int>(),
                                      c["converged"].get<bool>() ? "" : " (iteration limit reached)",
                                      c["qp_iterations"].get<int>()));
    }
    if (!summary.comparison) section.figures(own.figures);

    // Tone curves of every run, with the display's range for reference.
    Plot plot{"Tone curves on grey (log-log)", "scene luminance (cd/m²)",
              "displayed luminance (cd/m², emitted + reflected)", {}, true, true};
    for (const auto& r : summary.runs) plot.series.push_back(curve_series(r));
    SceneStats st;
    st.min_positive_nits = scene["min_positive_nits"].get<double>();
    st.max_nits = scene["max_nits"].get<double>();
    const auto [lo, hi] = curve_range(st);
    plot.series.push_back({"display max", {lo, hi}, {p.display.max_nits(), p.display.max_nits()}});
    plot.series.push_back({"display min", {lo, hi}, {p.display.min_nits(), p.display.min_nits()}});
    section.plot(std::move(plot));

    Table table;
    table.header = {"operator", "PU21-PSNR (dB)", "PU21-SSIM", "contrast distortion (JND)", "clipped white",
                    "clipped black", "time (ms)"};
    for (const auto& r : summary.runs)
        table.rows.push_back({r.method == p.op.label() && summary.comparison ? r.method + " (chosen)" : r.method,
                              metric_cell(r.metrics, "pu21_psnr", 4), metric_cell(r.metrics, "pu21_ssim", 4),
                              metric_cell(r.metrics, "contrast_distortion", 4),
                              metric_cell(r.metrics, "clipped_white", 0, true),
                              metric_cell(r.metrics, "clipped_black", 0, true),
                              format_number(r.details["timing_ms"]["total"].get<double>(), 3)});
    section.table(std::move(table));
    if (summary.comparison) {
        // The appearance of each operator, rows of at most five pictures.
        std::vector<Figure> figs;
        for (const auto& r : summary.runs)
            if (r.figures.size() > 1) figs.push_back({r.figures[1].file, r.method});
        for (std::size_t i = 0; i < figs.size(); i += 5)
            section.figures(std::vector<Figure>(figs.begin() + std::ptrdiff_t(i),
                                                figs.begin() + std::ptrdiff_t(std::min(i + 5, figs.size()))));
    }

    Json& data = section.data();
    data["content"] = Json{{"label", content.label}, {"width", content.scene.width()}, {"height", content.scene.height()}};
    data["display"] = to_json(p.display);
    data["operator"] = own.details["operator"];
    data["derived"] = own.details["derived"];
    data["tone_curve"] = own.details["tone_curve"];
    data["metrics"] = own.metrics;
    if (content.cleaning.clamped > 0) {
        data["content_cleaning"] = content.cleaning.to_json();
        section.paragraph(fmt::format("{} slightly negative values (down to {:.6g} cd/m², within the tolerance of "
                                      "{:.3g} cd/m²) were clamped to 0 (--negative error refuses them).",
                                      content.cleaning.clamped, content.cleaning.most_negative,
                                      content.cleaning.tolerance_abs));
    }
    data["metrics_note"] = "scene (cd/m²) against the appearance (display + reflection, cd/m²): PU21-PSNR over RGB and "
                           "PU21-SSIM on luminance (peak 256), contrast distortion = RMS difference of Mantiuk'08 "
                           "contrast responses (CSF at each image's local background) over all pixels and bands; "
                           "--eval fast computes PU21-PSNR and clipping only";
    if (summary.comparison) {
        Json cmp = Json::object();
        for (const auto& r : summary.runs)
            cmp[r.method] = {{"metrics", r.metrics}, {"time_ms", r.details["timing_ms"]["total"]},
                             {"params", r.details["operator"]}};
        data["comparison"] = cmp;
    }
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const int w = quick ? 192 : 960, h = quick ? 108 : 540;
    const Content content{demo_scene(w, h), "built-in HDR scene (procedural, 10^-2 .. 10^4 cd/m²)", {}};
    const std::vector<std::string> presets =
        quick ? std::vector<std::string>{"lcd_office", "lcd_bright"} : preset_names();
    std::vector<DemoCase> cases;
    for (const auto& preset : presets) {
        DemoCase c;
        c.title = "Tone mapping for the " + preset + " display (display-adaptive vs global operators)";
        c.subdir = "tonemap/" + preset;
        c.params.display = preset_display(preset);
        c.params.display.source = "built-in preset " + preset;
        c.content = content;
        cases.push_back(std::move(c));
    }
    return cases;
}

}  // namespace compdisp::tonemap
