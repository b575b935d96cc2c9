#include "displays/curved/family.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/quantize.h"
#include "displays/common/view_signals.h"
#include "displays/common/viewer_options.h"
#include "displays/curved/generate.h"
#include "displays/curved/simulate.h"
#include "perception/metrics.h"
#include "render/context.h"
#include "render/raycaster.h"

namespace compdisp::curved {

namespace fs = std::filesystem;
using namespace render;
using view::decode_signal;
using view::encode_signal;
using view::fmt_eye;
using view::preview;

namespace {

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

std::string display_label(const CurvedDisplay& d) {
    return fmt::format("{} seen from {}, {} mapping, {}x{} base texture", surface_name(d.surface->kind()),
                       d.side == ViewSide::inside ? "inside" : "outside", mapping_name(d.mapping), d.texture_width,
                       d.texture_height);
}

Table errors_table(const std::vector<std::vector<std::string>>& rows) {
    return {{"method", "base texture PSNR vs ray cast (dB)", "edge deviation max (px)", "edge deviation RMS (px)", "patches",
             "triangles after tessellation", "viewer PSNR vs ideal display (dB)"},
            rows};
}
Table timing_table(const std::vector<std::vector<std::string>>& rows) {
    return {{"generation", "CPU pre-pass (ms)", "GPU (ms)", "wall (ms)"}, rows};
}

// The radius of the largest ball around the surface's centre inside it.
double inner_radius(const ParametricSurface& s) {
    double inner = s.bounding_radius();
    if (auto* c = dynamic_cast<const CylinderSurface*>(&s)) inner = std::min(c->radius(), c->height() / 2);
    if (auto* t = dynamic_cast<const TorusPatchSurface*>(&s)) inner = t->ring_radius() - t->tube_radius();
    return inner;
}
}  // namespace

Scene load_user_scene(const CurvedDisplay& d, const fs::path& path, SceneFit fit) {
    Scene scene = load_scene(path);
    if (fit == SceneFit::fit && d.side == ViewSide::outside && is_model_file(path))
        fit_scene_to_volume(scene, d.surface->center(), inner_radius(*d.surface), 0.95);
    return scene;
}

Scene default_scene(const CurvedDisplay& d, const std::optional<std::string>& builtin) {
    const ParametricSurface& s = *d.surface;
    const double inner = inner_radius(s);
    const std::string name = builtin.value_or(d.side == ViewSide::inside ? "checker_room" : "depths");
    // Outside: the scene fits inside the display (its corners within 0.95 of the inner radius);
    // inside: a room around the viewer, beyond the surface.
    Scene scene = builtin_scene(name, d.side == ViewSide::inside ? 2.0 * s.bounding_radius() : 0.55 * inner);
    translate_scene(scene, s.center());
    return scene;
}

Family::Params Family::parse(const ConfigNode& root) { return parse_display(root); }
std::string Family::label(const Params& p) { return method_name(p.method); }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "curved";
        i.summary = "view-dependent base textures for curved displays (per-vertex ray casting + tessellation)";
        i.input = "scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room; "
                  "default: the display's \"scene\", else a built-in one sized to the display";
        i.display = "display description (JSON, \"type\": \"curved\"), required";
        i.methods = {{"tessellation", "Harish & Narayanan 2011: per-vertex ray casting with tessellation shaders (default)"},
                     {"ray_cast", "per-texel ray casting on the CPU (the reference, as a method)"}};
        i.flags = viewer_flags();
        i.eval_none = true;
        return i;
    }();
    return info;
}

void Family::apply_extras(Params& p, const Json& extras) { p.viewer.apply(viewer_override(extras)); }

void Family::set_method(Params& p, const std::string& method) {
    p.method = method == "ray_cast" ? Method::ray_cast : Method::tessellation;
}

std::vector<Family::Params> Family::comparison(const Params& p) {
    return view::each_method(p, {Method::tessellation, Method::ray_cast});
}

