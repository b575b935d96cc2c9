#include "displays/multiplanar/generate.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <numbers>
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
constexpr int kCells = 16;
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

Bins bin_triangles(const WorldScene& scene, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                   const Vec3& eye, double near_z) {
    const std::size_t nf = facets.size();
    std::vector<std::array<Vec4, 5>> planes(nf);
    std::vector<std::uint32_t> lit_ids;
    for (std::size_t f = 0; f < nf; ++f)
        if (lit[f]) {
            planes[f] = frustum_planes(facets[f], eye, near_z);
            lit_ids.push_back(std::uint32_t(f));
        }
    // Cells -> facets whose direction cone overlaps the cell's cone.
    std::vector<std::vector<std::uint32_t>> cells(6 * kCells * kCells);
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
        parallel_for(0, 6 * kCells, [&](std::int64_t row) {
            const int face = int(row / kCells), j = int(row % kCells);
            for (int i = 0; i < kCells; ++i) {
                const double u0 = -1 + 2.0 * i / kCells, u1 = -1 + 2.0 * (i + 1) / kCells;
                const double v0 = -1 + 2.0 * j / kCells, v1 = -1 + 2.0 * (j + 1) / kCells;
                const Vec3 axis = face_dir(face, (u0 + u1) / 2, (v0 + v1) / 2);
                double cos_cell = 1;
                for (const Vec3& c : {face_dir(face, u0, v0), face_dir(face, u1, v0), face_dir(face, u0, v1),
                                      face_dir(face, u1, v1)})
                    cos_cell = std::min(cos_cell, axis.dot(c));
                const double sin_cell = std::sqrt(std::max(0.0, 1 - cos_cell * cos_cell));
                auto& list = cells[(face * kCells + j) * kCells + i];
                for (std::size_t k = 0; k < lit_ids.size(); ++k) {
                    const Cone& fc = facet_cones[k];
                    const double cos_sum = fc.cos_half * cos_cell - fc.sin_half * sin_cell;
                    // A margin of 1e-9 in cosine keeps the test conservative under rounding.
                    if (fc.wide || cos_sum <= -1 + 1e-12 || axis.dot(fc.axis) >= cos_sum - 1e-9) list.push_back(lit_ids[k]);
                }
            }
        });
    }
    const std::size_t nt = scene.triangle_count();
    const std::int64_t grain = 4096;
    const std::int64_t chunks = (std::int64_t(nt) + grain - 1) / grain;
    std::vector<Bins> partial(std::size_t(std::max<std::int64_t>(chunks, 0)));
    parallel_for(0, chunks, [&](std::int64_t chunk) {
        Bins& out = partial[std::size_t(chunk)];
        std::vector<std::uint32_t> candidates;
        std::vector<std::uint32_t> stamp(nf, ~0u);
        const std::size_t begin = std::size_t(chunk) * grain, end = std::min(nt, begin + grain);
        for (std::size_t t = begin; t < end; ++t) {
            const Vec3& p0 = scene.positions[scene.indices[3 * t]];
            const Vec3& p1 = scene.positions[scene.indices[3 * t + 1]];
            const Vec3& p2 = scene.positions[scene.indices[3 * t + 2]];
            const Vec3 d0 = p0 - eye, d1 = p1 - eye, d2 = p2 - eye;
            const int face = cube_face(d0);
            candidates.clear();
            if (cube_face(d1) == face && cube_face(d2) == face) {
                // Central projection keeps straight lines straight, so the triangle's
                // directions lie in the cell box of its projected corners.
                const Vec2 a = face_uv(face, d0), b = face_uv(face, d1), c = face_uv(face, d2);
                const int i0 = cell_index(std::min({a.x(), b.x(), c.x()})), i1 = cell_index(std::max({a.x(), b.x(), c.x()}));
                const int j0 = cell_index(std::min({a.y(), b.y(), c.y()})), j1 = cell_index(std::max({a.y(), b.y(), c.y()}));
                for (int j = j0; j <= j1; ++j)
                    for (int i = i0; i <= i1; ++i)
                        for (auto f : cells[(face * kCells + j) * kCells + i])
                            if (stamp[f] != t) {
                                stamp[f] = std::uint32_t(t);
                                candidates.push_back(f);
                            }
                std::sort(candidates.begin(), candidates.end());
            } else {
                candidates = lit_ids;
            }
            for (auto f : candidates) {
                bool culled = false;
                for (const Vec4& pl : planes[f]) {
                    const Vec3 n = pl.head<3>();
                    if (n.dot(p0) + pl.w() < 0 && n.dot(p1) + pl.w() < 0 && n.dot(p2) + pl.w() < 0) {
                        culled = true;
                        break;
                    }
                }
                if (!culled) {
                    out.triangle.push_back(std::uint32_t(t));
                    out.facet.push_back(f);
                }
            }
        }
    });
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
    vec4 tile;        // quilt tile: scale x, scale y, offset x, offset y (NDC)
    vec4 planes[5];   // world-space frustum planes: 4 sides, near
    vec4 axis;        // view axis a_f (xyz) and -a_f.eye (w): z_f = dot(a_f, x) + w
    vec4 depth;       // 1/near, 1/far
};
layout(std430, binding = 1) readonly buffer Facets { FacetData facets[]; };
)";

