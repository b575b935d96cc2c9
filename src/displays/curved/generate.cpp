#include "displays/curved/generate.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.h"
#include "core/parallel.h"
#include "displays/curved/glsl.h"
#include "render/framebuffer.h"
#include "render/gl.h"
#include "render/scene_renderer.h"
#include "render/shader.h"

namespace compdisp::curved {

using namespace render;

// ---- CPU per-vertex ray casting ----

Projector::Projector(const CurvedDisplay& d, const Vec3& eye)
    : display_(d), mapping_(d.texture_mapping()), eye_(eye), width_(d.texture_width), height_(d.texture_height) {}

std::optional<Vec2> Projector::st(const Vec3& world) const {
    const Vec3 dir = world - eye_;
    if (dir.squaredNorm() <= 0) return std::nullopt;
    const auto hit = display_.surface->first_hit(eye_, dir, display_.side == ViewSide::inside, 0.0);
    if (hit) return mapping_.to_texture(hit->uv);
    // A sphere seen from outside: a ray that misses lands on the silhouette (the
    // surface point towards the ray's closest approach), which is continuous with
    // the hits, so triangles across the silhouette still cover it; the fragment
    // stage keeps only texels whose ray meets the triangle itself.
    if (display_.surface->kind() == SurfaceKind::sphere && display_.side == ViewSide::outside) {
        const Vec3& c = display_.surface->center();
        const Vec3 closest = eye_ + std::max(0.0, (c - eye_).dot(dir) / dir.squaredNorm()) * dir;
        if ((closest - c).squaredNorm() <= 0) return std::nullopt;
        const Vec2 uv = display_.surface->params(c + (closest - c).normalized());
        return mapping_.to_texture(uv);
    }
    return std::nullopt;
}

std::optional<Vec2> Projector::apex_st(const Vec3& q, const Vec3& toward) const {
    const auto a = st(q), b = st(q + 0.02 * (toward - q));
    if (!a || !b) return std::nullopt;
    return Vec2(b->x(), a->y());
}

bool Projector::on_display(const Vec2& st) const {
    const double s = periodic() ? st.x() - std::floor(st.x()) : st.x();
    return mapping_.to_params(Vec2(s, st.y())).has_value();
}

double Projector::edge_px(const Vec3& a, const Vec3& b, bool a_is_apex, const Vec3& toward) const {
    double length = 0;
    std::optional<Vec2> prev;
    for (int k = 0; k <= 8; ++k) {
        const auto cur = k == 0 && a_is_apex ? apex_st(a, toward) : st(a + (k / 8.0) * (b - a));
        if (cur && prev) {
            double ds = cur->x() - prev->x();
            if (periodic()) ds -= std::round(ds);
            length += std::hypot(ds * width_, (cur->y() - prev->y()) * height_);
        }
        if (cur) prev = cur;
    }
    return length;
}

int Projector::level(double length_px, double threshold_px, int max_level) const {
    return std::clamp(int(std::ceil(length_px / threshold_px - 1e-6)), 1, max_level);
}

bool Projector::texel_visible(const Vec2& uv) const {
    const Vec3 p = display_.surface->point(uv);
    const auto hit = display_.surface->first_hit(eye_, p - eye_, false, 1e-9);
    return hit && std::abs(hit->t - 1) < 1e-6;
}

namespace {
template <class F>
void for_each_texel(const CurvedDisplay& d, F&& f) {
    const TextureMapping m = d.texture_mapping();
    const int w = d.texture_width, h = d.texture_height;
    parallel_for(0, h, [&](std::int64_t y) {
        for (int x = 0; x < w; ++x) {
            const Vec2 st((x + 0.5) / w, 1 - (double(y) + 0.5) / h);
            f(x, int(y), m.to_params(st));
        }
    });
}
}  // namespace

Image visibility_mask(const CurvedDisplay& d, const Vec3& eye) {
    const Projector proj(d, eye);
    Image mask(d.texture_width, d.texture_height, 1, 0.0f);
    for_each_texel(d, [&](int x, int y, const std::optional<Vec2>& uv) {
        if (uv && proj.texel_visible(*uv)) mask.at(x, y, 0) = 1.0f;
    });
    return mask;
}

Image ray_cast_base_texture(const RayCaster& rc, const CurvedDisplay& d, const Vec3& eye) {
    const Projector proj(d, eye);
    Image img(d.texture_width, d.texture_height, 3, 0.0f);
    for_each_texel(d, [&](int x, int y, const std::optional<Vec2>& uv) {
        if (!uv || !proj.texel_visible(*uv)) return;
        const Vec3 dir = (d.surface->point(*uv) - eye).normalized();
        const Vec3 c = rc.trace(eye, dir, d.near_z);
        for (int k = 0; k < 3; ++k) img.at(x, y, k) = float(c[k]);
    });
    return img;
}

// ---- CPU pre-pass ----

namespace {
struct WVtx {
    Vec3 p, n;
    Vec2 uv;
};
WVtx lerp(const WVtx& a, const WVtx& b, double f) { return {a.p + f * (b.p - a.p), a.n + f * (b.n - a.n), a.uv + f * (b.uv - a.uv)}; }
struct WTri {
    std::array<WVtx, 3> v;
    bool apex = false;  // v[0] lies on a pole of the mapping
};

// Ray eye -> target against the triangle (Möller–Trumbore): barycentrics (b1, b2) strictly inside.
std::optional<Vec2> ray_triangle(const Vec3& o, const Vec3& d, const WTri& t) {
    const Vec3 e1 = t.v[1].p - t.v[0].p, e2 = t.v[2].p - t.v[0].p, pv = d.cross(e2);
    const double det = e1.dot(pv);
    if (std::abs(det) < 1e-300) return std::nullopt;
    const Vec3 tv = o - t.v[0].p;
    const double b1 = tv.dot(pv) / det;
    const Vec3 qv = tv.cross(e1);
    const double b2 = d.dot(qv) / det, tt = e2.dot(qv) / det;
    const double eps = 1e-9;
    if (tt <= 0 || b1 < eps || b2 < eps || b1 + b2 > 1 - eps) return std::nullopt;
    return Vec2(b1, b2);
}

struct PrepassContext {
    const Projector& proj;
    double threshold, near_z;
    int max_level;
    std::vector<Vec3> poles;  // singular points the eye actually sees
};

struct ChunkOut {
    std::vector<PatchVertex> vertices, seam_vertices;  // seam: patches that may reach past s = 0 or 1
    std::size_t dropped = 0, size_splits = 0, pole_fans = 0, miss_splits = 0;
};

void emit(const WTri& t, bool seam, ChunkOut& out) {
    std::vector<PatchVertex>& dst = seam ? out.seam_vertices : out.vertices;
    for (int k = 0; k < 3; ++k) {
        PatchVertex pv{};
        for (int c = 0; c < 3; ++c) {
            pv.position[c] = float(t.v[k].p[c]);
            pv.normal[c] = float(t.v[k].n[c]);
        }
        pv.uv[0] = float(t.v[k].uv.x());
        pv.uv[1] = float(t.v[k].uv.y());
        pv.apex = (k == 0 && t.apex) ? 1.0f : 0.0f;
        dst.push_back(pv);
    }
}

// Splits edge (i, j) at its midpoint; the child that keeps v[0] keeps the apex.
std::array<WTri, 2> split(const WTri& t, int i, int j) {
    const WVtx m = lerp(t.v[i], t.v[j], 0.5);
    WTri a = t, b = t;
    a.v[j] = m;
    b.v[i] = m;
    a.apex = t.apex && j != 0;
    b.apex = t.apex && i != 0;
    return {a, b};
}

void process(const WTri& t, int depth, const PrepassContext& c, ChunkOut& out) {
    const Projector& proj = c.proj;
    for (const auto& v : t.v)
        if ((v.p - proj.eye()).norm() < c.near_z) {
            ++out.dropped;
            return;
        }
    const Vec3 mid12 = 0.5 * (t.v[1].p + t.v[2].p);
    std::array<std::optional<Vec2>, 3> st;
    for (int k = 0; k < 3; ++k) st[k] = (k == 0 && t.apex) ? proj.apex_st(t.v[0].p, mid12) : proj.st(t.v[k].p);
    auto longest_3d = [&]() {
        int best = 0;
        double len = -1;
        for (int k = 0; k < 3; ++k) {
            const double l = (t.v[(k + 1) % 3].p - t.v[k].p).squaredNorm();
            if (l > len) len = l, best = k;
        }
        return best;
    };
    if (!st[0] || !st[1] || !st[2]) {
        // Some eye rays miss the surface (an outside viewer, near the silhouette): split, keep the pieces that land.
        if (depth >= 8) {
            ++out.dropped;
            return;
        }
        ++out.miss_splits;
        const int k = longest_3d();
        for (const auto& child : split(t, k, (k + 1) % 3)) process(child, depth + 1, c, out);
        return;
    }
    if (!t.apex && depth < 16)
        for (const Vec3& pole : c.poles) {
            const auto b = ray_triangle(proj.eye(), pole - proj.eye(), t);
            if (!b) continue;
            // A fan around the point Q where the pole's eye ray crosses the triangle; Q is vertex 0 of each piece.
            const double b0 = 1 - b->x() - b->y();
            WVtx q{b0 * t.v[0].p + b->x() * t.v[1].p + b->y() * t.v[2].p, b0 * t.v[0].n + b->x() * t.v[1].n + b->y() * t.v[2].n,
                   b0 * t.v[0].uv + b->x() * t.v[1].uv + b->y() * t.v[2].uv};
            ++out.pole_fans;
            for (int k = 0; k < 3; ++k) {
                WTri piece;
                piece.v = {q, t.v[k], t.v[(k + 1) % 3]};
                piece.apex = true;
                process(piece, depth + 1, c, out);
            }
            return;
        }
    // Seam span and projected edge lengths against what one GL patch can do.
    std::array<double, 3> s = {st[0]->x(), st[1]->x(), st[2]->x()};
    if (proj.periodic())
        for (int k = 1; k < 3; ++k) s[k] -= std::round(s[k] - s[0]);
    const double span = *std::max_element(s.begin(), s.end()) - *std::min_element(s.begin(), s.end());
    const double limit = c.max_level * c.threshold;
    double chord = 0;
    for (int k = 0; k < 3; ++k) {
        const int j = (k + 1) % 3;
        chord = std::max(chord, std::hypot((s[j] - s[k]) * proj.width(), (st[j]->y() - st[k]->y()) * proj.height()));
    }
    bool fits = span <= 0.25 && chord <= 0.25 * limit;
    std::array<double, 3> len{0, 0, 0};
    if (!fits && span <= 0.25) {
        for (int k = 0; k < 3; ++k) {
            const int j = (k + 1) % 3;
            // An edge from the apex starts at the apex; the others in their own direction.
            len[k] = (t.apex && j == 0) ? proj.edge_px(t.v[0].p, t.v[k].p, true, mid12)
                                        : proj.edge_px(t.v[k].p, t.v[j].p, t.apex && k == 0, mid12);
        }
        fits = *std::max_element(len.begin(), len.end()) <= limit;
    }
    if (fits || depth >= 16) {
        // Only patches near or across the seam need the second, shifted instance; the margin
        // covers the GL stage's single-precision projection (a spare instance is culled there).
        const double lo = *std::min_element(s.begin(), s.end()), hi = *std::max_element(s.begin(), s.end());
        emit(t, proj.periodic() && (lo < 1e-3 || hi > 1 - 1e-3), out);
        return;
    }
    ++out.size_splits;
    int k = 0;
    if (span > 0.25) k = longest_3d();
    else k = int(std::max_element(len.begin(), len.end()) - len.begin());
    for (const auto& child : split(t, k, (k + 1) % 3)) process(child, depth + 1, c, out);
}
}  // namespace

PatchList build_patches(const WorldScene& scene, const Projector& proj, double threshold_px, int max_level, double near_z) {
    PrepassContext ctx{proj, threshold_px, near_z, max_level, {}};
    const ParametricSurface& surf = *proj.display().surface;
    for (const Vec3& pole : surf.singular_points(proj.mapping().kind())) {
        const auto hit = surf.first_hit(proj.eye(), pole - proj.eye(), proj.display().side == ViewSide::inside, 0.0);
        if (hit && (hit->point - pole).norm() <= 1e-9 * surf.bounding_radius() + 1e-12) ctx.poles.push_back(pole);
    }
    PatchList list;
    list.source_triangles = scene.triangle_count();
    for (const auto& g : scene.groups) {
        const std::int64_t tris = std::int64_t(g.index_count / 3);
        const std::int64_t chunks = std::clamp<std::int64_t>(tris / 256, 1, 256);
        std::vector<ChunkOut> outs(static_cast<std::size_t>(chunks));
        parallel_for(0, chunks, [&](std::int64_t k) {
            ChunkOut& out = outs[std::size_t(k)];
            const std::int64_t b = tris * k / chunks, e = tris * (k + 1) / chunks;
            out.vertices.reserve(std::size_t(e - b) * 3);
            for (std::int64_t i = b; i < e; ++i) {
                WTri t;
                for (int c = 0; c < 3; ++c) {
                    const std::uint32_t idx = scene.indices[g.first_index + std::size_t(3 * i + c)];
                    t.v[c] = {scene.positions[idx], scene.normals[idx], scene.uvs[idx]};
                }
                process(t, 0, ctx, out);
            }
        });
        PatchList::Group pg;
        pg.first = list.vertices.size();
        for (auto& o : outs) list.vertices.insert(list.vertices.end(), o.vertices.begin(), o.vertices.end());
        pg.seam_first = list.vertices.size();
        for (auto& o : outs) {
            list.vertices.insert(list.vertices.end(), o.seam_vertices.begin(), o.seam_vertices.end());
            list.dropped += o.dropped;
            list.size_splits += o.size_splits;
            list.pole_fans += o.pole_fans;
            list.miss_splits += o.miss_splits;
        }
        pg.count = list.vertices.size() - pg.first;
        list.groups.push_back(pg);
    }
    list.patches = list.vertices.size() / 3;
    return list;
}

EdgeDeviation measure_edge_deviation(const PatchList& patches, const Projector& proj, double threshold_px, int max_level,
                                     int samples) {
    const std::int64_t n = std::int64_t(patches.patches);
    const std::int64_t chunks = std::clamp<std::int64_t>(n / 64, 1, 256);
    struct Partial {
        double max = 0, sum_sq = 0, level_sum = 0;
        std::size_t edges = 0, count = 0;
    };
    std::vector<Partial> parts(static_cast<std::size_t>(chunks));
    const double w = proj.width(), h = proj.height();
    auto pos = [](const PatchVertex& v) { return Vec3(v.position[0], v.position[1], v.position[2]); };
    parallel_for(0, chunks, [&](std::int64_t c) {
        Partial& part = parts[std::size_t(c)];
        for (std::int64_t p = n * c / chunks; p < n * (c + 1) / chunks; ++p) {
            const PatchVertex* v = &patches.vertices[std::size_t(3 * p)];
            const bool apex = v[0].apex > 0.5f;
            for (int e = 0; e < 3; ++e) {
                const int i = e, j = (e + 1) % 3;
                if (apex && (i == 0 || j == 0)) continue;  // fan spokes are not scene edges
                const Vec3 a = pos(v[i]), b = pos(v[j]);
                const int level = proj.level(proj.edge_px(a, b, false, a), threshold_px, max_level);
                const auto ref = proj.st(a);
                if (!ref) continue;
                auto px = [&](const Vec2& st) {
                    double s = st.x();
                    if (proj.periodic()) s -= std::round(s - ref->x());
                    return Vec2(s * w, st.y() * h);
                };
                std::vector<std::optional<Vec2>> verts(std::size_t(level) + 1);
                for (int k = 0; k <= level; ++k) {
                    const auto st = proj.st(a + (double(k) / level) * (b - a));
                    if (st) verts[std::size_t(k)] = px(*st);
                }
                ++part.edges;
                part.level_sum += level;
                for (int k = 0; k < level; ++k) {
                    const auto& p0 = verts[std::size_t(k)];
                    const auto& p1 = verts[std::size_t(k) + 1];
                    if (!p0 || !p1) continue;
                    const Vec2 seg = *p1 - *p0;
                    const double seg_len2 = seg.squaredNorm();
                    for (int m = 1; m < samples; ++m) {
                        const double f = (k + double(m) / samples) / level;
                        const auto st = proj.st(a + f * (b - a));
                        // Only where the edge lands on the display's texture (off it nothing is drawn).
                        if (!st || !proj.on_display(*st)) continue;
                        const Vec2 q = px(*st);
                        const double along = seg_len2 > 0 ? std::clamp((q - *p0).dot(seg) / seg_len2, 0.0, 1.0) : 0.0;
                        const double dev = (q - (*p0 + along * seg)).norm();
                        part.max = std::max(part.max, dev);
                        part.sum_sq += dev * dev;
                        ++part.count;
                    }
                }
            }
        }
    });
    EdgeDeviation out;
    double sum_sq = 0, level_sum = 0;
    for (const auto& p : parts) {
        out.max_px = std::max(out.max_px, p.max);
        sum_sq += p.sum_sq;
        level_sum += p.level_sum;
        out.edges += p.edges;
        out.samples += p.count;
    }
    out.rms_px = out.samples ? std::sqrt(sum_sq / double(out.samples)) : 0.0;
    out.mean_level = out.edges ? level_sum / double(out.edges) : 0.0;
    return out;
}

// ---- the GL stage ----

namespace {
const char* kVertex = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in float a_apex;
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
out float v_apex;
flat out int v_instance;
void main() {
    v_world = a_position;
    v_normal = a_normal;
    v_uv = a_uv;
    v_apex = a_apex;
    v_instance = gl_InstanceID;
}
)";

// Shared by the control and evaluation stages.
const char* kProjection = R"(
uniform vec2 u_tex_size;
uniform bool u_periodic;
vec2 apex_st(vec3 q, vec3 toward) {
    vec2 a, b;
    world_st(q, a);
    world_st(q + 0.02 * (toward - q), b);
    return vec2(b.x, a.y);
}
float wrap_to(float s, float ref) { return u_periodic ? s - round(s - ref) : s; }
)";

