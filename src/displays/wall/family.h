// The `wall` family on the contract of src/framework/family.h (docs/wall.md):
// a tiled display wall driven like Garuda (Nirnimesh, Harish & Narayanan,
// TVCG 2007) over a Transport: in one process (threads as ranks) or over MPI
// under mpirun (rank 0 the server, ranks 1..N the tiles).
//
//   generate  the session: per frame the server culls and streams objects,
//             every client renders its tile (render core, EGL), the swap
//             barrier; the tiles' images and every stage's numbers
//   simulate  the stitched wall as the viewer sees it (tiles in place,
//             bezels black) and a single-view render of the same camera
//   evaluate  PSNR against the single view with the bezel pixels masked, the
//             max seam discontinuity (px), bytes per frame and per client,
//             cache hits / misses / evictions, per-stage times, swap skew
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/image.h"
#include "displays/wall/geometry.h"
#include "displays/wall/params.h"
#include "displays/wall/session.h"
#include "framework/family.h"
#include "render/context.h"

namespace compdisp::wall {

struct Family {
    using Params = WallJob;
    struct Content {
        std::shared_ptr<const render::Scene> scene;
        std::shared_ptr<render::GlContext> gl;
        std::string label;
        Vec3 lo{0, 0, 0}, hi{0, 0, 0};  // the scene's bounds at t = 0 (the built-in paths are placed by them)
    };
    struct Signals {
        Method method = Method::garuda;
        std::string transport;  // "in-process" or "mpi"
        std::vector<FrameView> frames;
        SessionResult session;
        double session_ms = 0;
        std::shared_ptr<const render::Scene> scene;
        std::shared_ptr<render::GlContext> gl;
    };
    struct Perceived {
        Canvas canvas;
        std::vector<Image> stitched;   // per completed frame: the wall as the viewer sees it
        std::vector<Image> reference;  // per completed frame: one view of the whole canvas
        Image mask;                    // 1 where a tile is seen, 0 on bezels and gaps
        const Signals* signals = nullptr;
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   load: INPUT: a scene the render core loads (glTF, OBJ, scene JSON, builtin:NAME); default the description's.
    COMPDISP_FAMILY_VERBS;
};

// The scene of a run: INPUT, the description's file, or its built-in.
render::Scene load_wall_scene(const ContentRequest& request, const WallJob& p);

// The stitched wall: each canvas pixel's ray from the eye onto the nearest
// tile in front, the tile's pixel there (black where it meets no tile).
Image stitch(const WallJob& job, const Canvas& canvas, const std::vector<Image>& tiles, Image* mask = nullptr);

// PSNR (peak 1) over the pixels where mask > 0, values clamped to [0, 1].
double masked_psnr(const Image& a, const Image& b, const Image& mask);

// p in [0, 1] of `v` (nearest rank).
double percentile(std::vector<double> v, double p);

}  // namespace compdisp::wall
