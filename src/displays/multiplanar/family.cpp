#include "displays/multiplanar/family.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/quantize.h"
#include "displays/common/view_signals.h"
#include "displays/common/viewer_options.h"
#include "displays/multiplanar/evaluate.h"
#include "displays/multiplanar/generate.h"
#include "displays/multiplanar/params.h"
#include "perception/colormap.h"
#include "perception/metrics.h"
#include "render/raycaster.h"

namespace compdisp::multiplanar {

namespace fs = std::filesystem;
using namespace render;
using view::decode_signal;
using view::encode_signal;
using view::fmt_eye;
using view::preview;

namespace {

std::string facet_name(std::size_t i, std::size_t count) {
    const int digits = std::max(2, int(std::to_string(count - 1).size()));
    return fmt::format("facet{:0{}}", i, digits);
}

Json errors_json(const FacetErrors& e) {
    return {{"facet_psnr_min_db", e.psnr_min},       {"facet_psnr_mean_db", e.psnr_mean},
            {"seam_error_max_px", e.seam_max_px},    {"seam_error_rms_px", e.seam_rms_px}, {"seam_error_p95_px", e.seam_p95_px},
            {"seam_psnr_db", e.seam_psnr},           {"seam_windows", e.seam_windows},
            {"seam_windows_at_depth_discontinuities", e.seam_windows_at_discontinuities},
            {"reprojection_tiles_at_depth_discontinuities", e.reprojection_tiles_at_discontinuities},
            {"reprojection_rms_px", e.reprojection_rms_px}, {"reprojection_max_px", e.reprojection_max_px},
            {"reprojection_tiles", e.reprojection_tiles}};
}

Table errors_table(const std::vector<std::vector<std::string>>& rows) {
    return {{"method", "facet PSNR min (dB)", "facet PSNR mean (dB)", "seam error max (px)", "seam error RMS (px)",
             "seam-band PSNR (dB)", "reprojection RMS (px)", "viewer PSNR vs ideal panels (dB)"},
            rows};
}
Table timing_table(const std::vector<std::vector<std::string>>& rows) {
    return {{"generation", "wall (ms)", "GPU (ms)", "binning (ms)", "passes", "triangles drawn"}, rows};
}

}  // namespace

Scene load_content(const std::optional<fs::path>& path, const Vec3& center, double radius, SceneFit fit) {
    if (!path || path->string().rfind("builtin:", 0) == 0) {
        const std::string name = path ? path->string().substr(8) : "depths";
        Scene s = builtin_scene(name, 0.8 * radius);
        translate_scene(s, center);
        return s;
    }
    Scene s = load_scene(*path);
    if (fit == SceneFit::fit && is_model_file(*path)) fit_scene_to_volume(s, center, radius);
    return s;
}

namespace {

std::vector<std::string> metrics_row(const std::string& name, const Json& m, const std::string& prefix) {
    return {name,
            view::metric_cell(m, prefix + "facet_psnr_min_db", 4),
            view::metric_cell(m, prefix + "facet_psnr_mean_db", 4),
            view::metric_cell(m, prefix + "seam_error_max_px", 3),
            view::metric_cell(m, prefix + "seam_error_rms_px", 3),
            view::metric_cell(m, prefix + "seam_psnr_db", 4),
            view::metric_cell(m, prefix + "reprojection_rms_px", 3),
            view::metric_cell(m, prefix + "viewer_psnr_db", 4)};
}

constexpr const char* kIdeal = "ideal_panels_";
constexpr const char* kRaskar = "projective_texture_";

// The flat metrics as report.json's nested "errors": the method's, "ideal_panels", "projective_texture".
Json errors_of(const std::string& method, const Json& m) {
    Json e = Json::object();
    for (auto it = m.begin(); it != m.end(); ++it) {
        const std::string& k = it.key();
        if (k.rfind(kIdeal, 0) == 0) e["ideal_panels"][k.substr(std::string(kIdeal).size())] = it.value();
        else if (k.rfind(kRaskar, 0) == 0) e["projective_texture"][k.substr(std::string(kRaskar).size())] = it.value();
        else e[method][k] = it.value();
    }
    return e;
}

}  // namespace

Family::Params Family::parse(const ConfigNode& root) { return parse_display(root); }
std::string Family::label(const Params& p) { return method_name(p.method); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "multiplanar";
        i.summary = "view-dependent images for displays of planar facets (single-pass quilt rendering)";
        i.input = "scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room; "
                  "default: the display's \"scene\", else builtin:depths";
        i.display = "display description (JSON, \"type\": \"multiplanar\"), required";
        i.methods = {{"single_pass", "Harish & Narayanan: all facets in one pass into quilt images (default)"},
                     {"multi_pass", "one off-axis pass per facet"}};
        i.presets = preset_names();
        i.flags = viewer_flags();
        i.eval_none = true;
        return i;
    }();
    return info;
}

