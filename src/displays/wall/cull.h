// Server-side culling (Garuda; Nirnimesh, Harish & Narayanan, ICVGIP 2006):
// a bounding-volume hierarchy over the scene's objects with oriented bounding
// boxes (PCA of the vertices, Eigen), a quadtree of tile groups whose nodes
// bound their tiles' frusta, and a traversal that tests a pair (object node,
// frustum node) and descends whichever of the two is larger. The brute force
// tests every object against every tile. Both decide a pair by the same exact
// test (separating axes between the box and the frustum), and the hierarchy
// only skips what that test would reject, so the visible sets are identical.
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "displays/wall/geometry.h"
#include "render/scene.h"

namespace compdisp::wall {

struct Obb {
    Vec3 center{0, 0, 0};
    render::Mat3 axes = render::Mat3::Identity();  // columns: unit axes
    Vec3 half{0, 0, 0};
    std::array<Vec3, 8> corners() const;
    double radius() const { return half.norm(); }
};
// The box of `points` along their principal axes (covariance eigenvectors).
Obb fit_obb(const std::vector<Vec3>& points);

// -1: the box is outside the plane, +1 inside, 0 it straddles.
int classify(const Obb& box, const Plane& p);
// Exact: do the box and the frustum (a convex polyhedron) intersect?
// Separating axes: the frustum's face normals, the box's axes and the cross
// products of their edge directions.
bool intersects(const Obb& box, const Frustum& f);

// A group of tiles of the frustum quadtree: its tiles and a bound of their
// frusta (planes through the eye, and a plane behind it).
struct FrustumNode {
    std::vector<int> tiles;
    std::vector<Plane> bound;  // every tile frustum of the group is inside every plane
    double angle = 0;          // half-angle the group subtends at the eye (radians)
    int children[4] = {-1, -1, -1, -1};
    bool leaf() const { return children[0] < 0; }
};
struct FrustumTree {
    std::vector<Frustum> frusta;  // per tile (rank order)
    std::vector<FrustumNode> nodes;  // nodes[0] is the root
};
// The quadtree of `job`'s tiles for one frame: grid ranges split in four.
FrustumTree build_frustum_tree(const WallJob& job, const Mat4& world_to_wall);

struct BvhNode {
    Obb box;
    std::uint32_t first = 0, count = 0;  // into ObjectBvh::order (leaves)
    int left = -1, right = -1;
    bool leaf() const { return left < 0; }
};
struct ObjectBvh {
    std::vector<Obb> boxes;             // per object
    std::vector<std::uint32_t> order;   // object ids, leaves' ranges
    std::vector<BvhNode> nodes;         // nodes[0] is the root
};
// A BVH over the given object boxes (median split along the widest spread of
// their centres, up to `leaf_size` objects a leaf), node boxes by PCA of their
// children's corners (so each contains its children).
ObjectBvh build_bvh(std::vector<Obb> boxes, int leaf_size = 4);
// Each object's box at time t (its mesh's vertices through its transform).
std::vector<Obb> object_boxes(const render::Scene& scene, double t = 0);

// Per tile, the sorted ids of the objects whose box meets its frustum.
using VisibleSets = std::vector<std::vector<std::uint32_t>>;
struct CullStats {
    std::size_t pair_tests = 0, exact_tests = 0;
};
VisibleSets cull_hierarchical(const ObjectBvh& bvh, const FrustumTree& tree, CullStats* stats = nullptr);
VisibleSets cull_brute_force(const std::vector<Obb>& boxes, const std::vector<Frustum>& frusta,
                             CullStats* stats = nullptr);

}  // namespace compdisp::wall
