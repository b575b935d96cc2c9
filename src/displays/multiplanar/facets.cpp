#include "displays/multiplanar/facets.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::multiplanar {

namespace {
std::string fmt_vec(const Vec3& v) { return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", v.x(), v.y(), v.z()); }
}  // namespace

Vec3 Facet::centroid() const {
    Vec3 c = Vec3::Zero();
    for (const auto& p : polygon) c += p;
    return c / double(polygon.size());
}

Vec2 Facet::pixel_of(const Vec3& p) const {
    const Vec3 d = p - rect.pc;
    return {d.dot(rect.right()) / rect.width() * width, -d.dot(rect.up()) / rect.height() * height};
}

bool Facet::contains(const Vec3& p, double tol) const {
    const Vec3 n = normal();
    for (std::size_t i = 0; i < polygon.size(); ++i) {
        const Vec3& a = polygon[i];
        const Vec3& b = polygon[(i + 1) % polygon.size()];
        // Inside a CCW convex polygon: left of every edge.
        const Vec3 inward = n.cross(b - a).normalized();
        if (inward.dot(p - a) < -tol) return false;
    }
    return true;
}

bool Facet::pixel_inside(int x, int y) const {
    if (full_rectangle) return true;
    return contains(rect.point_at((x + 0.5) / width, (y + 0.5) / height));
}

Facet make_facet(const std::vector<Vec3>& poly, int pixels, const Vec3& up_hint, const std::string& file,
                 const std::string& field) {
    if (poly.size() < 3)
        throw_user_error(file, field, "3 or more corners [x, y, z]", fmt::format("{} corners", poly.size()),
                         "a facet needs at least three corners");
    // Newell's normal: robust for any planar polygon; its length is twice the area.
    Vec3 newell = Vec3::Zero();
    double extent = 0;
    for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec3& a = poly[i];
        const Vec3& b = poly[(i + 1) % poly.size()];
        newell += Vec3((a.y() - b.y()) * (a.z() + b.z()), (a.z() - b.z()) * (a.x() + b.x()),
                       (a.x() - b.x()) * (a.y() + b.y()));
        extent = std::max(extent, (b - a).norm());
        for (std::size_t j = i + 1; j < poly.size(); ++j)
            if ((poly[j] - a).norm() <= 1e-12 * std::max(1.0, a.norm()))
                throw_user_error(file, field, "distinct corners", fmt_vec(a),
                                 fmt::format("degenerate facet: corners {} and {} coincide", i, j));
    }
    if (!(extent > 0) || newell.norm() <= 1e-9 * extent * extent)
        throw_user_error(file, field, "corners spanning a plane (non-collinear)", fmt_vec(poly[0]),
                         "degenerate facet: its corners are collinear (zero area)");
    const Vec3 n = newell.normalized();
    const Vec3 c = [&] {
        Vec3 s = Vec3::Zero();
        for (const auto& p : poly) s += p;
        return Vec3(s / double(poly.size()));
    }();
    for (std::size_t i = 0; i < poly.size(); ++i) {
        const double off = std::abs(n.dot(poly[i] - c));
        if (off > 1e-6 * extent)
            throw_user_error(file, field, fmt::format("all corners within {:.3g} of one plane", 1e-6 * extent),
                             fmt::format("corner {} is {:.6g} off the plane", i, off), "non-planar facet corners");
    }
    for (std::size_t i = 0; i < poly.size(); ++i) {
        const Vec3& a = poly[i];
        const Vec3& b = poly[(i + 1) % poly.size()];
        const Vec3& d = poly[(i + 2) % poly.size()];
        if ((b - a).cross(d - b).dot(n) < -1e-12 * extent * extent)
            throw_user_error(file, field, "a convex polygon, corners counter-clockwise seen from the front",
                             fmt::format("a reflex turn at corner {}", (i + 1) % poly.size()), "non-convex facet");
    }
    Vec3 up = up_hint - up_hint.dot(n) * n;
    if (up.norm() < 1e-6 * std::max(1.0, up_hint.norm())) up = n.cross(poly[1] - poly[0]);
    up.normalize();
    const Vec3 right = up.cross(n).normalized();
    double lo_r = 1e300, hi_r = -1e300, lo_u = 1e300, hi_u = -1e300;
    for (const auto& p : poly) {
        lo_r = std::min(lo_r, right.dot(p - c));
        hi_r = std::max(hi_r, right.dot(p - c));
        lo_u = std::min(lo_u, up.dot(p - c));
        hi_u = std::max(hi_u, up.dot(p - c));
    }
    Facet f;
    f.polygon = poly;
    const Vec3 origin = c - n.dot(c - poly[0]) * n;  // on the plane
    f.rect = {origin + lo_r * right + lo_u * up, origin + hi_r * right + lo_u * up, origin + lo_r * right + hi_u * up};
    const double w = hi_r - lo_r, h = hi_u - lo_u;
    if (pixels < 1) throw_user_error(file, field, ">= 1 pixel", std::to_string(pixels), "facet resolution");
    f.width = w >= h ? pixels : std::max(1, int(std::lround(pixels * w / h)));
    f.height = h >= w ? pixels : std::max(1, int(std::lround(pixels * h / w)));
    // A polygon whose bounding rectangle it fills (a 4-corner rectangle).
    double poly_area = newell.norm() / 2;
    f.full_rectangle = std::abs(poly_area - w * h) <= 1e-9 * w * h;
    return f;
}