void Family::apply_extras(Params& p, const Json& extras) { p.viewer.apply(viewer_override(extras)); }

void Family::set_method(Params& p, const std::string& method) {
    p.method = method == "multi_pass" ? Method::multi_pass : Method::single_pass;
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    return view::each_method(p, {Method::single_pass, Method::multi_pass});
}

void Family::validate(const Params& p) {
    for (const auto& fr : viewer_frames(p)) visible_facets(p.facets, fr.eye, p.source, p.viewer.source_field);
}

Family::Content Family::load(const ContentRequest& request, const Params& d) {
    const SceneFit fit = request.options.scene_fit;
    Scene scene;
    if (request.path) scene = load_content(request.path, d.center, d.radius, fit);
    else if (d.inline_scene) scene = *d.inline_scene;
    else if (d.scene_file) scene = load_content(d.scene_file, d.center, d.radius, fit);
    else scene = load_content(std::nullopt, d.center, d.radius);
    return {std::make_shared<const Scene>(std::move(scene)), view::new_gl_context()};
}

Family::Signals Family::generate(const Content& content, const Params& d) {
    const auto frames = viewer_frames(d);
    std::vector<std::vector<bool>> lit;
    for (const auto& fr : frames) lit.push_back(visible_facets(d.facets, fr.eye, d.source, d.viewer.source_field));

    Signals s;
    s.scene = content.scene;
    s.gl = content.gl;
    const Scene& scene = *content.scene;
    WorldScene world = flatten(scene, frames.front().t);
    FacetRenderer renderer(*content.gl, d.facets, world, d.near_z, d.far_z);
    double worst_fraction = 1.0;
    int worst_diff = 0;
    for (std::size_t k = 0; k < frames.size(); ++k) {
        if (k > 0) {
            world = flatten(scene, frames[k].t);
            renderer.update_scene(world);
        }
        const Vec3& eye = frames[k].eye;
        const FrameTiming multi_t = renderer.render_multi_pass(eye, lit[k]);
        const auto multi = renderer.read_facets(lit[k]);
        std::vector<Image> multi_quilts;
        if (d.method == Method::multi_pass)
            for (std::size_t q = 0; q < renderer.layout().sizes.size(); ++q) multi_quilts.push_back(renderer.read_quilt(int(q)));
        const FrameTiming single_t = renderer.render_single_pass(eye, lit[k]);
        const auto single = renderer.read_facets(lit[k]);
        const Agreement agree = code_agreement(single, multi, d.panel_bits, 1);
        worst_fraction = std::min(worst_fraction, agree.fraction);
        worst_diff = std::max(worst_diff, agree.max_difference);
        const auto& chosen = d.method == Method::single_pass ? single : multi;
        FrameSignals fs_;
        fs_.t = frames[k].t;
        fs_.eye = eye;
        fs_.lit = lit[k];
        for (const auto& img : chosen) fs_.facets.push_back(encode_signal(img, d.panel_bits));
        for (std::size_t q = 0; q < renderer.layout().sizes.size(); ++q) {
            const Image quilt = d.method == Method::single_pass ? renderer.read_quilt(int(q)) : multi_quilts[q];
            fs_.quilts.push_back(encode_signal(quilt, d.panel_bits));
        }
        int lit_count = 0;
        for (bool b : lit[k]) lit_count += b;
        s.frame_list.push_back({{"t", frames[k].t},
                                {"eye", {eye.x(), eye.y(), eye.z()}},
                                {"lit_facets", lit_count},
                                {"single_pass", {{"wall_ms", single_t.wall_ms}, {"gpu_ms", single_t.gpu_ms}, {"binning_ms", single_t.binning_ms},
                                                 {"passes", single_t.passes}, {"triangles_drawn", single_t.triangles_drawn}}},
                                {"multi_pass", {{"wall_ms", multi_t.wall_ms}, {"gpu_ms", multi_t.gpu_ms}, {"passes", multi_t.passes},
                                                {"triangles_drawn", multi_t.triangles_drawn}}},
                                {"agreement_within_1_code", agree.fraction},
                                {"max_code_difference", agree.max_difference}});
        if (k == 0) {
            s.single_pass = single_t;
            s.multi_pass = multi_t;
        }
        s.frames.push_back(std::move(fs_));
    }
    s.agreement = {{"fraction_within_1_code", worst_fraction}, {"max_code_difference", worst_diff}, {"bits", d.panel_bits}};
    return s;
}

