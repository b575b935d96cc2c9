#include "displays/filmic/family.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "displays/filmic/grade.h"
#include "displays/filmic/lens.h"
#include "displays/filmic/motion_blur.h"
#include "perception/flip.h"
#include "perception/metrics.h"

namespace compdisp::filmic {

namespace fs = std::filesystem;

namespace {

// Lens samples of the accumulation reference by evaluation mode (content.reference_samples overrides).
int reference_samples(const FilmicParams& p, EvalMode mode) {
    if (p.content.reference_samples > 0) return p.content.reference_samples;
    return mode == EvalMode::full ? 128 : 48;
}

// Sub-frames of the temporal motion-blur reference by evaluation mode (content.reference_subframes overrides).
int reference_subframes(const FilmicParams& p, EvalMode mode) {
    if (p.content.reference_subframes > 0) return p.content.reference_subframes;
    return mode == EvalMode::full ? 32 : 16;
}

double sum_of(const Image& img) {
    return parallel_sum(img.value_count(), [&](std::size_t i) { return double(img.data()[i]); });
}

// Pixels whose reference |CoC| lies in [lo, hi).
Image coc_mask(const Image& depth, const CameraParams& cam, double lo, double hi, std::size_t* count) {
    const Image coc = coc_map(depth, cam);
    Image mask(coc.width(), coc.height(), 1);
    std::size_t n = 0;
    for (std::size_t i = 0; i < coc.value_count(); ++i) {
        const double r = std::fabs(coc.data()[i]);
        const bool in = r >= lo && r < hi;
        mask.data()[i] = in ? 1.0f : 0.0f;
        n += in;
    }
    if (count) *count = n;
    return mask;
}

// A scene-linear stage as an 8-bit preview through the metric view; display-referred ones as they are encoded.
Image stage_preview(const StageImage& s, const std::string& transfer) {
    if (!s.display_referred) return metric_view(s.image);
    Image out(s.image.width(), s.image.height(), 3);
    for (std::size_t i = 0; i < out.value_count(); ++i) out.data()[i] = encode_output(s.image.data()[i], transfer);
    return out;
}

std::string cell(const Metrics& m, const std::string& key, int digits = 4) {
    return m.contains(key) ? format_number(m[key].get<double>(), digits) : "–";
}

}  // namespace

Image metric_view(const Image& linear) {
    Image out(linear.width(), linear.height(), 3, 0.0f, Encoding::srgb);
    const float* s = linear.data();
    float* d = out.data();
    parallel_for_chunks(0, std::int64_t(out.value_count()), 1 << 14, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t i = b; i < e; ++i) {
            const float x = std::max(s[i], 0.0f);
            d[i] = linear_to_srgb(x / (1.0f + x));
        }
    });
    return out;
}

const std::vector<CocBin>& coc_bins() {
    static const std::vector<CocBin> bins = {
        {"coc_0_1", 0, 1}, {"coc_1_4", 1, 4}, {"coc_4_12", 4, 12}, {"coc_12_up", 12, 1e30}};
    return bins;
}

Family::Params Family::parse(const ConfigNode& root) { return parse_look(root); }
void Family::validate(const Params& p) { filmic::validate(p); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "filmic";
        i.summary = "a real-time filmic post-processing stack (Farouk 2013): depth of field, lens, flare, grading, grain";
        i.input = "scene-linear EXR with RGB + depth (Blender/Nuke channel names, docs/filmic.md); default: the "
                  "built-in street scene ray cast with depth";
        i.display = "look description (JSON, \"type\": \"filmic\", \"look\": film_35mm | game_default | none); "
                    "default: film_35mm";
        i.default_display = R"({"type": "filmic"})";
        i.methods = {{"gather", "depth of field by gathering with per-sample rejection by CoC and depth (default)"},
                     {"gaussian", "naive baseline: a Gaussian blur by each pixel's CoC, no rejection"},
                     {"pinhole", "no depth of field (everything in focus)"}};
        i.presets = look_names();
        i.flags = {{"--look", "A look preset: film_35mm, game_default, none (shorthand for --set /look=NAME)", "/look"},
                   {"--f-number", "The lens's f-number (shorthand for --set /camera/f_number=N)", "/camera/f_number"},
                   {"--focus", "Focus distance in metres (shorthand for --set /camera/focus_distance_m=M)",
                    "/camera/focus_distance_m"}};
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) {
    const auto names = dof_method_names();
    p.dof.method = DofMethod(std::find(names.begin(), names.end(), canonical_name(method)) - names.begin());
    p.dof.enabled = true;
}

