// The `multiplanar` family on the contract of src/framework/family.h:
// view-dependent images for displays made of planar facets (Harish &
// Narayanan, TVCG 2013 / VRCAI 2009). docs/multiplanar.md.
//
//   generate  scene + facets + viewer (an eye, or the frames of a head track)
//             -> per viewer frame the facet images (panel codes) and their
//             quilt images, by the single-pass quilt method or one pass per
//             facet (both are rendered: their agreement is in details())
//   simulate  the first frame's facet images as textured polygons, seen from
//             the eye and from a third-person camera (simulate_view); with them
//             the references through the same camera: the scene ray-cast
//             through the viewer's pixels and, when "evaluate"/"raskar", the
//             projective-texture baseline (they are written beside the view)
//   evaluate  full: facet PSNR, seam and reprojection error (Lucas–Kanade)
//             against the ray-cast facet images, viewer PSNR vs ideal panels
//             and vs the scene, the same for the projective-texture baseline.
//             fast: skips the per-facet ray-cast ground truth and everything
//             measured against it (facet PSNR, seam/reprojection error, PSNR
//             vs ideal panels): only the viewer PSNR vs the scene is left.
//
// The GL context: one per run, created by load() and held by the Content
// (shared_ptr); generate copies it into the Signals, so simulate and evaluate
// draw with the same context on the runner's thread.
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
#include "displays/multiplanar/generate.h"
#include "displays/multiplanar/params.h"
#include "framework/family.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/scene.h"
#include "report/report.h"

namespace compdisp::multiplanar {

struct Family {
    using Params = MultiplanarDisplay;
    using Content = view::SceneContent;  // the scene and the run's GL context (see above)
    // What the panels show, per viewer frame.
    struct FrameSignals {
        double t = 0;
        Vec3 eye{0, 0, 0};
        std::vector<bool> lit;             // facets the eye sees from the front
        std::vector<CodeImage> facets;     // panel_bits sRGB codes, facet order
        std::vector<CodeImage> quilts;     // the quilt images of the method
    };
    struct Signals {
        std::vector<FrameSignals> frames;
        Json frame_list = Json::array();   // per frame: eye, lit facets, both methods' timing, agreement
        Json agreement = Json::object();   // worst single pass vs multi pass agreement over the frames
        FrameTiming single_pass, multi_pass;  // of the first frame (the timing table)
        std::shared_ptr<const render::Scene> scene;
        std::shared_ptr<render::GlContext> gl;
    };
    // What the eye (and a third person) sees of the first frame.
    struct Perceived {
        Vec3 eye{0, 0, 0};
        double t = 0;
        std::vector<bool> lit;
        std::vector<Image> shown;          // the facet images as shown (codes decoded, linear)
        render::PinholeCamera camera;      // the viewer's
        Image viewer, mask;                // mask: 1 where a lit facet is seen
        Image ground_truth;                // the scene ray-cast through the viewer's pixels (masked)
        Image third_person;
        Vec3 third_person_eye{0, 0, 0};
        // The projective-texture baseline ("evaluate"/"raskar").
        bool raskar = false;
        int raskar_resolution = 0;
        std::vector<Image> raskar_shown;
        Image raskar_viewer;
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   comparison: single_pass and multi_pass on the same display.
    //   validate: every viewer frame's eye is checked (visible_facets) before anything is rendered.
    //   load: the scene (request path, else the description's "scene", else builtin:depths)
    //     and the run's GL context. request.options.scene_fit: see load_content.
    //   write: signals/facetNN.png and quiltQ.png (signals/frameNNNN/... along a track);
    //     perceived/viewer.exr, viewer.png, ground_truth.png,
    //     viewer_projective_texture.png, third_person.png.
    //   details: frames, agreement, facets, triangles, renderer.
    //   demo_cases: a 0.3 m cube seen from three eyes (one case each, one GL context).
    COMPDISP_FAMILY_VERBS;

    // --eye / --track (RunRequest::extras) replace the description's viewer.
    static void apply_extras(Params& p, const Json& extras);
};

// The scene for a display: from a path (JSON, OBJ, glTF, "builtin:NAME") or the
// built-in one sized to the display (extent 0.8 x its radius, at its centre).
// A model file (OBJ, glTF) is fitted into the display's volume with `fit`
// (render::fit_scene_to_volume: bounding sphere 0.8 x radius at the centre);
// a scene JSON places its objects in display coordinates and is never fitted.
render::Scene load_content(const std::optional<std::filesystem::path>& path, const render::Vec3& center,
                           double radius, SceneFit fit = SceneFit::fit);

}  // namespace compdisp::multiplanar
