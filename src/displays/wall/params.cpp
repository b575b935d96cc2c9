#include "displays/wall/params.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::wall {

namespace {

constexpr double kPi = 3.14159265358979323846;

Vec3 vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }
Json vec_json(const Vec3& v) { return Json::array({v.x(), v.y(), v.z()}); }

// A rectangle of width w, height h centred at c with right axis r and up axis u.
Screen rect(const Vec3& c, const Vec3& r, const Vec3& u, double w, double h) {
    return Screen::from_center(c, r, u, w, h);
}

Screen rotated(const Screen& s, int deg) {
    if (deg == 0) return s;
    const Vec3 c = 0.5 * (s.pb + s.pc);
    const double a = deg * kPi / 180;
    const Vec3 r = std::cos(a) * s.right() + std::sin(a) * s.up();
    const Vec3 u = -std::sin(a) * s.right() + std::cos(a) * s.up();
    return rect(c, r, u, s.width(), s.height());
}

// Is point p (on or near s's plane) strictly inside s, by more than `margin`?
bool inside(const Screen& s, const Vec3& p, double margin) {
    if (std::abs(s.normal().dot(p - s.pa)) > 1e-6 * std::max(s.width(), s.height())) return false;
    const double x = s.right().dot(p - s.pa), y = s.up().dot(p - s.pa);
    return x > margin && x < s.width() - margin && y > margin && y < s.height() - margin;
}

}  // namespace

std::string method_name(Method m) {
    switch (m) {
        case Method::garuda: return "garuda";
        case Method::garuda_no_cache: return "garuda_no_cache";
        case Method::replicate: return "replicate";
        case Method::primitive_stream: return "primitive_stream";
    }
    return "garuda";
}

std::vector<std::string> method_names() { return {"garuda", "garuda_no_cache", "replicate", "primitive_stream"}; }

Method method_from_name(const std::string& name, const std::string& file, const std::string& field) {
    for (Method m : {Method::garuda, Method::garuda_no_cache, Method::replicate, Method::primitive_stream})
        if (method_name(m) == name) return m;
    throw_user_error(file, field, "garuda, garuda_no_cache, replicate, primitive_stream", name, "unknown method");
}

std::string Tile::name() const { return fmt::format("tile at column {}, row {}", column, row); }

Vec3 default_eye(const WallJob& job) {
    const Grid& g = job.grid;
    if (g.curve_radius_m > 0) return {0, 0, g.curve_radius_m};
    const double w = g.columns * (g.width_m + g.bezel.left + g.bezel.right);
    return {0, 0, 0.5 * w / std::tan(0.5 * job.viewer.fov_deg * kPi / 180)};
}

