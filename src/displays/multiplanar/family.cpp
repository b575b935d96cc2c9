#include "displays/multiplanar/family.h"

#include <chrono>
#include <cmath>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/quantize.h"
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

namespace {

void shift_scene(Scene& s, const Vec3& offset) {
    Mat4 t = Mat4::Identity();
    t.block<3, 1>(0, 3) = offset;
    for (auto& o : s.objects) o.transform = t * o.transform;
}

std::string facet_name(std::size_t i, std::size_t count) {
    const int digits = std::max(2, int(std::to_string(count - 1).size()));
    return fmt::format("facet{:0{}}", i, digits);
}

CodeImage encode_signal(const Image& linear, int bits) {
    Image clamped = linear;
    for (auto& v : clamped.values()) v = std::clamp(v, 0.0f, 1.0f);
    return quantize(from_linear(clamped, Encoding::srgb), bits);
}
Image decode_signal(const CodeImage& codes) {
    Image e = dequantize(codes, Encoding::srgb);
    return to_linear(e);
}

Image preview(const Image& linear) {
    Image c = linear;
    for (auto& v : c.values()) v = std::clamp(v, 0.0f, 1.0f);
    return from_linear(c, Encoding::srgb);
}

std::string fmt_eye(const Vec3& e) { return fmt::format("({:.3f}, {:.3f}, {:.3f})", e.x(), e.y(), e.z()); }

Json errors_json(const FacetErrors& e) {
    return {{"facet_psnr_min_db", e.psnr_min},       {"facet_psnr_mean_db", e.psnr_mean},
            {"seam_error_max_px", e.seam_max_px},    {"seam_error_rms_px", e.seam_rms_px}, {"seam_error_p95_px", e.seam_p95_px},
            {"seam_psnr_db", e.seam_psnr},           {"seam_windows", e.seam_windows},
            {"seam_windows_at_depth_discontinuities", e.seam_windows_at_discontinuities},
            {"reprojection_tiles_at_depth_discontinuities", e.reprojection_tiles_at_discontinuities},
            {"reprojection_rms_px", e.reprojection_rms_px}, {"reprojection_max_px", e.reprojection_max_px},
            {"reprojection_tiles", e.reprojection_tiles}};
}

std::vector<std::string> errors_row(const std::string& name, const FacetErrors& e, double view_psnr) {
    return {name,
            format_number(e.psnr_min, 4),
            format_number(e.psnr_mean, 4),
            format_number(e.seam_max_px, 3),
            format_number(e.seam_rms_px, 3),
            format_number(e.seam_psnr, 4),
            format_number(e.reprojection_rms_px, 3),
            format_number(view_psnr, 4)};
}

struct Outcome {
    Json data;
    std::vector<Figure> figures;
    std::vector<std::vector<std::string>> rows;
    std::vector<std::vector<std::string>> timing_rows;
};

// Generates, writes and evaluates every frame of a display description; files go under `prefix` in out.
Outcome process(GlContext& gl, const MultiplanarDisplay& d, const Scene& scene, OutputDir& out,
                const std::string& prefix, const ProgressCallback& progress) {
    const auto frames = viewer_frames(d);
    // Check every eye before anything is rendered.
    std::vector<std::vector<bool>> lit;
    for (const auto& fr : frames)
        lit.push_back(visible_facets(d.facets, fr.eye, d.source, d.viewer.source_field));

    const fs::path signals = out.signals() / prefix, perceived = out.perceived() / prefix;
    fs::create_directories(signals);
    fs::create_directories(perceived);
    const std::string rel_signals = prefix.empty() ? "signals" : "signals/" + prefix;
    const std::string rel_perceived = prefix.empty() ? "perceived" : "perceived/" + prefix;

    Outcome o;
    WorldScene world = flatten(scene, frames.front().t);
    FacetRenderer renderer(gl, d.facets, world, d.near_z, d.far_z);
    Json frame_list = Json::array();
    double worst_fraction = 1.0;
    int worst_diff = 0;
    std::vector<Image> method_images;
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
        const fs::path dir = frames.size() == 1 ? signals : signals / fmt::format("frame{:04}", k);
        fs::create_directories(dir);
        std::vector<Image> shown;
        for (std::size_t f = 0; f < chosen.size(); ++f) {
            const CodeImage codes = encode_signal(chosen[f], d.panel_bits);
            write_png(dir / (facet_name(f, chosen.size()) + ".png"), codes);
            shown.push_back(decode_signal(codes));
        }
        for (std::size_t q = 0; q < renderer.layout().sizes.size(); ++q) {
            const Image quilt = d.method == Method::single_pass ? renderer.read_quilt(int(q)) : multi_quilts[q];
            write_png(dir / fmt::format("quilt{}.png", q), encode_signal(quilt, d.panel_bits));
        }
        if (k == 0) method_images = std::move(shown);
        int lit_count = 0;
        for (bool b : lit[k]) lit_count += b;
        frame_list.push_back({{"t", frames[k].t},
                              {"eye", {eye.x(), eye.y(), eye.z()}},
                              {"lit_facets", lit_count},
                              {"single_pass", {{"wall_ms", single_t.wall_ms}, {"gpu_ms", single_t.gpu_ms}, {"binning_ms", single_t.binning_ms},
                                               {"passes", single_t.passes}, {"triangles_drawn", single_t.triangles_drawn}}},
                              {"multi_pass", {{"wall_ms", multi_t.wall_ms}, {"gpu_ms", multi_t.gpu_ms}, {"passes", multi_t.passes},
                                              {"triangles_drawn", multi_t.triangles_drawn}}},
                              {"agreement_within_1_code", agree.fraction},
                              {"max_code_difference", agree.max_difference}});
        if (k == 0)
            o.timing_rows.push_back({"single pass", format_number(single_t.wall_ms, 4), format_number(single_t.gpu_ms, 4),
                                     format_number(single_t.binning_ms, 3), std::to_string(single_t.passes),
                                     std::to_string(single_t.triangles_drawn)});
        if (k == 0)
            o.timing_rows.push_back({"one pass per facet", format_number(multi_t.wall_ms, 4), format_number(multi_t.gpu_ms, 4), "-",
                                     std::to_string(multi_t.passes), std::to_string(multi_t.triangles_drawn)});
        if (progress) progress("multiplanar frames", double(k + 1) / double(frames.size() + 1));
    }
    o.data["frames"] = frame_list;
    o.data["agreement"] = {{"fraction_within_1_code", worst_fraction}, {"max_code_difference", worst_diff},
                           {"bits", d.panel_bits}};

