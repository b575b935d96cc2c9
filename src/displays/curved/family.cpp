#include "displays/curved/family.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/quantize.h"
#include "displays/common/viewer_options.h"
#include "displays/curved/generate.h"
#include "displays/curved/simulate.h"
#include "perception/metrics.h"
#include "render/context.h"
#include "render/raycaster.h"

namespace compdisp::curved {

namespace fs = std::filesystem;
using namespace render;

namespace {

CodeImage encode_signal(const Image& linear, int bits) {
    Image clamped = linear;
    for (auto& v : clamped.values()) v = std::clamp(v, 0.0f, 1.0f);
    return quantize(from_linear(clamped, Encoding::srgb), bits);
}
Image decode_signal(const CodeImage& codes) { return to_linear(dequantize(codes, Encoding::srgb)); }
Image preview(const Image& linear) {
    Image c = linear;
    for (auto& v : c.values()) v = std::clamp(v, 0.0f, 1.0f);
    return from_linear(c, Encoding::srgb);
}
std::string fmt_eye(const Vec3& e) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", e.x(), e.y(), e.z()); }
double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

struct Outcome {
    Json data;
    std::vector<Figure> figures;
    std::vector<std::vector<std::string>> rows, timing_rows;
};

std::string display_label(const CurvedDisplay& d) {
    return fmt::format("{} seen from {}, {} mapping, {}x{} base texture", surface_name(d.surface->kind()),
                       d.side == ViewSide::inside ? "inside" : "outside", mapping_name(d.mapping), d.texture_width,
                       d.texture_height);
}

Outcome process(GlContext& gl, const CurvedDisplay& d, const Scene& scene, OutputDir& out, const std::string& prefix,
                const ProgressCallback& progress) {
    const auto frames = viewer_frames(d);  // checks every eye before anything is rendered
    const fs::path signals = out.signals() / prefix, perceived = out.perceived() / prefix;
    fs::create_directories(signals);
    fs::create_directories(perceived);
    const std::string rel_perceived = prefix.empty() ? "perceived" : "perceived/" + prefix;

    Outcome o;
    WorldScene world = flatten(scene, frames.front().t);
    TessellationGenerator generator(gl, world, d);
    Json frame_list = Json::array();
    Image first_signal, first_method;
    PatchList first_patches;
    TessellationGenerator::Stats first_stats;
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
        const fs::path dir = frames.size() == 1 ? signals : signals / fmt::format("frame{:05}", k);
        fs::create_directories(dir);
        const CodeImage codes = encode_signal(texture, d.panel_bits);
        write_png(dir / "base_texture.png", codes);
        Json fr = {{"t", frames[k].t},
                   {"eye", {eye.x(), eye.y(), eye.z()}},
                   {"tessellation", {{"prepass_ms", stats.prepass_ms}, {"gpu_ms", stats.gpu_ms}, {"wall_ms", stats.wall_ms},
                                     {"readback_ms", stats.readback_ms}, {"patches", stats.patches},
                                     {"triangles_after_tessellation", stats.primitives_generated}}}};
        if (d.method == Method::ray_cast) fr["ray_cast_ms"] = ray_ms;
        frame_list.push_back(fr);
        if (k == 0) {
            first_signal = decode_signal(codes);
            first_method = texture;
            first_patches = std::move(patches);
            first_stats = stats;
        }
        if (progress) progress("curved frames", double(k + 1) / double(frames.size() + 2));
    }
    o.data["frames"] = frame_list;