std::vector<Tile> layout_tiles(const WallJob& job) {
    const Grid& g = job.grid;
    const Bezel& b = g.bezel;
    const std::string& src = job.source;
    if (b.left + b.right >= g.width_m)
        throw_user_error(src, "/grid/bezel", fmt::format("left + right < the tile's width {} m", g.width_m),
                         fmt::format("{} m", b.left + b.right), "the bezels are wider than the tile");
    if (b.top + b.bottom >= g.height_m)
        throw_user_error(src, "/grid/bezel", fmt::format("top + bottom < the tile's height {} m", g.height_m),
                         fmt::format("{} m", b.top + b.bottom), "the bezels are taller than the tile");
    // The cell of a tile holds its active area and its bezels; g.width_m is the active area.
    const double cw = g.width_m + b.left + b.right, ch = g.height_m + b.top + b.bottom;
    const double W = g.columns * cw, H = g.rows * ch;
    // Without correction the images abut: each tile renders as if there were no bezels.
    const double ccw = job.bezel_corrected ? cw : g.width_m, cch = job.bezel_corrected ? ch : g.height_m;
    const double CW = g.columns * ccw, CH = g.rows * cch;
    auto place = [&](int c, int r, double cellw, double cellh, double total_w, double total_h, bool active) {
        // Centre of the active area along the row (x or arc length) and the column (y).
        const double x = -0.5 * total_w + (c + 0.5) * cellw + (active ? 0.5 * (b.left - b.right) : 0.0);
        const double y = 0.5 * total_h - (r + 0.5) * cellh + (active ? 0.5 * (b.bottom - b.top) : 0.0);
        if (g.curve_radius_m <= 0) return rect({x, y, 0}, {1, 0, 0}, {0, 1, 0}, g.width_m, g.height_m);
        // The row bent round a vertical axis at (0, ·, R): arc length x is the angle x / R.
        const double R = g.curve_radius_m, a = x / R;
        return rect({R * std::sin(a), y, R - R * std::cos(a)}, {std::cos(a), 0, std::sin(a)}, {0, 1, 0}, g.width_m,
                    g.height_m);
    };
    std::vector<Tile> tiles;
    for (int r = 0; r < g.rows; ++r)
        for (int c = 0; c < g.columns; ++c) {
            const TileOverride* o = nullptr;
            for (const auto& ov : job.overrides)
                if (ov.column == c && ov.row == r) o = &ov;
            if (o && o->missing) continue;
            Tile t;
            t.column = c, t.row = r, t.width = g.tile_width, t.height = g.tile_height;
            t.screen = place(c, r, cw, ch, W, H, true);
            t.content = job.bezel_corrected ? t.screen : place(c, r, ccw, cch, CW, CH, false);
            if (o && o->frame) {
                t.screen = t.content = *o->frame;
            } else if (o && o->rotate_deg != 0) {
                t.screen = rotated(t.screen, o->rotate_deg);
                t.content = rotated(t.content, o->rotate_deg);
            }
            tiles.push_back(t);
        }
    if (tiles.empty()) throw_user_error(src, "/tiles", "at least one tile that is not missing", "0 tiles", "no tile left");
    // Overlap: a sample grid of each tile's interior inside another coplanar tile.
    for (std::size_t i = 0; i < tiles.size(); ++i)
        for (std::size_t j = 0; j < tiles.size(); ++j) {
            if (i == j) continue;
            const Screen& a = tiles[i].screen;
            const Screen& o = tiles[j].screen;
            // Far apart: no overlap (keeps the check cheap on large walls).
            if ((0.5 * (a.pb + a.pc) - 0.5 * (o.pb + o.pc)).norm() >
                0.5 * ((a.pb - a.pc).norm() + (o.pb - o.pc).norm()))
                continue;
            const double margin = 1e-6 * std::max(a.width(), a.height());
            for (int sy = 0; sy <= 8; ++sy)
                for (int sx = 0; sx <= 8; ++sx) {
                    const Vec3 p = a.point_at(0.001 + 0.998 * sx / 8.0, 0.001 + 0.998 * sy / 8.0);
                    if (inside(tiles[j].screen, p, margin))
                        throw_user_error(src, "/tiles", "tiles whose active areas do not overlap",
                                         fmt::format("{} and {}", tiles[i].name(), tiles[j].name()),
                                         "two tiles overlap");
                }
        }
    // The eye must be in front of every tile.
    for (const Tile& t : tiles) {
        for (const Screen* s : {&t.screen, &t.content})
            if (s->eye_distance(job.eye) <= 1e-9)
                throw_user_error(src, "/viewer/eye", "an eye in front of every tile (on the side of its normal)",
                                 fmt::format("({}, {}, {}) against {}", job.eye.x(), job.eye.y(), job.eye.z(), t.name()),
                                 "the eye is behind a tile");
    }
    return tiles;
}