void Family::validate(const Params& p) { (void)viewer_frames(p); }

Family::Content Family::load(const ContentRequest& request, const Params& d) {
    const SceneFit fit = request.options.scene_fit;
    const auto& path = request.path;
    Scene scene;
    if (path && path->string().rfind("builtin:", 0) == 0) scene = default_scene(d, path->string().substr(8));
    else if (path) scene = load_user_scene(d, *path, fit);
    else if (d.inline_scene) scene = *d.inline_scene;
    else if (d.scene_file) scene = load_user_scene(d, *d.scene_file, fit);
    else scene = default_scene(d);
    return {std::make_shared<const Scene>(std::move(scene)), view::new_gl_context()};
}

Family::Signals Family::generate(const Content& content, const Params& d) {
    const auto frames = viewer_frames(d);  // checks every eye before anything is rendered
    const Scene& scene = *content.scene;
    Signals s;
    s.scene = content.scene;
    s.gl = content.gl;
    auto first = std::make_shared<FirstFrame>();
    WorldScene world = flatten(scene, frames.front().t);
    TessellationGenerator generator(*content.gl, world, d);  // keeps a reference to `world`
    for (std::size_t k = 0; k < frames.size(); ++k) {
        if (k > 0) world = flatten(scene, frames[k].t);
        const Vec3& eye = frames[k].eye;
        Image texture;
        PatchList patches;
        const auto stats = generator.render(eye, d.threshold_px, d.max_level, &texture, &patches);
        double ray_ms = 0;
        if (d.method == Method::ray_cast) {
            const auto t0 = std::chrono::steady_clock::now();
            const RayCaster rc(world);
            texture = ray_cast_base_texture(rc, d, eye);
            ray_ms = ms_since(t0);
        }
        s.textures.push_back(encode_signal(texture, d.panel_bits));
        Json fr = {{"t", frames[k].t},
                   {"eye", {eye.x(), eye.y(), eye.z()}},
                   {"tessellation", {{"prepass_ms", stats.prepass_ms}, {"gpu_ms", stats.gpu_ms}, {"wall_ms", stats.wall_ms},
                                     {"readback_ms", stats.readback_ms}, {"patches", stats.patches},
                                     {"triangles_after_tessellation", stats.primitives_generated}}}};
        if (d.method == Method::ray_cast) fr["ray_cast_ms"] = ray_ms;
        s.frame_list.push_back(fr);
        if (k == 0) {
            first->t = frames[k].t;
            first->eye = eye;
            first->method = texture;
            first->patches = std::move(patches);
            first->stats = stats;
        }
    }
    // The first frame again: the tessellation's texture (when the method is
    // ray_cast) and the untessellated baseline (level 1).
    world = flatten(scene, frames.front().t);
    first->tessellated = first->method;
    if (d.method == Method::ray_cast) generator.render(first->eye, d.threshold_px, d.max_level, &first->tessellated);
    first->flat_stats = generator.render(first->eye, d.threshold_px, 1, &first->untessellated, &first->flat_patches, 64);
    s.first = std::move(first);
    return s;
}

