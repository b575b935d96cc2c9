// Splash (SAT Metalab's projection-mapping software) configurations: the
// projectors' intrinsics and poses of a setup (docs/projector.md, "Interop").
//
// A Splash file (JSON, comments allowed) lists its scenes under "scenes" (an
// array of {"name": ...} whose objects sit under the root key of that name,
// or, in newer files, an object of scenes each with "objects"). Every object
// of "type": "camera" is a projector: "size" [w, h] (pixels), "eye", "target"
// and "up" (world, metres), "fov" (vertical field of view, degrees) and
// "principalPoint" [cx, cy] (fractions of the size; [0.5, 0.5] centred).
// Splash's defaults apply where a key is missing (fov 35, principal point
// centred, up [0, 0, 1]); size, eye and target are required.
#pragma once

#include <array>
#include <string>
#include <vector>

namespace compdisp::projector {

struct SplashCamera {
    std::string name;
    std::string path;  // JSON path in the Splash file ("/local/cam1"), for messages
    int width = 0, height = 0;
    std::array<double, 3> eye{}, target{}, up{0, 0, 1};
    double fov_deg = 35;
    std::array<double, 2> principal{0.5, 0.5};
};

// The cameras of every scene, in file order (scene by scene). Throws
// UserError naming `source` and the JSON path of a bad or missing value.
std::vector<SplashCamera> parse_splash(const std::string& text, const std::string& source);

// The pinhole intrinsics fx, fy, cx, cy (pixels) of a Splash camera: square
// pixels, fy = (h / 2) / tan(fov / 2).
std::array<double, 4> splash_intrinsics(const SplashCamera& c);

}  // namespace compdisp::projector