    // Evaluation on the first frame.
    const Vec3 eye = frames.front().eye;
    world = flatten(scene, frames.front().t);
    const RayCaster rc(world);
    auto t0 = std::chrono::steady_clock::now();
    const Image reference = ray_cast_base_texture(rc, d, eye);
    const double ray_ms = ms_since(t0);
    const Image mask = visibility_mask(d, eye);
    Image tess = first_method;
    if (d.method == Method::ray_cast) generator.render(eye, d.threshold_px, d.max_level, &tess);
    const double tess_psnr = masked_psnr(reference, tess, mask);
    // Without tessellation (level 1): straight edges between per-vertex ray-cast corners.
    Image flat;
    PatchList flat_patches;
    const auto flat_stats = generator.render(eye, d.threshold_px, 1, &flat, &flat_patches, 64);
    const double flat_psnr = masked_psnr(reference, flat, mask);
    const Projector proj(d, eye);
    const EdgeDeviation dev = measure_edge_deviation(first_patches, proj, d.threshold_px, d.max_level);
    const EdgeDeviation flat_dev = measure_edge_deviation(flat_patches, proj, d.threshold_px, 1);
    if (progress) progress("curved evaluation", double(frames.size() + 1) / double(frames.size() + 2));

    write_png(perceived / "base_texture_reference.png", preview(reference));
    write_png(perceived / "base_texture_untessellated.png", preview(flat));
    o.figures.push_back({(prefix.empty() ? "signals" : "signals/" + prefix) +
                             (frames.size() == 1 ? std::string("/base_texture.png") : std::string("/frame00000/base_texture.png")),
                         "base texture (" + method_name(d.method) + ") for the eye " + fmt_eye(eye)});
    o.figures.push_back({rel_perceived + "/base_texture_reference.png", "reference: per-texel ray casting"});
    o.figures.push_back({rel_perceived + "/base_texture_untessellated.png", "without tessellation (straight edges between projected vertices)"});

    // What the eye sees of the display, and the scene itself through the same pixels.
    const PinholeCamera cam = viewer_camera(d, eye, world, d.simulate_size);
    Image view_mask;
    const Image seen = simulate_view(gl, d, first_signal, cam, d.supersample, &view_mask);
    const Image seen_ideal = simulate_view(gl, d, decode_signal(encode_signal(reference, d.panel_bits)), cam, d.supersample);
    const Image seen_truth = rc.render_masked_view(cam, view_mask, d.supersample, d.near_z);
    const double view_psnr = masked_psnr(seen_ideal, seen, view_mask);
    const double scene_psnr = masked_psnr(seen_truth, seen, view_mask);
    write_exr(perceived / "viewer.exr", seen);
    write_png(perceived / "viewer.png", preview(seen));
    write_png(perceived / "ground_truth.png", preview(seen_truth));
    o.figures.push_back({rel_perceived + "/viewer.png", "seen from the eye " + fmt_eye(eye)});
    o.figures.push_back({rel_perceived + "/ground_truth.png", "ground truth: the scene ray-cast from the eye"});
    const PinholeCamera cam3 = third_person_camera(d, d.simulate_size);
    write_png(perceived / "third_person.png", preview(simulate_view(gl, d, first_signal, cam3, d.supersample)));
    o.figures.push_back({rel_perceived + "/third_person.png", "third person: the display from " + fmt_eye(cam3.eye)});