WallJob parse_job(const ConfigNode& root) {
    WallJob job;
    job.source = root.source();
    root.require_string("type", {"wall"});
    job.name = root.string("name", "");
    job.method = method_from_name(root.string("method", "garuda"), job.source, root.path_of("method"));
    job.bezel_corrected = root.boolean("bezel_corrected", true);

    const ConfigNode grid = root.child("grid");
    Grid& g = job.grid;
    g.columns = grid.integer("columns", g.columns, 1, 32);
    g.rows = grid.integer("rows", g.rows, 1, 32);
    g.tile_width = grid.integer("tile_width", g.tile_width, 1, 8192);
    g.tile_height = grid.integer("tile_height", g.tile_height, 1, 8192);
    g.width_m = grid.number("width_m", g.width_m, Range{0.0, 100.0, true});
    g.height_m = grid.number("height_m", g.height_m, Range{0.0, 100.0, true});
    g.curve_radius_m = grid.number("curve_radius_m", 0, Range{0.0, 1000.0});
    const ConfigNode bezel = grid.child("bezel");
    if (const double all = bezel.number("all", -1, Range{-1, 10}); all >= 0) g.bezel = {all, all, all, all};
    g.bezel.left = bezel.number("left", g.bezel.left, Range{0, 10});
    g.bezel.right = bezel.number("right", g.bezel.right, Range{0, 10});
    g.bezel.top = bezel.number("top", g.bezel.top, Range{0, 10});
    g.bezel.bottom = bezel.number("bottom", g.bezel.bottom, Range{0, 10});

    for (const ConfigNode& t : root.children("tiles")) {
        TileOverride o;
        o.column = t.require_integer("column", 0, g.columns - 1);
        o.row = t.require_integer("row", 0, g.rows - 1);
        o.missing = t.boolean("missing", false);
        o.rotate_deg = t.integer("rotate_deg", 0, 0, 270);
        if (o.rotate_deg % 90 != 0)
            t.fail("rotate_deg", "0, 90, 180 or 270", std::to_string(o.rotate_deg), "a panel turns in quarter turns");
        if (t.has("frame")) {
            const ConfigNode f = t.child("frame");
            Screen s{vec3(f.numbers("pa", {}, 3)), vec3(f.numbers("pb", {}, 3)), vec3(f.numbers("pc", {}, 3))};
            if (!(s.width() > 1e-9 && s.height() > 1e-9) || std::abs(s.right().dot(s.up())) > 1e-6)
                f.fail("pa", "three corners of a rectangle of non-zero size (pb - pa perpendicular to pc - pa)",
                       fmt::format("width {} m, height {} m", s.width(), s.height()), "not a tile's frame");
            o.frame = s;
        }
        job.overrides.push_back(o);
    }

    const ConfigNode viewer = root.child("viewer");
    job.viewer.fov_deg = viewer.number("fov_deg", job.viewer.fov_deg, Range{1.0, 170.0});
    if (viewer.has("eye")) job.viewer.eye = vec3(viewer.numbers("eye", {}, 3));

    const ConfigNode path = root.child("camera_path");
    CameraPath& cp = job.path;
    cp.frames = path.integer("frames", cp.frames, 1, 100000);
    cp.fps = path.number("fps", cp.fps, Range{0.0, 1000.0, true});
    for (const ConfigNode& k : path.children("keyframes")) {
        PathKey key;
        key.t = k.require_number("t", Range{0, 1e6});
        key.position = vec3(k.numbers("position", {}, 3));
        key.target = vec3(k.numbers("target", {}, 3));
        if ((key.position - key.target).norm() < 1e-12)
            k.fail("target", "a point other than the position", "the position", "the camera looks nowhere");
        if (!cp.keys.empty() && key.t <= cp.keys.back().t)
            k.fail("t", fmt::format("> {} (keyframes in time order)", cp.keys.back().t), std::to_string(key.t),
                   "keyframes out of order");
        cp.keys.push_back(key);
    }
    cp.builtin = path.string("builtin", cp.keys.empty() ? "slow_pan" : "",
                             {"", "static", "slow_pan", "fast_pan", "zoom_out", "fly_through"});
    if (cp.builtin.empty() && cp.keys.empty())
        path.fail("keyframes", "at least one keyframe, or a built-in path", "none", "no camera path");

    const ConfigNode scene = root.child("scene");
    if (scene.has("file")) job.scene_file = scene.file_path("file").string();
    job.scene.builtin = scene.string("builtin", job.scene.builtin);
    job.scene.objects = scene.integer("objects", job.scene.objects, 1, 10'000'000);
    job.scene.seed = std::uint64_t(scene.integer("seed", 1, 0, 1 << 30));
    job.scene.triangles_per_object = scene.integer("triangles_per_object", job.scene.triangles_per_object, 12, 100000);
    job.scene.animated_fraction = scene.number("animated_fraction", job.scene.animated_fraction, Range{0, 1});

    const ConfigNode net = root.child("network");
    job.network.timeout_s = net.number("timeout_s", job.network.timeout_s, Range{0.0, 3600.0, true});
    job.network.cache_bytes = std::size_t(net.number("cache_mib", double(job.network.cache_bytes >> 20), Range{0, 1 << 20}) *
                                          double(1 << 20));
    job.network.ranks = net.integer("ranks", 0, 0, 4097);
    job.network.transport = net.string("transport", "auto", {"auto", "in_process", "mpi"});
    job.near_z = root.number("near", job.near_z, Range::positive());
    job.far_z = root.number("far", job.far_z, Range{job.near_z, 1e9, true});

    job.eye = job.viewer.eye ? *job.viewer.eye : default_eye(job);
    job.tiles = layout_tiles(job);
    if (job.network.ranks > 0 && int(job.tiles.size()) + 1 > job.network.ranks)
        throw_user_error(job.source, "/network/ranks",
                         fmt::format("at least {} ranks (one server + one per tile)", job.tiles.size() + 1),
                         std::to_string(job.network.ranks), "more tiles than ranks");
    return job;
}

