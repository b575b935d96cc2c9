#include "displays/lightfield/family.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "displays/lightfield/evaluate.h"
#include "framework/registry.h"

namespace compdisp::lightfield {

namespace fs = std::filesystem;

namespace {

std::string describe(const LightFieldDisplay& d) {
    std::string depths;
    for (double z : d.depths_mm) depths += (depths.empty() ? "" : ", ") + format_number(z, 4);
    return fmt::format("{}: {} layer{} at depths [{}] mm, pitch {} mm, {} frame{}, {}-bit layers (gamma {}), field of view "
                       "{}°x{}°, solver {} ({} iterations), brightness β = {}.",
                       method_name(d.method), d.layer_count(), d.layer_count() == 1 ? "" : "s", depths, d.pitch_mm, d.frames,
                       d.frames == 1 ? "" : "s", d.layer_bits, d.layer_gamma, d.fov_x_deg, d.fov_y_deg, d.solver.name,
                       d.solver.iterations, d.solver.brightness) +
           (d.directional_backlight
                ? fmt::format(" Directional backlight: {0} x {0} directions per cell of {0} x {0} layer pixels, plane at {1} mm.",
                              d.backlight_angular, format_number(d.backlight_depth_mm(), 4))
                : std::string());
}

Table view_table(const LightField& lf, const std::vector<double>& psnr) {
    Table t;
    t.header.push_back("view row \\ column");
    for (int c = 0; c < lf.cols(); ++c) t.header.push_back(std::to_string(c));
    for (int r = 0; r < lf.rows(); ++r) {
        std::vector<std::string> row{std::to_string(r)};
        for (int c = 0; c < lf.cols(); ++c) row.push_back(format_number(psnr[std::size_t(r * lf.cols() + c)], 4));
        t.rows.push_back(std::move(row));
    }
    return t;
}

// Depth of field: for planes of stripes at several distances from the display
// centre and several spatial frequencies, the fraction of the stripes' contrast
// that the display reproduces (all views, amplitude of the reconstruction at the
// stripes' frequency in plane coordinates over that of the target), and per
// distance the highest frequency up to which every frequency keeps >= 50 % contrast.
struct DofResult {
    std::vector<double> depths_mm, frequencies, cutoff;  // cycles/mm
    std::vector<std::vector<double>> transfer;           // [depth][frequency]
};

double stripe_amplitude(const Image& img, const Rect& r, double pitch, double depth, double vx, double freq, bool linear_in) {
    double c = 0, s = 0, n = 0;
    for (int j = r.y; j < r.y + r.height; ++j)
        for (int i = r.x; i < r.x + r.width; ++i) {
            const double x = (i + 0.5 - 0.5 * img.width()) * pitch + depth * vx;
            const double v = linear_in ? img.at(i, j, 0) : srgb_to_linear(img.at(i, j, 0));
            c += v * std::cos(2 * std::numbers::pi * freq * x);
            s += v * std::sin(2 * std::numbers::pi * freq * x);
            n += 1;
        }
    return n > 0 ? 2 * std::hypot(c, s) / n : 0.0;
}

DofResult dof_curve(const LightFieldDisplay& base, int width, int height, int views, int iterations) {
    DofResult res;
    LightFieldDisplay d = base;
    d.solver.iterations = iterations;
    d.solver.track_psnr = false;
    const double t = std::max(base.thickness_mm(), 1.0);
    for (double f : {-2.0, -1.5, -1.0, -0.5, 0.0, 0.5, 1.0, 1.5, 2.0}) res.depths_mm.push_back(f * t);
    const double nyquist = 0.5 / base.pitch_mm;
    for (double f : {1.0 / 16, 1.0 / 8, 1.0 / 4, 3.0 / 8, 1.0 / 2, 3.0 / 4}) res.frequencies.push_back(f * nyquist);
    const double lo = linear_to_srgb(0.25f), hi = linear_to_srgb(0.75f);
    for (double z : res.depths_mm) {
        std::vector<double> row;
        double cutoff = 0;
        bool kept = true;  // every lower frequency kept >= 50 % (aliased stripes can score high again beyond)
        for (double f : res.frequencies) {
            Scene s;
            s.rows = s.cols = views;
            s.width = width, s.height = height, s.pitch_mm = base.pitch_mm, s.supersample = 2;
            s.fov_x_deg = base.fov_x_deg, s.fov_y_deg = base.fov_y_deg;
            s.planes = {{z, {0, 0}, {1e6, 1e6}, Texture::stripes, 1.0 / f, {{{lo, lo, lo}, {hi, hi, hi}}}, 1}};
            const LightField lf = render_scene(s);
            try {
                validate(d, lf);
            } catch (const UserError&) {
                row.push_back(std::nan(""));
                kept = false;
                continue;
            }
            const Solution sol = generate(d, lf, {});
            const auto dirs = RayGeometry::grid_views(views, views, d.fov_x_deg, d.fov_y_deg);
            const Rendered r = simulate(d, sol, width, height, dirs);
            double rec = 0, tgt = 0;
            for (std::size_t v = 0; v < dirs.size(); ++v) {
                rec += stripe_amplitude(r.views[v], r.valid[v], d.pitch_mm, z, dirs[v].vx, f, true);
                tgt += sol.brightness * stripe_amplitude(lf.views()[v], r.valid[v], d.pitch_mm, z, dirs[v].vx, f, false);
            }
            const double ratio = tgt > 0 ? rec / tgt : 0.0;
            row.push_back(ratio);
            kept = kept && ratio >= 0.5;
            if (kept) cutoff = f;
        }
        res.transfer.push_back(row);
        res.cutoff.push_back(cutoff);
    }
    return res;
}

void add_dof(ReportSection& section, const DofResult& dof, const std::string& label) {
    Plot p{"Depth of field: highest spatial frequency reproduced at >= 50% contrast", "plane distance from the display centre (mm)",
           "frequency (cycles/mm)", {}};
    PlotSeries s{label, dof.depths_mm, dof.cutoff};
    p.series.push_back(s);
    section.plot(p);
    Table t;
    t.header.push_back("distance (mm) \\ cycles/mm");
    for (double f : dof.frequencies) t.header.push_back(format_number(f, 3));
    for (std::size_t i = 0; i < dof.depths_mm.size(); ++i) {
        std::vector<std::string> row{format_number(dof.depths_mm[i], 3)};
        for (double v : dof.transfer[i]) row.push_back(std::isfinite(v) ? format_number(v, 2) : "—");
        t.rows.push_back(std::move(row));
    }
    section.paragraph("Contrast transfer (reproduced / target stripe amplitude over all views) per plane distance and frequency:");
    section.table(std::move(t));
    Json& j = section.data()["dof_curve"];
    j["depths_mm"] = dof.depths_mm;
    j["frequencies_cycles_per_mm"] = dof.frequencies;
    j["cutoff_cycles_per_mm"] = dof.cutoff;
    j["transfer"] = dof.transfer;
}


// The metrics report.json has always shown per run (the view and untrained-view
// PSNRs have their own entries).
Json headline_metrics(const Metrics& m) {
    Json out = Json::object();
    for (const char* k : {"psnr", "psnr_min_view", "psnr_central", "flip_central", "pu21_psnr_central",
                          "mean_transmittance", "relative_brightness", "brightness_beta"})
        if (m.contains(k)) out[k] = m[k];
    return out;
}

std::vector<double> view_psnrs(const Metrics& m, const LightField& lf) {
    std::vector<double> out;
    for (int r = 0; r < lf.rows(); ++r)
        for (int c = 0; c < lf.cols(); ++c) out.push_back(m.value(view_metric(r, c), std::nan("")));
    return out;
}

std::string cell(const Metrics& m, const char* key, int digits) {
    return m.contains(key) ? format_number(m[key].get<double>(), digits) : "–";
}

// A mosaic of target (left) and reconstructed (right) views at the corners, edges and centre.
Image grid_mosaic(const LightField& lf, const Rendered& views, double brightness) {
    std::vector<int> rows = {0, lf.rows() / 2, lf.rows() - 1}, cols = {0, lf.cols() / 2, lf.cols() - 1};
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    const int W = lf.width(), H = lf.height(), C = lf.channels(), gap = 4;
    const int ncols = int(cols.size()) * 2, nrows = int(rows.size());
    Image mosaic(ncols * W + (ncols - 1) * gap, nrows * H + (nrows - 1) * gap, C, 1.0f);
    for (int ri = 0; ri < nrows; ++ri)
        for (std::size_t ci = 0; ci < cols.size(); ++ci) {
            const Image target = linear_view(lf.view(rows[std::size_t(ri)], cols[ci]));
            const Image& recon = views.views[std::size_t(rows[std::size_t(ri)] * lf.cols() + cols[ci])];
            for (int half = 0; half < 2; ++half) {
                const int ox = int(ci * 2 + half) * (W + gap), oy = ri * (H + gap);
                for (int j = 0; j < H; ++j)
                    for (int i = 0; i < W; ++i)
                        for (int c = 0; c < C; ++c)
                            mosaic.at(ox + i, oy + j, c) =
                                half == 0 ? float(target.at(i, j, c) * brightness) : recon.at(i, j, c);
            }
        }
    return to_srgb(mosaic);
}

std::string view_name(int v, int cols) { return fmt::format("view_{:02}_{:02}", v / cols, v % cols); }

std::optional<Scene> scene_beside(const fs::path& content) {
    const fs::path dir = fs::is_directory(content) ? content : content.parent_path();
    if (!fs::exists(dir / "scene.json")) return std::nullopt;
    const Config cfg = Config::load(dir / "scene.json");
    return parse_scene(cfg.root());
}

// The light-field-dependent checks (view grid, layer resolution, depths).
void check(const LightFieldDisplay& d, const LightField& lf) { validate(d, lf); }

int compare_ntf(const LightFieldDisplay& p) {
    return p.compare_ntf_iterations > 0 ? p.compare_ntf_iterations : std::max(p.solver.iterations, 50);
}

// Bytes the solve keeps: the layer (and backlight) planes of every frame, and
// per channel the target ray planes (and, for SART / projected gradient, the
// right-hand side; projected gradient also its residual and weights) plus a
// few layer-sized work vectors.
Json memory_estimate(const LightFieldDisplay& d, const Solution& s, const LightField& lf) {
    double layer_bytes = 0;
    for (const Image& v : s.values) layer_bytes += double(v.value_count()) * 4;
    for (const Image& v : s.backlight) layer_bytes += double(v.value_count()) * 4;
    const double plane = double(layer_width(d, lf.width())) * layer_height(d, lf.height());
    const double rays = plane * lf.view_count();
    double ray_planes = 0, layer_vectors = 0;
    switch (d.method) {
        case Method::layered3d:
        case Method::polarization:
            ray_planes = d.solver.name == "projected_gradient" ? 4 : 2;
            layer_vectors = 3;
            break;
        case Method::hr3d:
        case Method::tensor:
            ray_planes = 1;
            layer_vectors = 2.0 * d.frames;
            break;
        default: ray_planes = 1;
    }
    return {{"layers_bytes", layer_bytes},
            {"solver_buffers_bytes", rays * 4 * ray_planes + plane * d.layer_count() * 4 * layer_vectors},
            {"note", "estimate of what one channel's solve holds, besides the light field itself"}};
}

}  // namespace

LightFieldDisplay resolve(const LightFieldDisplay& p, const Family::Content& content) {
    LightFieldDisplay d = p;
    if (content.geometry) {
        adopt_content_geometry(d, *content.geometry, content.file);
    } else {
        d.pitch_from = d.pitch_given ? "display" : "default";
        d.fov_from = d.fov_given ? "display" : "default";
    }
    return d;
}

Family::Params Family::parse(const ConfigNode& root) { return parse_display(root); }
std::string Family::label(const Params& p) { return p.label.empty() ? method_name(p.method) : p.label; }

const FamilyInfo& Family::info() {
    static const FamilyInfo info = [] {
        FamilyInfo i;
        i.type = "lightfield";
        i.summary = "glasses-free 3D on layered (compressive) light field displays and their baselines";
        i.input = "light field: a folder of views (view_RR_CC.png), one with lightfield.json, or a manifest; "
                  "default: a built-in scene";
        i.display = "display description (JSON, \"type\": \"lightfield\"); default: a built-in Layered 3D display";
        i.default_display = R"({"type": "lightfield"})";
        i.methods = {{"layered3d", "Layered 3D (Wetzstein 2011): attenuating layers, log-domain SART (default)"},
                     {"polarization", "polarization fields (Lanman 2011): rotating layers, SART on angles"},
                     {"hr3d", "content-adaptive parallax barriers (Lanman 2010): 2 layers x T frames, weighted NMF"},
                     {"tensor", "tensor displays (Wetzstein 2012): N layers x M frames, weighted NTF"},
                     {"parallax_barrier", "an 8-view parallax barrier (baseline)"},
                     {"lenslet", "an 8-view lenslet sheet (baseline)"}};
        i.eval_none = true;
        return i;
    }();
    return info;
}

void Family::set_method(Params& p, const std::string& method) {
    const Method m = method_from_name(method, "", "-m/--method");
    if (m == p.method) return;  // keep the description's parameters for its own method
    const double t = p.thickness_mm() > 0 ? p.thickness_mm() : 16.7;
    const double centre = p.depths_mm.empty() ? 0.0 : 0.5 * (p.depths_mm.front() + p.depths_mm.back());
    const int layers = default_layer_count(m);
    LightFieldDisplay d = default_display(m, layers, default_frame_count(m));
    for (int k = 0; k < layers; ++k) d.depths_mm[std::size_t(k)] = layers == 1 ? centre : centre - 0.5 * t + t * k / (layers - 1);
    d.source = p.source;
    d.pitch_mm = p.pitch_mm, d.pitch_given = p.pitch_given;
    d.fov_x_deg = p.fov_x_deg, d.fov_y_deg = p.fov_y_deg, d.fov_given = p.fov_given;
    d.layer_bits = p.layer_bits, d.layer_gamma = p.layer_gamma, d.peak_nits = p.peak_nits;
    d.views = p.views, d.resolution = p.resolution, d.dof_curve = p.dof_curve;
    d.pad_px = is_solved(m) ? p.pad_px : 0;
    d.solver.track_psnr = p.solver.track_psnr;
    d.write_all_views = p.write_all_views, d.write_extras = p.write_extras;
    p = d;
}

std::vector<Family::Params> Family::comparison(const Params& base) {
    // The comparison of issue 5: every display type on the same light field and the
    // same stack thickness, pitch, field of view and layer bit depth.
    const double t = base.thickness_mm() > 0 ? base.thickness_mm() : 16.7;
    const int sart_iterations = base.solver.iterations, ntf_iterations = compare_ntf(base);
    auto make = [&](Method m, int layers, int frames, std::string label) {
        LightFieldDisplay d = default_display(m, layers, frames);
        for (int k = 0; k < layers; ++k) d.depths_mm[std::size_t(k)] = layers == 1 ? 0.0 : -0.5 * t + t * k / (layers - 1);
        d.pitch_mm = base.pitch_mm, d.fov_x_deg = base.fov_x_deg, d.fov_y_deg = base.fov_y_deg;
        d.pitch_given = base.pitch_given, d.fov_given = base.fov_given;
        d.layer_bits = base.layer_bits, d.layer_gamma = base.layer_gamma, d.peak_nits = base.peak_nits;
        d.pad_px = is_solved(m) ? base.pad_px : 0;
        d.solver.track_psnr = false;
        d.solver.iterations = m == Method::hr3d || m == Method::tensor ? ntf_iterations : sart_iterations;
        d.source = base.source;
        d.label = std::move(label);
        d.write_all_views = false, d.write_extras = false;
        d.compare_ntf_iterations = base.compare_ntf_iterations;
        return d;
    };
    std::vector<Params> set = {make(Method::layered3d, 2, 1, "layered3d_2"),     make(Method::layered3d, 3, 1, "layered3d_3"),
            make(Method::layered3d, 5, 1, "layered3d_5"),     make(Method::polarization, 3, 1, "polarization_3"),
            make(Method::hr3d, 2, 3, "hr3d_rank3"),           make(Method::hr3d, 2, 6, "hr3d_rank6"),
            make(Method::hr3d, 2, 9, "hr3d_rank9"),           make(Method::tensor, 3, 3, "tensor_3x3"),
            make(Method::parallax_barrier, 2, 1, "parallax_barrier_8"), make(Method::lenslet, 2, 1, "lenslet_8")};
    // The tensor display over a directional backlight of 4 x 4 directions
    // (fewer on layers narrower than 4 pixels: fit_backlight), next to the uniform one.
    Params e = make(Method::tensor, 3, 3, "tensor_3x3_directional");
    e.directional_backlight = true;
    e.backlight_angular = 4;
    e.fit_backlight = true;
    set.insert(set.begin() + 8, std::move(e));
    return set;
}

void Family::validate(const Params& p) {
    if (p.pad_px > 0 && !is_solved(p.method))
        throw_user_error(p.source, "/layers/pad_px", "0 for " + method_name(p.method) + " (a closed-form baseline)",
                         std::to_string(p.pad_px), "no padding for this method");
}

Family::Content Family::load(const ContentRequest& request, const Params& p) {
    Content c;
    if (!request.path) {
        Scene s = demo_scene(128, 96, 5, 5);
        s.pitch_mm = p.pitch_mm, s.fov_x_deg = p.fov_x_deg, s.fov_y_deg = p.fov_y_deg;
        c.lf = std::make_shared<const LightField>(render_scene(s));
        c.label = "built-in scene";
    } else {
        ReadOptions read;
        read.encoding = request.options.encoding;
        std::error_code ec;
        const fs::path& content = *request.path;
        fs::path source = content;
        if (fs::is_directory(content, ec) && fs::exists(content / "lightfield.json")) source = content / "lightfield.json";
        LightField lf;
        if (source.extension() == ".json") lf = load_lightfield_manifest(source, read);
        else lf = load_lightfield_folder(source, LightFieldGeometry{p.fov_x_deg, p.fov_y_deg, {}, {}, {}, false}, read);
        c.geometry = lf.geometry();
        c.file = source.string();
        c.lf = std::make_shared<const LightField>(std::move(lf));
        c.scene = scene_beside(content);
        c.label = content.string();
    }
    check(resolve(p, c), *c.lf);
    return c;
}

Family::Signals Family::generate(const Content& content, const Params& p) {
    LightFieldDisplay d = resolve(p, content);
    const LightField& lf = *content.lf;
    if (d.fit_backlight && d.directional_backlight)
        d.backlight_angular = std::max(2, std::min({d.backlight_angular, layer_width(d, lf.width()), layer_height(d, lf.height())}));
    check(d, lf);
    Signals s{lightfield::generate(d, lf, {}), d, content.lf};
    return s;
}

Family::Perceived Family::simulate(const Signals& s, const Params&) {
    const LightFieldDisplay& d = s.display;
    const LightField& lf = *s.target;
    Perceived q;
    q.views = lightfield::simulate(d, s.solution, lf.width(), lf.height(),
                                   RayGeometry::grid_views(lf.rows(), lf.cols(), d.fov_x_deg, d.fov_y_deg));
    std::vector<ViewDirection> dirs;
    for (const auto& n : untrained_views(d, lf.rows(), lf.cols())) dirs.push_back(n.dir);
    q.novel = lightfield::simulate(d, s.solution, lf.width(), lf.height(), dirs);
    q.brightness = s.solution.brightness;
    q.target = s.target;
    return q;
}

Metrics Family::evaluate(const Perceived& q, const Content& content, const Params& p, EvalMode mode) {
    return lightfield::evaluate(resolve(p, content), *content.lf, content.scene, q.views, q.novel, q.brightness, mode);
}

std::vector<Figure> Family::write(const Signals& sig, const Perceived* q, const Params& p, const RunFiles& files) {
    std::vector<Figure> figs;
    const Solution& s = sig.solution;
    const int M = int(s.codes.size()) / std::max(1, s.layers);
    for (int m = 0; m < M; ++m)
        for (int k = 0; k < s.layers; ++k) {
            const fs::path f = files.signal(fmt::format("layer{}_frame{}.png", k, m));
            write_png(f, s.codes[std::size_t(m * s.layers + k)]);
            if (m == 0) figs.push_back({files.relative(f), fmt::format("layer {} (rear = 0), frame {}", k, m)});
        }
    for (std::size_t m = 0; m < s.backlight_codes.size(); ++m) {
        const fs::path f = files.signal(fmt::format("backlight_frame{}.png", m));
        write_png(f, s.backlight_codes[m]);
        if (m == 0)
            figs.push_back({files.relative(f), fmt::format("directional backlight, frame {}: {} x {} tiles (one per direction, "
                                                           "left to right and top to bottom as the views) of {} x {} cells",
                                                           m, s.backlight_tiles, s.backlight_tiles, s.backlight_cells_x,
                                                           s.backlight_cells_y)});
    }
    if (!q) return figs;
    const LightField& lf = *sig.target;
    const int centre = (lf.rows() / 2) * lf.cols() + lf.cols() / 2;
    for (int v = 0; v < lf.view_count(); ++v) {
        if (!p.write_all_views && v != centre) continue;
        const std::string name = view_name(v, lf.cols());
        write_exr(files.perceived(name + ".exr"), q->views.views[std::size_t(v)]);
        const fs::path png = files.perceived(name + ".png");
        write_png(png, to_srgb(q->views.views[std::size_t(v)]));
        if (v == centre) figs.push_back({files.relative(png), "central view, reconstructed"});
    }
    if (!p.write_extras) return figs;
    const fs::path grid = files.perceived("grid.png");
    write_png(grid, grid_mosaic(lf, q->views, q->brightness));
    figs.push_back({files.relative(grid), "target (left) and reconstructed (right) views: corners, edges, centre"});
    const auto novel = untrained_views(sig.display, lf.rows(), lf.cols());
    for (std::size_t i = 0; i < novel.size(); ++i) {
        write_exr(files.perceived("novel_" + novel[i].name + ".exr"), q->novel.views[i]);
        const fs::path png = files.perceived("novel_" + novel[i].name + ".png");
        write_png(png, to_srgb(q->novel.views[i]));
        figs.push_back({files.relative(png), "untrained view: " + novel[i].name});
    }
    return figs;
}

Json Family::details(const Signals& sig, const Params&) {
    const Solution& s = sig.solution;
    Json d = Json::object();
    d["display"] = to_json(sig.display);
    d["geometry_from"] = {{"pitch_mm", sig.display.pitch_from}, {"fov_deg", sig.display.fov_from}};
    d["layers"] = s.layers;
    d["frames"] = s.frames;
    d["backlight_frames"] = s.backlight_codes.size();
    d["iterations"] = s.iterations;
    d["status"] = s.status;
    d["solve_seconds"] = s.solve_seconds;
    d[s.history_linear ? "psnr_per_iteration" : "residual_psnr_per_iteration"] = s.psnr_history;
    d["memory"] = memory_estimate(sig.display, s, *sig.target);
    if (!s.values.empty()) d["layer_size"] = {s.values.front().width(), s.values.front().height()};
    return d;
}

void Family::report(const Params& p, const Content& content, const RunSummary& summary, ReportSection& section) {
    const LightFieldDisplay d = resolve(p, content);
    const LightField& lf = *content.lf;
    if (section.title() == info().type)
        section.set_title("Light field display (" + method_name(d.method) + "): " + content.label);
    if (!content.intro.empty()) section.paragraph(content.intro);
    const bool scored = summary.eval != EvalMode::none;
    if (summary.comparison) {
        Table t;
        t.header = {"display", "layers x frames", "PSNR (dB)", "worst view (dB)", "central FLIP", "relative brightness",
                    "solve (s)"};
        Json& data = section.data()["compare"];
        std::vector<Figure> figs;
        for (const MethodRun& r : summary.runs) {
            const Metrics& m = r.metrics;
            t.rows.push_back({r.method, fmt::format("{} x {}", r.details["layers"].get<int>(), r.details["frames"].get<int>()),
                              cell(m, "psnr", 4), cell(m, "psnr_min_view", 4), cell(m, "flip_central", 3),
                              cell(m, "relative_brightness", 3), format_number(r.details["solve_seconds"].get<double>(), 3)});
            data[r.method] = {{"display", r.details["display"]}, {"metrics", headline_metrics(m)},
                              {"solve_seconds", r.details["solve_seconds"]}, {"iterations", r.details["iterations"]}};
            for (const Figure& f : r.figures)
                if (f.caption == "central view, reconstructed") figs.push_back({f.file, r.method});
        }
        section.paragraph(fmt::format("Every display type on the same {}x{} light field of {}x{} views, a {} mm stack, pitch {} mm: "
                                      "PSNR in linear light against β·target over the rays each display covers (β = 1/8 for the "
                                      "parallax barrier, whose slits pass an eighth of the light; 1 otherwise); Layered 3D and "
                                      "polarization fields {} SART iterations, HR3D and tensor {} NTF iterations.",
                                      lf.width(), lf.height(), lf.rows(), lf.cols(), format_number(d.thickness_mm(), 4),
                                      d.pitch_mm, p.solver.iterations, compare_ntf(p)));
        section.table(std::move(t));
        for (std::size_t i = 0; i < figs.size(); i += 5)
            section.figures(std::vector<Figure>(figs.begin() + std::ptrdiff_t(i),
                                                figs.begin() + std::ptrdiff_t(std::min(figs.size(), i + 5))));
        return;
    }
    CD_ASSERT(summary.runs.size() == 1, "lightfield report: {} runs of a single method", summary.runs.size());
    const MethodRun& run = summary.runs.front();
    const Json& det = run.details;
    section.paragraph(describe(d));
    std::vector<Figure> layer_figs, grid_figs, novel_figs;
    for (const Figure& f : run.figures) {
        const std::string file = fs::path(f.file).generic_string();
        if (file.rfind("signals/", 0) == 0) layer_figs.push_back(f);
        else if (f.caption.rfind("untrained view", 0) == 0) novel_figs.push_back(f);
        else if (fs::path(f.file).filename() == "grid.png") grid_figs.push_back(f);
    }
    section.figures(layer_figs);
    if (!grid_figs.empty()) section.figures(grid_figs);
    if (!novel_figs.empty()) section.figures(novel_figs);
    const bool linear = det.contains("psnr_per_iteration");
    const Json& history = linear ? det["psnr_per_iteration"] : det["residual_psnr_per_iteration"];
    if (!history.empty()) {
        Plot plot{linear ? "PSNR per iteration (linear light, all views)"
                         : "Solver residual PSNR per iteration (its own domain; solver.track_psnr for linear light)",
                  "iteration", "PSNR (dB)", {}};
        PlotSeries series{method_name(d.method), {}, {}};
        for (std::size_t i = 0; i < history.size(); ++i) series.x.push_back(double(i)), series.y.push_back(history[i].get<double>());
        plot.series.push_back(series);
        section.plot(plot);
    }
    const std::vector<double> view_psnr = scored ? view_psnrs(run.metrics, lf) : std::vector<double>{};
    if (scored) {
        section.paragraph("PSNR (dB) per view, quantized layers, against β·target:");
        section.table(view_table(lf, view_psnr));
    }
    Json& data = section.data();
    data["display"] = to_json(d);
    data["geometry_from"] = {{"pitch_mm", d.pitch_from}, {"fov_deg", d.fov_from}};
    if (scored) {
        data["metrics"] = headline_metrics(run.metrics);
        Json novel = Json::object();
        const bool exact = exact_reference(lf, content.scene);
        for (const auto& n : untrained_views(d, lf.rows(), lf.cols()))
            novel[n.name] = {{"tan_theta", {n.dir.vx, n.dir.vy}},
                             {"psnr", run.metrics.value(novel_metric(n.name), std::nan(""))},
                             {"reference", exact ? "scene rendered in this direction" : "light field interpolated between views"}};
        data["novel_views"] = novel;
        data["view_psnr"] = view_psnr;
    }
    data[linear ? "psnr_per_iteration" : "residual_psnr_per_iteration"] = history;
    data["iterations"] = det["iterations"];
    data["status"] = det["status"];
    Json signals = Json::array();
    const std::string dir =
        layer_figs.empty() ? std::string("signals") : fs::path(layer_figs.front().file).parent_path().generic_string();
    for (int m = 0; m < det["frames"].get<int>(); ++m)
        for (int k = 0; k < det["layers"].get<int>(); ++k) signals.push_back(fmt::format("{}/layer{}_frame{}.png", dir, k, m));
    for (std::size_t m = 0; m < det["backlight_frames"].get<std::size_t>(); ++m)
        signals.push_back(fmt::format("{}/backlight_frame{}.png", dir, m));
    data["signals"] = signals;
    data["solve_seconds"] = det["solve_seconds"];
    data["memory"] = det["memory"];
    data["light_field"] = {{"rows", lf.rows()}, {"cols", lf.cols()}, {"width", lf.width()}, {"height", lf.height()}};
    if (d.pad_px > 0) data["layer_size"] = det["layer_size"];
    // The depth-of-field curve: extra small solves, so only with --eval full.
    if (d.dof_curve && summary.eval == EvalMode::full)
        add_dof(section, dof_curve(d, 64, 48, std::min(5, std::max(lf.rows(), lf.cols())), std::min(d.solver.iterations, 15)),
                method_name(d.method));
}

std::vector<Family::DemoCase> Family::demo_cases(bool quick) {
    const int W = quick ? 64 : 192, H = quick ? 48 : 144, N = quick ? 3 : 5;
    const Scene scene = demo_scene(W, H, N, N);
    LightFieldDisplay base = default_display(Method::layered3d, 5, 1);
    base.pitch_mm = scene.pitch_mm;
    base.dof_curve = !quick;
    base.source = "built-in demo display";
    base.write_all_views = false;
    Content content;
    content.lf = std::make_shared<const LightField>(render_scene(scene));
    content.scene = scene;
    content.label = "built-in demo scene";
    std::vector<DemoCase> cases;
    Content own = content;
    own.intro = fmt::format("Three textured planes at -12, 0 and +10 mm (behind, inside and in front of a 16.7 mm "
                            "stack) over a gradient background, {}x{} views of {}x{} pixels over 10°.",
                            N, N, W, H);
    cases.push_back({"Light field: Layered 3D on a procedural scene", "lightfield/layered3d", base, std::move(own), false});
    LightFieldDisplay cmp = base;
    cmp.solver.iterations = quick ? 4 : 15;
    cmp.compare_ntf_iterations = quick ? 4 : 30;
    cases.push_back({"Light field: every display type on the same scene", "lightfield/compare", cmp, content, true});
    return cases;
}

void synth(const Config& scene_file, OutputDir& out, const ProgressCallback& progress) {
    const Scene s = parse_scene(scene_file.root());
    scene_file.require_all_keys_known();
    const LightField lf = render_scene(s);
    if (progress) progress("lightfield synth", 1.0);
    write_lightfield(s, lf, out.root());
    // A light field folder holds views only: drop the empty run folders.
    std::error_code ec;
    fs::remove(out.signals(), ec);
    fs::remove(out.perceived(), ec);
}

}  // namespace compdisp::lightfield
