// The wall's geometry per frame: the camera path (world -> wall space), each
// tile's off-axis frustum from the render core's Kooima projection
// (render::off_axis_projection), and frusta as planes and corners in world
// space for culling.
#pragma once

#include <array>
#include <vector>

#include "displays/wall/params.h"
#include "render/scene.h"

namespace compdisp::wall {

// A plane n·x + d = 0 with n pointing to the inside (n·x + d ≥ 0 inside).
struct Plane {
    Vec3 n{0, 0, 1};
    double d = 0;
    double distance(const Vec3& p) const { return n.dot(p) + d; }
};

// A tile's frustum in world space: six planes (left, right, bottom, top,
// near, far) and its eight corners (near ll, lr, ul, ur, then far).
struct Frustum {
    std::array<Plane, 6> planes;
    std::array<Vec3, 8> corners;
    Vec3 eye{0, 0, 0};
};

// One frame of the camera path: time and the transform world -> wall space
// (the camera at the eye, looking along −z of the wall, y up).
struct FrameView {
    int index = 0;
    double t = 0;
    Mat4 world_to_wall = Mat4::Identity();
};

// The camera path of `job` over a scene whose bounds are [lo, hi] (the
// built-in paths are placed relative to them).
std::vector<FrameView> camera_frames(const WallJob& job, const Vec3& lo, const Vec3& hi);

// The view-projection of `content` (the rectangle a tile renders) for the eye,
// applied to world points: Kooima's P · Mᵀ · T(−eye) · world_to_wall.
Mat4 tile_view_projection(const Screen& content, const Vec3& eye, double near_z, double far_z, const Mat4& world_to_wall);

// The frustum of `content` seen from `eye` (wall space) between near and far,
// in world space.
Frustum tile_frustum(const Screen& content, const Vec3& eye, double near_z, double far_z, const Mat4& world_to_wall);

// Where a world point lands on the plane of `canvas` seen from `eye` (both in
// wall space), in canvas pixels of `pitch` metres (x right, y down from pc).
render::Vec2 canvas_position(const Screen& canvas, const Vec3& eye, const Vec3& wall_point, double pitch);

// The rectangle the stitched wall is shown on: every tile's corners projected
// from the eye onto the plane z = 0 of wall space, their bounding box; and its
// pixel count at the first tile's pixel pitch.
struct Canvas {
    Screen screen;
    int width = 0, height = 0;
    double pitch = 0;  // metres per pixel
};
Canvas wall_canvas(const WallJob& job);

// The bezel correction's geometric check: for every pair of neighbouring tiles
// (edges closer than the widest gap of bezels), the difference, in canvas
// pixels, between the displacement of the content on either side of the
// border (where a tile's pixel shows its content against where that content
// belongs in the single view). 0 when corrected; the bezels' width when not.
double max_seam_discontinuity_px(const WallJob& job);

}  // namespace compdisp::wall