    std::size_t visible = 0;
    for (float v : mask.values()) visible += v > 0.5f;
    o.data["evaluation"] = {
        {"threshold_px", d.threshold_px},
        {"max_level", d.max_level},
        {"visible_texels", visible},
        {"base_texture_psnr_db", tess_psnr},
        {"base_texture_psnr_untessellated_db", flat_psnr},
        {"edge_deviation_max_px", dev.max_px},
        {"edge_deviation_rms_px", dev.rms_px},
        {"edge_deviation_untessellated_max_px", flat_dev.max_px},
        {"edge_deviation_untessellated_rms_px", flat_dev.rms_px},
        {"edges_measured", dev.edges},
        {"mean_edge_level", dev.mean_level},
        {"triangles_scene", first_patches.source_triangles},
        {"patches", first_patches.patches},
        {"pole_fans", first_patches.pole_fans},
        {"size_splits", first_patches.size_splits},
        {"miss_splits", first_patches.miss_splits},
        {"dropped", first_patches.dropped},
        {"triangles_after_tessellation", first_stats.primitives_generated},
        {"triangles_untessellated", flat_stats.primitives_generated},
        {"viewer_psnr_db", view_psnr},
        {"viewer_psnr_vs_scene_db", scene_psnr},
        {"viewer_psnr_ideal_vs_scene_db", masked_psnr(seen_truth, seen_ideal, view_mask)},
        {"tessellation_wall_ms", first_stats.wall_ms},
        {"tessellation_gpu_ms", first_stats.gpu_ms},
        {"tessellation_prepass_ms", first_stats.prepass_ms},
        {"ray_cast_ms", ray_ms},
    };
    o.rows.push_back({"tessellation", format_number(tess_psnr, 4), format_number(dev.max_px, 3), format_number(dev.rms_px, 3),
                      std::to_string(first_patches.patches), std::to_string(first_stats.primitives_generated),
                      format_number(view_psnr, 4)});
    o.rows.push_back({"no tessellation (level 1)", format_number(flat_psnr, 4), format_number(flat_dev.max_px, 3),
                      format_number(flat_dev.rms_px, 3), std::to_string(flat_patches.patches),
                      std::to_string(flat_stats.primitives_generated), "-"});
    o.timing_rows.push_back({"tessellation (GL)", format_number(first_stats.prepass_ms, 3), format_number(first_stats.gpu_ms, 3),
                             format_number(first_stats.wall_ms, 3)});
    o.timing_rows.push_back({"per-texel ray casting (CPU)", "-", "-", format_number(ray_ms, 4)});
    return o;
}

Table errors_table(const std::vector<std::vector<std::string>>& rows) {
    return {{"method", "base texture PSNR vs ray cast (dB)", "edge deviation max (px)", "edge deviation RMS (px)", "patches",
             "triangles after tessellation", "viewer PSNR vs ideal display (dB)"},
            rows};
}
Table timing_table(const std::vector<std::vector<std::string>>& rows) {
    return {{"generation", "CPU pre-pass (ms)", "GPU (ms)", "wall (ms)"}, rows};
}

void shift_scene(Scene& s, const Vec3& offset) {
    Mat4 t = Mat4::Identity();
    t.block<3, 1>(0, 3) = offset;
    for (auto& obj : s.objects) obj.transform = t * obj.transform;
}

}  // namespace

namespace {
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
    shift_scene(scene, s.center());
    return scene;
}

void run(const Config& display, const std::optional<fs::path>& scene_path, const RunOptions& opts, OutputDir& out,
         Report& report, ProgressCallback progress) {
    CurvedDisplay d = parse_display(display.root());
    d.viewer.apply(opts.viewer);
    Scene scene;
    if (scene_path && scene_path->string().rfind("builtin:", 0) == 0) scene = default_scene(d, scene_path->string().substr(8));
    else if (scene_path) scene = load_user_scene(d, *scene_path, opts.scene_fit);
    else if (d.scene_node) scene = parse_scene(*d.scene_node);
    else if (d.scene && d.scene->is_string()) scene = load_user_scene(d, display.root().file_path("scene"), opts.scene_fit);
    else scene = default_scene(d);

    auto gl = create_headless_context();
    const Outcome o = process(*gl, d, scene, out, "", progress);
    ReportSection& section = report.add_section(fmt::format("Curved display: {}, scene {}", display_label(d), scene.name));
    const auto& e = o.data["evaluation"];
    section.paragraph(fmt::format(
        "{} triangles; base texture by {} ({}-bit sRGB PNG). Tessellation threshold {} px: edges deviate from the exact "
        "curves by at most {:.3f} px (RMS {:.3f} px; {:.3f} px without tessellation); base-texture PSNR against per-texel "
        "ray casting {:.2f} dB ({:.2f} dB without tessellation). Renderer: {}.",
        scene.triangle_count(), method_name(d.method), d.panel_bits, d.threshold_px, e["edge_deviation_max_px"].get<double>(),
        e["edge_deviation_rms_px"].get<double>(), e["edge_deviation_untessellated_max_px"].get<double>(),
        e["base_texture_psnr_db"].get<double>(), e["base_texture_psnr_untessellated_db"].get<double>(), gl->info().renderer));
    section.table(errors_table(o.rows));
    section.table(timing_table(o.timing_rows));
    section.figures(o.figures);
    section.data() = o.data;
    section.data()["surface"] = surface_name(d.surface->kind());
    section.data()["mapping"] = mapping_name(d.mapping);
    section.data()["view"] = d.side == ViewSide::inside ? "inside" : "outside";
    section.data()["triangles"] = scene.triangle_count();
    section.data()["renderer"] = gl->info().renderer;
}