// The single pass without a geometry stage: the bins are one multi-draw per
// material and quilt, a sub-draw per facet whose baseInstance names the facet
// (indexed, so the post-transform vertex cache still works); each vertex is
// pre-warped by its facet's homography and clipped to its tile.
std::string single_vertex(bool depth_in_vertex) {
    return std::string(R"(#version 450 core
)") + (depth_in_vertex ? "#define DEPTH_IN_VERTEX 1\n" : "") + R"(
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec3 a_normal;
layout(location = 2) in vec2 a_uv;
layout(location = 3) in uint a_facet;  // per instance: the draw's baseInstance is its facet
uniform mat4 u_virtual_view_projection;  // the virtual camera at the eye
out vec3 v_world;
out vec3 v_normal;
out vec2 v_uv;
flat out int v_facet;
out float gl_ClipDistance[5];
)" + std::string(kFacetBlock) + R"(
void main() {
    int f = int(a_facet);
    vec3 world = a_position;
    // The virtual camera's image plane (x, y, w), then the homography to the facet.
    vec4 c = u_virtual_view_projection * vec4(world, 1.0);
    vec3 p = mat3(facets[f].homography) * c.xyw;
    vec4 tile = facets[f].tile;
#ifdef DEPTH_IN_VERTEX
    // The facet's clip z is linear in its depth d·a_f = w: exact per vertex.
    float n = 1.0 / facets[f].depth.x, fa = 1.0 / facets[f].depth.y;
    float z = (fa + n) / (fa - n) * p.z - 2.0 * fa * n / (fa - n);
#else
    // z = 0: the depth comes from the fragment stage.
    float z = 0.0;
#endif
    gl_Position = vec4(p.x * tile.x + tile.z * p.z, p.y * tile.y + tile.w * p.z, z, p.z);
    for (int k = 0; k < 5; ++k) gl_ClipDistance[k] = dot(facets[f].planes[k].xyz, world) + facets[f].planes[k].w;
    v_world = world;
    v_normal = a_normal;
    v_uv = a_uv;
    v_facet = f;
}
)";
}

std::string single_fragment(bool depth_in_vertex) {
    return std::string(R"(#version 450 core
)") + (depth_in_vertex ? "#define DEPTH_IN_VERTEX 1\n" : "") + R"(
in vec3 v_world;
in vec3 v_normal;
in vec2 v_uv;
flat in int v_facet;
layout(location = 0) out vec4 o_color;
)" + std::string(kFacetBlock) + shading_glsl() + R"(
void main() {
#ifndef DEPTH_IN_VERTEX
    // Depth correction: the facet's own eye-space depth along its axis.
    float z = dot(facets[v_facet].axis.xyz, v_world) + facets[v_facet].axis.w;
    vec4 d = facets[v_facet].depth;
    gl_FragDepth = (d.x - 1.0 / z) / (d.x - d.y);
#endif
    o_color = vec4(shade_surface(v_normal, v_uv), 1.0);
}
)";
}

struct FacetGpu {
    float homography[16];
    float tile[4];
    float planes[5][4];
    float axis[4];
    float depth[4];
};
static_assert(sizeof(FacetGpu) == 192);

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

double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

}  // namespace

