#include "displays/multiplanar/generate.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <numbers>
#include <string_view>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"
#include "core/parallel.h"
#include "render/gl.h"

namespace compdisp::multiplanar {

using namespace render;

std::vector<bool> visible_facets(const std::vector<Facet>& facets, const Vec3& eye, const std::string& file,
                                 const std::string& field, double tolerance) {
    std::vector<bool> lit(facets.size());
    bool any = false;
    for (std::size_t i = 0; i < facets.size(); ++i) {
        const Facet& f = facets[i];
        const double d = f.rect.eye_distance(eye);
        const double size = std::max(f.rect.width(), f.rect.height());
        if (std::abs(d) <= tolerance * size) {
            // In the facet's plane: on the panel itself is an error; beside it the
            // facet is seen edge-on and shows nothing.
            if (f.contains(eye - d * f.normal(), tolerance * size))
                throw_user_error(file, field, "an eye off the surface of the display",
                                 fmt::format("[{:.6g}, {:.6g}, {:.6g}], on facet {}", eye.x(), eye.y(), eye.z(), i),
                                 "the eye is on the surface of the display");
            lit[i] = false;
            continue;
        }
        lit[i] = d > 0;
        any = any || lit[i];
    }
    if (!any)
        throw_user_error(file, field, "an eye in front of at least one facet (on the side its normal points to)",
                         fmt::format("[{:.6g}, {:.6g}, {:.6g}]", eye.x(), eye.y(), eye.z()),
                         "the eye is behind every facet");
    return lit;
}

QuiltLayout layout_quilts(const std::vector<Facet>& facets, int max_size) {
    QuiltLayout q;
    q.tiles.resize(facets.size());
    // Quilt width: about square for the total area, capped at max_size.
    double area = 0;
    int widest = 1;
    for (const auto& f : facets) {
        area += double(f.width) * f.height;
        widest = std::max(widest, f.width);
    }
    const int width = std::min(max_size, std::max(widest, int(std::ceil(std::sqrt(area) * 1.1))));
    int quilt = 0, x = 0, y = 0, row_h = 0, used_w = 0;
    for (std::size_t i = 0; i < facets.size(); ++i) {
        const Facet& f = facets[i];
        CD_ASSERT(f.width <= max_size && f.height <= max_size, "facet {} of {}x{} exceeds the texture limit {}", i,
                  f.width, f.height, max_size);
        if (x + f.width > width) {
            x = 0;
            y += row_h;
            row_h = 0;
        }
        if (y + f.height > max_size) {
            q.sizes.push_back({used_w, y});
            ++quilt;
            x = y = row_h = used_w = 0;
        }
        q.tiles[i] = {int(i), quilt, {x, y, f.width, f.height}};
        x += f.width;
        used_w = std::max(used_w, x);
        row_h = std::max(row_h, f.height);
    }
    q.sizes.push_back({used_w, y + row_h});
    return q;
}

namespace {

// A facet's view frustum from the eye: four side planes through the eye and
// the pixel rectangle's edges, and the near plane; inside is dot(n, x) + d >= 0.
std::array<Vec4, 5> frustum_planes(const Facet& f, const Vec3& eye, double near_z) {
    const Screen& s = f.rect;
    const std::array<Vec3, 4> c = {s.pa, s.pb, s.corner_upper_right(), s.pc};
    const Vec3 inside = (s.pa + s.corner_upper_right()) / 2;
    std::array<Vec4, 5> planes;
    for (int k = 0; k < 4; ++k) {
        Vec3 n = (c[k] - eye).cross(c[(k + 1) % 4] - eye).normalized();
        if (n.dot(inside - eye) < 0) n = -n;
        planes[k] = Vec4(n.x(), n.y(), n.z(), -n.dot(eye));
    }
    const Vec3 axis = -s.normal();
    planes[4] = Vec4(axis.x(), axis.y(), axis.z(), -axis.dot(eye) - near_z);
    return planes;
}

// Directions from the eye, bucketed on a cube map of kCells x kCells cells per face.
constexpr int kCells = 32;
int cube_face(const Vec3& d) {
    const Vec3 a = d.cwiseAbs();
    if (a.x() >= a.y() && a.x() >= a.z()) return d.x() > 0 ? 0 : 1;
    if (a.y() >= a.z()) return d.y() > 0 ? 2 : 3;
    return d.z() > 0 ? 4 : 5;
}
// Face k: major axis k/2 with sign (k even: +), and two in-face axes.
struct CubeFace {
    Vec3 major, u, v;
};
const std::array<CubeFace, 6>& cube_faces() {
    static const std::array<CubeFace, 6> f = {{{Vec3(1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},
                                               {Vec3(-1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},
                                               {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)},
                                               {Vec3(0, -1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)},
                                               {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)},
                                               {Vec3(0, 0, -1), Vec3(1, 0, 0), Vec3(0, 1, 0)}}};
    return f;
}
// Gnomonic coordinates in [-1, 1] of a direction in the face's pyramid.
Vec2 face_uv(int face, const Vec3& d) {
    const CubeFace& f = cube_faces()[face];
    const double m = f.major.dot(d);
    return {f.u.dot(d) / m, f.v.dot(d) / m};
}
Vec3 face_dir(int face, double u, double v) {
    const CubeFace& f = cube_faces()[face];
    return (f.major + u * f.u + v * f.v).normalized();
}
int cell_index(double c) { return std::clamp(int((c + 1) / 2 * kCells), 0, kCells - 1); }

}  // namespace

namespace {

// Per cell of the direction cube map: a lit facet whose frustum may overlap the
// cell's pyramid of directions, and whether the pyramid lies inside the
// frustum's four side planes (then a triangle inside the cell needs no side test).
struct CellEntry {
    std::uint32_t facet;
    bool inside;
};

// Per vertex, seen from the eye: its cube-map cell, and where that cell lies
// inside exactly one facet's side planes and the vertex is beyond the near
// plane, that "home" facet and the vertex's pixel position on it. One 16-byte
// record, so a triangle with one cell and one home facet reads three of them
// and nothing else.
constexpr std::uint32_t kNoFacet = ~0u;
struct VertexBin {
    std::uint32_t home = kNoFacet;
    float u = 0, v = 0;
    std::uint16_t cell = 0;  // (face * kCells + j) * kCells + i
    std::uint8_t i = 0, j = 0;
    int face() const { return cell / (kCells * kCells); }
};
static_assert(kCells <= 256 && 6 * kCells * kCells <= 65536);
static_assert(sizeof(VertexBin) == 16);

}  // namespace

void bin_triangle_chunks(const WorldScene& scene, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                         const Vec3& eye, double near_z, std::size_t grain, std::vector<Bins>& partial,
                         bool cull_small) {
    const std::size_t nf = facets.size();
    std::vector<std::array<Vec4, 5>> planes(nf);
    std::vector<std::uint32_t> lit_ids;
    for (std::size_t f = 0; f < nf; ++f)
        if (lit[f]) {
            planes[f] = frustum_planes(facets[f], eye, near_z);
            lit_ids.push_back(std::uint32_t(f));
        }
    // Cells -> facets whose frustum overlaps the cell's pyramid: a cone test
    // first (cheap), then the side planes against the cell's corner rays (the
    // pyramid is their convex hull: outside if all four are outside one plane).
    std::vector<std::vector<CellEntry>> cells(6 * kCells * kCells);
    {
        // Cone overlap without trigonometry per pair: angle(a, b) <= α + β
        // ⟺ cos angle >= cos α cos β − sin α sin β (for α + β < π).
        struct Cone {
            Vec3 axis;
            double cos_half, sin_half;
            bool wide;  // half-angle >= 90°: overlaps everything
        };
        std::vector<Cone> facet_cones;
        for (auto f : lit_ids) {
            const Screen& s = facets[f].rect;
            const Vec3 axis = ((s.pa + s.corner_upper_right()) / 2 - eye).normalized();
            double cos_half = 1;
            for (const Vec3& c : {s.pa, s.pb, s.pc, s.corner_upper_right()})
                cos_half = std::min(cos_half, axis.dot((c - eye).normalized()));
            facet_cones.push_back({axis, cos_half, std::sqrt(std::max(0.0, 1 - cos_half * cos_half)), cos_half <= 0});
        }
        // One cone around all lit facets' cones: a cell outside it (most of the
        // cube map: the display covers a small part of the eye's sphere of
        // directions) needs no per-facet test.
        Cone all{Vec3::Zero(), -1, 0, true};
        {
            Vec3 sum = Vec3::Zero();
            for (const Cone& fc : facet_cones) sum += fc.axis;
            double half = std::numbers::pi;
            if (sum.norm() > 1e-9) {
                all.axis = sum.normalized();
                half = 0;
                for (const Cone& fc : facet_cones)
                    half = std::max(half, std::acos(std::clamp(all.axis.dot(fc.axis), -1.0, 1.0)) +
                                              std::acos(std::clamp(fc.cos_half, -1.0, 1.0)));
                half += 1e-6;  // rad: conservative against the rounding of acos
            }
            all.wide = half >= std::numbers::pi / 2;
            all.cos_half = std::cos(half);
            all.sin_half = std::sin(std::min(half, std::numbers::pi));
        }
        auto cones_overlap = [](const Cone& fc, const Vec3& axis, double cos_cell, double sin_cell) {
            const double cos_sum = fc.cos_half * cos_cell - fc.sin_half * sin_cell;
            // A margin of 1e-9 in cosine keeps the test conservative under rounding.
            return fc.wide || cos_sum <= -1 + 1e-12 || axis.dot(fc.axis) >= cos_sum - 1e-9;
        };
        parallel_for(0, 6 * kCells, [&](std::int64_t row) {
            const int face = int(row / kCells), j = int(row % kCells);
            for (int i = 0; i < kCells; ++i) {
                const double u0 = -1 + 2.0 * i / kCells, u1 = -1 + 2.0 * (i + 1) / kCells;
                const double v0 = -1 + 2.0 * j / kCells, v1 = -1 + 2.0 * (j + 1) / kCells;
                const Vec3 axis = face_dir(face, (u0 + u1) / 2, (v0 + v1) / 2);
                const std::array<Vec3, 4> corner = {face_dir(face, u0, v0), face_dir(face, u1, v0),
                                                    face_dir(face, u0, v1), face_dir(face, u1, v1)};
                double cos_cell = 1;
                for (const Vec3& c : corner) cos_cell = std::min(cos_cell, axis.dot(c));
                const double sin_cell = std::sqrt(std::max(0.0, 1 - cos_cell * cos_cell));
                auto& list = cells[(face * kCells + j) * kCells + i];
                if (!cones_overlap(all, axis, cos_cell, sin_cell)) continue;
                for (std::size_t k = 0; k < lit_ids.size(); ++k) {
                    if (!cones_overlap(facet_cones[k], axis, cos_cell, sin_cell)) continue;
                    const auto& pl = planes[lit_ids[k]];
                    bool outside = false, inside = true;
                    for (int p = 0; p < 4 && !outside; ++p) {
                        const Vec3 n = pl[p].head<3>();  // side planes pass through the eye
                        int in = 0, out = 0;
                        for (const Vec3& c : corner) {
                            const double s = n.dot(c);
                            in += s > 1e-9;
                            out += s < -1e-9;
                        }
                        outside = out == 4;
                        inside = inside && in == 4;
                    }
                    if (!outside) list.push_back({lit_ids[k], inside});
                }
            }
        });
    }
    // Each lit facet's pixel coordinates of a point X as a projective map of
    // d = X - eye: u = a_u·d / n·d, v = a_v·d / n·d (pixel centres at k + ½),
    // for small-primitive culling: a triangle whose pixel bounding box holds no
    // pixel centre of the facet produces no fragment there and is dropped (exact,
    // up to a margin that keeps it conservative against the GPU's float rounding).
    struct PixelMap {
        Vec3 au, av, n;
    };
    std::vector<PixelMap> pixel_maps(nf);
    for (auto f : lit_ids) {
        const Screen& s = facets[f].rect;
        const Vec3 n = s.normal();
        const Vec3 ru = (s.pb - s.pa) * (facets[f].width / (s.pb - s.pa).squaredNorm());
        const Vec3 rv = (s.pc - s.pa) * (facets[f].height / (s.pc - s.pa).squaredNorm());
        const double plane = n.dot(s.pa - eye);
        pixel_maps[f] = {(eye - s.pa).dot(ru) * n + plane * ru, (eye - s.pa).dot(rv) * n + plane * rv, n};
    }
    constexpr double kCoverMargin = 1e-2;  // px
    // The cell of every vertex, once (vertices are shared by about six triangles),
    // and its home facet and pixel position there (for the culling of the
    // triangles around it, and the one-cell fast path below).
    const std::size_t nv = scene.positions.size();
    std::vector<VertexBin> vbin(nv);
    parallel_for_chunks(0, std::int64_t(nv), 8192, [&](std::int64_t b, std::int64_t e) {
        for (std::int64_t v = b; v < e; ++v) {
            const Vec3 d = scene.positions[std::size_t(v)] - eye;
            const int face = cube_face(d);
            const Vec2 uv = face_uv(face, d);
            VertexBin& out = vbin[std::size_t(v)];
            out.i = std::uint8_t(cell_index(uv.x()));
            out.j = std::uint8_t(cell_index(uv.y()));
            out.cell = std::uint16_t((face * kCells + out.j) * kCells + out.i);
            const auto& list = cells[out.cell];
            if (list.size() != 1 || !list[0].inside) continue;
            const PixelMap& m = pixel_maps[list[0].facet];
            const double w = -m.n.dot(d);
            if (!(w > near_z)) continue;
            out.home = list[0].facet;
            out.u = float(-m.au.dot(d) / w);
            out.v = float(-m.av.dot(d) / w);
        }
    });
    // Float pixel positions round by < 1e-3 px (facets up to 8192 px): inside the margin.
    auto home_covers_no_pixel_centre = [](const VertexBin& h0, const VertexBin& h1, const VertexBin& h2) {
        const double lo_u = std::min({h0.u, h1.u, h2.u}) - kCoverMargin;
        const double hi_u = std::max({h0.u, h1.u, h2.u}) + kCoverMargin;
        if (std::floor(hi_u - 0.5) < std::ceil(lo_u - 0.5)) return true;
        const double lo_v = std::min({h0.v, h1.v, h2.v}) - kCoverMargin;
        const double hi_v = std::max({h0.v, h1.v, h2.v}) + kCoverMargin;
        return std::floor(hi_v - 0.5) < std::ceil(lo_v - 0.5);
    };
    const std::size_t nt = scene.triangle_count();
    grain = std::max<std::size_t>(grain, 1);
    const std::size_t chunks = (nt + grain - 1) / grain;
    partial.resize(chunks);
    parallel_for(0, std::int64_t(chunks), [&](std::int64_t chunk) {
        Bins& out = partial[std::size_t(chunk)];
        const std::size_t begin = std::size_t(chunk) * grain, end = std::min(nt, begin + grain);
        out.triangle.clear();
        out.facet.clear();
        out.triangle.reserve((end - begin) * 5 / 4);
        out.facet.reserve((end - begin) * 5 / 4);
        std::vector<std::uint32_t> candidates;
        std::vector<std::uint32_t> stamp(nf, ~0u);
        for (std::size_t t = begin; t < end; ++t) {
            const std::uint32_t* tri = &scene.indices[3 * t];
            const VertexBin &a = vbin[tri[0]], &b = vbin[tri[1]], &c = vbin[tri[2]];
            // Fast path: all three vertices in one cell that lies inside exactly
            // one facet's side planes, each beyond its near plane (12 % of the
            // triangles at 120 facets / 100k, more where facets span many cells).
            // The general path below would test just that facet, skip the side
            // planes (the cell is inside them), pass the near plane and cull with
            // the same home pixel positions: the same result, without reading
            // the positions.
            if (a.cell == b.cell && a.cell == c.cell && a.home != kNoFacet && b.home != kNoFacet &&
                c.home != kNoFacet) {
                if (!cull_small || !home_covers_no_pixel_centre(a, b, c)) {
                    out.triangle.push_back(std::uint32_t(t));
                    out.facet.push_back(a.home);
                }
                continue;
            }
            const Vec3& p0 = scene.positions[tri[0]];
            const Vec3& p1 = scene.positions[tri[1]];
            const Vec3& p2 = scene.positions[tri[2]];
            auto outside_plane = [&](const Vec4& pl) {
                const Vec3 n = pl.head<3>();
                return n.dot(p0) + pl.w() < 0 && n.dot(p1) + pl.w() < 0 && n.dot(p2) + pl.w() < 0;
            };
            const Vec3 d0 = p0 - eye, d1 = p1 - eye, d2 = p2 - eye;
            auto covers_no_pixel_centre = [&](std::uint32_t f) {
                if (a.home == f && b.home == f && c.home == f) return home_covers_no_pixel_centre(a, b, c);
                const PixelMap& m = pixel_maps[f];
                // n points back at the eye: n·d < 0 in front of it. Near or behind the eye: keep.
                const double w0 = -m.n.dot(d0), w1 = -m.n.dot(d1), w2 = -m.n.dot(d2);
                if (!(w0 > near_z && w1 > near_z && w2 > near_z)) return false;
                const double u0 = -m.au.dot(d0) / w0, u1 = -m.au.dot(d1) / w1, u2 = -m.au.dot(d2) / w2;
                const double lo_u = std::min({u0, u1, u2}) - kCoverMargin, hi_u = std::max({u0, u1, u2}) + kCoverMargin;
                if (std::floor(hi_u - 0.5) < std::ceil(lo_u - 0.5)) return true;
                const double v0 = -m.av.dot(d0) / w0, v1 = -m.av.dot(d1) / w1, v2 = -m.av.dot(d2) / w2;
                const double lo_v = std::min({v0, v1, v2}) - kCoverMargin, hi_v = std::max({v0, v1, v2}) + kCoverMargin;
                return std::floor(hi_v - 0.5) < std::ceil(lo_v - 0.5);
            };
            auto emit = [&](std::uint32_t f) {
                if (cull_small && covers_no_pixel_centre(f)) return;
                out.triangle.push_back(std::uint32_t(t));
                out.facet.push_back(f);
            };
            auto test_all = [&](std::uint32_t f) {
                for (const Vec4& pl : planes[f])
                    if (outside_plane(pl)) return;
                emit(f);
            };
            if (a.face() != b.face() || a.face() != c.face()) {
                for (auto f : lit_ids) test_all(f);
                continue;
            }
            // Central projection keeps straight lines straight, so the triangle's
            // directions lie in the cell box of its corners' cells.
            const int i0 = std::min({a.i, b.i, c.i}), i1 = std::max({a.i, b.i, c.i});
            const int j0 = std::min({a.j, b.j, c.j}), j1 = std::max({a.j, b.j, c.j});
            if (i0 == i1 && j0 == j1) {
                // The common case: one cell. Facets whose side planes hold the
                // whole cell need only the near-plane test.
                for (const CellEntry& entry : cells[(a.face() * kCells + j0) * kCells + i0]) {
                    if (!entry.inside)
                        test_all(entry.facet);
                    else if (!outside_plane(planes[entry.facet][4]))
                        emit(entry.facet);
                }
                continue;
            }
            candidates.clear();
            for (int j = j0; j <= j1; ++j)
                for (int i = i0; i <= i1; ++i)
                    for (const CellEntry& entry : cells[(a.face() * kCells + j) * kCells + i])
                        if (stamp[entry.facet] != t) {
                            stamp[entry.facet] = std::uint32_t(t);
                            candidates.push_back(entry.facet);
                        }
            std::sort(candidates.begin(), candidates.end());
            for (auto f : candidates) test_all(f);
        }
    });
}

Bins bin_triangles(const WorldScene& scene, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                   const Vec3& eye, double near_z, bool cull_small) {
    std::vector<Bins> partial;
    bin_triangle_chunks(scene, facets, lit, eye, near_z, kBinGrain, partial, cull_small);
    Bins all;
    std::size_t total = 0;
    for (const auto& p : partial) total += p.size();
    all.triangle.reserve(total);
    all.facet.reserve(total);
    for (const auto& p : partial) {
        all.triangle.insert(all.triangle.end(), p.triangle.begin(), p.triangle.end());
        all.facet.insert(all.facet.end(), p.facet.begin(), p.facet.end());
    }
    return all;
}

namespace {

const char* kFacetBlock = R"(
struct FacetData {
    mat4 homography;  // upper 3x3: virtual image plane (x, y, w) -> facet clip (x, y, w)
    vec4 tile;        // quilt tile: scale x, scale y, offset x, offset y (NDC; without viewport arrays)
    vec4 planes[4];   // world-space side planes of the facet's frustum (without viewport arrays)
};
layout(std430, binding = 1) readonly buffer Facets { FacetData facets[]; };
)";

// The single pass without a geometry stage: the bins are one multi-draw per
// material and block of facets, a sub-draw per facet whose instance attribute
// names the facet and its viewport (indexed, so the post-transform vertex
// cache still works); each vertex is pre-warped by its facet's homography.
// With viewport arrays (GL_ARB_shader_viewport_layer_array) the vertex stage
// selects the facet's tile as viewport and scissor, and the GL clips against
// the facet's frustum exactly as one pass per facet does; without them it maps
// into the tile itself and clip distances cut at the frustum's side planes.
std::string single_vertex(bool depth_in_vertex, bool viewport_index) {
    return std::string("#version 450 core\n") +
           (viewport_index ? "#extension GL_ARB_shader_viewport_layer_array : require\n#define VIEWPORT_INDEX 1\n"
                           : "") +
           (depth_in_vertex ? "#define DEPTH_IN_VERTEX 1\n" : "") + R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in uvec2 a_facet;  // per instance: facet, viewport index
uniform mat4 u_virtual_view_projection;  // the virtual camera at the eye
uniform vec2 u_clip_z;  // the facets' clip z = u_clip_z.x * w + u_clip_z.y (near, far are shared)
out vec3 v_normal;
out vec2 v_uv;
#ifndef DEPTH_IN_VERTEX
out float v_facet_depth;
#endif
#ifndef VIEWPORT_INDEX
out float gl_ClipDistance[4];
#endif
)" + std::string(kFacetBlock) + R"(
void main() {
    uint f = a_facet.x;
    // The virtual camera's image plane (x, y, w), then the homography to the
    // facet's: p.z is the facet's clip w, its depth d·a_f along its axis.
    vec4 c = u_virtual_view_projection * vec4(a_position, 1.0);
    vec3 p = mat3(facets[f].homography) * c.xyw;
    // The facet's clip z is linear in its w: exact per vertex; it clips at the
    // near and far planes (and, with DEPTH_IN_VERTEX, is the depth).
    float z = u_clip_z.x * p.z + u_clip_z.y;
#ifdef VIEWPORT_INDEX
    gl_Position = vec4(p.xy, z, p.z);
    gl_ViewportIndex = int(a_facet.y);
#else
    vec4 tile = facets[f].tile;
    gl_Position = vec4(p.x * tile.x + tile.z * p.z, p.y * tile.y + tile.w * p.z, z, p.z);
    for (int k = 0; k < 4; ++k) gl_ClipDistance[k] = dot(facets[f].planes[k].xyz, a_position) + facets[f].planes[k].w;
#endif
#ifndef DEPTH_IN_VERTEX
    v_facet_depth = p.z;
#endif
    v_normal = a_normal;
    v_uv = a_uv;
}
)";
}

