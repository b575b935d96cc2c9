// Built-in HDR content in absolute luminance (cd/m²), for demos, tests and
// benchmarks of HDR displays. Both scenes are procedural and deterministic:
// defined in normalized image coordinates, so any size renders the same scene
// (features thinner than a pixel are widened to one pixel so they never vanish).
#pragma once

#include "core/image.h"

namespace compdisp {

// A sun-lit outdoor scene, linear Rec.709 RGB in cd/m² (nits_per_unit = 1):
// a sky of ~1200–2800 cd/m² with the sun disc (60 000 cd/m²) and its aureole,
// sun-lit ground (~130–950 cd/m²) with the building's shadow on it, a sun-lit
// facade (~900 cd/m²) whose windows (3–8 cd/m²) and doorway (0.3–1.5 cd/m²)
// are in shade, and glossy spheres with specular highlights (~26 000 cd/m²).
// The luminance spans more than 10^5 : 1.
Image hdr_sunlit_scene(int width, int height);

// A night scene, linear Rec.709 RGB in cd/m²: a dark sky (~0.02 cd/m²), a street
// (~0.1–2 cd/m²) under a row of small street lamps (~6000 cd/m² heads with
// faint pools of light), lit windows (~40–150 cd/m²) and a few point-like
// lights (car head lights, ~4000 cd/m²) of one to a few pixels.
Image hdr_night_scene(int width, int height);

}  // namespace compdisp