const char* kControl = R"(
layout(vertices = 3) out;
in vec3 v_world[];
in vec3 v_normal[];
in vec2 v_uv[];
in float v_apex[];
flat in int v_instance[];
out vec3 c_world[];
out vec3 c_normal[];
out vec2 c_uv[];
patch out vec2 p_st[3];
patch out float p_shift;
patch out float p_apex;
uniform float u_threshold;
uniform float u_max_level;

vec2 corner_st(int i) {
    if (i == 0 && v_apex[0] > 0.5) return apex_st(v_world[0], 0.5 * (v_world[1] + v_world[2]));
    vec2 st;
    world_st(v_world[i], st);
    return st;
}
// Length in base-texture px of the projected edge a -> b from 8 chords (Projector::edge_px).
float edge_px(int ia, int ib) {
    vec3 a = v_world[ia], b = v_world[ib];
    bool from_apex = ia == 0 && v_apex[0] > 0.5;
    float len = 0.0;
    vec2 prev;
    bool have = false;
    for (int k = 0; k <= 8; ++k) {
        vec2 cur;
        bool ok = true;
        if (k == 0 && from_apex) cur = apex_st(a, 0.5 * (v_world[1] + v_world[2]));
        else ok = world_st(mix(a, b, float(k) / 8.0), cur);
        if (ok && have) {
            float ds = cur.x - prev.x;
            if (u_periodic) ds -= round(ds);
            len += length(vec2(ds, cur.y - prev.y) * u_tex_size);
        }
        if (ok) { prev = cur; have = true; }
    }
    return len;
}
float level(float len) { return clamp(ceil(len / u_threshold - 1e-6), 1.0, u_max_level); }

