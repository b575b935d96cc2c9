#include "displays/hdr/family.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <chrono>
#include <cmath>

#include "core/color.h"
#include "core/hdr_scenes.h"
#include "core/image_io.h"
#include "core/sequence.h"
#include "displays/hdr/dual_modulation.h"
#include "displays/hdr/evaluate.h"
#include "displays/hdr/params.h"
#include "framework/registry.h"
#include "perception/metrics.h"
#include "tonemap/tonemap.h"

namespace compdisp::hdr {

namespace fs = std::filesystem;

std::vector<std::string> scene_names() { return {"sunlit", "night"}; }

Image builtin_scene(const std::string& name, int width, int height) {
    if (name == "sunlit") return hdr_sunlit_scene(width, height);
    if (name == "night") return hdr_night_scene(width, height);
    throw_user_error("", "--scene", "sunlit, night", name, "unknown built-in scene");
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct Content {
    std::string label;
    std::vector<Image> frames;  // cd/m², 1 or 3 channels, panel size
    HdrCleanReport clean;       // negatives clamped over all frames
};

// Content in absolute luminance, checked: finite (read_image refuses NaN/Inf),
// negatives per `opts.negative` (clamped within the tolerance and counted in
// `clean`), the panel's size (or fitted to it by `opts.fit`); alpha dropped;
// grey expanded for RGB LEDs.
Content load_content(const fs::path& source, const HdrDisplay& d, std::optional<double> content_nits,
                     const ContentOptions& opts) {
    ReadOptions read;
    read.encoding = opts.encoding;
    const ImageSequence seq = load_sequence(source, d.temporal.frame_rate_hz, read);
    Content c{source.filename().string(), {}, {}};
    for (std::size_t f = 0; f < seq.frames.size(); ++f) {
        const std::string name = seq.frames.size() > 1 ? fmt::format("{} (frame {})", source.string(), f) : source.string();
        const Image raw = fit_image(seq.frames[f], d.lcd.width, d.lcd.height, opts.fit, name,
                                    "the LCD resolution, /lcd/width x /lcd/height");
        Image img = to_absolute(raw.channels() == 4 ? Image(raw.view()) : raw, content_nits);
        if (raw.channels() == 4) {
            Image rgb(img.width(), img.height(), 3);
            for (std::size_t i = 0; i < img.pixel_count(); ++i)
                for (int k = 0; k < 3; ++k) rgb.data()[3 * i + std::size_t(k)] = img.data()[4 * i + std::size_t(k)];
            img = std::move(rgb);
        }
        if (img.channels() == 4) img = img.channel(0);
        const HdrCleanReport r = clean_hdr_values(img, opts.negative, opts.negative_tolerance, name);
        c.clean.clamped += r.clamped;
        c.clean.most_negative = std::min(c.clean.most_negative, r.most_negative);
        c.clean.peak = std::max(c.clean.peak, r.peak);
        c.clean.tolerance_abs = std::max(c.clean.tolerance_abs, r.tolerance_abs);
        if (d.backlight.colour == LedBacklight::Colour::rgb && img.channels() == 1) {
            Image rgb(img.width(), img.height(), 3);
            for (std::size_t i = 0; i < img.pixel_count(); ++i)
                for (int k = 0; k < 3; ++k) rgb.data()[3 * i + std::size_t(k)] = img.data()[i];
            img = std::move(rgb);
        }
        img.set_nits_per_unit(1.0f);
        c.frames.push_back(std::move(img));
    }
    return c;
}

// Content outside the display's range is mapped into [black, peak] by the
// description's tonemap operator (BT.2390 by default) before anything else, so
// that the display is asked for what it can show. A sequence is mapped with one
// source range (its overall maximum) so that the mapping does not pump.
Json map_content(Content& c, const HdrDisplay& d) {
    double content_max = 0;
    for (const Image& f : c.frames)
        for (const float v : f.values()) content_max = std::max(content_max, double(v));
    const double peak = d.peak_nits();
    const ContentMapping& cm = d.content_mapping;
    const double black = cm.black_nits > 0 ? cm.black_nits : peak * d.lcd.leakage * 0.01;
    const bool apply = cm.apply == ContentMapping::Apply::always ||
                       (cm.apply == ContentMapping::Apply::automatic && content_max > peak);
    Json info = {{"applied", apply},
                 {"operator", cm.op.label()},
                 {"content_max_nits", content_max},
                 {"range_nits", {black, peak}}};
    if (!apply) return info;
    if (black >= peak)
        throw_user_error(d.source, "/content_mapping/black_nits", fmt::format("below the peak, {} cd/m²", peak),
                         fmt::format("{}", black), "content mapping range is empty");
    tonemap::TonemapDisplay td;
    td.model = GainGammaOffset{peak, black, 1.0, 0.0, 0.0};  // linear: only the luminance range matters here
    td.bits = 16;
    tonemap::OperatorParams op = cm.op;
    if (op.op == tonemap::Operator::bt2390 && op.bt2390_source_peak_nits <= 0) op.bt2390_source_peak_nits = content_max;
    for (Image& f : c.frames) {
        const Image rgb = tonemap::to_rgb(f);
        const tonemap::PreparedOperator prepared = tonemap::prepare_operator(rgb, op, td);
        Image rel;
        tonemap::map_to_relative(prepared, rgb, rel);
        Image mapped(f.width(), f.height(), f.channels());
        const float lo = float(black), span = float(peak - black);
        const float* r = rel.data();
        float* o = mapped.data();
        const int ch = f.channels();
        for (std::size_t i = 0; i < f.pixel_count(); ++i) {
            if (ch == 1)  // white LEDs, luminance content: the mapped grey's luminance
                o[i] = lo + span * (0.2126f * r[3 * i] + 0.7152f * r[3 * i + 1] + 0.0722f * r[3 * i + 2]);
            else
                for (int k = 0; k < 3; ++k) o[3 * i + std::size_t(k)] = lo + span * r[3 * i + std::size_t(k)];
        }
        mapped.set_nits_per_unit(1.0f);
        f = std::move(mapped);
    }
    return info;
}

Content scene_content(const std::string& scene, const HdrDisplay& d) {
    return {"built-in " + scene + " scene", {builtin_scene(scene, d.lcd.width, d.lcd.height)}, {}};
}

// led.png: one pixel per LED (column, row of the grid) at the LED bit depth.
CodeImage led_image(const HdrDisplay& d, const LedFrame& leds) {
    const auto& L = d.backlight.layout;
    CodeImage img(L.columns, L.rows, leds.channels, d.backlight.bits);
    for (int c = 0; c < leds.channels; ++c)
        for (int i = 0; i < leds.leds; ++i)
            img.at(L.leds[std::size_t(i)].column, L.leds[std::size_t(i)].row, c) = leds.codes[std::size_t(c) * std::size_t(leds.leds) + std::size_t(i)];
    return img;
}

Json led_layout_json(const HdrDisplay& d, const std::string& image_name) {
    const auto& L = d.backlight.layout;
    Json leds = Json::array();
    for (const auto& led : L.leds) leds.push_back({{"x", led.x}, {"y", led.y}, {"column", led.column}, {"row", led.row}});
    return {{"image", image_name},
            {"grid", L.grid == LedLayout::Grid::hex ? "hex" : "rect"},
            {"columns", L.columns},
            {"rows", L.rows},
            {"count", L.count()},
            {"bits", d.backlight.bits},
            {"channels", d.backlight.colour == LedBacklight::Colour::rgb ? 3 : 1},
            {"pitch_px", {L.pitch_x, L.pitch_y}},
            {"offset_px", {L.offset_x, L.offset_y}},
            {"coordinates", "panel pixels, x right, y down, pixel centres at integer + 0.5; LED i is pixel (column, row) of the image"},
            {"leds", leds}};
}

struct MethodResult {
    std::string method;
    Json params, metrics;
    FrameMetrics first;  // metrics of the first frame (for tables)
    ContrastResult contrast;
    double solve_ms = 0, compensate_ms = 0;
    int iterations = 0;
    std::vector<Figure> figures;
};

struct OutputPaths {
    fs::path signals, perceived;
    std::string signals_rel, perceived_rel;  // relative to the output root, for figures
};

std::string frame_name(const std::string& stem, std::size_t f, std::size_t frames, const std::string& ext) {
    return frames == 1 ? stem + ext : fmt::format("{}_{:05}{}", stem, f, ext);
}

CodeImage upscale_nearest(const CodeImage& c, int factor) {
    CodeImage o(c.width() * factor, c.height() * factor, c.channels(), c.bits());
    for (int y = 0; y < o.height(); ++y)
        for (int x = 0; x < o.width(); ++x)
            for (int k = 0; k < c.channels(); ++k) o.at(x, y, k) = c.at(x / factor, y / factor, k);
    return o;
}

MethodResult run_method(const DualModulation& dm, const Content& content, const MethodParams& method, const OutputPaths& out,
                        bool with_hdr_flip, bool with_accuracy, Json* accuracy_out, const ProgressCallback& progress) {
    const HdrDisplay& d = dm.display();
    MethodResult r;
    r.method = method_name(method.method);
    HdrDisplay shown = d;
    shown.method = method;
    r.params = to_json(shown)["method"];
    fs::create_directories(out.signals);
    fs::create_directories(out.perceived);
    const std::size_t frames = content.frames.size();
    std::vector<float> previous, previous_raw, previous_shown;
    double flicker = 0, flicker_raw = 0, flicker_max = 0;
    Json per_frame = Json::array();
    double sum_psnr = 0, sum_ssim = 0, sum_flip = 0, sum_clip = 0, sum_power = 0;
    for (std::size_t f = 0; f < frames; ++f) {
        const Image& target = content.frames[f];
        auto t0 = Clock::now();
        LedFrame leds = dm.solve(target, method);
        const std::vector<float> raw = leds.drive;
        if (f > 0) temporal_filter(d.temporal, previous, leds.drive);
        previous = leds.drive;
        dm.finalize(leds);
        r.solve_ms += ms_since(t0);
        t0 = Clock::now();
        FrameResult fr = dm.compensate(target, leds);
        r.compensate_ms += ms_since(t0);
        r.iterations += leds.iterations;
        if (f > 0) {
            // Frame-to-frame change of the drive values: as shown (filtered, quantized) and as solved.
            double s = 0, sr = 0;
            for (std::size_t i = 0; i < leds.drive.size(); ++i) {
                const double dd = std::abs(double(leds.drive[i]) - double(previous_shown[i]));
                s += dd;
                flicker_max = std::max(flicker_max, dd);
                sr += std::abs(double(raw[i]) - double(previous_raw[i]));
            }
            flicker += s / double(leds.drive.size());
            flicker_raw += sr / double(leds.drive.size());
        }
        previous_shown = leds.drive;
        previous_raw = raw;
        const FrameMetrics m = evaluate_frame(dm, target, fr, leds, with_hdr_flip);
        if (f == 0) r.first = m;
        per_frame.push_back(m.to_json());
        sum_psnr += m.pu21_psnr, sum_ssim += m.pu21_ssim, sum_flip += m.hdr_flip, sum_clip += m.clipped_fraction;
        sum_power += m.power_watts;

        // Signals: exactly what the hardware is driven with.
        write_png(out.signals / frame_name("led", f, frames, ".png"), led_image(d, leds));
        write_png(out.signals / frame_name("lcd", f, frames, ".png"), fr.lcd);
        write_exr(out.perceived / frame_name("perceived", f, frames, ".exr"), fr.perceived, ExrPixelType::float32);
        if (f == 0) {
            write_png(out.perceived / "perceived.png", log_preview(fr.perceived), 8);
            write_png(out.perceived / "target.png", log_preview(target), 8);
            const Image bl = dm.backlight_image(fr.backlight_grid, 0);
            write_exr(out.perceived / "backlight.exr", bl, ExrPixelType::float32);
            write_png(out.perceived / "backlight.png", log_preview(bl), 8);
            write_png(out.perceived / "led_preview.png", upscale_nearest(led_image(d, leds), 8));
            r.figures = {{out.perceived_rel + "/target.png", "target (log preview)"},
                         {out.perceived_rel + "/perceived.png", "perceived, " + r.method + " (log preview)"},
                         {out.perceived_rel + "/backlight.png", "backlight B (log preview)"},
                         {out.perceived_rel + "/led_preview.png", "LED drive values (8x)"}};
            if (with_accuracy && accuracy_out) {
                const BacklightAccuracy a = backlight_accuracy(dm, leds, fr.backlight_grid);
                *accuracy_out = {{"cell_px", a.cell},
                                 {"points", a.points},
                                 {"max_abs_error_of_peak", a.max_abs_error_of_peak},
                                 {"mean_rel_error", a.mean_rel_error}};
            }
        }
        if (progress) progress("hdr " + r.method, double(f + 1) / double(frames));
    }
    r.contrast = measure_contrast(dm, method);
    const double n = double(frames);
    r.metrics = r.first.to_json();
    r.metrics["pu21_psnr"] = finite_or_null(sum_psnr / n);
    r.metrics["pu21_ssim"] = sum_ssim / n;
    r.metrics["hdr_flip"] = sum_flip / n;
    r.metrics["clipped_fraction"] = sum_clip / n;
    r.metrics["power_watts"] = sum_power / n;
    r.metrics["sequential_contrast"] = finite_or_null(r.contrast.sequential);
    r.metrics["ansi_contrast"] = finite_or_null(r.contrast.ansi);
    r.metrics["white_nits"] = r.contrast.white_nits;
    r.metrics["black_nits"] = r.contrast.black_nits;
    r.metrics["ansi_white_nits"] = r.contrast.ansi_white_nits;
    r.metrics["ansi_black_nits"] = r.contrast.ansi_black_nits;
    r.metrics["solve_ms_per_frame"] = r.solve_ms / n;
    r.metrics["compensate_simulate_ms_per_frame"] = r.compensate_ms / n;
    r.metrics["solver_iterations_per_frame"] = double(r.iterations) / n;
    if (frames > 1) {
        r.metrics["frames"] = per_frame;
        r.metrics["led_change_mean"] = flicker / (n - 1);
        r.metrics["led_change_unfiltered_mean"] = flicker_raw / (n - 1);
        r.metrics["led_change_max"] = flicker_max;
    }
    return r;
}


std::string display_text(const DualModulation& dm) {
    const HdrDisplay& d = dm.display();
    const auto& L = d.backlight.layout;
    const auto& P = d.backlight.psf;
    std::string psf = P.kind == Psf::Kind::measured
                          ? fmt::format("measured PSF {}x{} at {} px per sample", P.image_width, P.image_height, P.sample_px)
                          : fmt::format("{} PSF, sigma {:.4g} px{}", P.kind == Psf::Kind::gaussian ? "Gaussian" : "super-Gaussian",
                                        P.sigma_px, P.kind == Psf::Kind::super_gaussian ? fmt::format(", exponent {}", P.exponent) : "");
    return fmt::format(
        "{}{}x{} LCD, {}-bit, {}, leakage {} ({:.0f}:1 native); {} {} LEDs ({} grid {}x{}, pitch {:.4g}x{:.4g} px), {}-bit, "
        "{} cd/m² full white; {}, support radius {:.4g} px. Backlight simulated on a {}-px grid, solved on a {}-px grid. "
        "Viewer at {} pixels per degree, {} lux ambient.",
        d.name.empty() ? "" : d.name + ": ", d.lcd.width, d.lcd.height, d.lcd.bits,
        d.lcd.response == LcdPanel::Response::lut ? "measured LUT response" : fmt::format("gamma {}", d.lcd.gamma),
        d.lcd.leakage, 1.0 / d.lcd.leakage, L.count(), d.backlight.colour == LedBacklight::Colour::rgb ? "RGB" : "white",
        L.grid == LedLayout::Grid::hex ? "hex" : "rectangular", L.columns, L.rows, L.pitch_x, L.pitch_y, d.backlight.bits,
        d.backlight.peak_nits, psf, P.radius_px, dm.simulation_model().cell(), dm.solver_model().cell(),
        d.viewing.pixels_per_degree, d.viewing.ambient_lux);
}

std::string contrast_text(double c) {
    if (!std::isfinite(c)) return "inf";
    return fmt::format("{}:1", format_number(c, 3));
}

Table comparison_table(const std::vector<MethodResult>& results) {
    Table t{{"method", "PU21-PSNR (dB)", "PU21-SSIM", "HDR-FLIP", "sequential contrast", "ANSI contrast", "clipped (%)",
             "above peak (%)", "halo energy", "halo (PU)", "power (W)", "solve (ms)", "LCD + simulate (ms)"},
            {}};
    for (const auto& r : results) {
        const Json& m = r.metrics;
        auto num = [&](const char* k, int digits) {
            return m[k].is_null() ? std::string("inf") : format_number(m[k].get<double>(), digits);
        };
        t.rows.push_back({r.method, num("pu21_psnr", 4), num("pu21_ssim", 4), num("hdr_flip", 3), contrast_text(r.contrast.sequential),
                          contrast_text(r.contrast.ansi), format_number(100.0 * m["clipped_fraction"].get<double>(), 3),
                          format_number(100.0 * m["above_peak_fraction"].get<double>(), 3), num("halo_energy", 3), num("halo_pu", 3),
                          num("power_watts", 4), num("solve_ms_per_frame", 3), num("compensate_simulate_ms_per_frame", 3)});
    }
    return t;
}

MethodParams with_method(const MethodParams& base, Method m) {
    if (m == base.method) return base;
    MethodParams p;
    p.method = m;
    return p;
}

void describe_metrics(ReportSection& section) {
    section.paragraph(
        "Metrics against the target in absolute luminance: PU21-PSNR and PU21-SSIM (peak 256 PU), HDR-FLIP (mean of the "
        "per-pixel maximum of LDR-FLIP over the exposures of the target's range, ACES tone curve), sequential contrast "
        "(full white / full black frames under the method) and ANSI contrast (4x4 checkerboard, patch centres), the "
        "fraction of pixels the LCD clips (backlight too dim) or cannot darken (backlight too bright), the fraction of "
        "content above the display's peak (left unmapped: content mapping is a separate step), halo energy (light added "
        "to the dark surround of bright features, relative to their light) and its mean PU21 excess, and electrical "
        "power. 'inf' marks a black of 0 cd/m² (LEDs fully off, no ambient light).");
}

// Every method on one content: signals/<prefix>/<method>/, perceived/<prefix>/<method>/.
std::vector<MethodResult> compare_all(const DualModulation& dm, const Content& content, const fs::path& root, const std::string& prefix,
                                      bool with_hdr_flip, ReportSection& section, const ProgressCallback& progress) {
    std::vector<MethodResult> results;
    Json accuracy;
    const auto names = method_names();
    for (std::size_t i = 0; i < names.size(); ++i) {
        const Method m = method_from_name(names[i], "", "method");
        OutputPaths paths{root / "signals" / prefix / names[i], root / "perceived" / prefix / names[i],
                          "signals/" + prefix + "/" + names[i], "perceived/" + prefix + "/" + names[i]};
        results.push_back(run_method(dm, content, with_method(dm.display().method, m), paths, with_hdr_flip, i == 0, &accuracy, progress));
        write_text_file(paths.signals / "led_layout.json", led_layout_json(dm.display(), "led.png").dump(2));
    }
    section.paragraph(content.label + ": every method on the same content and display.");
    section.table(comparison_table(results));
    std::vector<Figure> figs{results.front().figures.front()};
    for (const auto& r : results) figs.push_back(r.figures[1]);
    section.figures(std::move(figs));
    Json& data = section.data()[prefix];
    data["content"] = content.label;
    data["backlight_grid_accuracy"] = accuracy;
    for (const auto& r : results) data["methods"][r.method] = {{"params", r.params}, {"metrics", r.metrics}};
    return results;
}

}  // namespace

void run(const Config& display_file, const std::optional<fs::path>& content_path, const RunOptions& options, OutputDir& out,
         Report& report, const ProgressCallback& progress) {
    HdrDisplay d = parse_display(display_file.root());
    if (options.method) d.method = with_method(d.method, method_from_name(*options.method, "", "--method"));
    Content content = content_path ? load_content(*content_path, d, options.content_nits, options.content) : scene_content(options.scene, d);
    const Json mapping = map_content(content, d);
    const DualModulation dm(d);
    ReportSection& section = report.add_section("HDR dual modulation (hdr): " + content.label);
    section.paragraph(display_text(dm));
    describe_metrics(section);
    section.data()["display"] = to_json(d);
    section.data()["content"] = {{"label", content.label}, {"frames", content.frames.size()}};
    if (content.clean.clamped > 0) section.data()["content"]["cleaning"] = content.clean.to_json();
    section.data()["content_mapping"] = mapping;
    if (mapping["applied"].get<bool>())
        section.paragraph(fmt::format("Content up to {:.0f} cd/m² mapped into the display's {:.3g}–{:.0f} cd/m² by {} before "
                                      "generation; the metrics compare against the mapped content.",
                                      mapping["content_max_nits"].get<double>(), mapping["range_nits"][0].get<double>(),
                                      mapping["range_nits"][1].get<double>(), mapping["operator"].get<std::string>()));
    if (options.compare_all) {
        compare_all(dm, content, out.root(), "compare", options.hdr_flip, section, progress);
        return;
    }
    OutputPaths paths{out.signals(), out.perceived(), "signals", "perceived"};
    Json accuracy;
    const MethodResult r = run_method(dm, content, d.method, paths, options.hdr_flip, true, &accuracy, progress);
    write_text_file(out.signals() / "led_layout.json",
                    led_layout_json(d, content.frames.size() == 1 ? "led.png" : "led_NNNNN.png").dump(2));
    section.table(comparison_table({r}));
    section.figures(r.figures);
    section.paragraph(fmt::format("Reduced-resolution backlight vs the exact sum over LEDs at {} panel points: max error {:.3g}% "
                                  "of peak, mean relative error {:.3g}% (where B > 1% of peak).",
                                  accuracy["points"].get<int>(), 100 * accuracy["max_abs_error_of_peak"].get<double>(),
                                  100 * accuracy["mean_rel_error"].get<double>()));
    if (content.frames.size() > 1)
        section.paragraph(fmt::format("Video: {} frames at {} Hz; LED drive filter rise {} ms, fall {} ms; mean LED change per "
                                      "frame {:.4g} shown vs {:.4g} unfiltered.",
                                      content.frames.size(), d.temporal.frame_rate_hz, d.temporal.rise_ms, d.temporal.fall_ms,
                                      r.metrics["led_change_mean"].get<double>(), r.metrics["led_change_unfiltered_mean"].get<double>()));
    section.data()["method"] = r.params;
    section.data()["metrics"] = r.metrics;
    section.data()["backlight_grid_accuracy"] = accuracy;
}

// The demo display: SIM2 HDR47-like (2202 LEDs in 37 hex rows of 60/59, 4250 cd/m²,
// leakage 0.005) on a panel of the given size.
HdrDisplay demo_display(int width, int height) {
    const std::string json = fmt::format(R"J({{"type": "hdr", "name": "SIM2 HDR47-like (demo)",
        "lcd": {{"width": {}, "height": {}, "bits": 8, "leakage": 0.005}},
        "backlight": {{"peak_nits": 4250, "bits": 8,
                      "layout": {{"grid": "hex", "columns": 60, "rows": 37, "short_odd_rows": true}},
                      "psf": {{"type": "gaussian"}}}},
        "power": {{"led_watts": 0.6, "static_watts": 40}}}})J",
                                         width, height);
    const Config c = Config::parse(json, "built-in demo display");
    return parse_display(c.root());
}

