#include "displays/bitdepth/family.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/image_io.h"
#include "displays/bitdepth/mixing.h"
#include "perception/observer.h"

namespace compdisp::bitdepth {

namespace fs = std::filesystem;

namespace {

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

// An sRGB preview of a percept, relative to the panel's peak.
Image preview(const Image& nits, double peak) {
    Image p = nits;
    p.set_nits_per_unit(std::nullopt);
    for (float& v : p.values()) v = std::clamp(float(v / peak), 0.0f, 1.0f);
    return from_linear(p, Encoding::srgb);
}

// What the table and the report data show of a run: evaluate's metrics and
// generate's speed (details).
Json run_metrics(const MethodRun& r) {
    Json m = r.metrics;
    if (!m.is_object()) m = Json::object();
    m["ms_per_subframe"] = r.details["ms_per_subframe"];
    m["subframes_per_frame"] = r.details["subframes_per_frame"];
    return m;
}

// The perceived (time-averaged) level error along a ramp, per method.
Plot ramp_plot(const std::string& title, const RunSummary& summary, const std::vector<double>& target,
               std::size_t max_points) {
    Plot p{title, "target code (N-bit)", "perceived - target (N-bit LSB)", {}};
    for (const auto& r : summary.runs) {
        if (!r.details.contains("ramp_profile")) continue;
        const auto profile = r.details["ramp_profile"].get<std::vector<double>>();
        PlotSeries s{r.method, {}, {}};
        const std::size_t n = std::min({max_points, profile.size(), target.size()});
        for (std::size_t i = 0; i < n; ++i) {
            s.x.push_back(target[i]);
            s.y.push_back(profile[i] - target[i]);
        }
        p.series.push_back(std::move(s));
    }
    return p;
}

// One table row per method: value and rank per metric, then the mean rank.
// Columns: those of metric_columns() that every run has (--eval fast and none
// leave some out).
Table comparison_table(const std::vector<std::pair<std::string, Json>>& results, bool ramp, Json& ranks_out) {
    std::vector<MetricColumn> cols;
    for (const auto& c : metric_columns(ramp))
        if (std::all_of(results.begin(), results.end(), [&](const auto& r) { return r.second.contains(c.key); }))
            cols.push_back(c);
    Table t;
    t.header.push_back("method");
    for (const auto& c : cols) t.header.push_back(c.title);
    t.header.push_back("mean rank");
    std::vector<double> rank_sum(results.size(), 0.0);
    std::vector<std::vector<int>> ranks(results.size(), std::vector<int>(cols.size(), 0));
    for (std::size_t ci = 0; ci < cols.size(); ++ci) {
        std::vector<std::size_t> order(results.size());
        for (std::size_t i = 0; i < order.size(); ++i) order[i] = i;
        auto value = [&](std::size_t i) { return results[i].second.value(cols[ci].key, 0.0); };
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
    const double ncols = double(std::max<std::size_t>(1, cols.size()));
    for (std::size_t i = 0; i < results.size(); ++i) {
        std::vector<std::string> row{results[i].first};
        for (std::size_t ci = 0; ci < cols.size(); ++ci)
            row.push_back(fmt::format("{} ({})", format_number(results[i].second.value(cols[ci].key, 0.0), 3),
                                      ranks[i][ci]));
        row.push_back(format_number(rank_sum[i] / ncols, 3));
        t.rows.push_back(std::move(row));
        Json rj = Json::object();
        for (std::size_t ci = 0; ci < cols.size(); ++ci) rj[cols[ci].key] = ranks[i][ci];
        rj["mean"] = rank_sum[i] / ncols;
        ranks_out[results[i].first] = rj;
    }
    return t;
}

}  // namespace

Family::Params Family::parse(const ConfigNode& root) { return parse_display(root); }
std::string Family::label(const Params& p) { return method_name(p.method.method); }
void Family::validate(const Params& p) { bitdepth::validate(p); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "bitdepth";
        i.summary = "more intensity levels on an M-bit panel by spatio-temporal mixing and its rivals";
        i.input = "N-bit image, folder of frames or frame pattern; default: the built-in full ramp";
        i.display = "display description (JSON, \"type\": \"bitdepth\"); default: a built-in 8-bit 240 Hz panel";
        i.default_display = R"({"type": "bitdepth"})";
        i.methods = {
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
        i.flags = {{"--panel-bits", "Panel bit depth (shorthand for --set /panel/bits=N)", "/panel/bits"},
                   {"--refresh", "Panel refresh rate, Hz (shorthand for --set /panel/refresh_hz=HZ)",
                    "/panel/refresh_hz"}};
        i.eval_none = true;
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) {
    p = with_method(p, method_from_name(method, "", "-m/--method"));
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    std::vector<Params> set;
    for (const auto& name : method_names()) set.push_back(with_method(p, method_from_name(name, "", "method")));
    return set;
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    return request.path ? load_content(*request.path, p) : full_ramp(p.content_bits, 16);
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    for (std::size_t i = 0; i < s.subframes.size(); ++i) {
        const fs::path f = files.signal(fmt::format("subframe_{:05}.png", i));
        write_png(f, s.subframes[i]);
        if (i == 0) figs.push_back({files.relative(f), "first sub-frame (drive signal)"});
    }
    if (q)
        for (std::size_t fi = 0; fi < q->frames.size(); ++fi) {
            const std::string stem = fmt::format("frame_{:05}", fi);
            write_exr(files.perceived(stem + ".exr"), q->frames[fi].percept);
            const fs::path png = files.perceived(stem + ".png");
            write_png(png, preview(q->frames[fi].percept, p.eotf.peak_nits), 8);
            if (fi == 0) figs.push_back({files.relative(png), "perceived (observer model)"});
        }
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    Json d = Json::object();
    d["params"] = to_json(p)["method"];
    d["subframes_per_frame"] = s.subframes_per_frame;
    d["generate_ms"] = s.generate_ms;
    d["ms_per_subframe"] = s.subframes.empty() ? 0.0 : s.generate_ms / double(s.subframes.size());
    if (s.ramp && s.frames() > 0) {
        // The first frame's time-averaged light along the ramp (the plot's curve).
        const LuminanceTables tables = LuminanceTables::make(p);
        std::vector<Image> light;
        for (int j = 0; j < s.subframes_per_frame; ++j) light.push_back(to_luminance(s.subframes[j], tables.panel));
        d["ramp_profile"] = ramp_profile(time_average(light, p), tables.content);
    }
    return d;
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    if (section.title() == "bitdepth") section.set_title("Intensity resolution (bitdepth): " + content.label);
    const int frames = int(content.frames.size());
    section.paragraph(display_text(p));
    section.paragraph(timing_text(p, frames));
    Json& data = section.data();
    data["timing"] = timing_json(p, frames);
    data["display"] = to_json(p);
    if (summary.eval == EvalMode::none)
        section.paragraph("Not simulated nor evaluated (--eval none): the table has the sub-frames' speed only.");
    else if (summary.eval == EvalMode::fast)
        section.paragraph("--eval fast: CSF noise, flicker and pursuit error are not computed.");

    std::vector<std::pair<std::string, Json>> results;
    for (const auto& r : summary.runs) results.emplace_back(r.method, run_metrics(r));
    Json ranks = Json::object();
    Table table = comparison_table(results, content.ramp, ranks);
    std::vector<double> target;
    if (content.ramp && !content.frames.empty()) {
        const LuminanceTables tables = LuminanceTables::make(p);
        target = ramp_profile(to_luminance(content.frames[0], tables.content), tables.content);
    }
    const bool simulated = summary.eval != EvalMode::none;

    if (!summary.comparison) {
        const MethodRun& r = summary.runs.front();
        section.table(std::move(table));
        section.figures(r.figures);
        if (content.ramp && simulated)
            section.plot(ramp_plot("perceived level error along the ramp (first 256 columns)", summary, target, 256));
        data["method"] = r.details["params"];
        data["metrics"] = results.front().second;
        return;
    }
    section.paragraph(fmt::format("{}: every method on the same content. Each cell is the value and, in brackets, "
                                  "the method's rank on that metric (1 = best).",
                                  content.label));
    section.table(std::move(table));
    std::vector<Figure> figs;
    for (const auto& r : summary.runs)
        if (r.figures.size() > 1 && (r.method == "rounding" || r.method == "spatio_temporal" ||
                                     r.method == "blue_noise" || r.method == "error_diffusion"))
            figs.push_back({r.figures[1].file, "perceived, " + r.method});
    if (!figs.empty()) section.figures(std::move(figs));
    if (content.ramp && simulated)
        section.plot(ramp_plot(content.label + ": perceived level error along the ramp (first 64 columns)", summary,
                               target, 64));
    Json& cmp = data["compare"];
    cmp["content"] = content.label;
    cmp["display"] = to_json(p);
    cmp["ranks"] = ranks;
    for (std::size_t i = 0; i < summary.runs.size(); ++i)
        cmp["methods"][summary.runs[i].method] = {{"params", summary.runs[i].details["params"]},
                                                  {"metrics", results[i].second}};
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    BitDepthDisplay base;
    base.source = "built-in demo display";
    const int height = quick ? 4 : 16;
    std::vector<DemoCase> cases;
    for (int panel : {8, 6}) {
        base.panel_bits = panel;
        struct Item { int bits; Content content; };
        std::vector<Item> items;
        items.push_back({10, full_ramp(10, height)});
        items.push_back({10, dark_ramp(10, 8, 64, height)});  // the darkest 64 codes, 8 columns each
        items.push_back({12, quick ? dark_ramp(12, 4, 256, height) : full_ramp(12, height)});
        items.push_back({10, smooth_gradient(10, quick ? 160 : 384, quick ? 90 : 216)});
        for (auto& item : items) {
            DemoCase c;
            c.title = fmt::format("Intensity resolution on a {}-bit panel: {}", panel, item.content.label);
            c.subdir = fmt::format("bitdepth/panel{}/{}", panel, item.content.name);
            c.params = base;
            c.params.content_bits = item.bits;
            c.content = std::move(item.content);
            cases.push_back(std::move(c));
        }
    }
    return cases;
}

}  // namespace compdisp::bitdepth
