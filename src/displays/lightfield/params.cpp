#include "displays/lightfield/params.h"

#include <cmath>
#include <numbers>

#include "core/error.h"
#include "core/named_table.h"

namespace compdisp::lightfield {

namespace {

constexpr Named<Method> kMethods[] = {
    {Method::layered3d, "layered3d"},           {Method::polarization, "polarization"},
    {Method::hr3d, "hr3d"},                     {Method::tensor, "tensor"},
    {Method::parallax_barrier, "parallax_barrier"}, {Method::lenslet, "lenslet"},
};
}  // namespace

std::vector<std::string> method_names() { return names_of<Method>(kMethods); }

std::string method_name(Method m) { return name_of<Method>(kMethods, m); }

Method method_from_name(const std::string& name, const std::string& file, const std::string& field) {
    return value_of<Method>(kMethods, name, file, field, "unknown light field display method");
}

double LightFieldDisplay::thickness_mm() const {
    return depths_mm.empty() ? 0.0 : depths_mm.back() - depths_mm.front();
}

namespace {
std::vector<double> even_depths(int count, double thickness) {
    std::vector<double> d;
    for (int k = 0; k < count; ++k)
        d.push_back(count == 1 ? 0.0 : -0.5 * thickness + thickness * double(k) / double(count - 1));
    return d;
}

std::string default_solver(Method m) {
    switch (m) {
        case Method::hr3d:
        case Method::tensor: return "ntf";
        case Method::parallax_barrier:
        case Method::lenslet: return "none";
        default: return "sart";
    }
}
}  // namespace

LightFieldDisplay parse_display(const ConfigNode& root) {
    LightFieldDisplay d;
    d.source = root.source();
    root.string("type", "lightfield", {"lightfield"});
    root.string("name", "");
    d.method = method_from_name(root.string("method", "layered3d"), d.source, root.path_of("method"));

    const ConfigNode layers = root.child("layers");
    const int default_count = default_layer_count(d.method);
    if (layers.has("depths_mm")) {
        d.depths_mm = layers.numbers("depths_mm", {}, 0, {-1000.0, 1000.0});
        for (std::size_t k = 1; k < d.depths_mm.size(); ++k)
            if (!(d.depths_mm[k] > d.depths_mm[k - 1]))
                layers.fail("depths_mm", "strictly increasing depths, rear to front",
                            fmt::format("{} after {}", d.depths_mm[k], d.depths_mm[k - 1]), "layer depths out of order");
        if (layers.has("count") && layers.integer("count", 1, 1, 16) != int(d.depths_mm.size()))
            layers.fail("count", fmt::format("{} (the number of depths_mm)", d.depths_mm.size()),
                        std::to_string(layers.integer("count", 1, 1, 16)), "count differs from depths_mm");
        if (d.depths_mm.size() > 16)
            layers.fail("depths_mm", "1 to 16 layers", std::to_string(d.depths_mm.size()), "too many layers");
    } else {
        const int count = layers.integer("count", default_count, 1, 16);
        const double thickness = layers.number("thickness_mm", 16.7, {0.0, 1000.0, true});
        d.depths_mm = even_depths(count, thickness);
    }
    d.pitch_given = layers.has("pitch_mm");
    d.pitch_mm = layers.number("pitch_mm", d.pitch_mm, Range::positive());
    if (layers.has("resolution")) {
        const auto r = layers.numbers("resolution", {}, 2, {1.0, 16384.0});
        if (r[0] != std::floor(r[0]) || r[1] != std::floor(r[1]))
            layers.fail("resolution", "two whole numbers [width, height]", fmt::format("[{}, {}]", r[0], r[1]), "not whole pixels");
        d.resolution = std::make_pair(int(r[0]), int(r[1]));
    }
    d.pad_px = layers.integer("pad_px", d.pad_px, 0, 256);
    if (d.pad_px > 0 && !is_solved(d.method))
        layers.fail("pad_px", "0 for " + method_name(d.method) + " (padding is for the solved methods: layered3d, "
                    "polarization, hr3d, tensor)", std::to_string(d.pad_px), "no padding for a closed-form baseline");
    d.layer_bits = layers.integer("bits", d.layer_bits, 1, 16);
    d.layer_gamma = layers.number("gamma", d.layer_gamma, {0.2, 5.0});
    const std::string type = layers.string("type", d.method == Method::polarization ? "polarization_rotating" : "attenuating",
                                           {"attenuating", "polarization_rotating"});
    if ((type == "polarization_rotating") != (d.method == Method::polarization))
        layers.fail("type", d.method == Method::polarization ? "polarization_rotating" : "attenuating",
                    type, fmt::format("the {} method needs {} layers", method_name(d.method),
                                      d.method == Method::polarization ? "polarization-rotating" : "attenuating"));

    d.frames = root.integer("frames", default_frame_count(d.method), 1, 64);
    if (d.frames > 1 && (d.method == Method::layered3d || d.method == Method::polarization ||
                         d.method == Method::parallax_barrier || d.method == Method::lenslet))
        root.fail("frames", "1 for " + method_name(d.method) + " (time multiplexing is hr3d's and tensor's)",
                  std::to_string(d.frames), "this method shows one frame");
    if (d.method == Method::hr3d && d.layer_count() != 2)
        layers.fail(layers.has("depths_mm") ? "depths_mm" : "count", "2 layers for hr3d", std::to_string(d.layer_count()),
                    "HR3D is a dual-layer display");

    const ConfigNode backlight = root.child("backlight");
    const std::string bl = backlight.string("type", "uniform", {"uniform", "directional"});
    d.directional_backlight = bl == "directional";
    d.backlight_angular = backlight.integer("angular_samples", d.backlight_angular, 2, 16);
    if (d.directional_backlight && d.method != Method::tensor)
        backlight.fail("type", "uniform (a directional backlight is a tensor display mode)", bl, "not supported by this method");
    // The backlight plane sits `gap_mm` behind the rear layer (0: at its depth).
    d.backlight_gap_mm = backlight.number("gap_mm", d.backlight_gap_mm, {0.0, 1000.0});
    if (backlight.has("peak_nits")) d.peak_nits = backlight.number("peak_nits", 500.0, {0.1, 100000.0});

    if (const Json* fov = root.raw("fov_deg"); fov && fov->is_number()) {
        d.fov_x_deg = d.fov_y_deg = root.number("fov_deg", 10.0, {0.0, 120.0, true});
        d.fov_given = true;
    } else if (fov) {
        const auto f = root.numbers("fov_deg", {10.0, 10.0}, 2, {0.0, 120.0, true});
        d.fov_x_deg = f[0], d.fov_y_deg = f[1];
        d.fov_given = true;
    }
    if (root.has("views")) {
        const auto v = root.numbers("views", {}, 2, {1.0, 64.0});
        d.views = std::make_pair(int(v[0]), int(v[1]));
    }
    d.barrier_views = root.child("baseline").integer("views", d.barrier_views, 2, 32);

    d.dof_curve = root.child("evaluate").boolean("dof_curve", d.dof_curve);
    const ConfigNode s = root.child("solver");
    SolverParams& p = d.solver;
    const std::string def = default_solver(d.method);
    std::vector<std::string> allowed;
    if (d.method == Method::layered3d) allowed = {"sart", "projected_gradient"};
    else allowed = {def};
    p.name = s.string("name", def, allowed);
    p.iterations = s.integer("iterations", d.method == Method::hr3d || d.method == Method::tensor ? 50 : 15, 1, 10000);
    p.tolerance_db = s.number("tolerance_db", p.tolerance_db, {0.0, 100.0});
    p.brightness = s.number("brightness", p.brightness, {0.0, 1.0, true});
    p.min_transmittance = s.number("min_transmittance", p.min_transmittance, {0.0, 1.0, true});
    if (p.min_transmittance >= 1.0) s.fail("min_transmittance", "(0, 1)", "1", "no attenuation range left");
    p.seed = unsigned(s.integer("seed", int(p.seed), 0, 1 << 30));
    p.track_psnr = s.boolean("track_psnr", p.track_psnr);
    return d;
}

Json to_json(const LightFieldDisplay& d) {
    Json j = {{"type", "lightfield"},
              {"method", method_name(d.method)},
              {"layers",
               {{"depths_mm", d.depths_mm}, {"pitch_mm", d.pitch_mm}, {"bits", d.layer_bits}, {"gamma", d.layer_gamma},
                {"type", d.method == Method::polarization ? "polarization_rotating" : "attenuating"}}},
              {"frames", d.frames},
              {"backlight", {{"type", d.directional_backlight ? "directional" : "uniform"}}},
              {"fov_deg", {d.fov_x_deg, d.fov_y_deg}},
              {"solver",
               {{"name", d.solver.name}, {"iterations", d.solver.iterations}, {"tolerance_db", d.solver.tolerance_db},
                {"brightness", d.solver.brightness}, {"min_transmittance", d.solver.min_transmittance},
                {"seed", d.solver.seed}}}};
    if (d.directional_backlight) {
        j["backlight"]["angular_samples"] = d.backlight_angular;
        j["backlight"]["gap_mm"] = d.backlight_gap_mm;
    }
    if (d.peak_nits) j["backlight"]["peak_nits"] = *d.peak_nits;
    if (d.resolution) j["layers"]["resolution"] = {d.resolution->first, d.resolution->second};
    if (d.pad_px > 0) j["layers"]["pad_px"] = d.pad_px;
    if (d.solver.track_psnr) j["solver"]["track_psnr"] = true;
    if (d.method == Method::parallax_barrier || d.method == Method::lenslet) j["baseline"] = {{"views", d.barrier_views}};
    return j;
}

void validate(const LightFieldDisplay& d, const LightField& lf) {
    const std::string& f = d.source;
    const int pw = lf.width() + 2 * d.pad_px, ph = lf.height() + 2 * d.pad_px;
    if (d.resolution && (d.resolution->first != pw || d.resolution->second != ph))
        throw_user_error(f, "/layers/resolution",
                         d.pad_px > 0 ? fmt::format("[{}, {}] (the light field's views plus pad_px {} on every side)", pw, ph,
                                                    d.pad_px)
                                      : fmt::format("[{}, {}] (the light field's views)", pw, ph),
                         fmt::format("[{}, {}]", d.resolution->first, d.resolution->second),
                         "the layers must have the resolution of the light field's views");
    if (d.views && (d.views->first != lf.rows() || d.views->second != lf.cols()))
        throw_user_error(f, "/views", fmt::format("[{}, {}] (the light field's grid of views)", lf.rows(), lf.cols()),
                         fmt::format("[{}, {}]", d.views->first, d.views->second), "the display's views differ from the light field's");
    const int W = d.resolution ? d.resolution->first : lf.width();
    const int H = d.resolution ? d.resolution->second : lf.height();
    // The outermost view shifts a layer at depth z by |z|·tan(fov/2)/pitch pixels;
    // beyond a quarter of the layer, the outer views keep less than half their rays.
    const double tx = std::tan(d.fov_x_deg * 0.5 * std::numbers::pi / 180.0);
    const double ty = std::tan(d.fov_y_deg * 0.5 * std::numbers::pi / 180.0);
    double zmax = 0;
    for (double z : d.depths_mm) zmax = std::max(zmax, std::abs(z));
    const double sx = lf.cols() > 1 ? zmax * tx / d.pitch_mm : 0.0;
    const double sy = lf.rows() > 1 ? zmax * ty / d.pitch_mm : 0.0;
    if (sx > 0.25 * W || sy > 0.25 * H)
        throw_user_error(f, "/layers/depths_mm",
                         fmt::format("layers within |z| <= {:.4g} mm (the outermost view may shift a layer by at most a "
                                     "quarter of its {}x{} pixels at pitch {} mm and field of view {}°x{}°)",
                                     std::min(0.25 * W * d.pitch_mm / std::max(tx, 1e-12),
                                              0.25 * H * d.pitch_mm / std::max(ty, 1e-12)),
                                     W, H, d.pitch_mm, d.fov_x_deg, d.fov_y_deg),
                         fmt::format("|z| = {:.4g} mm shifts {:.1f} x {:.1f} pixels", zmax, sx, sy),
                         "layers deeper than the field of view can sample");
    // Cells of n x n layer pixels: at least one cell each way.
    if (d.directional_backlight && (d.backlight_angular > W || d.backlight_angular > H))
        throw_user_error(f, "/backlight/angular_samples",
                         fmt::format("2 to {} (cells of n x n layer pixels, at least one each way on the {}x{} layers)",
                                     std::min({16, W, H}), W, H),
                         std::to_string(d.backlight_angular), "backlight cells larger than the layers");
    if (d.method == Method::lenslet && (W < d.barrier_views || H < d.barrier_views))
        throw_user_error(f, "/baseline/views", fmt::format("at most {} pixels per lens", std::min(W, H)),
                         std::to_string(d.barrier_views), "lenses larger than the panel");
}

int default_layer_count(Method m) {
    switch (m) {
        case Method::hr3d:
        case Method::parallax_barrier:
        case Method::lenslet: return 2;
        case Method::tensor:
        case Method::polarization: return 3;
        default: return 5;
    }
}

int default_frame_count(Method m) { return m == Method::hr3d || m == Method::tensor ? 3 : 1; }

bool is_solved(Method m) { return m != Method::parallax_barrier && m != Method::lenslet; }

LightFieldDisplay default_display(Method m, int layers, int frames) {
    LightFieldDisplay d;
    d.method = m;
    d.depths_mm = even_depths(layers, 16.7);
    d.frames = frames;
    d.solver.name = default_solver(m);
    d.solver.iterations = m == Method::hr3d || m == Method::tensor ? 50 : 15;
    d.source = "built-in " + method_name(m);
    return d;
}

}  // namespace compdisp::lightfield

