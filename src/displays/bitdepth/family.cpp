#include "displays/bitdepth/family.h"

#include <algorithm>
#include <cmath>

#include "displays/bitdepth/evaluate.h"
#include "displays/bitdepth/params.h"
#include "framework/registry.h"

namespace compdisp::bitdepth {

namespace fs = std::filesystem;

namespace {

void apply_overrides(BitDepthDisplay& d, const RunOptions& o) {
    if (o.method) d.method.method = method_from_name(*o.method, "", "--method");
    if (o.panel_bits) d.panel_bits = *o.panel_bits;
    if (o.refresh_hz) d.refresh_hz = *o.refresh_hz;
}

// A copy of `base` running method `m` with its default parameters (the base's
// own method keeps the parameters from the display description).
BitDepthDisplay with_method(const BitDepthDisplay& base, Method m) {
    BitDepthDisplay d = base;
    if (m != base.method.method) {
        const MethodParams defaults;
        d.method = defaults;
        d.method.method = m;
    }
    return d;
}

std::string timing_text(const BitDepthDisplay& d, int frames) {
    const int k = d.subframes_per_frame();
    return fmt::format("{} content frame{} at {} Hz, {} sub-frames each at {} Hz ({:.3f} ms per sub-frame); "
                       "signals/subframe_NNNNN.png in display order.",
                       frames, frames == 1 ? "" : "s", d.content_hz, k, d.refresh_hz, 1000.0 / d.refresh_hz);
}

std::string display_text(const BitDepthDisplay& d) {
    return fmt::format("{}-bit content on a {}-bit panel ({} EOTF, {}–{} cd/m²), viewer at {} pixels per degree, "
                       "{} temporal integration; pursuit metric at {} px per content frame.",
                       d.content_bits, d.panel_bits, d.eotf.kind == PanelEotf::Kind::srgb ? "sRGB" : "gain-gamma-offset",
                       d.eotf.black_nits, d.eotf.peak_nits, d.pixels_per_degree, d.observer.filter,
                       d.observer.pursuit_px_per_frame);
}

Json timing_json(const BitDepthDisplay& d, int frames) {
    return {{"content_frames", frames},
            {"content_hz", d.content_hz},
            {"refresh_hz", d.refresh_hz},
            {"subframes_per_frame", d.subframes_per_frame()},
            {"subframe_ms", 1000.0 / d.refresh_hz},
            {"order", "signals/subframe_NNNNN.png, NNNNN = frame * subframes_per_frame + subframe"}};
}

Plot ramp_plot(const std::string& title, const std::vector<MethodResult>& results, std::size_t max_points) {
    Plot p{title, "target code (N-bit)", "perceived - target (N-bit LSB)", {}};
    for (const auto& r : results) {
        if (r.ramp_profile.empty()) continue;
        PlotSeries s{r.method, {}, {}};
        const std::size_t n = std::min(max_points, r.ramp_profile.size());
        for (std::size_t i = 0; i < n; ++i) {
            s.x.push_back(r.target_profile[i]);
            s.y.push_back(r.ramp_profile[i] - r.target_profile[i]);
        }
        p.series.push_back(std::move(s));
    }
    return p;
}

// One table row per method: value and rank per metric, then the mean rank.
Table comparison_table(const std::vector<MethodResult>& results, bool ramp, Json& ranks_out) {
    const auto& cols = metric_columns(ramp);
    Table t;
    t.header.push_back("method");
    for (const auto& c : cols) t.header.push_back(c.title);
    t.header.push_back("mean rank");
    std::vector<double> rank_sum(results.size(), 0.0);
    std::vector<std::vector<int>> ranks(results.size(), std::vector<int>(cols.size(), 0));
    for (std::size_t ci = 0; ci < cols.size(); ++ci) {
        std::vector<std::size_t> order(results.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        auto value = [&](std::size_t i) { return results[i].metrics.value(cols[ci].key, 0.0); };
        std::stable_sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) {
            return cols[ci].higher_is_better ? value(a) > value(b) : value(a) < value(b);
        });
        // Equal values share a rank.
        for (std::size_t pos = 0; pos < order.size(); ++pos) {
            int rank = int(pos) + 1;
            if (pos > 0 && value(order[pos]) == value(order[pos - 1])) rank = ranks[order[pos - 1]][ci];
            ranks[order[pos]][ci] = rank;
            rank_sum[order[pos]] += rank;
        }
    }
    for (std::size_t i = 0; i < results.size(); ++i) {
        std::vector<std::string> row{results[i].method};
        for (std::size_t ci = 0; ci < cols.size(); ++ci)
            row.push_back(fmt::format("{} ({})", format_number(results[i].metrics.value(cols[ci].key, 0.0), 3),
                                      ranks[i][ci]));
        row.push_back(format_number(rank_sum[i] / double(cols.size()), 3));
        t.rows.push_back(std::move(row));
        Json rj = Json::object();
        for (std::size_t ci = 0; ci < cols.size(); ++ci) rj[cols[ci].key] = ranks[i][ci];
        rj["mean"] = rank_sum[i] / double(cols.size());
        ranks_out[results[i].method] = rj;
    }
    return t;
}

// Every method on one content; writes signals/<prefix>/<method>/ and a report section.
void compare_all(const BitDepthDisplay& base, const Content& content, const fs::path& root, const std::string& prefix,
                 ReportSection& section, const ProgressCallback& progress) {
    std::vector<MethodResult> results;
    const auto names = method_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
        const Method m = method_from_name(names[i], "", "method");
        const BitDepthDisplay d = with_method(base, m);
        OutputPaths paths{root / "signals" / prefix / names[i], root / "perceived" / prefix / names[i],
                          "perceived/" + prefix + "/" + names[i], 1};
        results.push_back(run_method(d, content, paths, {}));
        if (progress) progress("bitdepth " + prefix, double(i + 1) / double(names.size()));
    }
    Json ranks = Json::object();
    section.paragraph(fmt::format("{}: every method on the same content. Each cell is the value and, in brackets, "
                                  "the method's rank on that metric (1 = best).",
                                  content.label));
    section.table(comparison_table(results, content.ramp, ranks));
    std::vector<Figure> figs;
    for (const auto& r : results)
        if (!r.figures.empty() && (r.method == "rounding" || r.method == "spatio-temporal" || r.method == "blue-noise" ||
                                   r.method == "error-diffusion"))
            figs.push_back({r.figures.front(), "perceived, " + r.method});
    if (!figs.empty()) section.figures(std::move(figs));
    if (content.ramp) section.plot(ramp_plot(content.label + ": perceived level error along the ramp (first 64 columns)", results, 64));
    Json& data = section.data()[prefix];
    data["content"] = content.label;
    data["display"] = to_json(base);
    data["ranks"] = ranks;
    for (const auto& r : results) data["methods"][r.method] = {{"params", r.params}, {"metrics", r.metrics}};
}

}  // namespace

