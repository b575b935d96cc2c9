// Base-texture generation for a curved display: what the display must show so
// that a viewer at the eye sees the virtual scene correctly through its surface.
//  (a) ray_cast_base_texture: per texel, its surface point P, one ray eye -> P
//      into the scene (double precision) — the reference;
//  (b) TessellationGenerator: the source's method on OpenGL 4.5 — per-vertex ray
//      casting (each scene vertex is moved to where the eye ray through it meets
//      the surface, then unwrapped to base-texture space), tessellation shaders
//      that split each triangle by the length of its projected edges against a
//      threshold in base-texture px, and a fragment stage that writes the exact
//      depth (and attributes) of the scene point seen through each texel.
// A CPU pre-pass (build_patches) makes every patch the GPU stage can handle:
// it splits triangles that straddle a pole of the mapping into a fan around the
// pole, splits triangles whose projected edges need more than the GL level cap
// or that span more than a quarter of the seam period, and drops triangles that
// the eye's rays miss the surface for. Triangles across the u seam are drawn
// twice (a second instance shifted by one period). See docs/curved.md.
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <vector>

#include "core/image.h"
#include "displays/curved/params.h"
#include "render/context.h"
#include "render/raycaster.h"

namespace compdisp::curved {

// Per-vertex ray casting on the CPU (double precision): the base-texture
// coordinates (s, t) of the surface point the eye sees in the direction of a
// world point. Outside viewers see the first crossing of the surface itself;
// inside viewers project onto the extended surface (full sphere, endless open
// cylinder) so every ray lands.
class Projector {
public:
    Projector(const CurvedDisplay& d, const Vec3& eye);
    std::optional<Vec2> st(const Vec3& world) const;
    // (s, t) of a pole-fan apex at the pole point q: t of the pole, s of the fan's interior direction.
    std::optional<Vec2> apex_st(const Vec3& q, const Vec3& toward) const;
    bool periodic() const { return mapping_.periodic_s(); }
    int width() const { return width_; }
    int height() const { return height_; }
    const Vec3& eye() const { return eye_; }
    const CurvedDisplay& display() const { return display_; }
    const TextureMapping& mapping() const { return mapping_; }
    // Whether (s, t) shows a point of the display (periodic s wraps; a fisheye point past the texture does not).
    bool on_display(const Vec2& st) const;
    // Length in base-texture px of the projected edge a -> b, from 8 chords (the GLSL twin does the same).
    double edge_px(const Vec3& a, const Vec3& b, bool a_is_apex, const Vec3& apex_toward) const;
    int level(double length_px, double threshold_px, int max_level) const;
    // Whether the eye sees the texel's surface point (first crossing of the surface along eye -> P is P).
    bool texel_visible(const Vec2& uv) const;

private:
    const CurvedDisplay& display_;
    TextureMapping mapping_;
    Vec3 eye_;
    int width_, height_;
};

// 1 where a base-texture texel is a point of the display seen from the eye, else 0.
Image visibility_mask(const CurvedDisplay& d, const Vec3& eye);
// (a) The reference. Texels not on the display or not seen from the eye are black.
Image ray_cast_base_texture(const render::RayCaster& rc, const CurvedDisplay& d, const Vec3& eye);

// One patch vertex as the GL stage reads it.
struct PatchVertex {
    float position[3], normal[3], uv[2];
    float apex;  // 1 on vertex 0 of a pole-fan triangle (it lies on the pole)
};
struct PatchList {
    std::vector<PatchVertex> vertices;  // 3 per patch, grouped by material
    struct Group {
        std::size_t first = 0, count = 0;  // in vertices
        std::size_t seam_first = 0;        // [seam_first, first + count): patches near the seam, drawn twice
    };
    std::vector<Group> groups;            // one per WorldScene group
    std::size_t source_triangles = 0, patches = 0;
    std::size_t dropped = 0;              // triangles (pieces) whose eye rays miss the surface, or too near the eye
    std::size_t size_splits = 0, pole_fans = 0, miss_splits = 0;
};
PatchList build_patches(const render::WorldScene& scene, const Projector& proj, double threshold_px, int max_level,
                        double near_z);

// How far rasterized edges stray from the exact curves: for every outer edge of
// every patch (pole-fan spokes excepted), the tessellated polyline (vertices at
// k/level, exactly projected) against the exact projection of dense points on
// the straight scene edge (distance to the polyline's piece, base-texture px),
// over the points that land on the display's part of the texture.
struct EdgeDeviation {
    double max_px = 0, rms_px = 0;
    std::size_t edges = 0, samples = 0;
    double mean_level = 0;
};
EdgeDeviation measure_edge_deviation(const PatchList& patches, const Projector& proj, double threshold_px, int max_level,
                                     int samples_per_piece = 8);

class TessellationGenerator {
public:
    TessellationGenerator(render::GlContext& gl, const render::WorldScene& scene, const CurvedDisplay& d);
    ~TessellationGenerator();
    TessellationGenerator(const TessellationGenerator&) = delete;
    TessellationGenerator& operator=(const TessellationGenerator&) = delete;

    struct Stats {
        double prepass_ms = 0, gpu_ms = 0, wall_ms = 0, readback_ms = 0;
        // CPU wall time of the parts after the pre-pass: the buffer upload; issuing the draws (on
        // llvmpipe the draw module runs vertex, control and evaluation shaders, clipping and
        // binning here, on the calling thread); glFinish (llvmpipe's rasterizer threads: fragments).
        double upload_ms = 0, submit_ms = 0, finish_ms = 0;
        std::size_t patches = 0, primitives_generated = 0;
    };
    // Renders the base texture for `eye` into the GPU target; `read`: also into an Image.
    // `split_level`: the level the CPU pre-pass splits triangles to fit (0: max_level); a
    // larger one than max_level renders coarser than the threshold (the untessellated baseline).
    Stats render(const Vec3& eye, double threshold_px, int max_level, Image* out, PatchList* patches_out = nullptr,
                 int split_level = 0);
    // The GL texture of the last render (linear RGBA32F), for the simulation.
    unsigned texture() const;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

}  // namespace compdisp::curved
