// The display description of the `curved` family (docs/curved.md): the
// surface and its texture mapping, which side the viewer is on, the base
// texture's size and bit depth, the tessellation threshold, the viewer (a fixed
// eye, a head track or a scripted orbit), the content scene, and simulation settings.
#pragma once

#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "displays/curved/surface.h"
#include <filesystem>
#include <memory>

#include "render/scene.h"
#include "render/viewer.h"

namespace compdisp::curved {

enum class Method { tessellation, ray_cast };
std::string method_name(Method m);
enum class ViewSide { outside, inside };

struct CurvedDisplay {
    std::shared_ptr<const ParametricSurface> surface;
    MappingKind mapping = MappingKind::equirectangular;
    double fisheye_fov_deg = 180;
    ViewSide side = ViewSide::outside;
    int texture_width = 1024, texture_height = 512;  // base texture
    int panel_bits = 8;
    double threshold_px = 1.0;   // tessellation: longest projected edge piece, base-texture px, [0.1, 64]
    int max_level = 8;           // GL tessellation level cap, [1, 64] (the pre-pass splits triangles to fit)
    double near_z = 0.01, far_z = 100;
    Method method = Method::tessellation;
    render::ViewerSettings viewer;
    int simulate_size = 256, supersample = 2, mesh_segments = 256;
    std::optional<Vec3> third_person_eye;
    const Json* scene = nullptr;
    std::optional<ConfigNode> scene_node;
    // The "scene" resolved by parse_display, so the params outlive the Config:
    // a file name relative to the description, or the inline scene parsed.
    std::optional<std::filesystem::path> scene_file;
    std::shared_ptr<const render::Scene> inline_scene;
    std::string source;

    TextureMapping texture_mapping() const { return TextureMapping(mapping, *surface, fisheye_fov_deg); }
};

CurvedDisplay parse_display(const ConfigNode& root);

// Rejects an eye on the surface or on the wrong side of it (UserError naming
// the file, `field` and the allowed side).
void check_eye(const CurvedDisplay& d, const Vec3& eye, const std::string& field);

// Eye positions per frame: one for a fixed eye; along a track at fps, predicted over the latency.
std::vector<render::HeadSample> viewer_frames(const CurvedDisplay& d);

}  // namespace compdisp::curved