    // Evaluation on the first frame.
    const Vec3 eye = frames.front().eye;
    world = flatten(scene, frames.front().t);
    const RayCaster rc(world);
    const auto truth = ray_cast_facets(rc, d.facets, lit[0], eye, d.near_z);
    const auto truth_depth = ray_cast_facet_depths(rc, d.facets, lit[0], eye, d.near_z);
    const FacetErrors method_err =
        compare_facets(d.facets, lit[0], method_images, truth, d.evaluate.seam_band, &truth_depth);
    const PinholeCamera cam = viewer_camera(d.facets, lit[0], eye, d.simulate.image_size);
    Image mask;
    const Image seen = simulate_view(gl, d.facets, lit[0], method_images, cam, d.simulate.supersample, &mask);
    const Image seen_truth = rc.render_masked_view(cam, mask, d.simulate.supersample, d.near_z);
    // Two references for what the eye sees: the scene itself (includes the
    // panels' finite resolution), and ideal panels (ray-cast facet images at the
    // same resolution), which isolates the error of the generation method.
    std::vector<Image> truth_shown;
    for (const auto& img : truth) truth_shown.push_back(decode_signal(encode_signal(img, d.panel_bits)));
    const Image seen_ideal = simulate_view(gl, d.facets, lit[0], truth_shown, cam, d.simulate.supersample);
    const double view_psnr = masked_psnr(seen_ideal, seen, mask);
    const double scene_psnr = masked_psnr(seen_truth, seen, mask);
    write_exr(perceived / "viewer.exr", seen);
    write_png(perceived / "viewer.png", preview(seen));
    write_png(perceived / "ground_truth.png", preview(seen_truth));
    o.figures.push_back({rel_perceived + "/viewer.png", "seen from the eye " + fmt_eye(eye) + " (" + method_name(d.method) + ")"});
    o.figures.push_back({rel_perceived + "/ground_truth.png", "ground truth: the scene ray-cast from the eye"});
    o.rows.push_back(errors_row(method_name(d.method), method_err, view_psnr));
    o.data["errors"][method_name(d.method)] = errors_json(method_err);
    o.data["errors"][method_name(d.method)]["viewer_psnr_db"] = view_psnr;
    o.data["errors"][method_name(d.method)]["viewer_psnr_vs_scene_db"] = scene_psnr;
    o.data["errors"]["ideal_panels"]["viewer_psnr_vs_scene_db"] = masked_psnr(seen_truth, seen_ideal, mask);
    if (d.evaluate.raskar) {
        double mean_size = 0;
        for (const auto& f : d.facets) mean_size += std::max(f.width, f.height);
        mean_size /= double(d.facets.size());
        const int res = d.evaluate.virtual_resolution > 0 ? d.evaluate.virtual_resolution
                                                          : std::clamp(int(4 * mean_size), 64, 4096);
        const auto raskar = projective_texture_facets(gl, world, d.facets, lit[0], eye, res, d.near_z, d.far_z);
        std::vector<Image> raskar_shown;
        for (const auto& img : raskar) raskar_shown.push_back(decode_signal(encode_signal(img, d.panel_bits)));
        const FacetErrors raskar_err =
            compare_facets(d.facets, lit[0], raskar_shown, truth, d.evaluate.seam_band, &truth_depth);
        const Image seen_raskar = simulate_view(gl, d.facets, lit[0], raskar_shown, cam, d.simulate.supersample);
        const double raskar_psnr = masked_psnr(seen_ideal, seen_raskar, mask);
        write_png(perceived / "viewer_projective_texture.png", preview(seen_raskar));
        o.figures.push_back({rel_perceived + "/viewer_projective_texture.png",
                             fmt::format("baseline: projective texture mapping from a {} px virtual plane", res)});
        o.rows.push_back(errors_row(fmt::format("projective texture ({} px plane)", res), raskar_err, raskar_psnr));
        o.data["errors"]["projective_texture"] = errors_json(raskar_err);
        o.data["errors"]["projective_texture"]["viewer_psnr_db"] = raskar_psnr;
        o.data["errors"]["projective_texture"]["viewer_psnr_vs_scene_db"] = masked_psnr(seen_truth, seen_raskar, mask);
        o.data["errors"]["projective_texture"]["virtual_resolution"] = res;
    }
    // Third person: the physical display with its images, from beside and above.
    const Vec3 third = d.simulate.third_person_eye.value_or(
        d.center + Vec3(-3.0 * d.radius, 2.5 * d.radius, 3.0 * d.radius));
    PinholeCamera cam3;
    cam3.eye = third;
    cam3.target = d.center;
    cam3.fovy_radians = 2 * std::atan(1.3 * d.radius / std::max((third - d.center).norm(), 1e-9));
    cam3.width = cam3.height = d.simulate.image_size;
    cam3.near_z = 0.001;
    cam3.far_z = 1000;
    const Image third_view = simulate_view(gl, d.facets, lit[0], method_images, cam3, d.simulate.supersample);
    write_png(perceived / "third_person.png", preview(third_view));
    o.figures.push_back({rel_perceived + "/third_person.png", "third person: the facets' images from " + fmt_eye(third)});
    return o;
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
        shift_scene(s, center);
        return s;
    }
    Scene s = load_scene(*path);
    if (fit == SceneFit::fit && is_model_file(*path)) fit_scene_to_volume(s, center, radius);
    return s;
}