void main() {
    c_world[gl_InvocationID] = v_world[gl_InvocationID];
    c_normal[gl_InvocationID] = v_normal[gl_InvocationID];
    c_uv[gl_InvocationID] = v_uv[gl_InvocationID];
    if (gl_InvocationID != 0) return;
    vec2 st0 = corner_st(0), st1 = corner_st(1), st2 = corner_st(2);
    st1.x = wrap_to(st1.x, st0.x);
    st2.x = wrap_to(st2.x, st0.x);
    p_st[0] = st0; p_st[1] = st1; p_st[2] = st2;
    p_apex = v_apex[0];
    float smin = min(st0.x, min(st1.x, st2.x)), smax = max(st0.x, max(st1.x, st2.x));
    // Instance 1 draws the copy one period over for a patch across the seam (else nothing).
    p_shift = 0.0;
    bool draw = true;
    if (v_instance[0] == 1) {
        if (u_periodic && smax > 1.0) p_shift = -1.0;
        else if (u_periodic && smin < 0.0) p_shift = 1.0;
        else draw = false;
    }
    // The culled copy skips the 27 edge projections (half of all control invocations).
    if (!draw) {
        gl_TessLevelOuter[0] = gl_TessLevelOuter[1] = gl_TessLevelOuter[2] = gl_TessLevelInner[0] = 0.0;
        return;
    }
    // Outer level i belongs to the edge opposite vertex i. Edges from the apex are measured from it.
    // With a cap of 1 (the pre-pass did all the splitting) nothing needs measuring.
    float l0 = 1.0, l1 = 1.0, l2 = 1.0;
    if (u_max_level > 1.0) { l0 = level(edge_px(1, 2)); l1 = level(edge_px(0, 2)); l2 = level(edge_px(0, 1)); }
    gl_TessLevelOuter[0] = l0;
    gl_TessLevelOuter[1] = l1;
    gl_TessLevelOuter[2] = l2;
    gl_TessLevelInner[0] = max(l0, max(l1, l2));
}
)";

