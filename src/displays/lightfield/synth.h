// Procedural light fields: textured rectangles at chosen depths (inside and
// outside the layer stack), occluding each other, over a gradient background,
// rendered by ray casting with the display's ray parametrization (a ray at
// display-plane position x in direction v meets depth z at x + z·v).
#pragma once

#include <array>
#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/lightfield.h"
#include "displays/lightfield/geometry.h"

namespace compdisp::lightfield {

enum class Texture { checker, stripes, rings, noise, chirp };

struct ScenePlane {
    double depth_mm = 0;                  // positive towards the viewer
    std::array<double, 2> center_mm{0, 0};
    std::array<double, 2> size_mm{20, 20};
    Texture texture = Texture::checker;
    double period_mm = 2.0;               // checker square / stripe / ring period; chirp: the longest period
    std::array<std::array<double, 3>, 2> colors{{{0.9, 0.9, 0.9}, {0.1, 0.1, 0.1}}};  // sRGB-encoded
    unsigned seed = 1;                    // noise
};

struct Scene {
    std::string source;
    int rows = 7, cols = 7;               // views
    int width = 256, height = 192;        // pixels per view
    double pitch_mm = 0.25;
    double fov_x_deg = 10.0, fov_y_deg = 10.0;
    std::array<double, 3> background_top{0.55, 0.7, 0.9}, background_bottom{0.15, 0.12, 0.1};  // sRGB
    double background_depth_mm = -40.0;
    std::vector<ScenePlane> planes;
    int supersample = 2;                  // per axis
};

Scene parse_scene(const ConfigNode& root);
Json to_json(const Scene& s);
// The built-in demo scene (three planes: behind, inside and in front of a 16.7 mm stack).
Scene demo_scene(int width, int height, int rows, int cols);

// Renders one view (sRGB-encoded values in [0, 1]).
Image render_scene_view(const Scene& s, ViewDirection dir);
LightField render_scene(const Scene& s);

// Writes view_RR_CC.png (8-bit sRGB), lightfield.json (manifest with the field
// of view and size) and scene.json into `dir` (which must exist).
void write_lightfield(const Scene& s, const LightField& lf, const std::filesystem::path& dir);

}  // namespace compdisp::lightfield