Family::Perceived Family::simulate(const Signals& s, const Params& d) {
    const FrameSignals& f0 = s.frames.front();
    render::GlContext& gl = *s.gl;
    Perceived q;
    q.eye = f0.eye;
    q.t = f0.t;
    q.lit = f0.lit;
    for (const auto& codes : f0.facets) q.shown.push_back(decode_signal(codes));
    q.camera = viewer_camera(d.facets, q.lit, q.eye, d.simulate.image_size);
    q.viewer = simulate_view(gl, d.facets, q.lit, q.shown, q.camera, d.simulate.supersample, &q.mask);
    const WorldScene world = flatten(*s.scene, q.t);
    const RayCaster rc(world);
    q.ground_truth = rc.render_masked_view(q.camera, q.mask, d.simulate.supersample, d.near_z);
    if (d.evaluate.raskar) {
        double mean_size = 0;
        for (const auto& f : d.facets) mean_size += std::max(f.width, f.height);
        mean_size /= double(d.facets.size());
        q.raskar = true;
        q.raskar_resolution = d.evaluate.virtual_resolution > 0 ? d.evaluate.virtual_resolution
                                                                : std::clamp(int(4 * mean_size), 64, 4096);
        const auto raskar =
            projective_texture_facets(gl, world, d.facets, q.lit, q.eye, q.raskar_resolution, d.near_z, d.far_z);
        for (const auto& img : raskar) q.raskar_shown.push_back(decode_signal(encode_signal(img, d.panel_bits)));
        q.raskar_viewer = simulate_view(gl, d.facets, q.lit, q.raskar_shown, q.camera, d.simulate.supersample);
    }
    // Third person: the physical display with its images, from beside and above.
    q.third_person_eye =
        d.simulate.third_person_eye.value_or(d.center + Vec3(-3.0 * d.radius, 2.5 * d.radius, 3.0 * d.radius));
    PinholeCamera cam3;
    cam3.eye = q.third_person_eye;
    cam3.target = d.center;
    cam3.fovy_radians = 2 * std::atan(1.3 * d.radius / std::max((q.third_person_eye - d.center).norm(), 1e-9));
    cam3.width = cam3.height = d.simulate.image_size;
    cam3.near_z = 0.001;
    cam3.far_z = 1000;
    q.third_person = simulate_view(gl, d.facets, q.lit, q.shown, cam3, d.simulate.supersample);
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& d, EvalMode mode) {
    Metrics m = Json::object();
    m["viewer_psnr_vs_scene_db"] = masked_psnr(q.ground_truth, q.viewer, q.mask);
    if (q.raskar) m[std::string(kRaskar) + "viewer_psnr_vs_scene_db"] = masked_psnr(q.ground_truth, q.raskar_viewer, q.mask);
    if (mode == EvalMode::fast) return m;
    // The ground truth: the ray caster through every facet pixel.
    const WorldScene world = flatten(*content.scene, q.t);
    const RayCaster rc(world);
    const auto truth = ray_cast_facets(rc, d.facets, q.lit, q.eye, d.near_z);
    const auto truth_depth = ray_cast_facet_depths(rc, d.facets, q.lit, q.eye, d.near_z);
    const FacetErrors err = compare_facets(d.facets, q.lit, q.shown, truth, d.evaluate.seam_band, &truth_depth);
    // Two references for what the eye sees: the scene itself (includes the
    // panels' finite resolution), and ideal panels (ray-cast facet images at the
    // same resolution), which isolates the error of the generation method.
    std::vector<Image> truth_shown;
    for (const auto& img : truth) truth_shown.push_back(decode_signal(encode_signal(img, d.panel_bits)));
    const Image seen_ideal = simulate_view(*content.gl, d.facets, q.lit, truth_shown, q.camera, d.simulate.supersample);
    const Json method_errors = errors_json(err);
    for (const auto& el : method_errors.items()) m[el.key()] = el.value();
    m["viewer_psnr_db"] = masked_psnr(seen_ideal, q.viewer, q.mask);
    m[std::string(kIdeal) + "viewer_psnr_vs_scene_db"] = masked_psnr(q.ground_truth, seen_ideal, q.mask);
    if (q.raskar) {
        const FacetErrors re = compare_facets(d.facets, q.lit, q.raskar_shown, truth, d.evaluate.seam_band, &truth_depth);
        const Json raskar_errors = errors_json(re);
        for (const auto& el : raskar_errors.items()) m[std::string(kRaskar) + el.key()] = el.value();
        m[std::string(kRaskar) + "viewer_psnr_db"] = masked_psnr(seen_ideal, q.raskar_viewer, q.mask);
        m[std::string(kRaskar) + "virtual_resolution"] = q.raskar_resolution;
    }
    return m;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    const bool track = s.frames.size() != 1;
    for (std::size_t k = 0; k < s.frames.size(); ++k) {
        const FrameSignals& fr = s.frames[k];
        const std::string dir = track ? fmt::format("frame{:04}/", k) : std::string();
        for (std::size_t f = 0; f < fr.facets.size(); ++f)
            write_png(files.signal(dir + facet_name(f, fr.facets.size()) + ".png"), fr.facets[f]);
        for (std::size_t i = 0; i < fr.quilts.size(); ++i) {
            const fs::path file = files.signal(dir + fmt::format("quilt{}.png", i));
            write_png(file, fr.quilts[i]);
            if (!q && k == 0 && i == 0) figs.push_back({files.relative(file), "quilt image 0 (" + label(p) + ")"});
        }
    }
    if (!q) return figs;
    write_exr(files.perceived("viewer.exr"), q->viewer);
    const fs::path viewer = files.perceived("viewer.png"), truth = files.perceived("ground_truth.png");
    write_png(viewer, preview(q->viewer));
    write_png(truth, preview(q->ground_truth));
    figs.push_back({files.relative(viewer), "seen from the eye " + fmt_eye(q->eye) + " (" + label(p) + ")"});
    figs.push_back({files.relative(truth), "ground truth: the scene ray-cast from the eye"});
    if (q->raskar) {
        const fs::path f = files.perceived("viewer_projective_texture.png");
        write_png(f, preview(q->raskar_viewer));
        figs.push_back({files.relative(f), fmt::format("baseline: projective texture mapping from a {} px virtual plane",
                                                       q->raskar_resolution)});
    }
    const fs::path third = files.perceived("third_person.png");
    write_png(third, preview(q->third_person));
    figs.push_back({files.relative(third), "third person: the facets' images from " + fmt_eye(q->third_person_eye)});
    return figs;
}