Facet make_rect_facet(const Screen& s, int width, int height, const std::string& file, const std::string& field) {
    const Vec3 r = s.pb - s.pa, u = s.pc - s.pa;
    if (r.norm() <= 0 || u.norm() <= 0 || r.cross(u).norm() <= 1e-9 * r.norm() * u.norm())
        throw_user_error(file, field, "three corners spanning a rectangle (lower-left, lower-right, upper-left)",
                         fmt_vec(s.pa), "degenerate facet: its corners are collinear or coincide");
    if (std::abs(r.normalized().dot(u.normalized())) > 1e-6)
        throw_user_error(file, field, "perpendicular edges pa->pb and pa->pc (a rectangular panel)",
                         fmt::format("angle {:.4f} deg", std::acos(r.normalized().dot(u.normalized())) * 180 / std::numbers::pi),
                         "facet corners do not form a rectangle");
    Facet f;
    f.rect = s;
    f.polygon = {s.pa, s.pb, s.corner_upper_right(), s.pc};
    f.width = width;
    f.height = height;
    f.full_rectangle = true;
    return f;
}

std::vector<std::string> preset_names() { return {"cube", "dodecahedron", "icosahedron", "sphere120", "sphere1024"}; }

namespace {

// Orients a face's corners counter-clockwise seen from outside (from `center`).
std::vector<Vec3> outward(std::vector<Vec3> poly, const Vec3& center) {
    Vec3 c = Vec3::Zero();
    for (const auto& p : poly) c += p;
    c /= double(poly.size());
    const Vec3 n = (poly[1] - poly[0]).cross(poly[2] - poly[1]);
    if (n.dot(c - center) < 0) std::reverse(poly.begin(), poly.end());
    return poly;
}

std::vector<Vec3> icosahedron_vertices() {
    const double phi = (1 + std::sqrt(5.0)) / 2;
    std::vector<Vec3> v;
    for (double a : {-1.0, 1.0})
        for (double b : {-phi, phi}) {
            v.emplace_back(0, a, b);
            v.emplace_back(a, b, 0);
            v.emplace_back(b, 0, a);
        }
    for (auto& p : v) p.normalize();
    return v;
}

// The 20 faces: vertex triples at mutual nearest-neighbour distance.
std::vector<std::array<int, 3>> icosahedron_faces(const std::vector<Vec3>& v) {
    double edge = 1e300;
    for (std::size_t i = 0; i < v.size(); ++i)
        for (std::size_t j = i + 1; j < v.size(); ++j) edge = std::min(edge, (v[i] - v[j]).norm());
    auto adjacent = [&](int i, int j) { return std::abs((v[i] - v[j]).norm() - edge) < 1e-9; };
    std::vector<std::array<int, 3>> faces;
    const int n = int(v.size());
    for (int i = 0; i < n; ++i)
        for (int j = i + 1; j < n; ++j)
            for (int k = j + 1; k < n; ++k)
                if (adjacent(i, j) && adjacent(j, k) && adjacent(i, k)) faces.push_back({i, j, k});
    return faces;
}

}  // namespace