const char* kEvaluation = R"(
layout(triangles, equal_spacing, ccw) in;
in vec3 c_world[];
in vec3 c_normal[];
in vec2 c_uv[];
patch in vec2 p_st[3];
patch in float p_shift;
patch in float p_apex;
flat out vec3 f_a, f_b, f_c, f_na, f_nb, f_nc;
flat out vec2 f_ta, f_tb, f_tc;
void main() {
    vec3 b = gl_TessCoord;
    vec3 w = b.x * c_world[0] + b.y * c_world[1] + b.z * c_world[2];
    vec2 st;
    if (p_apex > 0.5 && b.x > 0.99999) st = p_st[0];
    else if (!world_st(w, st)) st = b.x * p_st[0] + b.y * p_st[1] + b.z * p_st[2];
    st.x = wrap_to(st.x, p_st[0].x) + p_shift;
    gl_Position = vec4(2.0 * st - 1.0, 0.0, 1.0);
    f_a = c_world[0]; f_b = c_world[1]; f_c = c_world[2];
    f_na = c_normal[0]; f_nb = c_normal[1]; f_nc = c_normal[2];
    f_ta = c_uv[0]; f_tb = c_uv[1]; f_tc = c_uv[2];
}
)";

// Per texel: the surface point, the eye ray through it, its crossing with the
// scene triangle's plane: exact depth and attributes (the depth-correcting stage).
const char* kFragment = R"(
flat in vec3 f_a, f_b, f_c, f_na, f_nb, f_nc;
flat in vec2 f_ta, f_tb, f_tc;
uniform float u_near, u_far;
layout(location = 0) out vec4 o_color;
void main() {
    vec2 st = gl_FragCoord.xy / u_tex_size, uv;
    if (!to_params(st, uv)) discard;
    if (!texel_visible(uv)) discard;
    vec3 d = (u_center + local_point(uv)) - u_eye;
    vec3 e1 = f_b - f_a, e2 = f_c - f_a, n = cross(e1, e2);
    float denom = dot(n, d);
    if (abs(denom) < 1e-30) discard;
    float t = dot(n, f_a - u_eye) / denom;
    if (t <= 0.0) discard;
    vec3 x = u_eye + t * d;
    float dist = t * length(d);
    if (dist < u_near || dist > u_far) discard;
    // Barycentrics of x in the triangle.
    vec3 r = x - f_a;
    float d00 = dot(e1, e1), d01 = dot(e1, e2), d11 = dot(e2, e2), d20 = dot(r, e1), d21 = dot(r, e2);
    float den = d00 * d11 - d01 * d01;
    float b1 = (d11 * d20 - d01 * d21) / den, b2 = (d00 * d21 - d01 * d20) / den, b0 = 1.0 - b1 - b2;
    // Rasterized coverage may exceed the exact curve by less than the threshold: keep only texels whose ray meets the triangle.
    const float eps = -1e-4;
    if (b0 < eps || b1 < eps || b2 < eps) discard;
    gl_FragDepth = (1.0 / u_near - 1.0 / dist) / (1.0 / u_near - 1.0 / u_far);
    vec3 normal = b0 * f_na + b1 * f_nb + b2 * f_nc;
    vec2 tuv = b0 * f_ta + b1 * f_tb + b2 * f_tc;
    o_color = vec4(shade_surface(normal, tuv), 1.0);
}
)";