void run(const Config& display, const std::optional<fs::path>& scene_path, const RunOptions& opts, OutputDir& out,
         Report& report, ProgressCallback progress) {
    MultiplanarDisplay d = parse_display(display.root());
    if (opts.method) {
        if (*opts.method != "single_pass" && *opts.method != "multi_pass")
            throw_user_error("", "--method", "single_pass, multi_pass", *opts.method, "unknown method");
        d.method = *opts.method == "single_pass" ? Method::single_pass : Method::multi_pass;
    }
    d.viewer.apply(opts.viewer);
    Scene scene;
    if (scene_path) scene = load_content(scene_path, d.center, d.radius, opts.scene_fit);
    else if (d.scene_node) scene = parse_scene(*d.scene_node);
    else if (d.scene && d.scene->is_string()) scene = load_content(display.root().file_path("scene"), d.center, d.radius, opts.scene_fit);
    else scene = load_content(std::nullopt, d.center, d.radius);

    auto gl = create_headless_context();
    const Outcome o = process(*gl, d, scene, out, "", progress);
    ReportSection& section = report.add_section(
        fmt::format("Multi-planar display: {} ({} facets), scene {}", d.preset.empty() ? "custom" : d.preset,
                    d.facets.size(), scene.name));
    section.paragraph(fmt::format(
        "{} facets, {} triangles; signals by the {} method ({}-bit sRGB PNG per facet, quilt images beside them). "
        "Single pass vs one pass per facet: {:.4f}% of pixels within 1 code value (largest difference {}). "
        "Renderer: {}.",
        d.facets.size(), scene.triangle_count(), method_name(d.method), d.panel_bits,
        100 * o.data["agreement"]["fraction_within_1_code"].get<double>(), o.data["agreement"]["max_code_difference"].get<int>(),
        gl->info().renderer));
    section.table(errors_table(o.rows));
    section.table(timing_table(o.timing_rows));
    section.figures(o.figures);
    section.data() = o.data;
    section.data()["facets"] = d.facets.size();
    section.data()["triangles"] = scene.triangle_count();
    section.data()["renderer"] = gl->info().renderer;
}

