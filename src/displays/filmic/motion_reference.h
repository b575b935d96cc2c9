// Ground truth for motion blur: temporal supersampling. The shutter is open
// over [-extent/2, extent/2] of a content frame (centred on the frame's time);
// the reference is the average of N renderings at the sub-frame times
// t_k = extent · ((k + ½)/N − ½), every one of them exact, and the input of the
// post-process is the rendering at t = 0 with its exact depth and motion.
//
// A synthetic layered scene whose renderings are closed forms: a textured
// background at bg_depth_m moving at bg_velocity, and a textured disc at
// fg_depth_m in front of it moving at fg_velocity (pixels per content
// frame). Each pixel's colour is the mean of supersample² points over its
// area (anti-aliased edges), depth and motion are those of the pixel centre,
// as a renderer writes them.
#pragma once

#include <array>
#include <vector>

#include "core/image.h"

namespace compdisp::filmic {

struct LayeredScene {
    int width = 192, height = 128;
    std::array<double, 2> disc_centre{96.0, 64.0};  // at t = 0, pixels
    double disc_radius_px = 30.0;
    std::array<double, 2> fg_velocity{8.0, 0.0};     // pixels per content frame
    std::array<double, 2> bg_velocity{-2.0, 0.0};
    double fg_depth_m = 2.0, bg_depth_m = 10.0;
    int supersample = 3;
};

struct LayeredFrame {
    Image color;   // RGB in [0, 1]
    Image depth;   // metres, 1 channel
    Image motion;  // (u, v, 0) pixels per content frame
};
// The scene at time t (content frames).
LayeredFrame render_layers(const LayeredScene& scene, double t);
// The temporal-supersampling reference: render_layers(t_k).color averaged over
// `subframes` times across a shutter open for `extent` content frames.
Image layered_temporal_reference(const LayeredScene& scene, double extent, int subframes);

// The sub-frame times of a shutter open for `extent` content frames.
std::vector<double> subframe_times(double extent, int subframes);

}  // namespace compdisp::filmic