void demo(DemoContext& ctx) {
    const int w = ctx.quick ? 240 : 960, h = ctx.quick ? 135 : 540;
    const DualModulation dm(demo_display(w, h));
    for (const std::string& scene : scene_names()) {
        ReportSection& section = ctx.report.add_section("HDR dual modulation: built-in " + scene + " scene");
        section.paragraph(display_text(dm));
        if (scene == scene_names().front()) describe_metrics(section);
        Content content = scene_content(scene, dm.display());
        const Json mapping = map_content(content, dm.display());
        if (mapping["applied"].get<bool>())
            section.paragraph(fmt::format("The scene (up to {:.0f} cd/m²) is mapped into the display's range by {} first.",
                                          mapping["content_max_nits"].get<double>(), mapping["operator"].get<std::string>()));
        const auto results = compare_all(dm, content, ctx.output.root(), "hdr/" + scene, !ctx.quick, section, ctx.progress);
        double best_psnr = -1;
        std::string best;
        for (const auto& r : results)
            if (!r.metrics["pu21_psnr"].is_null() && r.metrics["pu21_psnr"].get<double>() > best_psnr)
                best_psnr = r.metrics["pu21_psnr"].get<double>(), best = r.method;
        section.paragraph(fmt::format("Highest PU21-PSNR on this content: {} ({:.2f} dB).", best, best_psnr));
    }
}

