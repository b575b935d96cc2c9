#include "displays/lightfield/family.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "displays/lightfield/methods.h"
#include "displays/lightfield/synth.h"
#include "framework/registry.h"
#include "perception/flip.h"
#include "perception/metrics.h"

namespace compdisp::lightfield {

namespace fs = std::filesystem;

namespace {

Image to_srgb(const Image& linear) {
    Image out(linear.width(), linear.height(), linear.channels(), 0.0f, Encoding::srgb);
    for (std::size_t i = 0; i < linear.value_count(); ++i)
        out.data()[i] = linear_to_srgb(std::clamp(linear.data()[i], 0.0f, 1.0f));
    return out;
}

Image linear_view(const Image& v) {
    Image out(v.width(), v.height(), v.channels());
    const bool srgb = v.encoding() == Encoding::srgb;
    for (std::size_t i = 0; i < v.value_count(); ++i)
        out.data()[i] = std::clamp(srgb ? srgb_to_linear(v.data()[i]) : v.data()[i], 0.0f, 1.0f);
    return out;
}

struct ViewError {
    double sum_squares = 0, count = 0, recon_sum = 0, target_sum = 0;
};
ViewError view_error(const Image& target_linear, const Image& recon, const Rect& r, double scale) {
    ViewError e;
    const int C = recon.channels();
    for (int j = r.y; j < r.y + r.height; ++j)
        for (int i = r.x; i < r.x + r.width; ++i)
            for (int c = 0; c < C; ++c) {
                const double t = scale * target_linear.at(i, j, c), l = recon.at(i, j, c);
                e.sum_squares += (t - l) * (t - l);
                e.recon_sum += l;
                e.target_sum += t;
                e.count += 1;
            }
    return e;
}
double psnr_of(const ViewError& e) { return solvers::residual_psnr(e.sum_squares, e.count, 1.0); }

struct Evaluation {
    Json metrics = Json::object();
    std::vector<double> view_psnr;  // row-major
    std::vector<Figure> figures;
};

// Every trained view rendered from the quantized layers, compared with β·target
// on the rays the display covers.
Evaluation evaluate(const LightFieldDisplay& d, const LightField& lf, const Solution& s, const fs::path& root,
                    const std::string& rel, bool write_views) {
    Evaluation ev;
    const auto dirs = RayGeometry::grid_views(lf.rows(), lf.cols(), d.fov_x_deg, d.fov_y_deg);
    const Rendered r = simulate(d, s, lf.width(), lf.height(), dirs);
    ViewError all;
    const int centre = (lf.rows() / 2) * lf.cols() + lf.cols() / 2;
    fs::create_directories(root / rel);
    for (int v = 0; v < lf.view_count(); ++v) {
        const Image target = linear_view(lf.views()[std::size_t(v)]);
        const ViewError e = view_error(target, r.views[std::size_t(v)], r.valid[std::size_t(v)], s.brightness);
        all.sum_squares += e.sum_squares, all.count += e.count, all.recon_sum += e.recon_sum, all.target_sum += e.target_sum;
        ev.view_psnr.push_back(psnr_of(e));
        const std::string name = fmt::format("view_{:02}_{:02}", v / lf.cols(), v % lf.cols());
        if (write_views || v == centre) {
            write_exr(root / rel / (name + ".exr"), r.views[std::size_t(v)]);
            write_png(root / rel / (name + ".png"), to_srgb(r.views[std::size_t(v)]));
        }
        if (v == centre) {
            Image scaled = target;
            for (auto& x : scaled.values()) x = float(x * s.brightness);
            const FlipResult fl = flip(to_srgb(scaled), to_srgb(r.views[std::size_t(v)]));
            ev.metrics["flip_central"] = fl.mean;
            ev.metrics["psnr_central"] = ev.view_psnr.back();
            if (d.peak_nits) {
                Image a = scaled, b = r.views[std::size_t(v)];
                for (auto& x : a.values()) x = float(x * *d.peak_nits);
                for (auto& x : b.values()) x = float(x * *d.peak_nits);
                ev.metrics["pu21_psnr_central"] = pu21_psnr(a, b);
            }
            ev.figures.push_back({rel + "/" + name + ".png", "central view, reconstructed"});
        }
    }
    ev.metrics["psnr"] = psnr_of(all);
    ev.metrics["psnr_min_view"] = *std::min_element(ev.view_psnr.begin(), ev.view_psnr.end());
    ev.metrics["mean_transmittance"] = all.count > 0 ? all.recon_sum / all.count : 0.0;
    ev.metrics["relative_brightness"] = all.target_sum > 0 ? all.recon_sum / (all.target_sum / s.brightness) : 0.0;
    ev.metrics["brightness_beta"] = s.brightness;
    return ev;
}

// Views the display was not trained on: half-way between the central views, and
// beyond the field of view; compared with the scene when it is known, otherwise
// with the light field interpolated between its views.
Json novel_views(const LightFieldDisplay& d, const LightField& lf, const Solution& s, const std::optional<Scene>& scene,
                 const fs::path& root, std::vector<Figure>& figs) {
    const double tx = std::tan(d.fov_x_deg * 0.5 * std::numbers::pi / 180.0);
    const double ty = std::tan(d.fov_y_deg * 0.5 * std::numbers::pi / 180.0);
    const double step_x = lf.cols() > 1 ? 2 * tx / (lf.cols() - 1) : 0.0;
    const double step_y = lf.rows() > 1 ? 2 * ty / (lf.rows() - 1) : 0.0;
    struct Novel { std::string name; ViewDirection dir; };
    const std::vector<Novel> novel = {{"between", {0.5 * step_x, 0.5 * step_y}},
                                      {"beyond_right", {1.25 * tx, 0.0}},
                                      {"beyond_corner", {1.25 * tx, 1.25 * ty}}};
    std::vector<ViewDirection> dirs;
    for (const auto& n : novel) dirs.push_back(n.dir);
    const Rendered r = simulate(d, s, lf.width(), lf.height(), dirs);
    Json out = Json::object();
    fs::create_directories(root / "perceived");
    for (std::size_t i = 0; i < novel.size(); ++i) {
        const bool exact = scene && scene->width == lf.width() && scene->height == lf.height();
        const Image target = exact ? linear_view(render_scene_view(*scene, novel[i].dir)) : interpolate_view(lf, d, novel[i].dir);
        const ViewError e = view_error(target, r.views[i], r.valid[i], s.brightness);
        out[novel[i].name] = {{"tan_theta", {novel[i].dir.vx, novel[i].dir.vy}},
                              {"psnr", psnr_of(e)},
                              {"reference", exact ? "scene rendered in this direction" : "light field interpolated between views"}};
        write_exr(root / "perceived" / ("novel_" + novel[i].name + ".exr"), r.views[i]);
        write_png(root / "perceived" / ("novel_" + novel[i].name + ".png"), to_srgb(r.views[i]));
        figs.push_back({"perceived/novel_" + novel[i].name + ".png", "untrained view: " + novel[i].name});
    }
    return out;
}

// A mosaic of target (left) and reconstructed (right) views at the corners, edges and centre.
void write_grid(const LightFieldDisplay& d, const LightField& lf, const Solution& s, const fs::path& file) {
    std::vector<int> rows = {0, lf.rows() / 2, lf.rows() - 1}, cols = {0, lf.cols() / 2, lf.cols() - 1};
    rows.erase(std::unique(rows.begin(), rows.end()), rows.end());
    cols.erase(std::unique(cols.begin(), cols.end()), cols.end());
    std::vector<ViewDirection> dirs;
    const auto all = RayGeometry::grid_views(lf.rows(), lf.cols(), d.fov_x_deg, d.fov_y_deg);
    for (int r : rows)
        for (int c : cols) dirs.push_back(all[std::size_t(r * lf.cols() + c)]);
    const Rendered rend = simulate(d, s, lf.width(), lf.height(), dirs);
    const int W = lf.width(), H = lf.height(), C = lf.channels(), gap = 4;
    const int ncols = int(cols.size()) * 2, nrows = int(rows.size());
    Image mosaic(ncols * W + (ncols - 1) * gap, nrows * H + (nrows - 1) * gap, C, 1.0f);
    std::size_t idx = 0;
    for (int ri = 0; ri < nrows; ++ri)
        for (std::size_t ci = 0; ci < cols.size(); ++ci, ++idx) {
            const Image target = linear_view(lf.view(rows[std::size_t(ri)], cols[ci]));
            for (int half = 0; half < 2; ++half) {
                const int ox = int(ci * 2 + half) * (W + gap), oy = ri * (H + gap);
                for (int j = 0; j < H; ++j)
                    for (int i = 0; i < W; ++i)
                        for (int c = 0; c < C; ++c)
                            mosaic.at(ox + i, oy + j, c) =
                                half == 0 ? float(target.at(i, j, c) * s.brightness) : rend.views[idx].at(i, j, c);
            }
        }
    write_png(file, to_srgb(mosaic));
}

void write_signals(const Solution& s, const fs::path& dir, const std::string& rel, std::vector<Figure>& figs) {
    fs::create_directories(dir);
    const int M = int(s.codes.size()) / std::max(1, s.layers);
    for (int m = 0; m < M; ++m)
        for (int k = 0; k < s.layers; ++k) {
            const std::string name = fmt::format("layer{}_frame{}.png", k, m);
            write_png(dir / name, s.codes[std::size_t(m * s.layers + k)]);
            if (m == 0) figs.push_back({rel + "/" + name, fmt::format("layer {} (rear = 0), frame {}", k, m)});
        }
    for (std::size_t m = 0; m < s.backlight_codes.size(); ++m) {
        const std::string name = fmt::format("backlight_frame{}.png", m);
        write_png(dir / name, s.backlight_codes[m]);
        if (m == 0)
            figs.push_back({rel + "/" + name, fmt::format("directional backlight, frame {}: {} x {} tiles (one per direction, "
                                                          "left to right and top to bottom as the views) of {} x {} cells",
                                                          m, s.backlight_tiles, s.backlight_tiles, s.backlight_cells_x,
                                                          s.backlight_cells_y)});
    }
}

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

struct CompareEntry {
    std::string label;
    LightFieldDisplay display;
};

// The comparison of issue 5: every display type on the same light field and the
// same stack thickness, pitch, field of view and layer bit depth.
std::vector<CompareEntry> compare_set(const LightFieldDisplay& base, int sart_iterations, int ntf_iterations,
                                      int width, int height) {
    const double t = base.thickness_mm() > 0 ? base.thickness_mm() : 16.7;
    auto make = [&](Method m, int layers, int frames, std::string label) {
        LightFieldDisplay d = default_display(m, layers, frames);
        for (int k = 0; k < layers; ++k) d.depths_mm[std::size_t(k)] = layers == 1 ? 0.0 : -0.5 * t + t * k / (layers - 1);
        d.pitch_mm = base.pitch_mm, d.fov_x_deg = base.fov_x_deg, d.fov_y_deg = base.fov_y_deg;
        d.layer_bits = base.layer_bits, d.layer_gamma = base.layer_gamma, d.peak_nits = base.peak_nits;
        d.solver.track_psnr = false;
        d.solver.iterations = m == Method::hr3d || m == Method::tensor ? ntf_iterations : sart_iterations;
        d.source = base.source;
        return CompareEntry{std::move(label), d};
    };
    std::vector<CompareEntry> set = {make(Method::layered3d, 2, 1, "layered3d_2"),     make(Method::layered3d, 3, 1, "layered3d_3"),
            make(Method::layered3d, 5, 1, "layered3d_5"),     make(Method::polarization, 3, 1, "polarization_3"),
            make(Method::hr3d, 2, 3, "hr3d_rank3"),           make(Method::hr3d, 2, 6, "hr3d_rank6"),
            make(Method::hr3d, 2, 9, "hr3d_rank9"),           make(Method::tensor, 3, 3, "tensor_3x3"),
            make(Method::parallax_barrier, 2, 1, "parallax_barrier_8"), make(Method::lenslet, 2, 1, "lenslet_8")};
    // The tensor display over a directional backlight of 4 x 4 directions
    // (fewer on layers narrower than 4 pixels), next to the uniform one.
    if (const int n = std::min({4, width, height}); n >= 2) {
        CompareEntry e = make(Method::tensor, 3, 3, "tensor_3x3_directional");
        e.display.directional_backlight = true;
        e.display.backlight_angular = n;
        set.insert(set.begin() + 8, std::move(e));
    }
    return set;
}

void compare_all(const LightFieldDisplay& base, const LightField& lf, const fs::path& root, const std::string& prefix,
                 ReportSection& section, const ProgressCallback& progress, int sart_iterations, int ntf_iterations) {
    Table t;
    t.header = {"display", "layers x frames", "PSNR (dB)", "worst view (dB)", "central FLIP", "relative brightness",
                "solve (s)"};
    Json& data = section.data()["compare"];
    const auto entries = compare_set(base, sart_iterations, ntf_iterations, lf.width(), lf.height());
    std::vector<Figure> figs;
    for (std::size_t i = 0; i < entries.size(); ++i) {
        const auto& e = entries[i];
        validate(e.display, lf);
        const Solution s = generate(e.display, lf, {});
        std::vector<Figure> sig;
        write_signals(s, root / "signals" / prefix / e.label, "signals/" + prefix + "/" + e.label, sig);
        const Evaluation ev = evaluate(e.display, lf, s, root, "perceived/" + prefix + "/" + e.label, false);
        t.rows.push_back({e.label, fmt::format("{} x {}", s.layers, s.frames), format_number(ev.metrics["psnr"], 4),
                          format_number(ev.metrics["psnr_min_view"], 4), format_number(ev.metrics["flip_central"], 3),
                          format_number(ev.metrics["relative_brightness"], 3), format_number(s.solve_seconds, 3)});
        data[e.label] = {{"display", to_json(e.display)}, {"metrics", ev.metrics}, {"solve_seconds", s.solve_seconds},
                         {"iterations", s.iterations}};
        if (!ev.figures.empty()) figs.push_back({ev.figures.front().file, e.label});
        if (progress) progress("lightfield compare", double(i + 1) / double(entries.size()));
    }
    section.paragraph(fmt::format("Every display type on the same {}x{} light field of {}x{} views, a {} mm stack, pitch {} mm: "
                                  "PSNR in linear light against β·target over the rays each display covers (β = 1/8 for the "
                                  "parallax barrier, whose slits pass an eighth of the light; 1 otherwise); Layered 3D and "
                                  "polarization fields {} SART iterations, HR3D and tensor {} NTF iterations.",
                                  lf.width(), lf.height(), lf.rows(), lf.cols(), format_number(base.thickness_mm(), 4),
                                  base.pitch_mm, sart_iterations, ntf_iterations));
    section.table(std::move(t));
    for (std::size_t i = 0; i < figs.size(); i += 5)
        section.figures(std::vector<Figure>(figs.begin() + std::ptrdiff_t(i),
                                            figs.begin() + std::ptrdiff_t(std::min(figs.size(), i + 5))));
}

// One display on one light field: signals, every view, untrained views, the grid,
// PSNR per iteration and per view.
void run_display(const LightFieldDisplay& d, const LightField& lf, const std::optional<Scene>& scene, const fs::path& root,
                 const std::string& sig_rel, const std::string& per_rel, ReportSection& section,
                 const ProgressCallback& progress, bool write_views) {
    section.paragraph(describe(d));
    const Solution s = generate(d, lf, progress);
    std::vector<Figure> layer_figs;
    write_signals(s, root / sig_rel, sig_rel, layer_figs);
    Evaluation ev = evaluate(d, lf, s, root, per_rel, write_views);
    std::vector<Figure> novel_figs;
    const Json novel = novel_views(d, lf, s, scene, root, novel_figs);
    write_grid(d, lf, s, root / per_rel / "grid.png");
    section.figures(layer_figs);
    section.figures({{per_rel + "/grid.png", "target (left) and reconstructed (right) views: corners, edges, centre"}});
    section.figures(novel_figs);
    if (!s.psnr_history.empty()) {
        Plot p{"PSNR per iteration (linear light, all views)", "iteration", "PSNR (dB)", {}};
        PlotSeries series{method_name(d.method), {}, {}};
        for (std::size_t i = 0; i < s.psnr_history.size(); ++i) series.x.push_back(double(i)), series.y.push_back(s.psnr_history[i]);
        p.series.push_back(series);
        section.plot(p);
    }
    section.paragraph("PSNR (dB) per view, quantized layers, against β·target:");
    section.table(view_table(lf, ev.view_psnr));
    Json& data = section.data();
    data["display"] = to_json(d);
    data["geometry_from"] = {{"pitch_mm", d.pitch_from}, {"fov_deg", d.fov_from}};
    data["metrics"] = ev.metrics;
    data["novel_views"] = novel;
    data["view_psnr"] = ev.view_psnr;
    data["psnr_per_iteration"] = s.psnr_history;
    data["iterations"] = s.iterations;
    data["status"] = s.status;
    Json signals = Json::array();
    for (int m = 0; m < int(s.codes.size()) / std::max(1, s.layers); ++m)
        for (int k = 0; k < s.layers; ++k) signals.push_back(fmt::format("{}/layer{}_frame{}.png", sig_rel, k, m));
    for (std::size_t m = 0; m < s.backlight_codes.size(); ++m)
        signals.push_back(fmt::format("{}/backlight_frame{}.png", sig_rel, m));
    data["signals"] = signals;
    data["solve_seconds"] = s.solve_seconds;
    data["light_field"] = {{"rows", lf.rows()}, {"cols", lf.cols()}, {"width", lf.width()}, {"height", lf.height()}};
    if (d.dof_curve) {
        if (progress) progress("lightfield depth of field", 0.0);
        add_dof(section, dof_curve(d, 64, 48, std::min(5, std::max(lf.rows(), lf.cols())), std::min(d.solver.iterations, 15)),
                method_name(d.method));
    }
}

std::optional<Scene> scene_beside(const std::optional<fs::path>& content) {
    if (!content) return std::nullopt;
    const fs::path dir = fs::is_directory(*content) ? *content : content->parent_path();
    if (!fs::exists(dir / "scene.json")) return std::nullopt;
    const Config cfg = Config::load(dir / "scene.json");
    return parse_scene(cfg.root());
}

}  // namespace

LightField load_content(const std::optional<fs::path>& content, LightFieldDisplay& d, const ReadOptions& read) {
    LightField lf;
    if (!content) {
        Scene s = demo_scene(128, 96, 5, 5);
        s.pitch_mm = d.pitch_mm, s.fov_x_deg = d.fov_x_deg, s.fov_y_deg = d.fov_y_deg;
        d.pitch_from = d.pitch_given ? "display" : "default", d.fov_from = d.fov_given ? "display" : "default";
        return render_scene(s);
    }
    std::error_code ec;
    fs::path source = *content;
    if (fs::is_directory(*content, ec) && fs::exists(*content / "lightfield.json")) source = *content / "lightfield.json";
    if (source.extension() == ".json") lf = load_lightfield_manifest(source, read);
    else lf = load_lightfield_folder(source, LightFieldGeometry{d.fov_x_deg, d.fov_y_deg, {}, {}, {}, false}, read);
    adopt_content_geometry(d, lf.geometry(), source.string());
    return lf;
}

void run(const Config& display_file, const std::optional<fs::path>& content, const RunOptions& options, OutputDir& out,
         Report& report, const ProgressCallback& progress) {
    LightFieldDisplay d = parse_display(display_file.root());
    const LightField lf = load_content(content, d, options.read);
    if (d.resolution && (d.resolution->first != lf.width() || d.resolution->second != lf.height()))
        throw_user_error(d.source, "/layers/resolution", fmt::format("[{}, {}] (the light field's views)", lf.width(), lf.height()),
                         fmt::format("[{}, {}]", d.resolution->first, d.resolution->second),
                         "the layers must have the resolution of the light field's views");
    validate(d, lf);
    const std::optional<Scene> scene = scene_beside(content);
    ReportSection& section = report.add_section("Light field display (" + method_name(d.method) + "): " +
                                                (content ? content->string() : std::string("built-in scene")));
    if (options.compare_all) {
        compare_all(d, lf, out.root(), "compare", section, progress, d.solver.iterations, std::max(d.solver.iterations, 50));
        return;
    }
    run_display(d, lf, scene, out.root(), "signals", "perceived", section, progress, true);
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

void demo(DemoContext& ctx) {
    const fs::path root = ctx.output.root();
    const int W = ctx.quick ? 64 : 192, H = ctx.quick ? 48 : 144, N = ctx.quick ? 3 : 5;
    Scene scene = demo_scene(W, H, N, N);
    LightFieldDisplay base = default_display(Method::layered3d, 5, 1);
    base.pitch_mm = scene.pitch_mm;
    base.dof_curve = !ctx.quick;
    base.source = "built-in demo display";
    const LightField lf = render_scene(scene);
    fs::create_directories(root / "perceived" / "lightfield" / "scene");
    write_png(root / "perceived" / "lightfield" / "scene" / "central_target.png", lf.view(N / 2, N / 2), 8);
    {
        ReportSection& section = ctx.report.add_section("Light field: Layered 3D on a procedural scene");
        section.paragraph(fmt::format("Three textured planes at -12, 0 and +10 mm (behind, inside and in front of a 16.7 mm "
                                      "stack) over a gradient background, {}x{} views of {}x{} pixels over 10°.",
                                      N, N, W, H));
        section.figures({{"perceived/lightfield/scene/central_target.png", "central target view"}});
        run_display(base, lf, scene, root, "signals/lightfield/layered3d", "perceived/lightfield/layered3d", section,
                    ctx.progress, false);
    }
    ReportSection& cmp = ctx.report.add_section("Light field: every display type on the same scene");
    compare_all(base, lf, root, "lightfield/compare", cmp, ctx.progress, ctx.quick ? 4 : 15, ctx.quick ? 4 : 30);
}

void register_family() {
    FamilyInfo info;
    info.type = "lightfield";
    info.summary = "glasses-free 3D on layered (compressive) light field displays and their baselines";
    info.input = "light field: a folder of views (view_RR_CC.png), one with lightfield.json, or a manifest; "
                 "default: a built-in scene";
    info.display = "display description (JSON, \"type\": \"lightfield\"); default: a built-in Layered 3D display";
    info.default_display = R"({"type": "lightfield"})";
    info.methods = {{"layered3d", "Layered 3D (Wetzstein 2011): attenuating layers, log-domain SART (default)"},
                    {"polarization", "polarization fields (Lanman 2011): rotating layers, SART on angles"},
                    {"hr3d", "content-adaptive parallax barriers (Lanman 2010): 2 layers x T frames, weighted NMF"},
                    {"tensor", "tensor displays (Wetzstein 2012): N layers x M frames, weighted NTF"},
                    {"parallax_barrier", "an 8-view parallax barrier (baseline)"},
                    {"lenslet", "an 8-view lenslet sheet (baseline)"}};
    info.method_path = "/method";
    info.eval_none = false;
    FamilyRegistry::instance().add(
        {info,
         [](const RunContext& ctx) {
             RunOptions o;
             o.compare_all = ctx.request.compare_all;
             o.read.encoding = ctx.request.content.options.encoding;
             run(ctx.display, ctx.request.content.path, o, ctx.output, ctx.report, ctx.progress);
         },
         [](DemoContext& ctx) { demo(ctx); }});
}

}  // namespace compdisp::lightfield
