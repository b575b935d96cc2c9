#include "displays/lightfield/synth.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"

namespace compdisp::lightfield {

namespace {
const char* kTextures[] = {"checker", "stripes", "rings", "noise", "chirp"};

std::array<double, 3> colour(const ConfigNode& n, const std::string& key, std::array<double, 3> fallback) {
    const auto v = n.numbers(key, {fallback[0], fallback[1], fallback[2]}, 3, {0.0, 1.0});
    return {v[0], v[1], v[2]};
}

// A smooth hash noise in [0, 1] (value noise on a lattice of `period`).
double lattice(int x, int y, unsigned seed) {
    std::uint32_t h = std::uint32_t(x) * 374761393u + std::uint32_t(y) * 668265263u + seed * 2246822519u;
    h = (h ^ (h >> 13)) * 1274126177u;
    return double((h ^ (h >> 16)) & 0xffffff) / double(0xffffff);
}
double value_noise(double x, double y, unsigned seed) {
    const double fx = std::floor(x), fy = std::floor(y);
    const double tx = x - fx, ty = y - fy;
    const double sx = tx * tx * (3 - 2 * tx), sy = ty * ty * (3 - 2 * ty);
    const int ix = int(fx), iy = int(fy);
    const double a = lattice(ix, iy, seed), b = lattice(ix + 1, iy, seed);
    const double c = lattice(ix, iy + 1, seed), d = lattice(ix + 1, iy + 1, seed);
    return (a * (1 - sx) + b * sx) * (1 - sy) + (c * (1 - sx) + d * sx) * sy;
}

// Mix weight of colour 1 at local plane coordinates (u, v) in mm.
double texture_mix(const ScenePlane& p, double u, double v) {
    const double P = p.period_mm;
    switch (p.texture) {
        case Texture::checker: return ((int(std::floor(u / P)) + int(std::floor(v / P))) & 1) ? 1.0 : 0.0;
        case Texture::stripes: return 0.5 + 0.5 * std::cos(2 * std::numbers::pi * u / P);
        case Texture::rings: return 0.5 + 0.5 * std::cos(2 * std::numbers::pi * std::hypot(u, v) / P);
        case Texture::noise:
            return std::clamp(0.6 * value_noise(u / P, v / P, p.seed) + 0.4 * value_noise(4 * u / P, 4 * v / P, p.seed + 7),
                              0.0, 1.0);
        case Texture::chirp: {
            // Frequency rising linearly from 1/P at the left edge to 8/P at the right.
            const double t = std::clamp(u / p.size_mm[0] + 0.5, 0.0, 1.0);
            const double f0 = 1.0 / P, f1 = 8.0 / P;
            const double phase = 2 * std::numbers::pi * p.size_mm[0] * (f0 * t + 0.5 * (f1 - f0) * t * t);
            return 0.5 + 0.5 * std::cos(phase);
        }
    }
    return 0.0;
}
}  // namespace

Scene parse_scene(const ConfigNode& root) {
    Scene s;
    s.source = root.source();
    root.string("type", "lightfield_scene", {"lightfield_scene"});
    root.string("name", "");
    const auto views = root.numbers("views", {7, 7}, 2, {1.0, 64.0});
    s.rows = int(views[0]), s.cols = int(views[1]);
    const auto res = root.numbers("resolution", {256, 192}, 2, {4.0, 8192.0});
    s.width = int(res[0]), s.height = int(res[1]);
    s.pitch_mm = root.number("pitch_mm", s.pitch_mm, Range::positive());
    if (const Json* fov = root.raw("fov_deg"); fov && fov->is_number()) {
        s.fov_x_deg = s.fov_y_deg = root.number("fov_deg", 10.0, {0.0, 120.0, true});
    } else {
        const auto f = root.numbers("fov_deg", {10.0, 10.0}, 2, {0.0, 120.0, true});
        s.fov_x_deg = f[0], s.fov_y_deg = f[1];
    }
    s.supersample = root.integer("supersample", s.supersample, 1, 8);
    const ConfigNode bg = root.child("background");
    s.background_top = colour(bg, "top", s.background_top);
    s.background_bottom = colour(bg, "bottom", s.background_bottom);
    s.background_depth_mm = bg.number("depth_mm", s.background_depth_mm, {-100000.0, 100000.0});
    for (const ConfigNode& p : root.children("planes")) {
        ScenePlane pl;
        pl.depth_mm = p.require_number("depth_mm", {-10000.0, 10000.0});
        const auto c = p.numbers("center_mm", {0, 0}, 2);
        pl.center_mm = {c[0], c[1]};
        const auto sz = p.numbers("size_mm", {20, 20}, 2, Range::positive());
        pl.size_mm = {sz[0], sz[1]};
        const std::string t = p.string("texture", "checker", {"checker", "stripes", "rings", "noise", "chirp"});
        for (int i = 0; i < 5; ++i)
            if (t == kTextures[i]) pl.texture = Texture(i);
        pl.period_mm = p.number("period_mm", pl.period_mm, Range::positive());
        if (p.has("colors")) {
            const Json* list = p.raw("colors");
            if (!list->is_array() || list->size() != 2)
                p.fail("colors", "two sRGB colours [[r, g, b], [r, g, b]] in [0, 1]", describe_json_value(*list), "wrong colours");
            for (int k = 0; k < 2; ++k) {
                const Json& col = (*list)[std::size_t(k)];
                if (!col.is_array() || col.size() != 3)
                    p.fail("colors", "two sRGB colours [[r, g, b], [r, g, b]] in [0, 1]", describe_json_value(*list), "wrong colours");
                for (int ch = 0; ch < 3; ++ch) {
                    if (!col[std::size_t(ch)].is_number() || col[std::size_t(ch)].get<double>() < 0 || col[std::size_t(ch)].get<double>() > 1)
                        p.fail("colors", "two sRGB colours [[r, g, b], [r, g, b]] in [0, 1]", describe_json_value(*list), "wrong colours");
                    pl.colors[std::size_t(k)][std::size_t(ch)] = col[std::size_t(ch)].get<double>();
                }
            }
        }
        pl.seed = unsigned(p.integer("seed", 1, 0, 1 << 30));
        s.planes.push_back(pl);
    }
    return s;
}

Json to_json(const Scene& s) {
    Json planes = Json::array();
    for (const auto& p : s.planes)
        planes.push_back({{"depth_mm", p.depth_mm}, {"center_mm", p.center_mm}, {"size_mm", p.size_mm},
                          {"texture", kTextures[int(p.texture)]}, {"period_mm", p.period_mm},
                          {"colors", p.colors}, {"seed", p.seed}});
    return {{"type", "lightfield_scene"},
            {"views", {s.rows, s.cols}},
            {"resolution", {s.width, s.height}},
            {"pitch_mm", s.pitch_mm},
            {"fov_deg", {s.fov_x_deg, s.fov_y_deg}},
            {"supersample", s.supersample},
            {"background", {{"top", s.background_top}, {"bottom", s.background_bottom}, {"depth_mm", s.background_depth_mm}}},
            {"planes", planes}};
}

Scene demo_scene(int width, int height, int rows, int cols) {
    Scene s;
    s.source = "built-in demo scene";
    s.width = width, s.height = height, s.rows = rows, s.cols = cols;
    s.pitch_mm = 64.0 / width;  // a 64 mm wide display
    const double w = s.width * s.pitch_mm, h = s.height * s.pitch_mm;
    ScenePlane back{-12.0, {-0.12 * w, -0.05 * h}, {0.55 * w, 0.6 * h}, Texture::noise, 0.06 * w,
                    {{{0.95, 0.75, 0.3}, {0.35, 0.1, 0.05}}}, 3};
    ScenePlane middle{0.0, {0.15 * w, 0.12 * h}, {0.4 * w, 0.45 * h}, Texture::checker, 0.05 * w,
                      {{{0.9, 0.9, 0.85}, {0.1, 0.25, 0.6}}}, 1};
    ScenePlane front{10.0, {-0.05 * w, 0.25 * h}, {0.3 * w, 0.2 * h}, Texture::rings, 0.04 * w,
                     {{{0.2, 0.8, 0.3}, {0.95, 0.95, 0.95}}}, 1};
    s.planes = {back, middle, front};
    return s;
}

Image render_scene_view(const Scene& s, ViewDirection dir) {
    Image img(s.width, s.height, 3, 0.0f, Encoding::srgb);
    // Nearest plane first: the one furthest towards the viewer occludes the rest.
    std::vector<const ScenePlane*> order;
    for (const auto& p : s.planes) order.push_back(&p);
    std::stable_sort(order.begin(), order.end(), [](auto* a, auto* b) { return a->depth_mm > b->depth_mm; });
    const int S = s.supersample;
    const double half_h = 0.5 * s.height * s.pitch_mm;
    parallel_for(0, s.height, [&](std::int64_t j) {
        for (int i = 0; i < s.width; ++i) {
            double acc[3] = {0, 0, 0};
            for (int sy = 0; sy < S; ++sy)
                for (int sx = 0; sx < S; ++sx) {
                    // Display-plane position (mm, origin at the centre, y down).
                    const double x = (i + (sx + 0.5) / S - 0.5 * s.width) * s.pitch_mm;
                    const double y = (double(j) + (sy + 0.5) / S - 0.5 * s.height) * s.pitch_mm;
                    double lin[3];
                    bool hit = false;
                    for (const ScenePlane* p : order) {
                        const double u = x + p->depth_mm * dir.vx - p->center_mm[0];
                        const double v = y + p->depth_mm * dir.vy - p->center_mm[1];
                        if (std::abs(u) > 0.5 * p->size_mm[0] || std::abs(v) > 0.5 * p->size_mm[1]) continue;
                        const double m = texture_mix(*p, u, v);
                        for (int c = 0; c < 3; ++c)
                            lin[c] = srgb_to_linear(float(p->colors[0][c])) * (1 - m) + srgb_to_linear(float(p->colors[1][c])) * m;
                        hit = true;
                        break;
                    }
                    if (!hit) {
                        const double yb = y + s.background_depth_mm * dir.vy;
                        const double t = std::clamp(0.5 + 0.5 * yb / half_h, 0.0, 1.0);
                        for (int c = 0; c < 3; ++c)
                            lin[c] = srgb_to_linear(float(s.background_top[c])) * (1 - t) +
                                     srgb_to_linear(float(s.background_bottom[c])) * t;
                    }
                    for (int c = 0; c < 3; ++c) acc[c] += lin[c];
                }
            for (int c = 0; c < 3; ++c) img.at(i, int(j), c) = linear_to_srgb(float(acc[c] / (S * S)));
        }
    });
    return img;
}

LightField render_scene(const Scene& s) {
    std::vector<Image> views;
    for (const auto& d : RayGeometry::grid_views(s.rows, s.cols, s.fov_x_deg, s.fov_y_deg))
        views.push_back(render_scene_view(s, d));
    LightFieldGeometry g;
    g.fov_x_deg = s.fov_x_deg, g.fov_y_deg = s.fov_y_deg;
    g.width_mm = s.width * s.pitch_mm, g.height_mm = s.height * s.pitch_mm;
    return LightField(s.rows, s.cols, std::move(views), g);
}

void write_lightfield(const Scene& s, const LightField& lf, const std::filesystem::path& dir) {
    Json files = Json::array();
    for (int r = 0; r < lf.rows(); ++r)
        for (int c = 0; c < lf.cols(); ++c) {
            const std::string name = fmt::format("view_{:02}_{:02}.png", r, c);
            write_png(dir / name, lf.view(r, c), 8);
            files.push_back(name);
        }
    const Json manifest = {{"type", "lightfield"},
                           {"rows", lf.rows()},
                           {"cols", lf.cols()},
                           {"fov_deg", {s.fov_x_deg, s.fov_y_deg}},
                           {"size_mm", {s.width * s.pitch_mm, s.height * s.pitch_mm}},
                           {"views", files}};
    write_text_file(dir / "lightfield.json", manifest.dump(2) + "\n");
    write_text_file(dir / "scene.json", to_json(s).dump(2) + "\n");
}

}  // namespace compdisp::lightfield