Family::Perceived Family::simulate(const Signals& s, const Params& d) {
    Perceived q;
    q.first = s.first;
    const FirstFrame& f = *s.first;
    const WorldScene world = flatten(*s.scene, f.t);
    const RayCaster rc(world);
    const auto t0 = std::chrono::steady_clock::now();
    q.reference = ray_cast_base_texture(rc, d, f.eye);
    q.ray_cast_ms = ms_since(t0);
    q.shown = decode_signal(s.textures.front());
    // What the eye sees of the display, and the scene itself through the same pixels.
    q.camera = viewer_camera(d, f.eye, world, d.simulate_size);
    q.viewer = simulate_view(*s.gl, d, q.shown, q.camera, d.supersample, &q.mask);
    q.ground_truth = rc.render_masked_view(q.camera, q.mask, d.supersample, d.near_z);
    const PinholeCamera cam3 = third_person_camera(d, d.simulate_size);
    q.third_person_eye = cam3.eye;
    q.third_person = simulate_view(*s.gl, d, q.shown, cam3, d.supersample);
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& d, EvalMode mode) {
    const FirstFrame& f = *q.first;
    const Image mask = visibility_mask(d, f.eye);
    Metrics m = Json::object();
    std::size_t visible = 0;
    for (float v : mask.values()) visible += v > 0.5f;
    m["visible_texels"] = visible;
    m["base_texture_psnr_db"] = masked_psnr(q.reference, f.tessellated, mask);
    m["base_texture_psnr_untessellated_db"] = masked_psnr(q.reference, f.untessellated, mask);
    m["viewer_psnr_vs_scene_db"] = masked_psnr(q.ground_truth, q.viewer, q.mask);
    m["ray_cast_ms"] = q.ray_cast_ms;
    if (mode == EvalMode::fast) return m;
    const Projector proj(d, f.eye);
    const EdgeDeviation dev = measure_edge_deviation(f.patches, proj, d.threshold_px, d.max_level);
    const EdgeDeviation flat_dev = measure_edge_deviation(f.flat_patches, proj, d.threshold_px, 1);
    const Image seen_ideal =
        simulate_view(*content.gl, d, decode_signal(encode_signal(q.reference, d.panel_bits)), q.camera, d.supersample);
    m["edge_deviation_max_px"] = dev.max_px;
    m["edge_deviation_rms_px"] = dev.rms_px;
    m["edge_deviation_untessellated_max_px"] = flat_dev.max_px;
    m["edge_deviation_untessellated_rms_px"] = flat_dev.rms_px;
    m["edges_measured"] = dev.edges;
    m["mean_edge_level"] = dev.mean_level;
    m["viewer_psnr_db"] = masked_psnr(seen_ideal, q.viewer, q.mask);
    m["viewer_psnr_ideal_vs_scene_db"] = masked_psnr(q.ground_truth, seen_ideal, q.mask);
    return m;
}

std::vector<Figure> Family::write(const Signals& s, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    const bool track = s.textures.size() != 1;
    for (std::size_t k = 0; k < s.textures.size(); ++k) {
        const fs::path file = files.signal(track ? fmt::format("frame{:05}/base_texture.png", k) : "base_texture.png");
        write_png(file, s.textures[k]);
        if (k == 0)
            figs.push_back({files.relative(file), "base texture (" + label(p) + ") for the eye " + fmt_eye(s.first->eye)});
    }
    if (!q) return figs;
    const fs::path ref = files.perceived("base_texture_reference.png");
    const fs::path flat = files.perceived("base_texture_untessellated.png");
    write_png(ref, preview(q->reference));
    write_png(flat, preview(s.first->untessellated));
    figs.push_back({files.relative(ref), "reference: per-texel ray casting"});
    figs.push_back({files.relative(flat), "without tessellation (straight edges between projected vertices)"});
    write_exr(files.perceived("viewer.exr"), q->viewer);
    const fs::path viewer = files.perceived("viewer.png"), truth = files.perceived("ground_truth.png");
    write_png(viewer, preview(q->viewer));
    write_png(truth, preview(q->ground_truth));
    figs.push_back({files.relative(viewer), "seen from the eye " + fmt_eye(s.first->eye)});
    figs.push_back({files.relative(truth), "ground truth: the scene ray-cast from the eye"});
    const fs::path third = files.perceived("third_person.png");
    write_png(third, preview(q->third_person));
    figs.push_back({files.relative(third), "third person: the display from " + fmt_eye(q->third_person_eye)});
    return figs;
}