FacetRenderer::FacetRenderer(GlContext& gl, std::vector<Facet> facets, const WorldScene& scene, double near_z,
                             double far_z)
    : gl_(gl), facets_(std::move(facets)), scene_(&scene), near_(near_z), far_(far_z) {
    gl_.make_current();
    layout_ = layout_quilts(facets_, std::min(gl_.info().max_texture_size, 8192));
    for (const auto& [w, h] : layout_.sizes) quilts_.emplace_back(w, h, ColorFormat::rgba32f, true);
    renderer_ = std::make_unique<SceneRenderer>(scene);
    multi_program_ = ShaderProgram("multiplanar multi-pass", {{ShaderStage::vertex, scene_vertex_glsl()},
                                                              {ShaderStage::fragment, scene_fragment_glsl()}});
    single_program_ = ShaderProgram("multiplanar single pass", {{ShaderStage::vertex, single_vertex(false)},
                                                                {ShaderStage::fragment, single_fragment(false)}});
    single_vertex_depth_program_ = ShaderProgram("multiplanar single pass (vertex depth)",
                                                 {{ShaderStage::vertex, single_vertex(true)},
                                                  {ShaderStage::fragment, single_fragment(true)}});
    // The bins' vertex array: the scene's vertices, the binned indices, and
    // the facet id per instance (instance i reads facet_ids[baseInstance + i]).
    glCreateBuffers(1, &indirect_);
    glCreateBuffers(1, &facet_ids_);
    {
        std::vector<std::uint32_t> ids(facets_.size());
        for (std::size_t f = 0; f < ids.size(); ++f) ids[f] = std::uint32_t(f);
        glNamedBufferData(facet_ids_, GLsizeiptr(ids.size() * sizeof(std::uint32_t)), ids.data(), GL_STATIC_DRAW);
    }
    glCreateVertexArrays(1, &bin_vao_);
    glVertexArrayVertexBuffer(bin_vao_, 0, renderer_->vertex_buffer(), 0, 8 * sizeof(float));
    for (GLuint a = 0; a < 3; ++a) {
        glEnableVertexArrayAttrib(bin_vao_, a);
        glVertexArrayAttribFormat(bin_vao_, a, a == 2 ? 2 : 3, GL_FLOAT, GL_FALSE, a * 3 * sizeof(float));
        glVertexArrayAttribBinding(bin_vao_, a, 0);
    }
    glVertexArrayVertexBuffer(bin_vao_, 1, facet_ids_, 0, sizeof(std::uint32_t));
    glVertexArrayBindingDivisor(bin_vao_, 1, 1);
    glEnableVertexArrayAttrib(bin_vao_, 3);
    glVertexArrayAttribIFormat(bin_vao_, 3, 1, GL_UNSIGNED_INT, 0);
    glVertexArrayAttribBinding(bin_vao_, 3, 1);
    glCreateBuffers(1, &bin_pairs_);
    glCreateBuffers(1, &facet_data_);
    check_gl("FacetRenderer");
}