// The texels of the display the eye sees get the scene's background; the rest stay black.
const char* kBackgroundVertex = R"(#version 450 core
void main() {
    vec2 p = vec2(float((gl_VertexID & 1) << 2) - 1.0, float((gl_VertexID & 2) << 1) - 1.0);
    gl_Position = vec4(p, 1.0, 1.0);
}
)";
const char* kBackgroundFragment = R"(
uniform vec3 u_background;
layout(location = 0) out vec4 o_color;
void main() {
    vec2 st = gl_FragCoord.xy / u_tex_size, uv;
    bool shown = to_params(st, uv) && texel_visible(uv);
    o_color = vec4(shown ? u_background : vec3(0.0), 1.0);
}
)";

std::string stage(const std::string& body, bool shading) {
    return std::string("#version 450 core\n") + surface_glsl() + kProjection + (shading ? shading_glsl() : "") + body;
}
}  // namespace

struct TessellationGenerator::Impl {
    const WorldScene& scene;
    const CurvedDisplay& display;
    SceneRenderer materials;  // textures and material uniforms
    ShaderProgram program, background;
    Framebuffer target;
    GLuint vao = 0, vbo = 0, empty_vao = 0, query = 0;
    std::size_t capacity = 0;

    Impl(const WorldScene& s, const CurvedDisplay& d)
        : scene(s), display(d), materials(s),
          program("curved tessellation", {{ShaderStage::vertex, kVertex},
                                          {ShaderStage::tess_control, stage(kControl, false)},
                                          {ShaderStage::tess_evaluation, stage(kEvaluation, false)},
                                          {ShaderStage::fragment, stage(kFragment, true)}}),
          background("curved background", {{ShaderStage::vertex, kBackgroundVertex},
                                            {ShaderStage::fragment, stage(kBackgroundFragment, false)}}),
          target(d.texture_width, d.texture_height, ColorFormat::rgba32f, true) {
        glCreateVertexArrays(1, &vao);
        glCreateVertexArrays(1, &empty_vao);
        glCreateQueries(GL_PRIMITIVES_GENERATED, 1, &query);
        check_gl("TessellationGenerator");
    }
    ~Impl() {
        glDeleteVertexArrays(1, &vao);
        glDeleteVertexArrays(1, &empty_vao);
        if (vbo) glDeleteBuffers(1, &vbo);
        glDeleteQueries(1, &query);
    }
    void upload(const PatchList& list) {
        const std::size_t bytes = list.vertices.size() * sizeof(PatchVertex);
        if (bytes > capacity || !vbo) {
            if (vbo) glDeleteBuffers(1, &vbo);
            glCreateBuffers(1, &vbo);
            capacity = std::max<std::size_t>(bytes, 1024);
            glNamedBufferStorage(vbo, GLsizeiptr(capacity), nullptr, GL_DYNAMIC_STORAGE_BIT);
            glVertexArrayVertexBuffer(vao, 0, vbo, 0, sizeof(PatchVertex));
            render::set_float_attribs(vao, {{3, offsetof(PatchVertex, position)}, {3, offsetof(PatchVertex, normal)},
                                            {2, offsetof(PatchVertex, uv)}, {1, offsetof(PatchVertex, apex)}});
        }
        if (bytes) glNamedBufferSubData(vbo, 0, GLsizeiptr(bytes), list.vertices.data());
    }
};

