// The thin lens: circle of confusion, the aperture polygon and its sample
// pattern, the horizontal field of view that matches the CoC exactly, and
// the lens's per-channel aberration and natural vignetting.
#pragma once

#include <vector>

#include "core/image.h"
#include "displays/filmic/params.h"

namespace compdisp::filmic {

// Circle-of-confusion diameter on the sensor (mm) of a point at depth z (m, along
// the optical axis) for a thin lens focused at z_f:  c = A · f · |z − z_f| / (z · (z_f − f)),
// A = f / N. Zero in the focal plane, A·f/(z_f − f) at infinity.
double coc_diameter_mm(const CameraParams& cam, double depth_m);
// The same as a signed radius in pixels of an image `width_px` wide covering the
// sensor width: negative in front of the focal plane (near field), positive behind.
double coc_radius_px(const CameraParams& cam, double depth_m, int width_px);
// The distance from the lens to the sensor when focused at z_f: v = f z_f / (z_f − f) (mm).
double image_distance_mm(const CameraParams& cam);
// The horizontal field of view of the focused lens: 2 atan(sensor / (2 v)). A
// pinhole camera with this field of view images the focal plane exactly as the
// thin lens does, so the accumulation reference and the CoC agree.
double horizontal_fov_rad(const CameraParams& cam);

// Signed CoC radius (pixels) of every pixel of a depth image (metres).
Image coc_map(const Image& depth_m, const CameraParams& cam);

// A point of the aperture pattern: offset in units of the aperture's
// circumradius, its "gauge" rho (the radius of the polygon through it, in
// [0, 1]: the point lies on the boundary of the polygon scaled by rho) and its
// share of the aperture's area (the shares sum to 1).
struct ApertureSample {
    float x = 0, y = 0;
    float rho = 0;
    float area = 0;
};
// `count` points (the first at the centre) spread evenly over the aperture
// polygon with `blades` sides rotated by `rotation_deg` (blades = 0: a disk):
// Vogel's golden-angle spiral on the disk, mapped radially onto the polygon,
// each point weighted by the area its direction's scaling gives it.
std::vector<ApertureSample> aperture_samples(int count, int blades, double rotation_deg);
// The area of the aperture polygon of circumradius 1: (B/2) sin(2π/B), π for a disk.
double aperture_area(int blades);
// The polygon's boundary radius in direction `angle` (1 at the vertices).
double aperture_boundary(double angle, int blades, double rotation_rad);

// Lateral chromatic aberration: R and B resampled with their own radial scale
// (relative to the image centre, at the corner) and lateral offsets.
void chromatic_aberration(Image& rgb, const LensParams& lens);
// Natural vignetting: each pixel times lerp(1, cos⁴θ, strength), θ its field
// angle through the focused lens.
void vignette(Image& rgb, const LensParams& lens, const CameraParams& cam);

}  // namespace compdisp::filmic
