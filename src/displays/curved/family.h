// The `curved` family on the contract of src/framework/family.h:
// view-dependent base textures for curved (parametric) displays — spheres,
// domes, cylinders, a torus patch (Harish & Narayanan, "View Dependent
// Parametric Displays", JVRC 2011). docs/curved.md.
//
//   generate  scene + surface + viewer (an eye, or the frames of a head track)
//             -> per viewer frame the base texture (panel codes), by per-vertex
//             ray casting with tessellation shaders ("tessellation") or by
//             per-texel ray casting ("ray_cast"); for the first frame also the
//             untessellated baseline (level 1: straight edges between the
//             projected vertices) and the patch lists (for edge deviation)
//   simulate  the first frame's base texture on the physical surface seen from
//             the eye and from a third-person camera (simulate_view); with them
//             the references written beside them: the per-texel ray-cast base
//             texture and the scene ray-cast through the viewer's pixels
//   evaluate  full: base-texture PSNR against the ray-cast reference (with
//             and without tessellation), edge deviation from the exact curves
//             (with and without), viewer PSNR vs the ideal display and vs the
//             scene. fast: skips the edge-deviation measurement and the ideal
//             display's view (the PSNRs against the reference remain: the
//             reference itself is part of the simulation, it is written).
//
// The GL context: one per run, created by load() and held by the Content
// (shared_ptr); generate copies it into the Signals, so simulate draws with
// the same context on the runner's thread.
#pragma once

#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/content_options.h"
#include "core/image.h"
#include "core/quantize.h"
#include "displays/common/view_signals.h"
#include "displays/curved/generate.h"
#include "displays/curved/params.h"
#include "framework/family.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/scene.h"
#include "report/report.h"

namespace compdisp::curved {

struct Family {
    using Params = CurvedDisplay;
    using Content = view::SceneContent;  // the scene and the run's GL context (see above)
    // What generate derived for the first viewer frame, kept for simulate and evaluate.
    struct FirstFrame {
        double t = 0;
        Vec3 eye{0, 0, 0};
        Image method;        // the method's base texture before quantization (linear)
        Image tessellated;   // the tessellation's (= method for "tessellation")
        Image untessellated; // level 1
        PatchList patches, flat_patches;
        TessellationGenerator::Stats stats, flat_stats;
    };
    struct Signals {
        std::vector<CodeImage> textures;  // per viewer frame: the base texture, panel_bits sRGB codes
        Json frame_list = Json::array();  // per frame: eye, tessellation timing, patches
        std::shared_ptr<const FirstFrame> first;
        std::shared_ptr<const render::Scene> scene;
        std::shared_ptr<render::GlContext> gl;
    };
    struct Perceived {
        std::shared_ptr<const FirstFrame> first;
        Image shown;              // the first base texture as shown (codes decoded, linear)
        Image reference;          // per-texel ray casting (the ground truth base texture)
        double ray_cast_ms = 0;   // its time
        render::PinholeCamera camera;
        Image viewer, mask;       // mask: 1 where every subsample sees the display
        Image ground_truth;       // the scene ray-cast through the viewer's pixels (masked)
        Image third_person;
        Vec3 third_person_eye{0, 0, 0};
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   comparison: tessellation and ray_cast on the same display.
    //   validate: every viewer frame's eye is checked (side, not on the surface).
    //   load: the scene (request path, "builtin:NAME", else the description's "scene",
    //     else default_scene) and the run's GL context.
    //   write: signals/base_texture.png (signals/frameNNNNN/base_texture.png along a
    //     track); perceived/base_texture_reference.png, base_texture_untessellated.png,
    //     viewer.exr, viewer.png, ground_truth.png, third_person.png.
    //   details: frames, the first frame's patch and tessellation statistics, surface, mapping, view, triangles, renderer.
    //   demo_cases: a 0.2 m sphere seen from three eyes (one case each, one GL context).
    COMPDISP_FAMILY_VERBS;

    // --eye / --track (RunRequest::extras) replace the description's viewer.
    static void apply_extras(Params& p, const Json& extras);
};

// The default content: outside viewers see the built-in 'depths' scene inside
// the surface; inside viewers a 'checker_room' around the display.
render::Scene default_scene(const CurvedDisplay& d, const std::optional<std::string>& builtin = std::nullopt);

// A user's scene file. An OBJ/glTF model seen from outside is fitted (with
// `fit`) into the largest ball inside the surface: its bounding sphere 0.95 x
// that radius at the surface's centre, as the built-in scene is; models seen
// from inside and scene JSON files keep their coordinates (display metres).
render::Scene load_user_scene(const CurvedDisplay& d, const std::filesystem::path& path, SceneFit fit = SceneFit::fit);

}  // namespace compdisp::curved
