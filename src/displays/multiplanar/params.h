// The display description of the `multiplanar` family (docs/multiplanar.md):
// the facets (a preset or a list of corners), the panel bit depth, the viewer
// (a fixed eye, a tracked head path, or a scripted orbit), the content scene,
// and what to simulate and evaluate.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "displays/multiplanar/facets.h"
#include <filesystem>
#include <memory>

#include "render/scene.h"
#include "render/viewer.h"

namespace compdisp::multiplanar {

enum class Method { single_pass, multi_pass };
std::string method_name(Method m);

struct SimulateSettings {
    int image_size = 256;        // the viewer's camera image, longer side, [16, 4096]
    int supersample = 2;         // per axis, [1, 4]
    std::optional<Vec3> third_person_eye;  // default: beside and above the display
};

struct EvaluateSettings {
    bool raskar = true;          // compare against projective texture mapping from a virtual plane
    int virtual_resolution = 0;  // the virtual plane image's longer side; 0 = 4 x the mean facet size
    int seam_band = 6;           // window size along facet edges for the seam measure, [3, 32] px
};

struct MultiplanarDisplay {
    std::vector<Facet> facets;
    std::string preset;          // "" when facets are listed
    Vec3 center{0, 0, 0};
    double radius = 0.15;        // bounding radius of the facets (derived)
    int panel_bits = 8;          // [1, 16]
    double near_z = 0.01, far_z = 100;  // clip planes (world units), 0 < near < far
    Method method = Method::single_pass;
    render::ViewerSettings viewer;
    SimulateSettings simulate;
    EvaluateSettings evaluate;
    const Json* scene = nullptr;  // "scene": an object, or a file name (string); null: built-in
    std::optional<ConfigNode> scene_node;
    // The "scene" resolved by parse_display, so the params outlive the Config:
    // a file name relative to the description, or the inline scene parsed.
    std::optional<std::filesystem::path> scene_file;
    std::shared_ptr<const render::Scene> inline_scene;
    std::string source;
};

MultiplanarDisplay parse_display(const ConfigNode& root);

// Eye positions per frame (time, eye): one for a fixed eye; along a track at
// `fps` with prediction over the latency.
std::vector<render::HeadSample> viewer_frames(const MultiplanarDisplay& d);

}  // namespace compdisp::multiplanar
