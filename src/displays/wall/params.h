// The `wall` display description ("type": "wall", docs/wall.md "Description"):
// a grid of tiles (resolution, physical size, bezels per side), per-tile
// overrides (missing, rotated, an explicit frame of three corners), an
// optional curved row, the viewer, the camera path, the scene, the protocol's
// settings and the method, read field by field with ranges.
#pragma once

#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "render/camera.h"

namespace compdisp::wall {

using render::Mat4;
using render::Screen;
using render::Vec3;

enum class Method {
    garuda,            // server-side culling, only newly visible objects sent, client LRU cache (default)
    garuda_no_cache,   // the same with a zero cache: every visible object every frame
    replicate,         // the whole scene to every client once (Equalizer / OpenSG clusters)
    primitive_stream,  // every visible triangle every frame, in world space (Chromium)
};
std::string method_name(Method m);
Method method_from_name(const std::string& name, const std::string& file, const std::string& field);
std::vector<std::string> method_names();

// Hidden widths around each tile's active area (metres).
struct Bezel {
    double left = 0.01, right = 0.01, top = 0.01, bottom = 0.01;
};

struct TileOverride {
    int column = 0, row = 0;
    bool missing = false;
    int rotate_deg = 0;            // 0, 90, 180, 270: the panel turned in its plane about its centre
    std::optional<Screen> frame;   // three corners (metres, wall space): replaces the grid's placement
};

struct Grid {
    int columns = 2, rows = 2;
    int tile_width = 320, tile_height = 240;  // pixels
    double width_m = 0.4, height_m = 0.3;     // the active area of a tile
    Bezel bezel;
    double curve_radius_m = 0;                // > 0: the columns on a cylinder about a vertical axis in front
};

struct Viewer {
    std::optional<Vec3> eye;  // wall space (metres; the wall's centre at the origin, its normal +z)
    double fov_deg = 60;      // without an eye: centred at the distance where the wall spans this angle
};

struct PathKey {
    double t = 0;            // seconds
    Vec3 position{0, 0, 5};  // world
    Vec3 target{0, 0, 0};
};

struct CameraPath {
    std::string builtin = "slow_pan";  // static, slow_pan, fast_pan, zoom_out, fly_through ("" with keyframes)
    std::vector<PathKey> keys;
    int frames = 4;
    double fps = 30;
};

struct SceneSpec {
    std::string builtin = "city";  // "city" (procedural) or a render-core built-in ("depths", ...)
    int objects = 400;
    std::uint64_t seed = 1;
    int triangles_per_object = 12;
    double animated_fraction = 0.02;
};

struct Network {
    double timeout_s = 5;
    std::size_t cache_bytes = std::size_t(256) << 20;
    int ranks = 0;  // 0: one per tile + the server; under mpirun the world size
    std::string transport = "auto";  // auto (MPI under mpirun, else in-process), in_process, mpi
};

// One tile of the wall after the layout and its overrides.
struct Tile {
    int column = 0, row = 0;
    int width = 0, height = 0;  // pixels
    Screen screen;              // the active area (where its pixels physically are)
    Screen content;             // the rectangle its frustum is computed for (= screen when bezel-corrected)
    std::string name() const;
};

struct WallJob {
    std::string name, source;
    Grid grid;
    std::vector<TileOverride> overrides;
    Viewer viewer;
    CameraPath path;
    SceneSpec scene;
    std::optional<std::string> scene_file;  // "scene": {"file": ...}, resolved against the description
    Network network;
    bool bezel_corrected = true;
    Method method = Method::garuda;
    double near_z = 0.05, far_z = 4000;
    // Derived by parse: the tiles in rank order (row-major, missing tiles left out) and the eye.
    std::vector<Tile> tiles;
    Vec3 eye{0, 0, 1};
};

WallJob parse_job(const ConfigNode& root);
// The tiles of `job` (its grid, overrides and correction flag), refusing
// overlapping tiles, bezels wider than a tile and eyes behind a tile.
std::vector<Tile> layout_tiles(const WallJob& job);
Vec3 default_eye(const WallJob& job);
Json to_json(const WallJob& job);

// Built-in descriptions (the examples' text, used by the demo and the tests).
std::string monitors_description();   // examples/wall/monitors_2x2.json
std::string garuda_description();     // examples/wall/garuda_4x5.json
std::string curved_description();     // examples/wall/curved_row.json

}  // namespace compdisp::wall