std::string single_fragment(bool depth_in_vertex) {
    return std::string(R"(#version 450 core
)") + (depth_in_vertex ? "#define DEPTH_IN_VERTEX 1\n" : "") + R"(
in vec3 v_normal;
in vec2 v_uv;
#ifndef DEPTH_IN_VERTEX
in float v_facet_depth;
uniform vec2 u_inverse_near_far;
#endif
layout(location = 0) out vec4 o_color;
)" + shading_glsl() + R"(
void main() {
#ifndef DEPTH_IN_VERTEX
    // Depth correction: the facet's own eye-space depth z_f = d·a_f along its
    // axis at this fragment (affine in the world position, so its perspective-
    // correct interpolation is exact), as the window depth of a per-facet projection.
    float z = v_facet_depth;
    gl_FragDepth = (u_inverse_near_far.x - 1.0 / z) / (u_inverse_near_far.x - u_inverse_near_far.y);
#endif
    o_color = vec4(shade_surface(v_normal, v_uv), 1.0);
}
)";
}

struct FacetGpu {
    float homography[16];
    float tile[4];
    float planes[4][4];
};
static_assert(sizeof(FacetGpu) == 144);

void set_matrix(GLint location, const Mat4& m) {
    const Eigen::Matrix4f f = m.cast<float>();
    glUniformMatrix4fv(location, 1, GL_FALSE, f.data());
}

