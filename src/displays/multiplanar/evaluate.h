// Simulation and evaluation of a multi-planar display: the facets drawn as
// textured polygons (their pixels as the panels show them) seen from the eye
// and from a third-person camera; the ray-cast ground truth through every
// facet pixel; geometric error measured by Lucas–Kanade displacement between a
// facet image and its ground truth (over tiles: reprojection error; in windows
// along edges shared by two lit facets: seam error); PSNR; and the projective
// texture-mapping baseline (Raskar et al.: render a virtual plane, project it
// onto the facets), which resamples.
#pragma once

#include <vector>

#include "core/image.h"
#include "displays/multiplanar/generate.h"
#include "render/raycaster.h"

namespace compdisp::multiplanar {

// The displacement (px) that best explains `test` as `reference` moved, over
// the window [x0, x0+w) x [y0, y0+h) of luminance images (Lucas–Kanade, a few
// Gauss–Newton steps). `valid` is false where the window has too little
// texture to tell (the smaller structure-tensor eigenvalue below `min_texture`).
struct Displacement {
    double dx = 0, dy = 0;
    bool valid = false;
    double magnitude() const;
};
Displacement lucas_kanade(const Image& reference, const Image& test, int x0, int y0, int w, int h,
                          double min_texture = 1e-3);
Image luminance_image(const Image& rgb);

// Ground truth: the ray caster from `eye` through each lit facet's pixels (unlit: black; masked outside polygons).
std::vector<Image> ray_cast_facets(const render::RayCaster& rc, const std::vector<Facet>& facets,
                                   const std::vector<bool>& lit, const Vec3& eye, double near_z);
// The ground truth's hit distance along each facet pixel's ray (0 where the ray
// hits nothing, and for unlit facets): where the depth jumps, LK cannot model
// the image as a translation, so the seam measure skips windows there.
std::vector<Image> ray_cast_facet_depths(const render::RayCaster& rc, const std::vector<Facet>& facets,
                                         const std::vector<bool>& lit, const Vec3& eye, double near_z);
// 1 at both pixels of every 4-neighbour pair across a depth discontinuity of
// `depth`: one hits and the other misses, or the distances differ by more than
// `relative_jump` of the nearer one (a smooth surface does that between
// adjacent pixels only when seen within a few degrees of grazing).
constexpr double kDepthJump = 0.05;
// Gaussian blur (σ, px) applied to both luminance images before Lucas–Kanade.
constexpr double kLucasKanadeBlur = 0.8;
Image depth_discontinuities(const Image& depth, double relative_jump = kDepthJump);

// The baseline: the scene rendered once on a virtual plane (a perspective image
// from the eye covering every lit facet, `resolution` px on its longer side),
// then each facet pixel looks up the virtual image where its centre projects
// (bilinear) — projective texture mapping.
std::vector<Image> projective_texture_facets(render::GlContext& gl, const render::WorldScene& scene,
                                             const std::vector<Facet>& facets, const std::vector<bool>& lit,
                                             const Vec3& eye, int resolution, double near_z, double far_z);

struct FacetErrors {
    double psnr_min = 0, psnr_mean = 0;        // dB over lit pixels of lit facets, peak 1 (linear)
    double seam_max_px = 0, seam_rms_px = 0;   // LK displacement in windows along shared edges
    double seam_p95_px = 0;                    // its 95th percentile
    double seam_psnr = 0;                      // PSNR over pixels within the seam band
    double reprojection_rms_px = 0, reprojection_max_px = 0;  // LK displacement over tiles
    int seam_windows = 0, reprojection_tiles = 0;             // windows with enough texture
    // Windows skipped because they (or the one-pixel rim their gradients read)
    // contain a depth discontinuity of the ground truth (only with `depths`).
    int seam_windows_at_discontinuities = 0, reprojection_tiles_at_discontinuities = 0;
};
// `depths` (optional, from ray_cast_facet_depths): skip LK windows across depth
// discontinuities, where a translation does not model the image.
FacetErrors compare_facets(const std::vector<Facet>& facets, const std::vector<bool>& lit,
                           const std::vector<Image>& test, const std::vector<Image>& truth, int band,
                           const std::vector<Image>* depths = nullptr);

// Fraction of pixels whose codes (at `bits`, sRGB-encoded) agree within `tolerance`, and the largest difference.
struct Agreement {
    double fraction = 0;
    int max_difference = 0;
    std::size_t pixels = 0;
};
Agreement code_agreement(const std::vector<Image>& a, const std::vector<Image>& b, int bits, int tolerance);

// Draws the facets as textured polygons (nearest sampling: each panel pixel is
// a uniform square) into a camera image; `images` are the facet images shown.
// Pixels that see no lit facet are black. `mask` (optional) gets 1 where a lit facet is seen.
Image simulate_view(render::GlContext& gl, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                    const std::vector<Image>& images, const render::PinholeCamera& camera, int supersample,
                    Image* mask = nullptr);

// A camera at the eye that frames every lit facet.
render::PinholeCamera viewer_camera(const std::vector<Facet>& facets, const std::vector<bool>& lit, const Vec3& eye,
                                    int image_size);

}  // namespace compdisp::multiplanar