std::string Family::label(const Params& p) {
    return p.dof.enabled ? dof_method_name(p.dof.method) : dof_method_name(DofMethod::pinhole);
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    std::vector<Params> set;
    for (DofMethod m : {DofMethod::gather, DofMethod::gaussian, DofMethod::pinhole}) {
        Params v = p;
        v.dof.enabled = true;
        v.dof.method = m;
        set.push_back(std::move(v));
    }
    return set;
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    if (!request.path) return builtin_content(p, p.content.scene == "night_street");
    return load_content_file(*request.path, p);
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    return {run_pipeline(content.color, content.depth, content.motion, p, p.output.stage_images)};
}

Family::Perceived Family::simulate(const Signals& s, const Params& p) {
    // The display: each code decoded by its transfer and shown between black and peak.
    const CodeImage& codes = s.result.codes;
    std::vector<float> nits(std::size_t(codes.max_code()) + 1);
    for (std::size_t c = 0; c < nits.size(); ++c)
        nits[c] = float(p.output.black_nits + (p.output.peak_nits - p.output.black_nits) *
                                                  decode_output(float(c) / float(codes.max_code()), p.output.transfer));
    Perceived q{Image(codes.width(), codes.height(), 3), s.result.optical};
    q.appearance.set_nits_per_unit(1.0f);
    for (std::size_t i = 0; i < q.appearance.value_count(); ++i) q.appearance.data()[i] = nits[codes.data()[i]];
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode) {
    Metrics m = Json::object();
    // Motion blur against temporal supersampling of the built-in camera truck:
    // the stage on its own (on the pinhole frame, as the reference has no depth
    // of field), beside the no-blur baseline (the frame as it is).
    if (p.motion.enabled && content.scene && !content.motion.empty()) {
        const int n = reference_subframes(p, mode);
        const double extent = shutter_extent(p.motion, p.content.fps);
        const Image ref = metric_view(content.motion_reference(p.camera, p.content.truck_m_per_frame, extent, n));
        const Image blurred = motion_blur(content.color, content.depth, content.motion, p.content.fps, p.motion);
        m["motion_psnr_db"] = psnr(ref, metric_view(blurred), 1.0);
        m["motion_psnr_db_none"] = psnr(ref, metric_view(content.color), 1.0);
        m["reference_subframes"] = n;
    }
    // The stack moves light, it should not make or lose much: the lens image against the input.
    m["dof_energy_ratio"] = sum_of(q.optical) / std::max(sum_of(content.color), 1e-30);
    if (!content.scene) return m;  // no ground truth for a file's depth of field
    const int n = reference_samples(p, mode);
    const Image& reference = content.reference(p.camera, p.dof, n);
    // Occlusion by a blurred foreground changes what light reaches the lens: the
    // reference's own ratio is the one to match.
    m["reference_energy_ratio"] = sum_of(reference) / std::max(sum_of(content.color), 1e-30);
    const Image ref = metric_view(reference);
    const Image test = metric_view(q.optical);
    m["dof_psnr_db"] = psnr(ref, test, 1.0);
    for (const CocBin& b : coc_bins()) {
        std::size_t count = 0;
        const Image mask = coc_mask(content.depth, p.camera, b.lo, b.hi, &count);
        if (count) m[std::string("dof_psnr_db_") + b.key] = masked_psnr(ref, test, mask);
    }
    if (mode == EvalMode::full) m["dof_flip"] = flip(ref, test).mean;
    m["reference_lens_samples"] = n;
    return m;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    const fs::path out = files.signal("filmic.png");
    write_png(out, s.result.codes);
    std::vector<Figure> figs{{files.relative(out), "signals/filmic.png: the encoded output"}};
    int k = 0;
    for (const StageImage& st : s.result.stages) {
        const fs::path f = files.signal(fmt::format("stages/{:02d}_{}.png", k++, st.name));
        write_png(f, stage_preview(st, p.output.transfer), 8);
        figs.push_back({files.relative(f), "after " + st.name});
    }
    if (q) {
        write_exr(files.perceived("optical.exr"), q->optical);
        write_exr(files.perceived("appearance.exr"), q->appearance);
    }
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    Json d = Json::object();
    d["timing_ms"] = s.result.timing_ms;
    double total = 0;
    for (const auto& [k, v] : s.result.timing_ms.items()) total += v.get<double>();
    d["timing_ms"]["total"] = total;
    d["dof"] = {{"max_coc_px", s.result.dof.max_coc_px}, {"mean_coc_px", s.result.dof.mean_coc_px},
                {"capped_fraction", s.result.dof.capped_fraction}};
    d["flare"] = {{"bright_energy", s.result.flare.bright_energy}};
    if (p.motion.enabled)
        d["motion"] = {{"exposure_s", exposure_seconds(p.motion)},
                       {"shutter_extent_frames", shutter_extent(p.motion, p.content.fps)},
                       {"max_blur_px", s.result.motion.max_blur_px}, {"mean_blur_px", s.result.motion.mean_blur_px},
                       {"clamped_fraction", s.result.motion.clamped_fraction}};
    const int w = s.result.codes.width();
    d["lens"] = {{"coc_at_infinity_px", coc_radius_px(p.camera, 1e9, w)},
                 {"horizontal_fov_deg", horizontal_fov_rad(p.camera) * 180.0 / M_PI},
                 {"image_distance_mm", image_distance_mm(p.camera)}};
    return d;
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const auto own_it = std::find_if(summary.runs.begin(), summary.runs.end(),
                                     [&](const MethodRun& r) { return r.method == label(p); });
    const MethodRun& own = own_it == summary.runs.end() ? summary.runs.front() : *own_it;
    if (section.title() == "filmic") section.set_title("Filmic look " + p.look + " on " + content.label);
    const Json& lens = own.details["lens"];
    section.paragraph(fmt::format(
        "Lens: {} mm at f/{} focused at {} m on a {} mm wide sensor: horizontal field of view {:.1f}°, CoC radius "
        "{:.1f} px at infinity (largest in the frame {:.1f} px, capped at {} px). Depth of field: {} ({} samples, {} "
        "blades). Buffers: {}.",
        p.camera.focal_length_mm, p.camera.f_number, p.camera.focus_distance_m, p.camera.sensor_width_mm,
        lens["horizontal_fov_deg"].get<double>(), std::fabs(lens["coc_at_infinity_px"].get<double>()),
        own.details["dof"]["max_coc_px"].get<double>(), p.dof.max_coc_px, label(p), p.dof.samples, p.dof.blades,
        p.half_buffers ? "fp16 between stages" : "float"));
    if (p.motion.enabled && own.details.contains("motion")) {
        const Json& mb = own.details["motion"];
        section.paragraph(fmt::format(
            "Shutter: {} fps, {}° (open 1/{:.0f} s, {:.3f} of a {} fps content frame). Motion blur (McGuire et al. "
            "2012): {} samples, tiles of K = {} px; longest blur {:.1f} px, mean {:.2f} px.",
            p.motion.fps, p.motion.shutter_angle_deg, 1.0 / mb["exposure_s"].get<double>(),
            mb["shutter_extent_frames"].get<double>(), p.content.fps, p.motion.samples, p.motion.max_blur_px,
            mb["max_blur_px"].get<double>(), mb["mean_blur_px"].get<double>()));
    } else {
        section.paragraph("Motion blur: off.");
    }
    std::string stages;
    for (const auto& [k, v] : own.details["timing_ms"].items())
        stages += fmt::format("{}{} {:.1f} ms", stages.empty() ? "" : ", ", k, v.get<double>());
    section.paragraph("Stage times: " + stages + fmt::format(" ({} threads).", thread_count()));
    if (!content.scene)
        section.paragraph("File input: no ground truth for the depth of field (the accumulation reference needs the "
                          "built-in scene).");
    if (!summary.comparison) section.figures(own.figures);
    Table t;
    t.header = {"depth of field", "PSNR (dB)"};
    for (const CocBin& b : coc_bins()) t.header.push_back(fmt::format("PSNR |CoC| {}–{} px", b.lo, b.hi > 1e29 ? "∞" : fmt::format("{}", b.hi)));
    t.header.insert(t.header.end(), {"FLIP", "energy ratio", "time (ms)"});
    for (const auto& r : summary.runs) {
        std::vector<std::string> row{r.method, cell(r.metrics, "dof_psnr_db")};
        for (const CocBin& b : coc_bins()) row.push_back(cell(r.metrics, std::string("dof_psnr_db_") + b.key));
        row.push_back(cell(r.metrics, "dof_flip"));
        row.push_back(cell(r.metrics, "dof_energy_ratio", 5));
        row.push_back(format_number(r.details["timing_ms"]["total"].get<double>(), 3));
        t.rows.push_back(std::move(row));
    }
    section.table(std::move(t));
    if (own.metrics.contains("motion_psnr_db")) {
        Table mt;
        mt.header = {"motion blur", "PSNR (dB) against temporal supersampling"};
        mt.rows.push_back({"McGuire 2012 reconstruction", cell(own.metrics, "motion_psnr_db")});
        mt.rows.push_back({"none (the frame as rendered)", cell(own.metrics, "motion_psnr_db_none")});
        section.table(std::move(mt));
        section.paragraph(fmt::format("The temporal reference: the scene ray cast at {} sub-frame camera positions "
                                      "across the open shutter, averaged; the stage runs on the pinhole frame with its "
                                      "exact depth and motion vectors.",
                                      own.metrics["reference_subframes"].get<int>()));
    }
    if (summary.comparison) {
        std::vector<Figure> figs;
        for (const auto& r : summary.runs)
            if (!r.figures.empty()) figs.push_back({r.figures.front().file, r.method});
        section.figures(figs);
    }
    Json& data = section.data();
    data["content"] = {{"label", content.label}, {"width", content.color.width()}, {"height", content.color.height()},
                       {"has_depth", !content.depth.empty()}, {"has_motion", !content.motion.empty()}};
    data["look"] = to_json(p);
    data["metrics"] = own.metrics;
    data["details"] = own.details;
    if (summary.comparison) {
        Json cmp = Json::object();
        for (const auto& r : summary.runs) cmp[r.method] = {{"metrics", r.metrics}, {"timing_ms", r.details["timing_ms"]}};
        data["comparison"] = cmp;
    }
    data["metrics_note"] =
        "depth of field against the accumulation reference (the scene ray cast through reference_lens_samples points "
        "of the aperture, averaged), both seen through x/(1+x) and sRGB: PSNR over all pixels and per |CoC| bin of the "
        "pinhole depth, FLIP (full); dof_energy_ratio = Σ lens image / Σ input; motion_psnr_db (McGuire) and "
        "motion_psnr_db_none (no blur) against the temporal reference (reference_subframes renderings across the "
        "shutter), same view";
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    struct Spec {
        const char* title;
        const char* subdir;
        const char* look;
        CameraParams cam;
        bool night;
        double truck_m = 0.05;  // the camera's sideways motion per 24 fps frame
    };
    std::vector<Spec> specs = {{"35 mm film look: 50 mm f/2.8 focused at 4 m", "filmic/film_35mm", "film_35mm",
                                {50, 2.8, 4.0, 36}, false}};
    if (!quick) {
        specs.push_back({"Shallow-focus portrait: 85 mm f/1.4 at 2.6 m", "filmic/portrait", "film_35mm",
                         {85, 1.4, 2.6, 36}, false});
        specs.push_back({"Game default: 35 mm f/4", "filmic/game_default", "game_default", {35, 4.0, 5.0, 36}, false});
        specs.push_back({"Night street with strong flares", "filmic/night", "game_default", {35, 2.0, 6.5, 36}, true});
        specs.push_back({"Motion blur: the camera trucking 0.08 m per frame, 24 fps, 180° shutter", "filmic/motion_24fps",
                         "film_35mm", {35, 5.6, 4.0, 36}, false, 0.08});
    }
    std::vector<DemoCase> cases;
    for (const Spec& s : specs) {
        DemoCase c;
        c.title = s.title;
        c.subdir = s.subdir;
        c.params = look_preset(s.look);
        c.params.source = std::string("built-in demo ") + s.subdir;
        c.params.camera = s.cam;
        c.params.output.stage_images = true;
        c.params.content.width = quick ? 192 : 640;
        c.params.content.height = quick ? 108 : 360;
        c.params.content.truck_m_per_frame = s.truck_m;
        if (s.night) {
            c.params.flare.streaks = 0.06;
            c.params.flare.ghosts = 0.01;
            c.params.flare.halo = 0.005;
            c.params.grade.exposure_ev = 1.5;
        }
        c.content = builtin_content(c.params, s.night);
        c.eval = quick ? EvalMode::fast : EvalMode::full;
        cases.push_back(std::move(c));
    }
    return cases;
}

}  // namespace compdisp::filmic