void run(const Config& display_file, const std::optional<fs::path>& content_path, const RunOptions& options,
         OutputDir& out, Report& report, const ProgressCallback& progress) {
    BitDepthDisplay d = parse_display(display_file.root());
    apply_overrides(d, options);
    validate(d);
    const Content content = content_path ? load_content(*content_path, d) : full_ramp(d.content_bits, 16);
    ReportSection& section = report.add_section("Intensity resolution (bitdepth): " + content.label);
    section.paragraph(display_text(d));
    section.paragraph(timing_text(d, int(content.frames.size())));
    section.data()["timing"] = timing_json(d, int(content.frames.size()));
    section.data()["display"] = to_json(d);
    if (options.compare_all) {
        compare_all(d, content, out.root(), "compare", section, progress);
        return;
    }
    OutputPaths paths{out.signals(), out.perceived(), "perceived"};
    const MethodResult r = run_method(d, content, paths, progress);
    Json ranks = Json::object();
    section.table(comparison_table({r}, content.ramp, ranks));
    std::vector<Figure> figs{{"signals/subframe_00000.png", "first sub-frame (drive signal)"}};
    for (const auto& f : r.figures) figs.push_back({f, "perceived (observer model)"});
    section.figures(std::move(figs));
    if (content.ramp) section.plot(ramp_plot("perceived level error along the ramp (first 256 columns)", {r}, 256));
    section.data()["method"] = r.params;
    section.data()["metrics"] = r.metrics;
}