Json Family::details(const Signals& s, const Params& d) {
    const FirstFrame& f = *s.first;
    Json g = {{"threshold_px", d.threshold_px},
              {"max_level", d.max_level},
              {"triangles_scene", f.patches.source_triangles},
              {"patches", f.patches.patches},
              {"patches_untessellated", f.flat_patches.patches},
              {"pole_fans", f.patches.pole_fans},
              {"size_splits", f.patches.size_splits},
              {"miss_splits", f.patches.miss_splits},
              {"dropped", f.patches.dropped},
              {"triangles_after_tessellation", f.stats.primitives_generated},
              {"triangles_untessellated", f.flat_stats.primitives_generated},
              {"tessellation_wall_ms", f.stats.wall_ms},
              {"tessellation_gpu_ms", f.stats.gpu_ms},
              {"tessellation_prepass_ms", f.stats.prepass_ms}};
    Json out = Json::object();
    out["frames"] = s.frame_list;
    out["generation"] = g;
    out["surface"] = surface_name(d.surface->kind());
    out["mapping"] = mapping_name(d.mapping);
    out["view"] = d.side == ViewSide::inside ? "inside" : "outside";
    out["triangles"] = s.scene->triangle_count();
    out["renderer"] = s.gl->info().renderer;
    return out;
}

namespace {

// report.json's "evaluation" as before the port: the metrics and the generation's statistics.
Json evaluation_of(const MethodRun& r) {
    Json e = r.details["generation"];
    e.erase("patches_untessellated");
    const Json& m = r.metrics;
    for (auto it = m.begin(); it != m.end(); ++it) e[it.key()] = it.value();
    return e;
}

Json run_data(const MethodRun& r) {
    Json data = Json::object();
    data["frames"] = r.details["frames"];
    data["evaluation"] = evaluation_of(r);
    for (const char* k : {"surface", "mapping", "view", "triangles", "renderer"}) data[k] = r.details[k];
    return data;
}

void add_rows(const MethodRun& r, const std::string& prefix, std::vector<std::vector<std::string>>& rows) {
    const Json& g = r.details["generation"];
    const Json& m = r.metrics;
    // The first row is the tessellation's texture whatever the method (with
    // ray_cast the method's texture is the reference itself).
    rows.push_back({prefix + "tessellation",
                    view::metric_cell(m, "base_texture_psnr_db", 4), view::metric_cell(m, "edge_deviation_max_px", 3),
                    view::metric_cell(m, "edge_deviation_rms_px", 3), std::to_string(g["patches"].get<std::size_t>()),
                    std::to_string(g["triangles_after_tessellation"].get<std::size_t>()), view::metric_cell(m, "viewer_psnr_db", 4)});
    rows.push_back({prefix + "no tessellation (level 1)", view::metric_cell(m, "base_texture_psnr_untessellated_db", 4),
                    view::metric_cell(m, "edge_deviation_untessellated_max_px", 3), view::metric_cell(m, "edge_deviation_untessellated_rms_px", 3),
                    std::to_string(g["patches_untessellated"].get<std::size_t>()),
                    std::to_string(g["triangles_untessellated"].get<std::size_t>()), "-"});
}

void add_timing_rows(const MethodRun& r, std::vector<std::vector<std::string>>& rows) {
    const Json& g = r.details["generation"];
    rows.push_back({"tessellation (GL)", format_number(g["tessellation_prepass_ms"].get<double>(), 3),
                    format_number(g["tessellation_gpu_ms"].get<double>(), 3),
                    format_number(g["tessellation_wall_ms"].get<double>(), 3)});
    if (r.metrics.contains("ray_cast_ms"))
        rows.push_back({"per-texel ray casting (CPU)", "-", "-", format_number(r.metrics["ray_cast_ms"].get<double>(), 4)});
}

}  // namespace