void demo(DemoContext& ctx) {
    auto gl = create_headless_context();
    const int tex = ctx.quick ? 128 : 512;
    ReportSection& section = ctx.report.add_section("Curved displays: a sphere seen from three eyes");
    section.paragraph(
        "A 0.2 m spherical display (equirectangular base texture) showing the built-in 'depths' scene inside it, "
        "perspective-correct for each of three eye positions. Base textures come from per-vertex ray casting with "
        "tessellation shaders (threshold 1 px); the reference is per-texel ray casting in double precision.");
    std::vector<std::vector<std::string>> rows;
    std::vector<Figure> figs;
    Json data = Json::array();
    const std::vector<Vec3> eyes = {{0.1, 0.15, 0.7}, {-0.5, 0.25, 0.45}, {0.45, 0.5, 0.3}};
    for (std::size_t i = 0; i < eyes.size(); ++i) {
        const Config cfg = Config::parse(
            fmt::format(R"({{"type": "curved", "surface": {{"shape": "sphere", "radius": 0.2}}, "mapping": "equirectangular",
                "texture": {{"width": {}, "height": {}}}, "viewer": {{"eye": [{}, {}, {}]}}, "simulate": {{"image_size": {}, "mesh_segments": {}}}}})",
                        tex, tex / 2, eyes[i].x(), eyes[i].y(), eyes[i].z(), ctx.quick ? 64 : 256, ctx.quick ? 64 : 256),
            "built-in sphere display");
        const CurvedDisplay d = parse_display(cfg.root());
        const Scene scene = default_scene(d);
        const Outcome o = process(*gl, d, scene, ctx.output, fmt::format("curved/eye{}", i), nullptr);
        for (auto row : o.rows) {
            row[0] = fmt::format("eye {} {}: {}", i, fmt_eye(eyes[i]), row[0]);
            rows.push_back(row);
        }
        figs.push_back(o.figures[0]);
        figs.push_back(o.figures[3]);
        if (i == 0) figs.push_back(o.figures[4]);
        figs.push_back(o.figures.back());
        data.push_back(o.data);
        if (ctx.progress) ctx.progress("curved demo", double(i + 1) / 3.0);
    }
    section.table(errors_table(rows));
    section.figures(figs);
    section.data()["sphere"] = data;
}

void register_family() {
    FamilyInfo info;
    info.type = "curved";
    info.summary = "view-dependent base textures for curved displays (per-vertex ray casting + tessellation)";
    info.input = "scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room; "
                 "default: the display's \"scene\", else a built-in one sized to the display";
    info.display = "display description (JSON, \"type\": \"curved\"), required";
    info.methods = {{"per_vertex", "Harish & Narayanan 2011: per-vertex ray casting with tessellation shaders"}};
    info.flags = viewer_flags();
    info.eval_none = false;
    FamilyRegistry::instance().add(
        {info,
         [](const RunContext& ctx) {
             RunOptions o;
             o.viewer = viewer_override(ctx.request.extras);
             o.scene_fit = ctx.request.content.options.scene_fit;
             run(ctx.display, ctx.request.content.path, o, ctx.output, ctx.report, ctx.progress);
         },
         [](DemoContext& ctx) { demo(ctx); }});
}

}  // namespace compdisp::curved