std::vector<Facet> make_preset(const std::string& name, double size, const Vec3& center, int pixels,
                               const std::string& file, const std::string& field) {
    std::vector<std::vector<Vec3>> polys;
    const Vec3 up(0, 1, 0);
    if (name == "cube") {
        const double h = size / 2;
        // +z (front), +x, -z, -x, +y (top); the bottom stands on the table.
        const std::array<std::array<Vec3, 3>, 5> faces = {{{Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)},
                                                           {Vec3(1, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0)},
                                                           {Vec3(0, 0, -1), Vec3(-1, 0, 0), Vec3(0, 1, 0)},
                                                           {Vec3(-1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},
                                                           {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, -1)}}};
        for (const auto& [n, r, u] : faces) {
            const Vec3 c = center + h * n;
            polys.push_back({c - h * r - h * u, c + h * r - h * u, c + h * r + h * u, c - h * r + h * u});
        }
    } else if (name == "icosahedron" || name == "dodecahedron") {
        const auto v = icosahedron_vertices();
        const auto faces = icosahedron_faces(v);
        CD_ASSERT(faces.size() == 20, "icosahedron has {} faces", faces.size());
        if (name == "icosahedron") {
            for (const auto& f : faces) polys.push_back(outward({v[f[0]], v[f[1]], v[f[2]]}, Vec3::Zero()));
        } else {
            // The dual: one pentagon per icosahedron vertex, through the centres of its five faces.
            std::vector<Vec3> centres;
            for (const auto& f : faces) centres.push_back((v[f[0]] + v[f[1]] + v[f[2]]).normalized());
            for (std::size_t i = 0; i < v.size(); ++i) {
                std::vector<Vec3> ring;
                for (std::size_t k = 0; k < faces.size(); ++k)
                    if (faces[k][0] == int(i) || faces[k][1] == int(i) || faces[k][2] == int(i)) ring.push_back(centres[k]);
                const Vec3 axis = v[i];
                const Vec3 a = (ring[0] - axis.dot(ring[0]) * axis).normalized(), b = axis.cross(a);
                std::sort(ring.begin(), ring.end(), [&](const Vec3& p, const Vec3& q) {
                    return std::atan2(b.dot(p), a.dot(p)) < std::atan2(b.dot(q), a.dot(q));
                });
                polys.push_back(outward(ring, Vec3::Zero()));
            }
        }
        for (auto& p : polys)
            for (auto& q : p) q = center + size * q;
    } else if (name == "sphere120" || name == "sphere1024") {
        const int bands = name == "sphere120" ? 10 : 32, segments = name == "sphere120" ? 12 : 32;
        auto point = [&](int band, int seg) {
            const double theta = std::numbers::pi * band / bands, phi = 2 * std::numbers::pi * seg / segments;
            return Vec3(center + size * Vec3(std::sin(theta) * std::sin(phi), std::cos(theta),
                                             std::sin(theta) * std::cos(phi)));
        };
        for (int b = 0; b < bands; ++b)
            for (int s = 0; s < segments; ++s) {
                std::vector<Vec3> q;
                if (b == 0) q = {point(0, s), point(1, s), point(1, s + 1)};
                else if (b == bands - 1) q = {point(b, s), point(b + 1, s), point(b, s + 1)};
                else q = {point(b, s), point(b + 1, s), point(b + 1, s + 1), point(b, s + 1)};
                polys.push_back(outward(q, center));
            }
    } else {
        throw_user_error(file, field, fmt::format("{}", fmt::join(preset_names(), ", ")), name, "unknown preset");
    }
    std::vector<Facet> facets;
    for (std::size_t i = 0; i < polys.size(); ++i)
        facets.push_back(make_facet(polys[i], pixels, up, file, fmt::format("{} facet {}", field, i)));
    return facets;
}

}  // namespace compdisp::multiplanar