// (x, y, w) rows of a projection-times-view acting on (X - eye).
Mat3 xyw_rows(const Mat4& projection_rotation) {
    Mat3 a;
    a.row(0) = projection_rotation.block<1, 3>(0, 0);
    a.row(1) = projection_rotation.block<1, 3>(1, 0);
    a.row(2) = projection_rotation.block<1, 3>(3, 0);
    return a;
}

// Facets drawn between submissions (glFlush), in both methods: the single
// pass's block of viewports.
constexpr std::size_t kFacetsPerFlush = 16;

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

FacetRenderer::FacetRenderer(GlContext& gl, std::vector<Facet> facets, const WorldScene& scene, double near_z,
                             double far_z, QuiltFormat format)
    : gl_(gl), facets_(std::move(facets)), scene_(&scene), near_(near_z), far_(far_z) {
    gl_.make_current();
    layout_ = layout_quilts(facets_, std::min(gl_.info().max_texture_size, 8192));
    for (const auto& [w, h] : layout_.sizes) quilts_.emplace_back(w, h, format.color, true, format.depth);
    renderer_ = std::make_unique<SceneRenderer>(scene);
    multi_program_ = ShaderProgram("multiplanar multi-pass", {{ShaderStage::vertex, scene_vertex_glsl()},
                                                              {ShaderStage::fragment, scene_fragment_glsl()}});
    // Viewport arrays with the viewport chosen per vertex: the facet's tile is
    // its viewport and scissor (as in one pass per facet), no clip distances.
    {
        GLint n = 0;
        glGetIntegerv(GL_NUM_EXTENSIONS, &n);
        bool layer_array = false;
        for (GLint i = 0; i < n; ++i) {
            const auto* e = reinterpret_cast<const char*>(glGetStringi(GL_EXTENSIONS, GLuint(i)));
            if (e && std::string_view(e) == "GL_ARB_shader_viewport_layer_array") layer_array = true;
        }
        viewports_per_block_ = layer_array ? std::min(gl_.info().max_viewports, int(kFacetsPerFlush)) : 0;
        if (viewports_per_block_ < 2) viewports_per_block_ = 0;
    }
    for (int viewport = 0; viewport < 2; ++viewport) {
        if (viewport && viewports_per_block_ == 0) continue;
        for (int vertex_depth = 0; vertex_depth < 2; ++vertex_depth)
            single_programs_[viewport][vertex_depth] = ShaderProgram(
                fmt::format("multiplanar single pass ({} depth, {})", vertex_depth ? "vertex" : "fragment",
                            viewport ? "viewport arrays" : "clip distances"),
                {{ShaderStage::vertex, single_vertex(vertex_depth != 0, viewport != 0)},
                 {ShaderStage::fragment, single_fragment(vertex_depth != 0)}});
    }
    // The bins' vertex array: the scene's vertices, the binned indices, and
    // per instance (facet, viewport) from instance_data_ (a draw's baseInstance
    // is its index there).
    glCreateBuffers(1, &indirect_);
    glCreateBuffers(1, &instance_data_);
    glCreateVertexArrays(1, &bin_vao_);
    glVertexArrayVertexBuffer(bin_vao_, 0, renderer_->vertex_buffer(), 0, 8 * sizeof(float));
    render::set_float_attribs(bin_vao_, {{3, 0}, {3, 3 * sizeof(float)}, {2, 6 * sizeof(float)}});
    glVertexArrayVertexBuffer(bin_vao_, 1, instance_data_, 0, 2 * sizeof(std::uint32_t));
    glVertexArrayBindingDivisor(bin_vao_, 1, 1);
    glEnableVertexArrayAttrib(bin_vao_, 3);
    glVertexArrayAttribIFormat(bin_vao_, 3, 2, GL_UNSIGNED_INT, 0);
    glVertexArrayAttribBinding(bin_vao_, 3, 1);
    glCreateBuffers(1, &bin_pairs_);
    glCreateBuffers(1, &facet_data_);
    check_gl("FacetRenderer");
}

