// The facets of a multi-planar display: planar panels (or projected quads),
// each a convex polygon in 3D with a rectangular pixel grid that covers it.
// A rectangle facet's pixels fill it; a triangle or pentagon facet is the
// lit part of its bounding rectangle (the rest of that panel stays black).
#pragma once

#include <string>
#include <vector>

#include "render/camera.h"

namespace compdisp::multiplanar {

using render::Screen;
using render::Vec2;
using render::Vec3;

struct Facet {
    std::vector<Vec3> polygon;  // convex, counter-clockwise seen from the front (the viewer's side)
    Screen rect;                // the pixel rectangle: pa lower-left, pb lower-right, pc upper-left
    int width = 0, height = 0;  // pixels
    bool full_rectangle = false;  // the polygon is the rectangle itself (no masked pixels)

    Vec3 normal() const { return rect.normal(); }  // outward, towards the viewer
    Vec3 centroid() const;
    // Facet image coordinates (pixels, x right, y down, (0,0) the upper-left corner) of a point in its plane.
    Vec2 pixel_of(const Vec3& p) const;
    // Whether pixel (x, y)'s centre lies inside the polygon (the lit pixels).
    bool pixel_inside(int x, int y) const;
    bool contains(const Vec3& p_in_plane, double tolerance = 0) const;
};

// Builds a facet from its polygon. `pixels` sets the resolution: the longer
// side of the pixel rectangle gets `pixels`, the other in proportion (>= 1).
// `up_hint` orients the rectangle (its up axis is the hint projected into the
// plane; the first edge when the hint is along the normal). Throws UserError
// naming `file`/`field` for fewer than 3 corners, degenerate (collinear or
// repeated) corners, corners off one plane (beyond 1e-6 of the facet size),
// or a non-convex polygon.
Facet make_facet(const std::vector<Vec3>& polygon, int pixels, const Vec3& up_hint, const std::string& file,
                 const std::string& field);
// A rectangle facet from Kooima's three corners and an explicit resolution.
Facet make_rect_facet(const Screen& s, int width, int height, const std::string& file, const std::string& field);

// Presets, centred at `center`, with circumradius (sphere approximations,
// platonic solids) or edge (`cube`) `size`:
//   cube          5 faces of a cube (no bottom: it sits on a table), edge `size`
//   dodecahedron  12 pentagons; icosahedron 20 triangles
//   sphere120     10 latitude bands x 12 longitudes; sphere1024 32 x 32 (planar
//                 isosceles trapezoids; triangles at the poles)
std::vector<std::string> preset_names();
std::vector<Facet> make_preset(const std::string& name, double size, const Vec3& center, int pixels,
                               const std::string& file, const std::string& field);

}  // namespace compdisp::multiplanar