FacetRenderer::~FacetRenderer() {
    glDeleteBuffers(1, &bin_pairs_);
    glDeleteBuffers(1, &facet_data_);
    glDeleteVertexArrays(1, &bin_vao_);
    glDeleteBuffers(1, &indirect_);
    glDeleteBuffers(1, &facet_ids_);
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
        ++timing.passes;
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
    const ShaderProgram& program = depth == DepthCorrection::fragment ? single_program_ : single_vertex_depth_program_;
    const auto t0 = std::chrono::steady_clock::now();
    FrameTiming timing;
    const Bins bins = bin_triangles(*scene_, facets_, lit, eye, near_);
    timing.binning_ms = ms_since(t0);
    timing.triangles_drawn = bins.size();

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

    // Per-facet data (for lit facets) and the bins ordered by (quilt, material group).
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
        for (int k = 0; k < 5; ++k)
            for (int c = 0; c < 4; ++c) data[f].planes[k][c] = float(planes[k][c]);
        const Vec3 axis = -facets_[f].normal();
        data[f].axis[0] = float(axis.x());
        data[f].axis[1] = float(axis.y());
        data[f].axis[2] = float(axis.z());
        data[f].axis[3] = float(-axis.dot(eye));
        data[f].depth[0] = float(1.0 / near_);
        data[f].depth[1] = float(1.0 / far_);
    }
    const std::size_t groups = scene_->groups.size(), nq = quilts_.size(), nf = facets_.size();
    // Counting sort of the pairs by (quilt, material group, facet).
    auto key = [&](std::size_t g, std::size_t f) {
        return (std::size_t(layout_.tiles[f].quilt) * groups + g) * nf + f;
    };
    std::vector<std::size_t> counts(nq * groups * nf + 1, 0);
    std::vector<std::uint32_t> group_of_pair(bins.size());
    {
        std::size_t g = 0;
        for (std::size_t i = 0; i < bins.size(); ++i) {
            const std::size_t first_index = std::size_t(bins.triangle[i]) * 3;
            while (first_index >= scene_->groups[g].first_index + scene_->groups[g].index_count) ++g;
            group_of_pair[i] = std::uint32_t(g);
            ++counts[key(g, bins.facet[i]) + 1];
        }
    }
    for (std::size_t k = 1; k < counts.size(); ++k) counts[k] += counts[k - 1];
    std::vector<std::uint32_t> elements(bins.size() * 3);
    {
        std::vector<std::size_t> cursor(counts.begin(), counts.end() - 1);
        for (std::size_t i = 0; i < bins.size(); ++i) {
            const std::size_t slot = cursor[key(group_of_pair[i], bins.facet[i])]++;
            const std::size_t t = bins.triangle[i];
            for (int k = 0; k < 3; ++k) elements[3 * slot + k] = scene_->indices[3 * t + k];
        }
    }
    // One indirect sub-draw per non-empty (quilt, group, facet).
    struct DrawCommand {
        GLuint count, instance_count, first_index;
        GLint base_vertex;
        GLuint base_instance;
    };
    std::vector<DrawCommand> commands;
    std::vector<std::pair<std::size_t, std::size_t>> command_ranges(nq * groups);  // first command, count
    for (std::size_t q = 0; q < nq; ++q)
        for (std::size_t g = 0; g < groups; ++g) {
            command_ranges[q * groups + g].first = commands.size();
            for (std::size_t f = 0; f < nf; ++f) {
                const std::size_t k = (q * groups + g) * nf + f;
                const std::size_t n = counts[k + 1] - counts[k];
                if (n > 0) commands.push_back({GLuint(n * 3), 1, GLuint(counts[k] * 3), 0, GLuint(f)});
            }
            command_ranges[q * groups + g].second = commands.size() - command_ranges[q * groups + g].first;
        }
    const auto t_upload = std::chrono::steady_clock::now();
    if (bins.size() > bin_capacity_ || bin_capacity_ == 0) {
        bin_capacity_ = std::max<std::size_t>(bins.size(), 1);
        glNamedBufferData(bin_pairs_, GLsizeiptr(bin_capacity_ * 3 * sizeof(std::uint32_t)), nullptr, GL_DYNAMIC_DRAW);
    }
    if (bins.size() > 0)
        glNamedBufferSubData(bin_pairs_, 0, GLsizeiptr(elements.size() * sizeof(std::uint32_t)), elements.data());
    glNamedBufferData(indirect_, GLsizeiptr(std::max<std::size_t>(commands.size(), 1) * sizeof(DrawCommand)),
                      commands.empty() ? nullptr : commands.data(), GL_DYNAMIC_DRAW);
    glNamedBufferData(facet_data_, GLsizeiptr(data.size() * sizeof(FacetGpu)), data.data(), GL_DYNAMIC_DRAW);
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
    for (int k = 0; k < 5; ++k) glEnable(GLenum(GL_CLIP_DISTANCE0 + k));
    program.use();
    renderer_->set_light_uniforms(program);
    set_matrix(program.uniform("u_virtual_view_projection"), virtual_projection * virtual_view);
    glBindBufferBase(GL_SHADER_STORAGE_BUFFER, 1, facet_data_);
    glVertexArrayElementBuffer(bin_vao_, bin_pairs_);
    glBindVertexArray(bin_vao_);
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, indirect_);
    for (std::size_t q = 0; q < nq; ++q) {
        quilts_[q].bind();
        for (std::size_t g = 0; g < groups; ++g) {
            const auto [first, count] = command_ranges[q * groups + g];
            if (count == 0) continue;
            renderer_->bind_material(program, g);
            glMultiDrawElementsIndirect(GL_TRIANGLES, GL_UNSIGNED_INT,
                                        reinterpret_cast<const void*>(first * sizeof(DrawCommand)), GLsizei(count), 0);
        }
        ++timing.passes;
    }
    glBindBuffer(GL_DRAW_INDIRECT_BUFFER, 0);
    glBindVertexArray(0);
    for (int k = 0; k < 5; ++k) glDisable(GLenum(GL_CLIP_DISTANCE0 + k));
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