Json Family::details(const Signals& s, const Params& p) {
    Json d = Json::object();
    d["frames"] = s.frame_list;
    d["agreement"] = s.agreement;
    d["facets"] = p.facets.size();
    d["triangles"] = s.scene->triangle_count();
    d["renderer"] = s.gl->info().renderer;
    d["timing_rows"] = Json::array(
        {Json::array({"single pass", format_number(s.single_pass.wall_ms, 4), format_number(s.single_pass.gpu_ms, 4),
                      format_number(s.single_pass.binning_ms, 3), std::to_string(s.single_pass.passes),
                      std::to_string(s.single_pass.triangles_drawn)}),
         Json::array({"one pass per facet", format_number(s.multi_pass.wall_ms, 4), format_number(s.multi_pass.gpu_ms, 4),
                      "-", std::to_string(s.multi_pass.passes), std::to_string(s.multi_pass.triangles_drawn)})});
    return d;
}

namespace {

// The error rows of one run: the method, and the baseline when it was evaluated.
void add_rows(const MethodRun& r, const std::string& prefix, std::vector<std::vector<std::string>>& rows) {
    auto row = metrics_row(r.method, r.metrics, "");
    row[0] = prefix + row[0];
    rows.push_back(row);
    if (r.metrics.contains(std::string(kRaskar) + "viewer_psnr_vs_scene_db")) {
        const std::string res = r.metrics.contains(std::string(kRaskar) + "virtual_resolution")
                                    ? fmt::format(" ({} px plane)", r.metrics[std::string(kRaskar) + "virtual_resolution"].get<int>())
                                    : std::string();
        auto b = metrics_row("projective texture" + res, r.metrics, kRaskar);
        b[0] = prefix + b[0];
        rows.push_back(b);
    }
}

std::vector<std::vector<std::string>> timing_rows(const Json& details) {
    std::vector<std::vector<std::string>> rows;
    for (const auto& r : details["timing_rows"]) rows.push_back(r.get<std::vector<std::string>>());
    return rows;
}

// report.json's data of one run, as before the port: frames, agreement, errors, facets, triangles, renderer.
Json run_data(const MethodRun& r) {
    Json data = Json::object();
    data["frames"] = r.details["frames"];
    data["agreement"] = r.details["agreement"];
    if (!r.metrics.empty()) data["errors"] = errors_of(r.method, r.metrics);
    data["facets"] = r.details["facets"];
    data["triangles"] = r.details["triangles"];
    data["renderer"] = r.details["renderer"];
    return data;
}

std::string eval_note(EvalMode eval) {
    if (eval == EvalMode::none) return "Not simulated nor evaluated (--eval none): signals only.";
    if (eval == EvalMode::fast)
        return "--eval fast: the per-facet ray-cast ground truth is skipped, and with it facet PSNR, seam and "
               "reprojection error and the PSNR against ideal panels; the viewer PSNR against the scene remains.";
    return "";
}

}  // namespace

