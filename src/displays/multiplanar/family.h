// The `multiplanar` family: view-dependent images for displays made of planar
// facets (Harish & Narayanan, TVCG 2013 / VRCAI 2009). docs/multiplanar.md.
#pragma once

#include <filesystem>
#include <optional>

#include "core/config.h"
#include "core/content_options.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "framework/registry.h"
#include "render/camera.h"
#include "render/viewer.h"
#include "render/scene.h"
#include "report/report.h"

namespace compdisp::multiplanar {

struct RunOptions {
    render::ViewerOverride viewer;        // --eye / --track (a file or a recorded UDP stream)
    std::optional<std::string> method;    // --method
    SceneFit scene_fit = SceneFit::fit;   // OBJ/glTF models: fitted into the display's volume (load_content)
};

// `scene`: a scene JSON, an OBJ, or "builtin:NAME"; none: the display's "scene", else the built-in "depths".
void run(const Config& display, const std::optional<std::filesystem::path>& scene, const RunOptions& options,
         OutputDir& out, Report& report, ProgressCallback progress);
void demo(DemoContext& ctx);
void register_family();

// The scene for a display: from a path (JSON, OBJ, glTF, "builtin:NAME") or the
// built-in one sized to the display (extent 0.8 x its radius, at its centre).
// A model file (OBJ, glTF) is fitted into the display's volume with `fit`
// (render::fit_scene_to_volume: bounding sphere 0.8 x radius at the centre);
// a scene JSON places its objects in display coordinates and is never fitted.
render::Scene load_content(const std::optional<std::filesystem::path>& path, const render::Vec3& center,
                           double radius, SceneFit fit = SceneFit::fit);

}  // namespace compdisp::multiplanar
