#include "render/raycaster.h"

#include <algorithm>
#include <cmath>

#include "core/parallel.h"

namespace compdisp::render {

RayCaster::RayCaster(const WorldScene& scene) : scene_(scene) {
    const std::size_t n = scene.triangle_count();
    order_.resize(n);
    std::vector<Vec3> centroids(n);
    for (std::size_t i = 0; i < n; ++i) {
        order_[i] = static_cast<std::uint32_t>(i);
        centroids[i] = (scene.positions[scene.indices[3 * i]] + scene.positions[scene.indices[3 * i + 1]] +
                        scene.positions[scene.indices[3 * i + 2]]) /
                       3.0;
    }
    nodes_.reserve(2 * n / 2 + 1);
    nodes_.push_back({});
    if (n > 0) build(0, 0, static_cast<std::uint32_t>(n), centroids);
}

void RayCaster::build(std::uint32_t node, std::uint32_t begin, std::uint32_t end, std::vector<Vec3>& centroids) {
    Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300), clo = lo, chi = hi;
    for (std::uint32_t i = begin; i < end; ++i) {
        const std::uint32_t t = order_[i];
        for (int k = 0; k < 3; ++k) {
            const Vec3& p = scene_.positions[scene_.indices[3 * t + k]];
            lo = lo.cwiseMin(p);
            hi = hi.cwiseMax(p);
        }
        clo = clo.cwiseMin(centroids[t]);
        chi = chi.cwiseMax(centroids[t]);
    }
    nodes_[node].lo = lo;
    nodes_[node].hi = hi;
    int axis = 0;
    (chi - clo).maxCoeff(&axis);
    if (end - begin <= 4 || chi[axis] - clo[axis] <= 0) {
        nodes_[node].first = begin;
        nodes_[node].count = end - begin;
        return;
    }
    const std::uint32_t mid = begin + (end - begin) / 2;
    std::nth_element(order_.begin() + begin, order_.begin() + mid, order_.begin() + end,
                     [&](std::uint32_t a, std::uint32_t b) { return centroids[a][axis] < centroids[b][axis]; });
    const auto left = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back({});
    build(left, begin, mid, centroids);
    const auto right = static_cast<std::uint32_t>(nodes_.size());
    nodes_.push_back({});
    build(right, mid, end, centroids);
    nodes_[node].first = right;
    nodes_[node].count = 0;
}

std::optional<RayHit> RayCaster::intersect(const Vec3& o, const Vec3& d, double t_min, double t_max) const {
    if (order_.empty()) return std::nullopt;
    const Vec3 inv(1.0 / d.x(), 1.0 / d.y(), 1.0 / d.z());
    std::optional<RayHit> best;
    double best_t = t_max;
    std::uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const Node& n = nodes_[stack[--sp]];
        // Slab test.
        double t0 = t_min, t1 = best_t;
        for (int k = 0; k < 3; ++k) {
            double a = (n.lo[k] - o[k]) * inv[k], b = (n.hi[k] - o[k]) * inv[k];
            if (a > b) std::swap(a, b);
            if (std::isnan(a) || std::isnan(b)) continue;  // ray parallel and on the slab boundary
            t0 = std::max(t0, a);
            t1 = std::min(t1, b);
        }
        if (t0 > t1) continue;
        if (n.count == 0) {
            const std::uint32_t self = static_cast<std::uint32_t>(&n - nodes_.data());
            stack[sp++] = n.first;
            stack[sp++] = self + 1;
            continue;
        }
        for (std::uint32_t i = n.first; i < n.first + n.count; ++i) {
            const std::uint32_t tri = order_[i];
            const Vec3& p0 = scene_.positions[scene_.indices[3 * tri]];
            const Vec3 e1 = scene_.positions[scene_.indices[3 * tri + 1]] - p0;
            const Vec3 e2 = scene_.positions[scene_.indices[3 * tri + 2]] - p0;
            // Möller–Trumbore.
            const Vec3 pv = d.cross(e2);
            const double det = e1.dot(pv);
            if (std::abs(det) < 1e-300) continue;
            const double inv_det = 1.0 / det;
            const Vec3 tv = o - p0;
            const double u = tv.dot(pv) * inv_det;
            if (u < 0 || u > 1) continue;
            const Vec3 qv = tv.cross(e1);
            const double v = d.dot(qv) * inv_det;
            if (v < 0 || u + v > 1) continue;
            const double t = e2.dot(qv) * inv_det;
            if (t > t_min && t < best_t) {
                best_t = t;
                best = RayHit{t, tri, u, v};
            }
        }
    }
    return best;
}

