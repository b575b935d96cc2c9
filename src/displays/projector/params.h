// The `projector` display description ("type": "projector", docs/projector.md
// "Description"): the screen, the projectors, the camera, the method and each
// method's parameters, read field by field with ranges.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "displays/projector/defocus.h"
#include "displays/projector/model.h"
#include "displays/projector/mpcdi.h"
#include "displays/projector/photometric.h"
#include "displays/projector/structured_light.h"

namespace compdisp::projector {

// Each method runs the ones before it: blending and compensation calibrate
// the geometry by structured light first.
enum class Method {
    calibration,   // structured light -> homographies; content warped, no photometric correction
    blending,      // + feathered blend weights and the Majumder & Stevens attenuation map
    compensation,  // + radiometric compensation of the surface and the ambient, with global adaptation
    convergence,   // + per-channel structured light and each channel pre-warped by its own homography
    defocus,       // blending, then each projector's drive pre-filtered against its defocus PSF
};
std::string method_name(Method m);
Method method_from_name(const std::string& name, const std::string& file, const std::string& field);
std::vector<std::string> method_names();

struct ProjectorJob {
    Setup setup;
    Method method = Method::blending;
    CalibrationParams calibration;
    BlendParams blending;
    CompensationParams compensation;
    DefocusParams defocus;
    // "calibration": {"mpcdi": PATH}: every method takes its geometry from this
    // file instead of structured light; calibration and blending also its blend
    // maps and gamma (played back as a media server would).
    std::shared_ptr<const ImportedCalibration> imported;
    std::string name;
    std::string source;
};

ProjectorJob parse_job(const ConfigNode& root);
// The built-in reflectance "builtin:poster": a colourful textured poster
// (stripes, checks and discs; reflectance 0.25 .. 0.95 per channel), linear RGB.
Image poster_reflectance(int width, int height);

// The homography that maps the projector's pixels onto the screen canvas for a
// pinhole projector at `position` looking at `look_at` (metres; the screen is
// z = 0, x right, y down, the projector at z < 0) with intrinsics fx, fy, cx, cy
// (pixels), for a canvas of `canvas` pixels over `size_m` metres.
Mat3 pose_homography(const std::array<double, 4>& intrinsics, const std::array<double, 3>& position,
                     const std::array<double, 3>& look_at, const std::array<double, 3>& up, int canvas_width,
                     int canvas_height, const std::array<double, 2>& size_m);

Json to_json(const ProjectorJob& job);

}  // namespace compdisp::projector