void register_family() {
    FamilyInfo info;
    info.type = "hdr";
    info.summary = "dual-modulation HDR display: LED backlight x LCD (Seetzen 2004, Zerman 2016, baselines)";
    info.input = "HDR image (EXR/HDR in cd/m²; PNG/TIFF are display-encoded), folder or frame pattern; "
                 "default: a built-in scene (--scene)";
    info.display = "display description (JSON, \"type\": \"hdr\"), required";
    info.methods = {{"seetzen2004", "Seetzen et al. 2004: sqrt target, low-passed, LEDs refined against the PSFs"},
                    {"zerman2016", "Zerman et al. 2016: dilated target, LED refinement in PU21 space (default)"},
                    {"global_dimming", "one backlight level for the whole frame"},
                    {"full_backlight", "every LED at full drive (a plain LCD)"}};
    info.flags = {{"--scene", "Built-in content when no INPUT is given: " + join_names(scene_names())},
                  {"--content-nits", "PNG etc.: peak cd/m² of the SDR display they were graded on; EXR: cd/m² per unit"},
                  {"--no-flip", "Skip HDR-FLIP, the slowest metric (as --eval fast)", "", false}};
    info.eval_none = false;
    FamilyRegistry::instance().add(
        {info,
         [](const RunContext& ctx) {
             const Json& x = ctx.request.extras;
             RunOptions o;
             o.method = ctx.request.method;
             o.compare_all = ctx.request.compare_all;
             if (x.contains("scene")) o.scene = x["scene"].get<std::string>();
             if (x.contains("content_nits")) {
                 const std::string text = x["content_nits"].get<std::string>();
                 char* end = nullptr;
                 const double v = std::strtod(text.c_str(), &end);
                 if (end == text.c_str() || *end || !(v > 0) || !std::isfinite(v))
                     throw_user_error("", "--content-nits", "a positive number of cd/m²", text, "bad luminance");
                 o.content_nits = v;
             }
             o.content = ctx.request.content.options;
             o.hdr_flip = ctx.request.eval == EvalMode::full && !x.contains("no_flip");
             run(ctx.display, ctx.request.content.path, o, ctx.output, ctx.report, ctx.progress);
         },
         [](DemoContext& ctx) { demo(ctx); }});
}

}  // namespace compdisp::hdr