namespace compdisp::lightfield {

void adopt_content_geometry(LightFieldDisplay& d, const LightFieldGeometry& g, const std::string& content_file) {
    const std::string both = fmt::format("{} and {}", d.source, content_file);
    if (g.pitch_mm) {
        if (d.pitch_given && std::abs(*g.pitch_mm - d.pitch_mm) > 0.01 * std::max(*g.pitch_mm, d.pitch_mm))
            throw_user_error(both, "/layers/pitch_mm",
                             fmt::format("the content's pitch {:.6g} mm (from {}'s size_mm / pitch_mm), within 1 %", *g.pitch_mm,
                                         content_file),
                             fmt::format("{:.6g} mm in {}", d.pitch_mm, d.source), "the display's pitch contradicts the content's");
        if (!d.pitch_given) d.pitch_mm = *g.pitch_mm;
        d.pitch_from = d.pitch_given ? "display" : "content";
    } else {
        d.pitch_from = d.pitch_given ? "display" : "default";
    }
    if (g.fov_given) {
        if (d.fov_given && (std::abs(g.fov_x_deg - d.fov_x_deg) > 0.01 || std::abs(g.fov_y_deg - d.fov_y_deg) > 0.01))
            throw_user_error(both, "/fov_deg",
                             fmt::format("the content's field of view [{:.6g}, {:.6g}]° (from {}'s fov_deg), within 0.01°",
                                         g.fov_x_deg, g.fov_y_deg, content_file),
                             fmt::format("[{:.6g}, {:.6g}]° in {}", d.fov_x_deg, d.fov_y_deg, d.source),
                             "the display's field of view contradicts the content's");
        if (!d.fov_given) d.fov_x_deg = g.fov_x_deg, d.fov_y_deg = g.fov_y_deg;
        d.fov_from = d.fov_given ? "display" : "content";
    } else {
        d.fov_from = d.fov_given ? "display" : "default";
    }
}

}  // namespace compdisp::lightfield
