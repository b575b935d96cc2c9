// The procedural large scene for scaling: a seeded city of buildings on a
// square grid, from a thousand to millions of objects, some of them animated
// (they bob up and down, so the protocol sends transform deltas).
#pragma once

#include <cstdint>

#include "render/scene.h"

namespace compdisp::wall {

// `objects` buildings (plus one ground quad), each `triangles_per_object`
// triangles or more (12: a box; more: a sphere-capped tower of about that
// many), 4 m apart, sizes and colours from `seed`; `animated_fraction` of them
// move (keyframes over 2 s).
render::Scene city_scene(int objects, int triangles_per_object, std::uint64_t seed, double animated_fraction);

}  // namespace compdisp::wall