void Family::report(const Params& d, const Content& content, const RunSummary& summary, ReportSection& section) {
    const Scene& scene = *content.scene;
    if (section.title() == "multiplanar")
        section.set_title(fmt::format("Multi-planar display: {} ({} facets), scene {}",
                                      d.preset.empty() ? "custom" : d.preset, d.facets.size(), scene.name));
    const MethodRun& first = summary.runs.front();
    const Json& agreement = first.details["agreement"];
    const std::string renderer = first.details["renderer"].get<std::string>();
    if (!summary.comparison) {
        section.paragraph(fmt::format(
            "{} facets, {} triangles; signals by the {} method ({}-bit sRGB PNG per facet, quilt images beside them). "
            "Single pass vs one pass per facet: {:.4f}% of pixels within 1 code value (largest difference {}). "
            "Renderer: {}.",
            d.facets.size(), scene.triangle_count(), method_name(d.method), d.panel_bits,
            100 * agreement["fraction_within_1_code"].get<double>(), agreement["max_code_difference"].get<int>(),
            renderer));
    } else {
        section.paragraph(fmt::format("{} facets, {} triangles: both methods on the same display and scene ({}-bit "
                                      "sRGB PNG per facet). Renderer: {}.",
                                      d.facets.size(), scene.triangle_count(), d.panel_bits, renderer));
    }
    if (const std::string note = eval_note(summary.eval); !note.empty()) section.paragraph(note);
    std::vector<std::vector<std::string>> rows;
    if (summary.eval != EvalMode::none)
        for (const auto& r : summary.runs) add_rows(r, "", rows);
    if (!rows.empty()) section.table(errors_table(rows));
    section.table(timing_table(timing_rows(first.details)));
    std::vector<Figure> figs;
    for (const auto& r : summary.runs) figs.insert(figs.end(), r.figures.begin(), r.figures.end());
    section.figures(figs);
    Json& data = section.data();
    if (!summary.comparison) {
        const Json run = run_data(first);
        for (const auto& el : run.items()) data[el.key()] = el.value();
        return;
    }
    for (const auto& r : summary.runs) data["compare"]["methods"][r.method] = run_data(r);
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const std::shared_ptr<render::GlContext> gl = view::new_gl_context();
    const int pixels = quick ? 48 : 160;
    const std::vector<Vec3> eyes = {{0.15, 0.25, 0.9}, {-0.6, 0.35, 0.6}, {0.5, 0.6, 0.5}};
    std::vector<DemoCase> cases;
    for (std::size_t i = 0; i < eyes.size(); ++i) {
        const Config cfg = Config::parse(
            fmt::format(R"({{"type": "multiplanar", "preset": "cube", "size": 0.3, "facet_pixels": {},
                "viewer": {{"eye": [{}, {}, {}]}}, "simulate": {{"image_size": {}}}}})",
                        pixels, eyes[i].x(), eyes[i].y(), eyes[i].z(), quick ? 96 : 256),
            "built-in cube display");
        DemoCase c;
        c.params = parse_display(cfg.root());
        c.params.scene = nullptr;  // the Config is local: nothing may point into it
        c.params.scene_node.reset();
        c.title = fmt::format("Multi-planar displays: a cube seen from eye {} {}", i, fmt_eye(eyes[i]));
        c.subdir = fmt::format("multiplanar/eye{}", i);
        c.content = {std::make_shared<const Scene>(load_content(std::nullopt, c.params.center, c.params.radius)), gl};
        c.compare_all = false;
        cases.push_back(std::move(c));
    }
    return cases;
}

}  // namespace compdisp::multiplanar