void Family::report(const Params& d, const Content& content, const RunSummary& summary, ReportSection& section) {
    const Scene& scene = *content.scene;
    if (section.title() == "curved")
        section.set_title(fmt::format("Curved display: {}, scene {}", display_label(d), scene.name));
    const MethodRun& first = summary.runs.front();
    const std::string renderer = first.details["renderer"].get<std::string>();
    const Json& m = first.metrics;
    if (summary.eval == EvalMode::full && !summary.comparison) {
        section.paragraph(fmt::format(
            "{} triangles; base texture by {} ({}-bit sRGB PNG). Tessellation threshold {} px: edges deviate from the "
            "exact curves by at most {:.3f} px (RMS {:.3f} px; {:.3f} px without tessellation); base-texture PSNR "
            "against per-texel ray casting {:.2f} dB ({:.2f} dB without tessellation). Renderer: {}.",
            scene.triangle_count(), method_name(d.method), d.panel_bits, d.threshold_px,
            m["edge_deviation_max_px"].get<double>(), m["edge_deviation_rms_px"].get<double>(),
            m["edge_deviation_untessellated_max_px"].get<double>(), m["base_texture_psnr_db"].get<double>(),
            m["base_texture_psnr_untessellated_db"].get<double>(), renderer));
    } else {
        section.paragraph(fmt::format("{} triangles; base texture by {} ({}-bit sRGB PNG), tessellation threshold {} px. "
                                      "Renderer: {}.",
                                      scene.triangle_count(),
                                      summary.comparison ? std::string("each method") : method_name(d.method),
                                      d.panel_bits, d.threshold_px, renderer));
    }
    if (summary.eval == EvalMode::none)
        section.paragraph("Not simulated nor evaluated (--eval none): signals only.");
    else if (summary.eval == EvalMode::fast)
        section.paragraph("--eval fast: edge deviation and the ideal display's view are not computed; the PSNRs "
                          "against the per-texel ray-cast reference remain.");
    std::vector<std::vector<std::string>> rows, timing;
    for (const auto& r : summary.runs) {
        if (summary.eval != EvalMode::none) add_rows(r, summary.comparison ? r.method + ": " : "", rows);
        if (&r == &first) add_timing_rows(r, timing);
    }
    if (!rows.empty()) section.table(errors_table(rows));
    section.table(timing_table(timing));
    std::vector<Figure> figs;
    for (const auto& r : summary.runs) figs.insert(figs.end(), r.figures.begin(), r.figures.end());
    section.figures(figs);
    Json& data = section.data();
    if (!summary.comparison) {
        const Json run = run_data(first);
        for (auto it = run.begin(); it != run.end(); ++it) data[it.key()] = it.value();
        return;
    }
    for (const auto& r : summary.runs) data["compare"]["methods"][r.method] = run_data(r);
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const std::shared_ptr<render::GlContext> gl = view::new_gl_context();
    const int tex = quick ? 128 : 512;
    const std::vector<Vec3> eyes = {{0.1, 0.15, 0.7}, {-0.5, 0.25, 0.45}, {0.45, 0.5, 0.3}};
    std::vector<DemoCase> cases;
    for (std::size_t i = 0; i < eyes.size(); ++i) {
        const Config cfg = Config::parse(
            fmt::format(R"({{"type": "curved", "surface": {{"shape": "sphere", "radius": 0.2}}, "mapping": "equirectangular",
                "texture": {{"width": {}, "height": {}}}, "viewer": {{"eye": [{}, {}, {}]}}, "simulate": {{"image_size": {}, "mesh_segments": {}}}}})",
                        tex, tex / 2, eyes[i].x(), eyes[i].y(), eyes[i].z(), quick ? 64 : 256, quick ? 64 : 256),
            "built-in sphere display");
        DemoCase c;
        c.params = parse_display(cfg.root());
        c.params.scene = nullptr;  // the Config is local: nothing may point into it
        c.params.scene_node.reset();
        c.title = fmt::format("Curved displays: a sphere seen from eye {} {}", i, fmt_eye(eyes[i]));
        c.subdir = fmt::format("curved/eye{}", i);
        c.content = {std::make_shared<const Scene>(default_scene(c.params)), gl};
        c.compare_all = false;
        cases.push_back(std::move(c));
    }
    return cases;
}

}  // namespace compdisp::curved
