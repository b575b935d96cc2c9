// Motion blur by McGuire, Hennessy, Bukowski and Osman, "A Reconstruction
// Filter for Plausible Motion Blur" (I3D 2012), driven by the camera's frame
// rate and shutter (MotionParams).
//
//   V[X]         each pixel's velocity as half the distance it travels while the
//                shutter is open (pixels), its length clamped to K
//   TileMax      the longest V over each K x K tile
//   NeighborMax  the longest TileMax over the 3 x 3 tiles around each tile
//   gather       per pixel X: S samples Y = X + v_N·t, t evenly spaced in
//                (-1, 1) and jittered per pixel, along the neighbourhood's
//                dominant velocity v_N; the centre weighs 1/|V[X]|, every other
//                sample
//                  f·cone(Y→X, V[Y]) + b·cone(X→Y, V[X]) + 2·cylinder(Y, V[Y])·cylinder(X, V[X])
//                with f = soft "Y is in front of X", b = soft "Y is behind X"
//                (softDepthCompare over soft_z_m): a blurred foreground spreads
//                over what is behind it, a sharp background is smeared only by
//                its own motion, and two objects moving together blur as one.
//
// Zero motion (|v_N| <= ½ pixel) returns the pixel as it is.
#pragma once

#include <vector>

#include "core/image.h"
#include "displays/filmic/params.h"

namespace compdisp::filmic {

struct MotionBlurStats {
    double max_blur_px = 0;        // longest |displacement| while the shutter is open (before the cap)
    double mean_blur_px = 0;       // mean |displacement|
    double clamped_fraction = 0;   // pixels whose half displacement exceeded K
};

// The shutter is open for shutter_angle / 360 / fps seconds.
double exposure_seconds(const MotionParams& m);
// The share of one content frame's motion swept while the shutter is open:
// content_fps · exposure (a motion vector times this is the blur length in pixels).
double shutter_extent(const MotionParams& m, double content_fps);

struct Velocity {
    float x = 0, y = 0;
};
// V[X] = ½ · extent · motion[X] with its length clamped to K (w·h values).
std::vector<Velocity> half_velocities(const Image& motion, double extent, int max_blur_px);
// The longest velocity per K x K tile (ceil(w/K) x ceil(h/K) values, row-major).
std::vector<Velocity> tile_max(const std::vector<Velocity>& v, int width, int height, int tile);
// The longest of the 3 x 3 tiles around each tile.
std::vector<Velocity> neighbor_max(const std::vector<Velocity>& tiles, int tiles_x, int tiles_y);

// The stage: `rgb` (scene-linear), `depth_m` (1 channel, metres), `motion`
// ((u, v, ·) pixels per content frame at `content_fps`), all of one size.
Image motion_blur(const Image& rgb, const Image& depth_m, const Image& motion, double content_fps,
                  const MotionParams& m, MotionBlurStats* stats = nullptr);

}  // namespace compdisp::filmic