void demo(DemoContext& ctx) {
    const fs::path root = ctx.output.root();
    BitDepthDisplay base;
    base.source = "built-in demo display";
    const int height = ctx.quick ? 4 : 16;
    for (int panel : {8, 6}) {
        base.panel_bits = panel;
        ReportSection& section = ctx.report.add_section(fmt::format("Intensity resolution on a {}-bit panel", panel));
        base.content_bits = 10;
        section.paragraph(display_text(base));
        section.paragraph(timing_text(base, 1));
        struct Item { int bits; Content content; };
        std::vector<Item> items;
        items.push_back({10, full_ramp(10, height)});
        items.push_back({10, dark_ramp(10, 8, 64, height)});  // the darkest 64 codes, 8 columns each
        items.push_back({12, ctx.quick ? dark_ramp(12, 4, 256, height) : full_ramp(12, height)});
        items.push_back({10, smooth_gradient(10, ctx.quick ? 160 : 384, ctx.quick ? 90 : 216)});
        for (auto& item : items) {
            base.content_bits = item.bits;
            compare_all(base, item.content, root, fmt::format("bitdepth/panel{}/{}", panel, item.content.name), section,
                        ctx.progress);
        }
    }
}

void register_family() {
    FamilyInfo info;
    info.type = "bitdepth";
    info.summary = "more intensity levels on an M-bit panel by spatio-temporal mixing and its rivals";
    info.input = "N-bit image, folder of frames or frame pattern; default: the built-in full ramp";
    info.display = "display description (JSON, \"type\": \"bitdepth\"); default: a built-in 8-bit 240 Hz panel";
    info.default_display = R"({"type": "bitdepth"})";
    info.methods = {
        {"rounding", "nearest panel code in linear light (the baseline)"},
        {"temporal", "Harish 2012: K sub-frames per frame, round(K f) of them one code up"},
        {"spatial", "Harish 2012: a w x w window, k of its sub-pixels one code up"},
        {"spatio_temporal", "Harish 2012: both, the window's assignment rotated every display clock (default)"},
        {"bayer", "ordered dither with a Bayer matrix"},
        {"blue_noise", "void-and-cluster blue-noise threshold (Ulichney 1993)"},
        {"error_diffusion", "error diffusion: Floyd-Steinberg, Sierra-lite, JJN, Stucki, Atkinson"},
        {"white_noise", "white-noise temporal dither"},
        {"frc", "panel frame-rate control (4-phase)"},
        {"temporal_blue_noise", "blue-noise tile rotated per phase (libplacebo style, 8 phases)"},
        {"spatiotemporal_blue_noise", "spatiotemporal blue noise"}};
    info.flags = {{"--panel-bits", "Panel bit depth (shorthand for --set /panel/bits=N)", "/panel/bits"},
                  {"--refresh", "Panel refresh rate, Hz (shorthand for --set /panel/refresh_hz=HZ)", "/panel/refresh_hz"}};
    info.eval_none = false;
    FamilyRegistry::instance().add(
        {info,
         [](const RunContext& ctx) {
             RunOptions o;
             o.method = ctx.request.method;
             o.compare_all = ctx.request.compare_all;
             run(ctx.display, ctx.request.content.path, o, ctx.output, ctx.report, ctx.progress);
         },
         [](DemoContext& ctx) { demo(ctx); }});
}

}  // namespace compdisp::bitdepth
