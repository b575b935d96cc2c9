// The `projector` family on the contract of src/framework/family.h
// (docs/projector.md): computational projectors checked through a simulated
// projector-camera system.
//
//   generate  runs the method against the model: structured-light calibration
//             (every method), then blending or compensation measured through
//             the camera; gives each projector's drive image for the content
//             and for a flat white field
//   simulate  the drives on the screen: what the viewer sees (radiance, cd/m²),
//             what the camera captures, and the flat field's radiance
//   evaluate  calibration error against the true homographies (projector px),
//             the residual colour misregistration (per channel, projector px),
//             the viewer image's PSNR against the content, the seam (PU21
//             step across each overlap edge) and the flat field's PU21 range;
//             full adds the viewer image's SSIM
#pragma once

#include <string>
#include <vector>

#include "core/image.h"
#include "displays/projector/params.h"
#include "framework/family.h"

namespace compdisp::projector {

struct Family {
    using Params = ProjectorJob;
    struct Content {
        Image image;  // canvas size, RGB, linear [0, 1]
        std::string label;
    };
    struct Signals {
        Method method = Method::calibration;
        std::vector<Image> drives;  // per projector: drive values in [0, 1] (quantized to its bits)
        std::vector<Image> flat;    // per projector: the drive for a flat white field
        std::vector<ProjectorCalibration> calibration;
        std::vector<Mat3> estimated;  // projector -> canvas, from structured light
        std::vector<std::array<Mat3, 3>> channel_estimated;  // per colour channel (convergence; else `estimated` x 3)
        std::vector<Image> alpha;     // blend weights (canvas), when blending or compensating
        Image attenuation;            // the Majumder & Stevens map (blending)
        std::vector<double> gamma;    // measured responses
        Adaptation adaptation;        // compensation
        std::vector<int> defocus_iterations;       // defocus: per projector
        std::vector<double> defocus_residual_db;  // ‖G x − b‖ as a PSNR (peak 1), per projector
        // The calibration as MPCDI exports it (calibration and blending): each
        // projector's blend map in its own pixels (linear) and the gamma embedded.
        std::vector<Image> projector_alpha;
        std::vector<double> alpha_gamma;
        std::string imported;  // the MPCDI file the geometry came from ("": structured light)
        int captures = 0;
        double calibration_ms = 0, photometric_ms = 0;
    };
    struct Perceived {
        Image viewer;       // screen radiance for the content, cd/m² (canvas)
        Image flat_viewer;  // for the flat white field
        Image camera;       // the camera's capture of the content (codes)
        std::vector<Mat3> estimated;
        std::vector<std::array<Mat3, 3>> channel_estimated;
        Method method = Method::calibration;
    };
    using DemoCase = DemoCaseOf<Params, Content>;

    // The verbs (framework/family.h, COMPDISP_FAMILY_VERBS) here:
    //   load: an image (any format; integer files are sRGB unless --encoding) of the
    //     canvas size (or --fit), or the built-in scene at the canvas size.
    COMPDISP_FAMILY_VERBS;
};

// The seam across the overlaps of a flat field: the largest difference of the
// mean PU21 value (cd/m² encoded; 1 unit ≈ 1 JND) between the overlap and the
// singly covered canvas within `radius` pixels of each point of an overlap's
// edge, for the points whose window lies inside the canvas and away from unlit
// canvas (the outer edge of the image is no seam). `coverage`: how many
// projectors light each canvas pixel.
struct SeamMeasure {
    double max_pu21 = 0, mean_pu21 = 0;
    std::size_t edge_pixels = 0;
    int max_x = -1, max_y = -1;  // where the largest step is
};
SeamMeasure seam_pu21(const Image& radiance, const Image& coverage, int radius = 6);

// The viewer's image against the content after the best gain and offset (the
// viewer's adaptation), over the pixels where mask > 0: PSNR in dB, peak 1.
double adapted_psnr(const Image& viewer, const Image& content, const Image& mask, Image* fitted = nullptr);

// `scene` with fine stripes (6 x 8 pixels, a quarter of its level): the demo's
// content for defocus compensation.
Image detail_image(const Image& scene);

// How many projectors (true geometry) light each canvas pixel.
Image true_coverage(const Setup& s);

// The built-in descriptions of the examples (used by the demo and the tests),
// at `scale` times the size of examples/projector/wall.json, poster.json,
// misconverged.json and defocused.json.
std::string wall_description(double scale);
std::string poster_description(double scale);
std::string misconverged_description(double scale);
std::string defocused_description(double scale);

}  // namespace compdisp::projector