FacetRenderer::~FacetRenderer() {
    if (bin_mapped_) glUnmapNamedBuffer(bin_pairs_);
    glDeleteBuffers(1, &bin_pairs_);
    glDeleteBuffers(1, &facet_data_);
    glDeleteVertexArrays(1, &bin_vao_);
    glDeleteBuffers(1, &indirect_);
    glDeleteBuffers(1, &instance_data_);
}

void FacetRenderer::update_scene(const WorldScene& scene) {
    scene_ = &scene;
    renderer_->update(scene);
}

void FacetRenderer::clear_quilts() {
    for (auto& q : quilts_) q.clear(0, 0, 0, 0);
}

FrameTiming FacetRenderer::render_multi_pass(const Vec3& eye, const std::vector<bool>& lit) {
    const auto t0 = std::chrono::steady_clock::now();
    FrameTiming timing;
    GpuTimer timer;
    timer.begin();
    clear_quilts();
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    glEnable(GL_SCISSOR_TEST);
    multi_program_.use();
    renderer_->set_light_uniforms(multi_program_);
    const GLint vp = multi_program_.uniform("u_view_projection");
    const Vec3 bg = scene_->background;
    for (std::size_t f = 0; f < facets_.size(); ++f) {
        if (!lit[f]) continue;
        const QuiltTile& tile = layout_.tiles[f];
        const Rect& r = tile.rect;
        glBindFramebuffer(GL_FRAMEBUFFER, quilts_[tile.quilt].id());
        glViewport(r.x, r.y, r.width, r.height);
        glScissor(r.x, r.y, r.width, r.height);
        glClearColor(float(bg.x()), float(bg.y()), float(bg.z()), 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
        set_matrix(vp, off_axis_projection(facets_[f].rect, eye, near_, far_).view_projection());
        renderer_->draw(multi_program_);
        // Submit every kFacetsPerFlush passes, as the single pass does per block
        // of facets, so that rasterization overlaps the next passes' vertex work.
        if (++timing.passes % kFacetsPerFlush == 0) glFlush();
        timing.triangles_drawn += scene_->triangle_count();
    }
    glDisable(GL_SCISSOR_TEST);
    timer.end();
    glFinish();
    timing.gpu_ms = timer.milliseconds();
    timing.wall_ms = ms_since(t0);
    check_gl("render_multi_pass");
    return timing;
}

FrameTiming FacetRenderer::render_single_pass(const Vec3& eye, const std::vector<bool>& lit, DepthCorrection depth) {
    const bool viewport_program = viewports_per_block_ > 0 && use_viewport_arrays_;
    const ShaderProgram& program = single_programs_[viewport_program][depth == DepthCorrection::vertex];
    const auto t0 = std::chrono::steady_clock::now();
    FrameTiming timing;
    bin_triangle_chunks(*scene_, facets_, lit, eye, near_, kBinGrain, chunk_scratch_, cull_small_triangles_);
    const std::vector<Bins>& chunks = chunk_scratch_;
    timing.binning_ms = ms_since(t0);

    // The virtual camera: at the eye, looking at the display's centre. Any
    // invertible one works, since the homography acts before any division.
    Vec3 centre = Vec3::Zero();
    for (const auto& f : facets_) centre += f.centroid();
    centre /= double(facets_.size());
    Vec3 forward = centre - eye;
    if (forward.norm() < 1e-9) forward = -facets_.front().normal();
    const Vec3 up = std::abs(forward.normalized().y()) > 0.99 ? Vec3(0, 0, 1) : Vec3(0, 1, 0);
    const Mat4 virtual_view = look_at(eye, eye + forward, up);
    const Mat4 virtual_projection = perspective(1.5, 1.0, near_, far_);
    const Mat4 virtual_rotation = virtual_projection * [&] {
        Mat4 r = virtual_view;
        r.block<3, 1>(0, 3).setZero();
        return r;
    }();
    const Mat3 virtual_inverse = xyw_rows(virtual_rotation).inverse();

    // Per-facet data (for lit facets).
    std::vector<FacetGpu> data(facets_.size());
    for (std::size_t f = 0; f < facets_.size(); ++f) {
        if (!lit[f]) continue;
        const OffAxis o = off_axis_projection(facets_[f].rect, eye, near_, far_);
        Mat4 rot = o.view;
        rot.block<3, 1>(0, 3).setZero();
        const Mat3 h = xyw_rows(o.projection * rot) * virtual_inverse;
        Mat4 h4 = Mat4::Identity();
        h4.block<3, 3>(0, 0) = h;
        const Eigen::Matrix4f hf = h4.cast<float>();
        std::copy(hf.data(), hf.data() + 16, data[f].homography);
        const auto [qw, qh] = layout_.sizes[layout_.tiles[f].quilt];
        const Rect& r = layout_.tiles[f].rect;
        data[f].tile[0] = float(double(r.width) / qw);
        data[f].tile[1] = float(double(r.height) / qh);
        data[f].tile[2] = float((2.0 * r.x + r.width) / qw - 1);
        data[f].tile[3] = float((2.0 * r.y + r.height) / qh - 1);
        const auto planes = frustum_planes(facets_[f], eye, near_);
        for (int k = 0; k < 4; ++k)
            for (int c = 0; c < 4; ++c) data[f].planes[k][c] = float(planes[k][c]);
    }
    // Blocks of lit facets drawn together: with viewport arrays up to
    // viewports_per_block_ facets of one quilt (their tiles the viewports),
    // else all lit facets of a quilt.
    const bool viewport_arrays = viewports_per_block_ > 0 && use_viewport_arrays_;
    const std::size_t nf = facets_.size(), groups = scene_->groups.size();
    const std::size_t slots = viewport_arrays ? std::size_t(viewports_per_block_) : nf;
    struct Block {
        int quilt;
        std::vector<std::uint32_t> facets;  // by slot
    };
    std::vector<Block> blocks;
    std::vector<std::uint32_t> key_of_facet(nf, 0);  // block * slots + slot
    for (int q = 0; q < int(quilts_.size()); ++q)
        for (std::size_t f = 0; f < nf; ++f) {
            if (!lit[f] || layout_.tiles[f].quilt != q) continue;
            const bool full = viewport_arrays && !blocks.empty() && blocks.back().facets.size() == slots;
            if (blocks.empty() || blocks.back().quilt != q || full) {
                blocks.push_back({q, {}});
                if (!viewport_arrays) blocks.back().facets.assign(nf, ~0u);
            }
            const std::size_t slot = viewport_arrays ? blocks.back().facets.size() : f;
            if (viewport_arrays)
                blocks.back().facets.push_back(std::uint32_t(f));
            else
                blocks.back().facets[f] = std::uint32_t(f);
            key_of_facet[f] = std::uint32_t((blocks.size() - 1) * slots + slot);
        }
    // Counting sort of the pairs by (block, material group, slot), in parallel
    // over the binning's chunks: counts per chunk and key, offsets, then every
    // chunk scatters its triangles' indices straight into the mapped buffer.
    const std::size_t keys = blocks.size() * groups * slots;
    auto key = [&](std::size_t g, std::size_t f) {
        const std::size_t k = key_of_facet[f], block = k / slots, slot = k % slots;
        return (block * groups + g) * slots + slot;
    };
    const auto t_sort = std::chrono::steady_clock::now();
    std::vector<std::uint32_t> offsets(chunks.size() * keys, 0);
    auto& group_of = group_scratch_;
    group_of.resize(chunks.size());
    parallel_for(0, std::int64_t(chunks.size()), [&](std::int64_t c) {
        const Bins& bins = chunks[std::size_t(c)];
        std::uint32_t* count = &offsets[std::size_t(c) * keys];
        auto& groups_here = group_of[std::size_t(c)];
        groups_here.resize(bins.size());
        std::size_t g = 0;
        for (std::size_t i = 0; i < bins.size(); ++i) {
            const std::size_t first_index = std::size_t(bins.triangle[i]) * 3;
            while (first_index >= scene_->groups[g].first_index + scene_->groups[g].index_count) ++g;
            groups_here[i] = std::uint32_t(g);
            ++count[key(g, bins.facet[i])];
        }
    });
    std::vector<std::size_t> key_first(keys + 1, 0);
    {
        std::size_t running = 0;
        for (std::size_t k = 0; k < keys; ++k) {
            key_first[k] = running;
            for (std::size_t c = 0; c < chunks.size(); ++c) {
                const std::uint32_t n = offsets[c * keys + k];
                offsets[c * keys + k] = std::uint32_t(running);
                running += n;
            }
        }
        key_first[keys] = running;
    }
    const std::size_t pairs = key_first[keys];
    timing.triangles_drawn = pairs;
    const auto t_upload = std::chrono::steady_clock::now();
    if (pairs > bin_capacity_ || bin_capacity_ == 0) {
        // Immutable storage mapped once (persistent): refilling it each frame
        // costs no reallocation and no page faults (an orphaned or invalidated
        // buffer of a million triangles costs ~10% of the frame on llvmpipe).
        if (bin_mapped_) glUnmapNamedBuffer(bin_pairs_);
        glDeleteBuffers(1, &bin_pairs_);
        glCreateBuffers(1, &bin_pairs_);
        bin_capacity_ = std::max<std::size_t>(pairs + pairs / 4, 1024);
        const GLbitfield flags = GL_MAP_WRITE_BIT | GL_MAP_PERSISTENT_BIT | GL_MAP_COHERENT_BIT;
        const auto bytes = GLsizeiptr(bin_capacity_ * 3 * sizeof(std::uint32_t));
        glNamedBufferStorage(bin_pairs_, bytes, nullptr, flags);
        bin_mapped_ = static_cast<std::uint32_t*>(glMapNamedBufferRange(bin_pairs_, 0, bytes, flags));
        CD_ASSERT(bin_mapped_ != nullptr, "could not map the bin index buffer");
    }
    if (pairs > 0) {
        // The previous frame's draws finished (glFinish), so the buffer is free to overwrite.
        std::uint32_t* elements = bin_mapped_;
        parallel_for(0, std::int64_t(chunks.size()), [&](std::int64_t c) {
            const Bins& bins = chunks[std::size_t(c)];
            std::uint32_t* cursor = &offsets[std::size_t(c) * keys];
            const auto& groups_here = group_of[std::size_t(c)];
            for (std::size_t i = 0; i < bins.size(); ++i) {
                const std::size_t slot = cursor[key(groups_here[i], bins.facet[i])]++;
                const std::uint32_t* tri = &scene_->indices[3 * std::size_t(bins.triangle[i])];
                elements[3 * slot] = tri[0];
                elements[3 * slot + 1] = tri[1];
                elements[3 * slot + 2] = tri[2];
            }
        });
    }
    // One indirect sub-draw per non-empty (block, group, slot); its
    // baseInstance indexes the (facet, viewport) pairs.
    struct DrawCommand {
        GLuint count, instance_count, first_index;
        GLint base_vertex;
        GLuint base_instance;
    };
    std::vector<DrawCommand> commands;
    std::vector<std::uint32_t> instances;  // facet, viewport per command
    std::vector<std::pair<std::size_t, std::size_t>> command_ranges(blocks.size() * groups);  // first, count
    for (std::size_t b = 0; b < blocks.size(); ++b)
        for (std::size_t g = 0; g < groups; ++g) {
            command_ranges[b * groups + g].first = commands.size();
            for (std::size_t slot = 0; slot < slots; ++slot) {
                const std::size_t k = (b * groups + g) * slots + slot;
                const std::size_t n = key_first[k + 1] - key_first[k];
                if (n == 0) continue;
                commands.push_back({GLuint(n * 3), 1, GLuint(key_first[k] * 3), 0, GLuint(commands.size())});
                instances.push_back(blocks[b].facets[slot]);
                instances.push_back(std::uint32_t(slot));
            }
            command_ranges[b * groups + g].second = commands.size() - command_ranges[b * groups + g].first;
        }
    glNamedBufferData(indirect_, GLsizeiptr(std::max<std::size_t>(commands.size(), 1) * sizeof(DrawCommand)),
                      commands.empty() ? nullptr : commands.data(), GL_DYNAMIC_DRAW);
    glNamedBufferData(instance_data_, GLsizeiptr(std::max<std::size_t>(instances.size(), 2) * sizeof(std::uint32_t)),
                      instances.empty() ? nullptr : instances.data(), GL_DYNAMIC_DRAW);
    glNamedBufferData(facet_data_, GLsizeiptr(data.size() * sizeof(FacetGpu)), data.data(), GL_DYNAMIC_DRAW);
    timing.sort_ms = std::chrono::duration<double, std::milli>(t_upload - t_sort).count();
    timing.upload_ms = ms_since(t_upload);

    GpuTimer timer;
    timer.begin();
    clear_quilts();
    const Vec3 bg = scene_->background;
    glEnable(GL_SCISSOR_TEST);
    for (std::size_t f = 0; f < facets_.size(); ++f) {
        if (!lit[f]) continue;
        const QuiltTile& tile = layout_.tiles[f];
        glBindFramebuffer(GL_FRAMEBUFFER, quilts_[tile.quilt].id());
        glScissor(tile.rect.x, tile.rect.y, tile.rect.width, tile.rect.height);
        glClearColor(float(bg.x()), float(bg.y()), float(bg.z()), 1.0f);
        glClear(GL_COLOR_BUFFER_BIT);
    }
    glDisable(GL_SCISSOR_TEST);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    if (viewport_arrays)
        glEnable(GL_SCISSOR_TEST);  // every viewport's scissor: its tile
    else
        for (int k = 0; k < 4; ++k) glEnable(GLenum(GL_CLIP_DISTANCE0 + k));
    program.use();
    renderer_->set_light_uniforms(program);
    set_matrix(program.uniform("u_virtual_view_projection"), virtual_projection * virtual_view);
    // Clip z of a perspective projection with these near/far planes, as a
    // function of clip w (= the depth along the facet's axis).
    glUniform2f(program.uniform("u_clip_z"), float((far_ + near_) / (far_ - near_)),
                float(-2.0 * far_ * near_ / (far_ - near_)));
    glUniform2f(program.uniform("u_inverse_near_far"), float(1.0 / near_), float(1.0 / far_));
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, facet_data_);
    glVertexArrayElementBuffer(bin_vao_, bin_pairs_);
    glBindVertexArray(bin_vao_);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, indirect_);
    int bound_quilt = -1;
    std::vector<float> viewports;
    std::vector<GLint> scissors;
    for (std::size_t b = 0; b < blocks.size(); ++b) {
        if (blocks[b].quilt != bound_quilt) {
            bound_quilt = blocks[b].quilt;
            quilts_[std::size_t(bound_quilt)].bind();
            ++timing.passes;
        }
        if (viewport_arrays) {
            viewports.clear();
            scissors.clear();
            for (auto f : blocks[b].facets) {
                const Rect& r = layout_.tiles[f].rect;
                viewports.insert(viewports.end(), {float(r.x), float(r.y), float(r.width), float(r.height)});
                scissors.insert(scissors.end(), {r.x, r.y, r.width, r.height});
            }
            const auto n = GLsizei(blocks[b].facets.size());
            glViewportArrayv(0, n, viewports.data());
            glScissorArrayv(0, n, scissors.data());
        }
        for (std::size_t g = 0; g < groups; ++g) {
            const auto [first, count] = command_ranges[b * groups + g];
            if (count == 0 || !single_pass_draws_) continue;
            renderer_->bind_material(program, g);
            glMultiDrawElementsIndirect(GL_TRIANGLES, GL_UNSIGNED_INT,
                                        reinterpret_cast<const void*>(first * sizeof(DrawCommand)), GLsizei(count), 0);
        }
        // Submit each block (as the per-facet passes do every kFacetsPerFlush
        // facets): a software rasterizer then rasterizes it on its threads while
        // this thread sets up the next one; a GPU driver batches either way.
        glFlush();
    }
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    glBindVertexArray(0);
    if (viewport_arrays) {
        glDisable(GL_SCISSOR_TEST);
        if (bound_quilt >= 0) quilts_[std::size_t(bound_quilt)].bind();  // one full viewport again
    } else {
        for (int k = 0; k < 4; ++k) glDisable(GLenum(GL_CLIP_DISTANCE0 + k));
    }
    timer.end();
    glFinish();
    timing.gpu_ms = timer.milliseconds();
    timing.wall_ms = ms_since(t0);
    check_gl("render_single_pass");
    return timing;
}

Image FacetRenderer::read_quilt(int quilt) const { return quilts_[quilt].read(); }

std::vector<Image> FacetRenderer::read_facets(const std::vector<bool>& lit) const {
    std::vector<Image> out;
    for (std::size_t f = 0; f < facets_.size(); ++f) {
        const Facet& facet = facets_[f];
        if (!lit[f]) {
            out.emplace_back(facet.width, facet.height, 3, 0.0f);
            continue;
        }
        const QuiltTile& tile = layout_.tiles[f];
        Image img = quilts_[tile.quilt].read(tile.rect);
        if (!facet.full_rectangle)
            for (int y = 0; y < img.height(); ++y)
                for (int x = 0; x < img.width(); ++x)
                    if (!facet.pixel_inside(x, y))
                        for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.0f;
        out.push_back(std::move(img));
    }
    return out;
}

}  // namespace compdisp::multiplanar