Json to_json(const WallJob& j) {
    Json tiles = Json::array();
    for (const Tile& t : j.tiles)
        tiles.push_back({{"column", t.column}, {"row", t.row}, {"width", t.width}, {"height", t.height},
                         {"pa", vec_json(t.screen.pa)}, {"pb", vec_json(t.screen.pb)}, {"pc", vec_json(t.screen.pc)}});
    return {{"name", j.name},
            {"method", method_name(j.method)},
            {"grid", {{"columns", j.grid.columns}, {"rows", j.grid.rows}, {"tile_width", j.grid.tile_width},
                      {"tile_height", j.grid.tile_height}, {"width_m", j.grid.width_m}, {"height_m", j.grid.height_m},
                      {"bezel", {j.grid.bezel.left, j.grid.bezel.right, j.grid.bezel.top, j.grid.bezel.bottom}},
                      {"curve_radius_m", j.grid.curve_radius_m}}},
            {"bezel_corrected", j.bezel_corrected},
            {"eye", vec_json(j.eye)},
            {"camera_path", {{"builtin", j.path.builtin}, {"keyframes", j.path.keys.size()}, {"frames", j.path.frames},
                             {"fps", j.path.fps}}},
            {"scene", {{"builtin", j.scene_file ? *j.scene_file : j.scene.builtin}, {"objects", j.scene.objects},
                       {"seed", j.scene.seed}, {"triangles_per_object", j.scene.triangles_per_object}}},
            {"network", {{"timeout_s", j.network.timeout_s}, {"cache_bytes", j.network.cache_bytes}, {"transport", j.network.transport}}},
            {"tiles", tiles}};
}

std::string monitors_description() {
    // Four 24" monitors (0.52 x 0.32 m at 1920 x 1200 here scaled to 320 x 200 px: 1.625 mm pixels) with
    // 13 mm bezels (8 px) on every side.
    return R"({
  "type": "wall", "name": "2x2 desktop monitors with bezels", "method": "garuda",
  "grid": {"columns": 2, "rows": 2, "tile_width": 320, "tile_height": 200, "width_m": 0.52, "height_m": 0.325,
           "bezel": {"all": 0.013}},
  "viewer": {"eye": [0.0, 0.0, 1.2]},
  "camera_path": {"builtin": "slow_pan", "frames": 4},
  "scene": {"builtin": "city", "objects": 400, "seed": 7}
})";
}

std::string garuda_description() {
    // Garuda's wall: 4 rows x 5 columns of 1024 x 768 projection tiles (16 Mpixel), 1.024 x 0.768 m each (1 mm pixels), with
    // 2 mm mullions (2 px) between them.
    return R"({
  "type": "wall", "name": "Garuda-like 4x5 wall of 1024x768 projectors", "method": "garuda",
  "grid": {"columns": 5, "rows": 4, "tile_width": 1024, "tile_height": 768, "width_m": 1.024, "height_m": 0.768,
           "bezel": {"all": 0.001}},
  "viewer": {"fov_deg": 70},
  "camera_path": {"builtin": "slow_pan", "frames": 3},
  "scene": {"builtin": "city", "objects": 20000, "seed": 3, "triangles_per_object": 48},
  "network": {"timeout_s": 20}
})";
}

std::string curved_description() {
    // Five panels in a row bent round the viewer (radius 1.5 m), one mounted upside down.
    return R"({
  "type": "wall", "name": "a curved row of five panels", "method": "garuda",
  "grid": {"columns": 5, "rows": 1, "tile_width": 160, "tile_height": 240, "width_m": 0.4, "height_m": 0.6,
           "bezel": {"all": 0.01}, "curve_radius_m": 1.5},
  "tiles": [{"column": 4, "row": 0, "rotate_deg": 180}],
  "camera_path": {"builtin": "fast_pan", "frames": 3},
  "scene": {"builtin": "city", "objects": 600, "seed": 11}
})";
}

}  // namespace compdisp::wall