TessellationGenerator::TessellationGenerator(GlContext& gl, const WorldScene& scene, const CurvedDisplay& d) {
    gl.make_current();
    impl_ = std::make_unique<Impl>(scene, d);
    // llvmpipe compiles shader variants at the first draw: do it here, outside any timing.
    render(d.surface->center() + Vec3(0, 0, 3 * d.surface->bounding_radius() + 1), d.threshold_px, d.max_level, nullptr);
}
TessellationGenerator::~TessellationGenerator() = default;
unsigned TessellationGenerator::texture() const { return impl_->target.color_texture(); }

TessellationGenerator::Stats TessellationGenerator::render(const Vec3& eye, double threshold_px, int max_level, Image* out,
                                                           PatchList* patches_out, int split_level) {
    using clock = std::chrono::steady_clock;
    Impl& m = *impl_;
    const CurvedDisplay& d = m.display;
    Stats stats;
    const auto t0 = clock::now();
    const Projector proj(d, eye);
    PatchList list = build_patches(m.scene, proj, threshold_px, split_level > 0 ? split_level : max_level, d.near_z);
    const auto t1 = clock::now();
    stats.prepass_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
    stats.patches = list.patches;

    GpuTimer timer;
    timer.begin();
    m.upload(list);
    const auto t_upload = clock::now();
    m.target.bind();
    const float tex[2] = {float(d.texture_width), float(d.texture_height)};
    // Background where the display is seen, black elsewhere.
    glDisable(GL_DEPTH_TEST);
    glDisable(GL_CULL_FACE);
    m.background.use();
    set_surface_uniforms(m.background, d, eye);
    glUniform2fv(m.background.uniform("u_tex_size"), 1, tex);
    const Vec3 bg = m.scene.background;
    glUniform3f(m.background.uniform("u_background"), float(bg.x()), float(bg.y()), float(bg.z()));
    glBindVertexArray(m.empty_vao);
    glDrawArrays(GL_TRIANGLES, 0, 3);
    glClearDepth(1.0);
    glClear(GL_DEPTH_BUFFER_BIT);
    glEnable(GL_DEPTH_TEST);
    glDepthFunc(GL_LESS);
    m.program.use();
    set_surface_uniforms(m.program, d, eye);
    m.materials.set_light_uniforms(m.program);
    glUniform2fv(m.program.uniform("u_tex_size"), 1, tex);
    glUniform1i(m.program.uniform("u_periodic"), proj.periodic());
    glUniform1f(m.program.uniform("u_threshold"), float(threshold_px));
    glUniform1f(m.program.uniform("u_max_level"), float(max_level));
    glUniform1f(m.program.uniform("u_near"), float(d.near_z));
    glUniform1f(m.program.uniform("u_far"), float(d.far_z));
    glPatchParameteri(GL_PATCH_VERTICES, 3);
    glBindVertexArray(m.vao);
    glBeginQuery(GL_PRIMITIVES_GENERATED, m.query);
    for (std::size_t g = 0; g < list.groups.size(); ++g) {
        if (list.groups[g].count == 0) continue;
        m.materials.bind_material(m.program, g);
        // Batches of patches: llvmpipe's tessellator slows down more than linearly
        // with the patches of one draw (and misplaces vertices in very large draws).
        // Patches away from the seam are drawn once, those near it twice (the second shifted by a period).
        constexpr std::size_t kBatch = 3 * 512;
        const auto& grp = list.groups[g];
        const std::size_t ranges[2][2] = {{grp.first, grp.seam_first}, {grp.seam_first, grp.first + grp.count}};
        for (int r = 0; r < 2; ++r)
            for (std::size_t first = ranges[r][0]; first < ranges[r][1]; first += kBatch)
                glDrawArraysInstanced(GL_PATCHES, GLint(first), GLsizei(std::min(kBatch, ranges[r][1] - first)), r + 1);
    }
    glEndQuery(GL_PRIMITIVES_GENERATED);
    glBindVertexArray(0);
    glDisable(GL_DEPTH_TEST);
    timer.end();
    const auto t_submit = clock::now();
    glFinish();
    const auto t2 = clock::now();
    auto ms = [](auto a, auto b) { return std::chrono::duration<double, std::milli>(b - a).count(); };
    stats.upload_ms = ms(t1, t_upload);
    stats.submit_ms = ms(t_upload, t_submit);
    stats.finish_ms = ms(t_submit, t2);
    stats.gpu_ms = timer.milliseconds();
    stats.wall_ms = std::chrono::duration<double, std::milli>(t2 - t0).count();
    GLuint64 prims = 0;
    glGetQueryObjectui64v(m.query, GL_QUERY_RESULT, &prims);
    stats.primitives_generated = std::size_t(prims);
    check_gl("TessellationGenerator::render");
    if (out) {
        *out = m.target.read(3);
        stats.readback_ms = std::chrono::duration<double, std::milli>(clock::now() - t2).count();
    }
    if (patches_out) *patches_out = std::move(list);
    return stats;
}

}  // namespace compdisp::curved
