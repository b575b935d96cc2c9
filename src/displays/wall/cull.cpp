#include "displays/wall/cull.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include <Eigen/Eigenvalues>

namespace compdisp::wall {

using render::Mat3;

std::array<Vec3, 8> Obb::corners() const {
    std::array<Vec3, 8> c;
    for (int i = 0; i < 8; ++i) {
        const Vec3 s((i & 1) ? 1.0 : -1.0, (i & 2) ? 1.0 : -1.0, (i & 4) ? 1.0 : -1.0);
        c[std::size_t(i)] = center + axes * s.cwiseProduct(half);
    }
    return c;
}

Obb fit_obb(const std::vector<Vec3>& points) {
    Obb b;
    if (points.empty()) return b;
    Vec3 mean = Vec3::Zero();
    for (const Vec3& p : points) mean += p;
    mean /= double(points.size());
    Mat3 cov = Mat3::Zero();
    for (const Vec3& p : points) cov += (p - mean) * (p - mean).transpose();
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
    b.axes = eig.eigenvectors();
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (const Vec3& p : points) {
        const Vec3 q = b.axes.transpose() * (p - mean);
        lo = lo.cwiseMin(q), hi = hi.cwiseMax(q);
    }
    b.center = mean + b.axes * (0.5 * (lo + hi));
    b.half = 0.5 * (hi - lo);
    return b;
}

int classify(const Obb& box, const Plane& p) {
    const double r = box.half.x() * std::abs(p.n.dot(box.axes.col(0))) + box.half.y() * std::abs(p.n.dot(box.axes.col(1))) +
                     box.half.z() * std::abs(p.n.dot(box.axes.col(2)));
    const double s = p.distance(box.center);
    return s < -r ? -1 : s > r ? 1 : 0;
}

bool intersects(const Obb& box, const Frustum& f) {
    const auto& c = f.corners;
    const Vec3 edges[6] = {c[1] - c[0], c[2] - c[0], c[4] - c[0], c[5] - c[1], c[6] - c[2], c[7] - c[3]};
    auto separated = [&](const Vec3& a) {
        if (a.squaredNorm() < 1e-24) return false;
        const double bc = a.dot(box.center);
        const double br = box.half.x() * std::abs(a.dot(box.axes.col(0))) +
                          box.half.y() * std::abs(a.dot(box.axes.col(1))) + box.half.z() * std::abs(a.dot(box.axes.col(2)));
        double lo = 1e300, hi = -1e300;
        for (const Vec3& q : c) {
            const double v = a.dot(q);
            lo = std::min(lo, v), hi = std::max(hi, v);
        }
        return bc + br < lo || bc - br > hi;
    };
    for (const Plane& p : f.planes)
        if (separated(p.n)) return false;
    for (int i = 0; i < 3; ++i)
        if (separated(box.axes.col(i))) return false;
    for (int i = 0; i < 3; ++i)
        for (const Vec3& e : edges)
            if (separated(box.axes.col(i).cross(e))) return false;
    return true;
}

namespace {

// Planes through the eye (and a near and a far plane) around every corner of `frusta`.
void bound_group(FrustumNode& node, const std::vector<Frustum>& frusta) {
    const Vec3 eye = frusta[std::size_t(node.tiles.front())].eye;
    Vec3 m = Vec3::Zero();
    for (int t : node.tiles)
        for (int i = 4; i < 8; ++i) m += (frusta[std::size_t(t)].corners[std::size_t(i)] - eye).normalized();
    m.normalize();
    const Vec3 u = (std::abs(m.y()) < 0.9 ? Vec3(0, 1, 0) : Vec3(1, 0, 0)).cross(m).normalized();
    const Vec3 v = m.cross(u);
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300, z0 = 1e300, z1 = -1e300;
    for (int t : node.tiles)
        for (const Vec3& q : frusta[std::size_t(t)].corners) {
            const Vec3 d = q - eye;
            const double z = d.dot(m);
            x0 = std::min(x0, d.dot(u) / z), x1 = std::max(x1, d.dot(u) / z);
            y0 = std::min(y0, d.dot(v) / z), y1 = std::max(y1, d.dot(v) / z);
            z0 = std::min(z0, z), z1 = std::max(z1, z);
        }
    auto through_eye = [&](const Vec3& n) {
        const Vec3 k = n.normalized();
        return Plane{k, -k.dot(eye)};
    };
    node.bound = {through_eye(u - x0 * m), through_eye(x1 * m - u), through_eye(v - y0 * m), through_eye(y1 * m - v),
                  Plane{m, -(m.dot(eye) + z0)}, Plane{-m, m.dot(eye) + z1}};
    node.angle = std::atan(0.5 * std::hypot(x1 - x0, y1 - y0));
}

int build_group(FrustumTree& tree, const WallJob& job, int c0, int c1, int r0, int r1) {
    FrustumNode node;
    for (std::size_t i = 0; i < job.tiles.size(); ++i) {
        const Tile& t = job.tiles[i];
        if (t.column >= c0 && t.column < c1 && t.row >= r0 && t.row < r1) node.tiles.push_back(int(i));
    }
    if (node.tiles.empty()) return -1;
    const int id = int(tree.nodes.size());
    tree.nodes.push_back(node);
    if (node.tiles.size() == 1) {
        const Frustum& f = tree.frusta[std::size_t(node.tiles[0])];
        tree.nodes[std::size_t(id)].bound.assign(f.planes.begin(), f.planes.end());
        bound_group(node, tree.frusta);
        tree.nodes[std::size_t(id)].angle = node.angle;
        return id;
    }
    bound_group(tree.nodes[std::size_t(id)], tree.frusta);
    const int cm = c1 - c0 > 1 ? (c0 + c1) / 2 : c1, rm = r1 - r0 > 1 ? (r0 + r1) / 2 : r1;
    const int ranges[4][4] = {{c0, cm, r0, rm}, {cm, c1, r0, rm}, {c0, cm, rm, r1}, {cm, c1, rm, r1}};
    int k = 0;
    for (const auto& r : ranges) {
        if (r[0] >= r[1] || r[2] >= r[3]) continue;
        const int child = build_group(tree, job, r[0], r[1], r[2], r[3]);
        if (child >= 0) tree.nodes[std::size_t(id)].children[k++] = child;
    }
    return id;
}

int build_node(ObjectBvh& bvh, std::uint32_t first, std::uint32_t count, int leaf_size) {
    const int id = int(bvh.nodes.size());
    bvh.nodes.emplace_back();
    std::vector<Vec3> pts;
    if (count <= std::uint32_t(leaf_size)) {
        for (std::uint32_t i = first; i < first + count; ++i)
            for (const Vec3& q : bvh.boxes[bvh.order[i]].corners()) pts.push_back(q);
        bvh.nodes[std::size_t(id)].first = first;
        bvh.nodes[std::size_t(id)].count = count;
        bvh.nodes[std::size_t(id)].box = fit_obb(pts);
        return id;
    }
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
    for (std::uint32_t i = first; i < first + count; ++i) {
        lo = lo.cwiseMin(bvh.boxes[bvh.order[i]].center);
        hi = hi.cwiseMax(bvh.boxes[bvh.order[i]].center);
    }
    int axis = 0;
    (hi - lo).maxCoeff(&axis);
    const std::uint32_t mid = first + count / 2;
    std::nth_element(bvh.order.begin() + first, bvh.order.begin() + mid, bvh.order.begin() + first + count,
                     [&](std::uint32_t a, std::uint32_t b) { return bvh.boxes[a].center[axis] < bvh.boxes[b].center[axis]; });
    const int l = build_node(bvh, first, mid - first, leaf_size);
    const int r = build_node(bvh, mid, first + count - mid, leaf_size);
    for (int child : {l, r})
        for (const Vec3& q : bvh.nodes[std::size_t(child)].box.corners()) pts.push_back(q);
    BvhNode& n = bvh.nodes[std::size_t(id)];
    n.left = l, n.right = r, n.first = first, n.count = count;
    n.box = fit_obb(pts);
    return id;
}

// The one decision for a pair (box, tile): the planes first (outside one:
// disjoint; inside all: contained), then the box's centre (inside: they meet),
// and the exact separating-axis test only where that leaves it open.
bool box_meets_frustum(const Obb& box, const Frustum& f, CullStats& stats, unsigned mask = 0x3f) {
    int worst = 1;
    for (int i = 0; i < 6; ++i)
        if (mask & (1u << i)) worst = std::min(worst, classify(box, f.planes[std::size_t(i)]));
    if (worst != 0) return worst > 0;
    bool centre_inside = true;
    for (const Plane& p : f.planes) centre_inside = centre_inside && p.distance(box.center) >= 0;
    if (centre_inside) return true;
    ++stats.exact_tests;
    return intersects(box, f);
}

// Per tile a bit per object: the traversal sets bits in BVH order, the
// sorted id lists come out by one scan (cheaper than sorting them).
struct BitSets {
    std::size_t words = 0;
    std::vector<std::uint64_t> bits;
    BitSets(std::size_t tiles, std::size_t objects) : words((objects + 63) / 64), bits(tiles * words, 0) {}
    void set(int tile, std::uint32_t id) { bits[std::size_t(tile) * words + id / 64] |= std::uint64_t(1) << (id % 64); }
    std::vector<std::uint32_t> ids(std::size_t tile) const {
        std::vector<std::uint32_t> v;
        for (std::size_t w = 0; w < words; ++w)
            for (std::uint64_t b = bits[tile * words + w]; b != 0; b &= b - 1)
                v.push_back(std::uint32_t(w * 64 + std::size_t(__builtin_ctzll(b))));
        return v;
    }
};

struct Traversal {
    const ObjectBvh& bvh;
    const FrustumTree& tree;
    BitSets& out;
    CullStats& stats;

