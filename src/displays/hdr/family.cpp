#include "displays/hdr/family.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/hdr_scenes.h"
#include "core/image_io.h"
#include "core/sequence.h"
#include "displays/hdr/evaluate.h"
#include "framework/registry.h"
#include "perception/metrics.h"
#include "tonemap/tonemap.h"

namespace compdisp::hdr {

namespace fs = std::filesystem;

std::vector<std::string> scene_names() { return {"sunlit", "night"}; }

Image builtin_scene(const std::string& name, int width, int height) {
    if (name == "sunlit") return hdr_sunlit_scene(width, height);
    if (name == "night") return hdr_night_scene(width, height);
    throw_user_error("", "/content/scene", "sunlit, night", name, "unknown built-in scene");
}

HdrJob parse_job(const ConfigNode& root) {
    HdrJob job;
    job.display = parse_display(root);
    const ConfigNode content = root.child("content");
    job.scene = content.string("scene", job.scene);
    const auto names = scene_names();
    if (std::find(names.begin(), names.end(), job.scene) == names.end())
        content.fail("scene", join_names(names), job.scene, "unknown built-in scene");
    if (content.has("nits")) job.content_nits = content.number("nits", 100.0, Range::positive());
    return job;
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) { return std::chrono::duration<double, std::milli>(Clock::now() - t0).count(); }

struct LoadedContent {
    std::string label;
    std::vector<Image> frames;
    HdrCleanReport clean;
};

// Content in absolute luminance, checked: finite (read_image refuses NaN/Inf),
// negatives per `opts.negative` (clamped within the tolerance and counted in
// `clean`), the panel's size (or fitted to it by `opts.fit`); alpha dropped;
// grey expanded for RGB LEDs.
LoadedContent load_content(const fs::path& source, const HdrDisplay& d, std::optional<double> content_nits,
                           const ContentOptions& opts) {
    ReadOptions read;
    read.encoding = opts.encoding;
    const ImageSequence seq = load_sequence(source, d.temporal.frame_rate_hz, read);
    LoadedContent c{source.filename().string(), {}, {}};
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
Json map_content(std::vector<Image>& frames, const HdrDisplay& d) {
    double content_max = 0;
    for (const Image& f : frames)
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
    for (Image& f : frames) {
        const Image rgb = tonemap::to_rgb(f);
        const tonemap::PreparedOperator prepared = tonemap::prepare_operator(rgb, op, td);
        Image rel;
        tonemap::map_to_relative(prepared, rgb, rel);
        if (op.countershading.enabled) tonemap::add_countershading(rgb, rel, td, op.countershading);
        if (op.glare.enabled) tonemap::add_glare(rgb, rel, peak, black, td.pixels_per_degree, op.glare);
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

MethodParams with_method(const MethodParams& base, Method m) {
    if (m == base.method) return base;
    MethodParams p;
    p.method = m;
    return p;
}

Json method_json(const HdrDisplay& d) { return to_json(d)["method"]; }

// A metric of a table row: "inf" for null (an infinite ratio), "–" when not evaluated.
std::string metric_cell(const Json& m, const char* key, int digits, double scale = 1.0) {
    if (!m.contains(key)) return "–";
    if (m[key].is_null()) return "inf";
    return format_number(scale * m[key].get<double>(), digits);
}

std::string contrast_cell(const Json& m, const char* key) {
    if (!m.contains(key)) return "–";
    if (m[key].is_null()) return "inf";
    return fmt::format("{}:1", format_number(m[key].get<double>(), 3));
}

Table comparison_table(const RunSummary& summary) {
    Table t{{"method", "PU21-PSNR (dB)", "PU21-SSIM", "HDR-FLIP", "sequential contrast", "ANSI contrast", "clipped (%)",
             "above peak (%)", "halo energy", "halo (PU)", "power (W)", "solve (ms)", "LCD + simulate (ms)"},
            {}};
    for (const auto& r : summary.runs) {
        const Json& m = r.metrics;
        const Json& g = r.details["generation_ms_per_frame"];
        t.rows.push_back({r.method, metric_cell(m, "pu21_psnr", 4), metric_cell(m, "pu21_ssim", 4),
                          metric_cell(m, "hdr_flip", 3), contrast_cell(m, "sequential_contrast"),
                          contrast_cell(m, "ansi_contrast"), metric_cell(m, "clipped_fraction", 3, 100.0),
                          metric_cell(m, "above_peak_fraction", 3, 100.0), metric_cell(m, "halo_energy", 3),
                          metric_cell(m, "halo_pu", 3), metric_cell(m, "power_watts", 4),
                          format_number(g["solve"].get<double>(), 3), format_number(g["compensate_simulate"].get<double>(), 3)});
    }
    return t;
}

}  // namespace

Family::Params Family::parse(const ConfigNode& root) { return parse_job(root); }
std::string Family::label(const Params& p) { return method_name(p.display.method.method); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "hdr";
        i.summary = "dual-modulation HDR display: LED backlight x LCD (Seetzen 2004, Zerman 2016, baselines)";
        i.input = "HDR image (EXR/HDR in cd/m²; PNG/TIFF are display-encoded), folder or frame pattern; "
                  "default: a built-in scene (--scene)";
        i.display = "display description (JSON, \"type\": \"hdr\"), required";
        i.methods = {{"seetzen2004", "Seetzen et al. 2004: sqrt target, low-passed, LEDs refined against the PSFs"},
                     {"zerman2016", "Zerman et al. 2016: dilated target, LED refinement in PU21 space (default)"},
                     {"global_dimming", "one backlight level for the whole frame"},
                     {"full_backlight", "every LED at full drive (a plain LCD)"}};
        i.flags = {{"--scene",
                    "Built-in content when no INPUT is given: " + join_names(scene_names()) +
                        " (shorthand for --set /content/scene=NAME)",
                    "/content/scene"},
                   {"--content-nits",
                    "PNG etc.: peak cd/m² of the SDR display they were graded on; EXR: cd/m² per unit (shorthand for "
                    "--set /content/nits=N)",
                    "/content/nits"},
                   FamilyFlag::eval_alias("--no-flip", "Skip HDR-FLIP, the slowest metric (as --eval fast)",
                                          EvalMode::fast)};
        i.eval_none = true;
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) {
    p.display.method = with_method(p.display.method, method_from_name(method, "", "-m/--method"));
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    std::vector<Params> set;
    for (const std::string& name : method_names()) {
        Params v = p;
        v.display.method = with_method(p.display.method, method_from_name(name, "", "method"));
        set.push_back(std::move(v));
    }
    return set;
}

void Family::validate(const Params& p) {
    HdrDisplay d = p.display;  // hdr::validate takes the description to resolve into
    hdr::validate(d);
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    const HdrDisplay& d = p.display;
    LoadedContent c;
    if (request.path) {
        c = load_content(*request.path, d, p.content_nits, request.options);
    } else {
        c.label = "built-in " + p.scene + " scene";
        c.frames.push_back(builtin_scene(p.scene, d.lcd.width, d.lcd.height));
    }
    Content out;
    out.mapping = map_content(c.frames, d);
    out.label = std::move(c.label);
    out.clean = c.clean;
    out.frames = std::make_shared<const std::vector<Image>>(std::move(c.frames));
    return out;
}

Family::Stream Family::start_stream(const Params& p) {
    Stream st;
    st.model = std::make_shared<const DualModulation>(p.display);
    return st;
}

// One frame through the stream: the LED solve, the temporal filter against
// the frame before (none for the first), the power cap and quantization, the
// LCD compensation; the frame-to-frame change of the drive values for evaluate.
Family::SignalFrame Family::next_frame(const Image& target, const Params& p, Stream& st, double& solve_ms,
                                       double& compensate_ms) {
    const DualModulation& dm = *st.model;
    SignalFrame out;
    auto t0 = Clock::now();
    out.leds = dm.solve(target, p.display.method);
    out.unfiltered = out.leds.drive;
    if (st.has_previous) {
        temporal_filter(p.display.temporal, st.previous, out.leds.drive);
        LedChange& c = out.change.emplace();
        for (std::size_t i = 0; i < out.leds.drive.size(); ++i) {
            const double dd = std::abs(double(out.leds.drive[i]) - double(st.previous[i]));
            c.mean += dd;
            c.max = std::max(c.max, dd);
            c.unfiltered_mean += std::abs(double(out.unfiltered[i]) - double(st.previous_unfiltered[i]));
        }
        c.mean /= double(out.leds.drive.size());
        c.unfiltered_mean /= double(out.leds.drive.size());
    }
    st.previous = out.leds.drive;
    st.previous_unfiltered = out.unfiltered;
    st.has_previous = true;
    dm.finalize(out.leds);
    solve_ms += ms_since(t0);
    t0 = Clock::now();
    dm.compensate_into(target, out.leds, out.fused);
    compensate_ms += ms_since(t0);
    return out;
}

Family::Signals Family::generate_next(const Content& content, const Params& p, Stream& st, std::size_t) {
    Signals s;
    auto frames = std::make_shared<std::vector<SignalFrame>>();
    for (std::size_t f = 0; f < content.frame_count(); ++f) {
        frames->push_back(next_frame(content.frame(f), p, st, s.solve_ms, s.compensate_ms));
        s.iterations += frames->back().leds.iterations;
    }
    s.model = st.model;
    s.frames = std::move(frames);
    s.target = content.frames;
    return s;
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    Stream st = start_stream(p);
    return generate_next(content, p, st, 0);
}

Family::Perceived Family::simulate(const Signals& s, const Params&) {
    // The fused pass of generate already simulated these signals (see SignalFrame).
    return {s.model, s.frames, s.solve_ms, s.compensate_ms, s.iterations};
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode) {
    const DualModulation& dm = *q.model;
    const bool with_hdr_flip = mode == EvalMode::full;
    const std::size_t frames = q.frame_count();
    double flicker = 0, flicker_raw = 0, flicker_max = 0;
    int changes = 0;  // frames with a frame before them (in this content or, streamed, the one before)
    Json per_frame = Json::array();
    double sum_psnr = 0, sum_ssim = 0, sum_flip = 0, sum_clip = 0, sum_power = 0;
    FrameMetrics first;
    for (std::size_t f = 0; f < frames; ++f) {
        const SignalFrame& sf = (*q.frames)[f];
        if (sf.change) {
            flicker += sf.change->mean;
            flicker_raw += sf.change->unfiltered_mean;
            flicker_max = std::max(flicker_max, sf.change->max);
            ++changes;
        }
        const FrameMetrics m = evaluate_frame(dm, content.frame(f), sf.fused, sf.leds, with_hdr_flip);
        if (f == 0) first = m;
        Json mj = m.to_json();
        if (!with_hdr_flip) mj.erase("hdr_flip");
        per_frame.push_back(std::move(mj));
        sum_psnr += m.pu21_psnr, sum_ssim += m.pu21_ssim, sum_flip += m.hdr_flip, sum_clip += m.clipped_fraction;
        sum_power += m.power_watts;
    }
    const ContrastResult contrast = measure_contrast(dm, p.display.method);
    const double n = double(frames);
    Metrics r = first.to_json();
    r["pu21_psnr"] = finite_or_null(sum_psnr / n);
    r["pu21_ssim"] = sum_ssim / n;
    if (with_hdr_flip) r["hdr_flip"] = sum_flip / n;
    else r.erase("hdr_flip");
    r["clipped_fraction"] = sum_clip / n;
    r["power_watts"] = sum_power / n;
    r["sequential_contrast"] = finite_or_null(contrast.sequential);
    r["ansi_contrast"] = finite_or_null(contrast.ansi);
    r["white_nits"] = contrast.white_nits;
    r["black_nits"] = contrast.black_nits;
    r["ansi_white_nits"] = contrast.ansi_white_nits;
    r["ansi_black_nits"] = contrast.ansi_black_nits;
    r["solve_ms_per_frame"] = q.solve_ms / n;
    r["compensate_simulate_ms_per_frame"] = q.compensate_ms / n;
    r["solver_iterations_per_frame"] = double(q.iterations) / n;
    if (frames > 1) r["frames"] = per_frame;
    if (changes > 0) {
        r["led_change_mean"] = flicker / changes;
        r["led_change_unfiltered_mean"] = flicker_raw / changes;
        r["led_change_max"] = flicker_max;
    }
    return r;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    const HdrDisplay& d = p.display;
    const DualModulation& dm = *s.model;
    const std::size_t frames = s.frame_count();
    std::vector<Figure> figs;
    for (std::size_t f = 0; f < frames; ++f) {
        const SignalFrame& sf = s.frame(f);
        // Signals: exactly what the hardware is driven with.
        write_png(files.signal(frame_name("led", f, frames, ".png")), led_image(d, sf.leds));
        const fs::path lcd = files.signal(frame_name("lcd", f, frames, ".png"));
        write_png(lcd, sf.fused.lcd);
        if (!q) {
            if (f == 0) figs.push_back({files.relative(lcd), "LCD codes (not simulated: --eval none)"});
            continue;
        }
        const Image& shown = q->luminance(f);
        write_exr(files.perceived(frame_name("perceived", f, frames, ".exr")), shown, ExrPixelType::float32);
        if (f == 0) {
            const fs::path perceived = files.perceived("perceived.png"), target = files.perceived("target.png");
            const fs::path backlight = files.perceived("backlight.png"), preview = files.perceived("led_preview.png");
            write_png(perceived, log_preview(shown), 8);
            write_png(target, log_preview((*s.target)[0]), 8);
            const Image bl = dm.backlight_image((*q->frames)[0].fused.backlight_grid, 0);
            write_exr(files.perceived("backlight.exr"), bl, ExrPixelType::float32);
            write_png(backlight, log_preview(bl), 8);
            write_png(preview, upscale_nearest(led_image(d, sf.leds), 8));
            figs = {{files.relative(target), "target (log preview)"},
                    {files.relative(perceived), "perceived, " + label(p) + " (log preview)"},
                    {files.relative(backlight), "backlight B (log preview)"},
                    {files.relative(preview), "LED drive values (8x)"}};
        }
    }
    write_text_file(files.signal("led_layout.json"),
                    led_layout_json(d, frames == 1 ? "led.png" : "led_NNNNN.png").dump(2));
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    const DualModulation& dm = *s.model;
    const SignalFrame& first = s.frame(0);
    const BacklightAccuracy a = backlight_accuracy(dm, first.leds, first.fused.backlight_grid);
    const double n = double(s.frame_count());
    return {{"params", method_json(p.display)},
            {"display_text", display_text(dm)},
            {"frames", s.frame_count()},
            {"generation_ms_per_frame", {{"solve", s.solve_ms / n}, {"compensate_simulate", s.compensate_ms / n}}},
            {"backlight_grid_accuracy",
             {{"cell_px", a.cell},
              {"points", a.points},
              {"max_abs_error_of_peak", a.max_abs_error_of_peak},
              {"mean_rel_error", a.mean_rel_error}}}};
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const HdrDisplay& d = p.display;
    const MethodRun& front = summary.runs.front();
    if (section.title() == "hdr") section.set_title("HDR dual modulation (hdr): " + content.label);
    section.paragraph(front.details["display_text"].get<std::string>());
    if (summary.eval != EvalMode::none) describe_metrics(section);
    Json& data = section.data();
    data["display"] = to_json(d);
    data["content"] = {{"label", content.label}, {"frames", content.frame_count()}};
    if (content.clean.clamped > 0) data["content"]["cleaning"] = content.clean.to_json();
    data["content_mapping"] = content.mapping;
    const Json& mapping = content.mapping;
    if (mapping["applied"].get<bool>())
        section.paragraph(fmt::format("Content up to {:.0f} cd/m² mapped into the display's {:.3g}–{:.0f} cd/m² by {} before "
                                      "generation; the metrics compare against the mapped content.",
                                      mapping["content_max_nits"].get<double>(), mapping["range_nits"][0].get<double>(),
                                      mapping["range_nits"][1].get<double>(), mapping["operator"].get<std::string>()));
    if (summary.eval == EvalMode::none) section.paragraph("Not simulated or evaluated (--eval none): signals only.");
    else if (summary.eval == EvalMode::fast) section.paragraph("HDR-FLIP not computed (--eval fast).");
    const Json& accuracy = front.details["backlight_grid_accuracy"];
    if (summary.comparison) {
        section.paragraph(content.label + ": every method on the same content and display.");
        section.table(comparison_table(summary));
        std::vector<Figure> figs;
        if (front.figures.size() > 1) figs.push_back(front.figures.front());
        for (const auto& r : summary.runs)
            if (r.figures.size() > 1) figs.push_back(r.figures[1]);
        if (!figs.empty()) section.figures(std::move(figs));
        Json& cmp = data["compare"];
        cmp["content"] = content.label;
        cmp["backlight_grid_accuracy"] = accuracy;
        for (const auto& r : summary.runs) cmp["methods"][r.method] = {{"params", r.details["params"]}, {"metrics", r.metrics}};
        double best_psnr = -1;
        std::string best;
        for (const auto& r : summary.runs)
            if (r.metrics.contains("pu21_psnr") && !r.metrics["pu21_psnr"].is_null() &&
                r.metrics["pu21_psnr"].get<double>() > best_psnr)
                best_psnr = r.metrics["pu21_psnr"].get<double>(), best = r.method;
        if (!best.empty()) section.paragraph(fmt::format("Highest PU21-PSNR on this content: {} ({:.2f} dB).", best, best_psnr));
        return;
    }
    section.table(comparison_table(summary));
    section.figures(front.figures);
    section.paragraph(fmt::format("Reduced-resolution backlight vs the exact sum over LEDs at {} panel points: max error {:.3g}% "
                                  "of peak, mean relative error {:.3g}% (where B > 1% of peak).",
                                  accuracy["points"].get<int>(), 100 * accuracy["max_abs_error_of_peak"].get<double>(),
                                  100 * accuracy["mean_rel_error"].get<double>()));
    if (content.frame_count() > 1 && front.metrics.contains("led_change_mean"))
        section.paragraph(fmt::format("Video: {} frames at {} Hz; LED drive filter rise {} ms, fall {} ms; mean LED change per "
                                      "frame {:.4g} shown vs {:.4g} unfiltered.",
                                      content.frame_count(), d.temporal.frame_rate_hz, d.temporal.rise_ms, d.temporal.fall_ms,
                                      front.metrics["led_change_mean"].get<double>(),
                                      front.metrics["led_change_unfiltered_mean"].get<double>()));
    data["method"] = front.details["params"];
    data["metrics"] = front.metrics;
    data["backlight_grid_accuracy"] = accuracy;
}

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

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const int w = quick ? 240 : 960, h = quick ? 135 : 540;
    std::vector<DemoCase> cases;
    for (const std::string& scene : scene_names()) {
        DemoCase c;
        c.title = "HDR dual modulation: built-in " + scene + " scene";
        c.subdir = "hdr/" + scene;
        c.params.display = demo_display(w, h);
        c.params.scene = scene;
        c.content = load(ContentRequest{}, c.params);
        c.eval = quick ? EvalMode::fast : EvalMode::full;  // the quick demo skips HDR-FLIP, as it always did
        cases.push_back(std::move(c));
    }
    return cases;
}

}  // namespace compdisp::hdr