void demo(DemoContext& ctx) {
    auto gl = create_headless_context();
    const int pixels = ctx.quick ? 48 : 160;
    ReportSection& section = ctx.report.add_section("Multi-planar displays: a cube seen from three eyes");
    section.paragraph(
        "A 0.3 m cube display (five faces) showing the built-in 'depths' scene, perspective-correct for each of three "
        "eye positions. Facet images come from the single-pass quilt method; the ground truth is the double-precision "
        "ray caster; the baseline is projective texture mapping from a virtual plane.");
    std::vector<std::vector<std::string>> rows;
    std::vector<Figure> figs;
    Json data = Json::array();
    const std::vector<Vec3> eyes = {{0.15, 0.25, 0.9}, {-0.6, 0.35, 0.6}, {0.5, 0.6, 0.5}};
    for (std::size_t i = 0; i < eyes.size(); ++i) {
        const Config cfg = Config::parse(
            fmt::format(R"({{"type": "multiplanar", "preset": "cube", "size": 0.3, "facet_pixels": {},
                "viewer": {{"eye": [{}, {}, {}]}}, "simulate": {{"image_size": {}}}}})",
                        pixels, eyes[i].x(), eyes[i].y(), eyes[i].z(), ctx.quick ? 96 : 256),
            "built-in cube display");
        const MultiplanarDisplay d = parse_display(cfg.root());
        const Scene scene = load_content(std::nullopt, d.center, d.radius);
        const Outcome o = process(*gl, d, scene, ctx.output, fmt::format("multiplanar/eye{}", i), nullptr);
        for (auto row : o.rows) {
            row[0] = fmt::format("eye {} {}: {}", i, fmt_eye(eyes[i]), row[0]);
            rows.push_back(row);
        }
        figs.push_back(o.figures[0]);
        if (i == 0) {
            figs.push_back(o.figures[1]);
            if (o.figures.size() > 3) figs.push_back(o.figures[2]);
        }
        figs.push_back(o.figures.back());
        data.push_back(o.data);
        if (ctx.progress) ctx.progress("multiplanar demo", double(i + 1) / 3.0);
    }
    section.table(errors_table(rows));
    section.figures(figs);
    section.data()["cube"] = data;
}

void register_family() {
    FamilyInfo info;
    info.type = "multiplanar";
    info.summary = "view-dependent images for displays of planar facets (single-pass quilt rendering)";
    info.input = "scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room; "
                 "default: the display's \"scene\", else builtin:depths";
    info.display = "display description (JSON, \"type\": \"multiplanar\"), required";
    info.methods = {{"single_pass", "Harish & Narayanan: all facets in one pass into quilt images (default)"},
                    {"multi_pass", "one off-axis pass per facet"}};
    info.presets = preset_names();
    info.flags = viewer_flags();
    info.eval_none = false;
    FamilyRegistry::instance().add(
        {info,
         [](const RunContext& ctx) {
             RunOptions o;
             o.viewer = viewer_override(ctx.request.extras);
             o.scene_fit = ctx.request.content.options.scene_fit;
             o.method = ctx.request.method;
             run(ctx.display, ctx.request.content.path, o, ctx.output, ctx.report, ctx.progress);
         },
         [](DemoContext& ctx) { demo(ctx); }});
}

}  // namespace compdisp::multiplanar
