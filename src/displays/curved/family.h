// The `curved` family: view-dependent base textures for curved (parametric)
// displays — spheres, domes, cylinders, a torus patch (Harish & Narayanan,
// "View Dependent Parametric Displays", JVRC 2011). docs/curved.md.
#pragma once

#include <filesystem>
#include <optional>

#include "core/config.h"
#include "core/content_options.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "displays/curved/params.h"
#include "framework/registry.h"
#include "render/camera.h"
#include "render/viewer.h"
#include "render/scene.h"
#include "report/report.h"

namespace compdisp::curved {

struct RunOptions {
    render::ViewerOverride viewer;  // --eye / --track
    SceneFit scene_fit = SceneFit::fit;  // OBJ/glTF models seen from outside: fitted inside the surface
};

// `scene`: a scene JSON, an OBJ, or "builtin:NAME"; none: the display's "scene", else a built-in one sized to the display.
void run(const Config& display, const std::optional<std::filesystem::path>& scene, const RunOptions& options,
         OutputDir& out, Report& report, ProgressCallback progress);
void demo(DemoContext& ctx);
void register_family();

// The default content: outside viewers see the built-in 'depths' scene inside
// the surface; inside viewers a 'checker_room' around the display.
render::Scene default_scene(const CurvedDisplay& d, const std::optional<std::string>& builtin = std::nullopt);

// A user's scene file. An OBJ/glTF model seen from outside is fitted (with
// `fit`) into the largest ball inside the surface: its bounding sphere 0.95 x
// that radius at the surface's centre, as the built-in scene is; models seen
// from inside and scene JSON files keep their coordinates (display metres).
render::Scene load_user_scene(const CurvedDisplay& d, const std::filesystem::path& path, SceneFit fit = SceneFit::fit);

}  // namespace compdisp::curved
