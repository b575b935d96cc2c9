// The ground truth: a CPU ray caster in double precision over the same
// world-space triangles and shading rule as the OpenGL renderer. It renders
// from an eye through any set of physical pixels (a facet's pixel grid, a
// curved surface's texels, a pinhole camera), so every display family can be
// checked against what the eye would see of the scene directly.
#pragma once

#include <cstdint>
#include <functional>
#include <optional>
#include <vector>

#include "core/image.h"
#include "render/scene.h"

namespace compdisp::render {

struct RayHit {
    double t = 0;              // distance along the (unit) ray
    std::uint32_t triangle = 0;
    double b1 = 0, b2 = 0;     // barycentrics of vertices 1 and 2
};

class RayCaster {
public:
    explicit RayCaster(const WorldScene& scene);  // keeps a reference: `scene` must outlive the caster

    // The nearest hit with t in (t_min, t_max); `dir` need not be unit (t is then in its units).
    std::optional<RayHit> intersect(const Vec3& origin, const Vec3& dir, double t_min = 1e-9,
                                    double t_max = 1e300) const;
    // Shaded linear RGB seen along a ray (the background where nothing is hit).
    Vec3 trace(const Vec3& origin, const Vec3& dir, double t_min = 1e-9) const;
    Vec3 shade_hit(const RayHit& hit) const;

    // One ray per pixel, from `eye` through the world point `pixel_point(x, y)`
    // (the pixel's centre on the physical surface); linear RGB, row 0 at the top.
    // `near_z` skips surfaces closer to the eye than that along the ray direction's
    // projection on `axis` (the near plane of the matching GL projection); zero axis: none.
    Image render(int width, int height, const Vec3& eye, const std::function<Vec3(int x, int y)>& pixel_point,
                 const Vec3& axis = Vec3::Zero(), double near_z = 0) const;
    // Through a physical screen's pixel grid (centres at ((x+½)/w, (y+½)/h)).
    Image render_screen(const Screen& screen, int width, int height, const Vec3& eye, double near_z = 0) const;
    Image render_camera(const PinholeCamera& cam) const;
    // The same rays with the depth of each pixel's hit: its distance along the
    // camera's axis, t · (d · forward), as a z-buffer stores it (1 channel;
    // `miss_depth` where nothing is hit). The colour is render_camera's.
    struct ColorDepth {
        Image color, depth;
    };
    ColorDepth render_camera_depth(const PinholeCamera& cam, double miss_depth = 1e4) const;
    // The ground truth of a simulated view: the scene through `cam`'s pixels
    // where mask > 0.5 (black elsewhere), `supersample`² rays per pixel,
    // skipping surfaces nearer than `near_z` along the camera's axis.
    Image render_masked_view(const PinholeCamera& cam, const Image& mask, int supersample, double near_z) const;

    std::size_t node_count() const { return nodes_.size(); }

private:
    struct Node {
        Vec3 lo = Vec3::Zero(), hi = Vec3::Zero();
        std::uint32_t first = 0, count = 0;  // leaf: triangles [first, first+count); inner: count = 0, first = right child
    };
    void build(std::uint32_t node, std::uint32_t begin, std::uint32_t end, std::vector<Vec3>& centroids);

    const WorldScene& scene_;
    std::vector<std::uint32_t> order_;  // triangle ids in leaf order
    std::vector<Node> nodes_;
};

}  // namespace compdisp::render