    void add_all(int o, int tile) {
        const BvhNode& n = bvh.nodes[std::size_t(o)];
        for (std::uint32_t i = n.first; i < n.first + n.count; ++i) out.set(tile, bvh.order[i]);
    }

    // `mask`: the planes of fn.bound that the object node's ancestors were not
    // already inside (a child box lies inside its parent's, so those planes
    // cannot reject it: the classic plane-masking shortcut).
    void visit(int o, int f, unsigned mask = ~0u) {
        const BvhNode& on = bvh.nodes[std::size_t(o)];
        const FrustumNode& fn = tree.nodes[std::size_t(f)];
        ++stats.pair_tests;
        for (std::size_t i = 0; i < fn.bound.size(); ++i) {
            if (!(mask & (1u << i))) continue;
            const int k = classify(on.box, fn.bound[i]);
            if (k < 0) return;  // outside the group's bound: outside every frustum in it
            if (k > 0) mask &= ~(1u << i);
        }
        if (fn.leaf()) {
            const int tile = fn.tiles[0];
            if ((mask & 0x3f) == 0) return add_all(o, tile);  // inside the tile's frustum: every object in it meets it
            if (on.leaf()) {
                const Frustum& fr = tree.frusta[std::size_t(tile)];
                for (std::uint32_t i = on.first; i < on.first + on.count; ++i)
                    if (box_meets_frustum(bvh.boxes[bvh.order[i]], fr, stats, mask)) out.set(tile, bvh.order[i]);
                return;
            }
            visit(on.left, f, mask), visit(on.right, f, mask);
            return;
        }
        // Descend the larger: the object node when it subtends more than the tile group.
        const double dist = std::max(1e-12, (on.box.center - tree.frusta[std::size_t(fn.tiles[0])].eye).norm());
        const double angle = on.box.radius() >= dist ? 3.2 : std::asin(on.box.radius() / dist);
        if (!on.leaf() && angle > fn.angle) {
            visit(on.left, f, mask), visit(on.right, f, mask);
        } else {
            for (int c : fn.children)
                if (c >= 0) visit(o, c);  // another bound: every plane again
        }
    }
};

}  // namespace

FrustumTree build_frustum_tree(const WallJob& job, const Mat4& world_to_wall) {
    FrustumTree tree;
    for (const Tile& t : job.tiles) tree.frusta.push_back(tile_frustum(t.content, job.eye, job.near_z, job.far_z, world_to_wall));
    build_group(tree, job, 0, job.grid.columns, 0, job.grid.rows);
    return tree;
}

ObjectBvh build_bvh(std::vector<Obb> boxes, int leaf_size) {
    ObjectBvh bvh;
    bvh.boxes = std::move(boxes);
    bvh.order.resize(bvh.boxes.size());
    std::iota(bvh.order.begin(), bvh.order.end(), 0u);
    if (!bvh.boxes.empty()) {
        bvh.nodes.reserve(2 * bvh.boxes.size() / std::size_t(leaf_size) + 2);
        build_node(bvh, 0, std::uint32_t(bvh.boxes.size()), leaf_size);
    }
    return bvh;
}

std::vector<Obb> object_boxes(const render::Scene& scene, double t) {
    std::vector<Obb> boxes;
    boxes.reserve(scene.objects.size());
    std::vector<Vec3> pts;
    for (const auto& o : scene.objects) {
        const Mat4 m = o.transform_at(t);
        pts.clear();
        for (const Vec3& p : scene.meshes[std::size_t(o.mesh)].positions) pts.push_back((m * p.homogeneous()).hnormalized());
        boxes.push_back(fit_obb(pts));
    }
    return boxes;
}

VisibleSets cull_hierarchical(const ObjectBvh& bvh, const FrustumTree& tree, CullStats* stats) {
    BitSets bits(tree.frusta.size(), bvh.boxes.size());
    CullStats local;
    if (!bvh.nodes.empty() && !tree.nodes.empty()) Traversal{bvh, tree, bits, local}.visit(0, 0);
    VisibleSets out(tree.frusta.size());
    for (std::size_t t = 0; t < out.size(); ++t) out[t] = bits.ids(t);
    if (stats) *stats = local;
    return out;
}

VisibleSets cull_brute_force(const std::vector<Obb>& boxes, const std::vector<Frustum>& frusta, CullStats* stats) {
    VisibleSets out(frusta.size());
    CullStats local;
    for (std::size_t t = 0; t < frusta.size(); ++t)
        for (std::size_t i = 0; i < boxes.size(); ++i) {
            ++local.pair_tests;
            if (box_meets_frustum(boxes[i], frusta[t], local)) out[t].push_back(std::uint32_t(i));
        }
    if (stats) *stats = local;
    return out;
}

}  // namespace compdisp::wall