Vec3 RayCaster::shade_hit(const RayHit& h) const {
    const std::uint32_t i0 = scene_.indices[3 * h.triangle], i1 = scene_.indices[3 * h.triangle + 1],
                        i2 = scene_.indices[3 * h.triangle + 2];
    const double b0 = 1 - h.b1 - h.b2;
    const Vec3 n = (b0 * scene_.normals[i0] + h.b1 * scene_.normals[i1] + h.b2 * scene_.normals[i2]).normalized();
    const Vec2 uv = b0 * scene_.uvs[i0] + h.b1 * scene_.uvs[i1] + h.b2 * scene_.uvs[i2];
    // The material of a triangle: groups are contiguous index ranges.
    const std::size_t first_index = std::size_t(h.triangle) * 3;
    const Material* mat = &scene_.materials.front();
    for (const auto& g : scene_.groups)
        if (first_index >= g.first_index && first_index < g.first_index + g.index_count) mat = &scene_.materials[g.material];
    Vec3 albedo = mat->base_color;
    if (mat->texture >= 0) albedo = albedo.cwiseProduct(sample_texture((*scene_.textures)[mat->texture], uv));
    return shade(albedo, n, scene_.light);
}

Vec3 RayCaster::trace(const Vec3& o, const Vec3& d, double t_min) const {
    const auto h = intersect(o, d, t_min);
    return h ? shade_hit(*h) : scene_.background;
}

Image RayCaster::render(int width, int height, const Vec3& eye, const std::function<Vec3(int, int)>& pixel_point,
                        const Vec3& axis, double near_z) const {
    Image img(width, height, 3);
    parallel_for(0, height, [&](std::int64_t y) {
        for (int x = 0; x < width; ++x) {
            const Vec3 d = (pixel_point(x, int(y)) - eye).normalized();
            double t_min = 1e-9;
            if (near_z > 0 && axis.squaredNorm() > 0) {
                const double along = d.dot(axis);
                t_min = along > 0 ? near_z / along : 1e300;
            }
            const Vec3 c = trace(eye, d, t_min);
            float* p = img.pixel(x, int(y));
            for (int k = 0; k < 3; ++k) p[k] = static_cast<float>(c[k]);
        }
    });
    return img;
}

Image RayCaster::render_screen(const Screen& s, int width, int height, const Vec3& eye, double near_z) const {
    return render(
        width, height, eye, [&](int x, int y) { return s.point_at((x + 0.5) / width, (y + 0.5) / height); },
        -s.normal(), near_z);
}

Image RayCaster::render_camera(const PinholeCamera& cam) const {
    const Mat4 v = cam.view();
    const Vec3 forward = -v.block<1, 3>(2, 0).transpose();
    return render(
        cam.width, cam.height, cam.eye,
        [&](int x, int y) { return Vec3(cam.eye + cam.pixel_direction(x + 0.5, y + 0.5)); }, forward, cam.near_z);
}

RayCaster::ColorDepth RayCaster::render_camera_depth(const PinholeCamera& cam, double miss_depth) const {
    const Vec3 forward = (cam.target - cam.eye).normalized();
    ColorDepth out{Image(cam.width, cam.height, 3), Image(cam.width, cam.height, 1)};
    parallel_for(0, cam.height, [&](std::int64_t y) {
        for (int x = 0; x < cam.width; ++x) {
            const Vec3 d = cam.pixel_direction(x + 0.5, double(y) + 0.5);
            const double along = d.dot(forward);
            const auto hit = intersect(cam.eye, d, along > 0 ? cam.near_z / along : 1e300);
            const Vec3 c = hit ? shade_hit(*hit) : scene_.background;
            for (int k = 0; k < 3; ++k) out.color.at(x, int(y), k) = static_cast<float>(c[k]);
            out.depth.at(x, int(y), 0) = static_cast<float>(hit ? hit->t * along : miss_depth);
        }
    });
    return out;
}

Image RayCaster::render_masked_view(const PinholeCamera& cam, const Image& mask, int ss, double near_z) const {
    Image out(cam.width, cam.height, 3, 0.0f);
    const Vec3 forward = (cam.target - cam.eye).normalized();
    parallel_for(0, cam.height, [&](std::int64_t y) {
        for (int x = 0; x < cam.width; ++x) {
            if (mask.at(x, int(y), 0) < 0.5f) continue;
            Vec3 acc = Vec3::Zero();
            for (int j = 0; j < ss; ++j)
                for (int i = 0; i < ss; ++i) {
                    const Vec3 d = cam.pixel_direction(x + (i + 0.5) / ss, double(y) + (j + 0.5) / ss);
                    const double along = d.dot(forward);
                    acc += trace(cam.eye, d, along > 0 ? near_z / along : 1e-9);
                }
            acc /= double(ss * ss);
            for (int c = 0; c < 3; ++c) out.at(x, int(y), c) = float(acc[c]);
        }
    });
    return out;
}

}  // namespace compdisp::render
