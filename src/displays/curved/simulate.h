// What a viewer sees of the physical curved display: the surface as a fine
// mesh over its parameters (each vertex carrying its base-texture coordinates),
// textured with the base texture (nearest: each texel a uniform patch of the
// display), drawn from a camera; plus the cameras for the eye and a third person.
#pragma once

#include "core/image.h"
#include "displays/curved/params.h"
#include "render/camera.h"
#include "render/context.h"
#include "render/scene.h"

namespace compdisp::curved {

// `mask` (optional): 1 where every subsample of the pixel sees the display.
Image simulate_view(render::GlContext& gl, const CurvedDisplay& d, const Image& base, const render::PinholeCamera& camera,
                    int supersample, Image* mask = nullptr);

// A camera at the eye: outside, framing the surface; inside, looking at the scene's centre with a wide field of view.
render::PinholeCamera viewer_camera(const CurvedDisplay& d, const Vec3& eye, const render::WorldScene& scene, int size);
render::PinholeCamera third_person_camera(const CurvedDisplay& d, int size);

}  // namespace compdisp::curved
