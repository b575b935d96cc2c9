#include "displays/multiplanar/evaluate.h"

#include <algorithm>
#include <cmath>

#include "core/color.h"
#include "core/parallel.h"
#include "perception/filter.h"
#include "render/framebuffer.h"
#include "render/scene_renderer.h"
#include "render/shader.h"

namespace compdisp::multiplanar {

using namespace render;

double Displacement::magnitude() const { return std::hypot(dx, dy); }

Image luminance_image(const Image& rgb) {
    Image out(rgb.width(), rgb.height(), 1);
    for (int y = 0; y < rgb.height(); ++y)
        for (int x = 0; x < rgb.width(); ++x) {
            const float* p = rgb.pixel(x, y);
            // Perceptually even-ish: luminance then sRGB encoding, so dark texture counts too.
            out.at(x, y, 0) = linear_to_srgb(std::clamp(0.2126f * p[0] + 0.7152f * p[1] + 0.0722f * p[2], 0.0f, 1.0f));
        }
    return out;
}

namespace {
double bilinear(const Image& img, double x, double y) {
    x = std::clamp(x, 0.0, img.width() - 1.0);
    y = std::clamp(y, 0.0, img.height() - 1.0);
    const int x0 = std::min(int(x), img.width() - 2 < 0 ? 0 : img.width() - 2), y0 = std::min(int(y), img.height() - 2 < 0 ? 0 : img.height() - 2);
    const int x1 = std::min(x0 + 1, img.width() - 1), y1 = std::min(y0 + 1, img.height() - 1);
    const double ax = x - x0, ay = y - y0;
    return (1 - ay) * ((1 - ax) * img.at(x0, y0, 0) + ax * img.at(x1, y0, 0)) +
           ay * ((1 - ax) * img.at(x0, y1, 0) + ax * img.at(x1, y1, 0));
}
}  // namespace

Displacement lucas_kanade(const Image& ref, const Image& test, int x0, int y0, int w, int h, double min_texture) {
    Displacement d;
    // Structure tensor of the reference (central differences, inside the image).
    double a11 = 0, a12 = 0, a22 = 0;
    const int xb = std::max(x0, 1), yb = std::max(y0, 1);
    const int xe = std::min(x0 + w, ref.width() - 1), ye = std::min(y0 + h, ref.height() - 1);
    if (xe - xb < 2 || ye - yb < 2) return d;
    std::vector<double> gx, gy;
    for (int y = yb; y < ye; ++y)
        for (int x = xb; x < xe; ++x) {
            const double ix = 0.5 * (ref.at(x + 1, y, 0) - ref.at(x - 1, y, 0));
            const double iy = 0.5 * (ref.at(x, y + 1, 0) - ref.at(x, y - 1, 0));
            gx.push_back(ix);
            gy.push_back(iy);
            a11 += ix * ix;
            a12 += ix * iy;
            a22 += iy * iy;
        }
    const double n = double(gx.size());
    const double tr = (a11 + a22) / n, det = (a11 * a22 - a12 * a12) / (n * n);
    const double min_eig = tr / 2 - std::sqrt(std::max(0.0, tr * tr / 4 - det));
    if (min_eig < min_texture) return d;
    d.valid = true;
    // test(x) = ref(x − d): Gauss–Newton on d, sampling ref at x − d.
    for (int iter = 0; iter < 4; ++iter) {
        double b1 = 0, b2 = 0;
        std::size_t k = 0;
        for (int y = yb; y < ye; ++y)
            for (int x = xb; x < xe; ++x, ++k) {
                const double r = test.at(x, y, 0) - bilinear(ref, x - d.dx, y - d.dy);
                b1 += gx[k] * r;
                b2 += gy[k] * r;
            }
        // r(d + u) ≈ r + g·u, so the least-squares step is u = −A⁻¹ Σ g r and d += u.
        const double dt = a11 * a22 - a12 * a12;
        const double ux = -(a22 * b1 - a12 * b2) / dt, uy = -(a11 * b2 - a12 * b1) / dt;
        d.dx += ux;
        d.dy += uy;
        if (std::hypot(ux, uy) < 1e-4) break;
    }
    // A displacement beyond half the window is not measurable from it.
    if (d.magnitude() > 0.5 * std::min(w, h)) d.valid = false;
    return d;
}

std::vector<Image> ray_cast_facets(const RayCaster& rc, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                                   const Vec3& eye, double near_z) {
    std::vector<Image> out;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        const Facet& facet = facets[f];
        if (!lit[f]) {
            out.emplace_back(facet.width, facet.height, 3, 0.0f);
            continue;
        }
        Image img = rc.render_screen(facet.rect, facet.width, facet.height, eye, near_z);
        if (!facet.full_rectangle)
            for (int y = 0; y < img.height(); ++y)
                for (int x = 0; x < img.width(); ++x)
                    if (!facet.pixel_inside(x, y))
                        for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0;
        out.push_back(std::move(img));
    }
    return out;
}

std::vector<Image> ray_cast_facet_depths(const RayCaster& rc, const std::vector<Facet>& facets,
                                         const std::vector<bool>& lit, const Vec3& eye, double near_z) {
    std::vector<Image> out;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        const Facet& facet = facets[f];
        Image depth(facet.width, facet.height, 1, 0.0f);
        if (lit[f]) {
            // The same rays as RayCaster::render_screen (pixel centres, near plane along the facet axis).
            const Vec3 axis = -facet.rect.normal();
            parallel_for(0, facet.height, [&](std::int64_t y) {
                for (int x = 0; x < facet.width; ++x) {
                    const Vec3 d =
                        (facet.rect.point_at((x + 0.5) / facet.width, (double(y) + 0.5) / facet.height) - eye).normalized();
                    const double along = d.dot(axis);
                    const auto hit = rc.intersect(eye, d, along > 0 ? near_z / along : 1e300);
                    if (hit) depth.at(x, int(y), 0) = float(hit->t);
                }
            });
        }
        out.push_back(std::move(depth));
    }
    return out;
}

Image depth_discontinuities(const Image& depth, double relative_jump) {
    Image mask(depth.width(), depth.height(), 1, 0.0f);
    auto jump = [&](float a, float b) {
        if ((a > 0) != (b > 0)) return true;
        if (a <= 0) return false;
        return std::abs(double(a) - b) > relative_jump * std::min(a, b);
    };
    for (int y = 0; y < depth.height(); ++y)
        for (int x = 0; x < depth.width(); ++x) {
            const float d = depth.at(x, y, 0);
            if (x + 1 < depth.width() && jump(d, depth.at(x + 1, y, 0))) mask.at(x, y, 0) = mask.at(x + 1, y, 0) = 1;
            if (y + 1 < depth.height() && jump(d, depth.at(x, y + 1, 0))) mask.at(x, y, 0) = mask.at(x, y + 1, 0) = 1;
        }
    return mask;
}

PinholeCamera viewer_camera(const std::vector<Facet>& facets, const std::vector<bool>& lit, const Vec3& eye,
                            int image_size) {
    Vec3 target = Vec3::Zero();
    int n = 0;
    for (std::size_t f = 0; f < facets.size(); ++f)
        if (lit[f])
            for (const auto& p : facets[f].polygon) {
                target += p;
                ++n;
            }
    target /= std::max(n, 1);
    const Vec3 forward = (target - eye).normalized();
    double half = 0;
    for (std::size_t f = 0; f < facets.size(); ++f)
        if (lit[f])
            for (const auto& p : facets[f].polygon)
                half = std::max(half, std::acos(std::clamp(forward.dot((p - eye).normalized()), -1.0, 1.0)));
    PinholeCamera cam;
    cam.eye = eye;
    cam.target = target;
    cam.up = std::abs(forward.y()) > 0.99 ? Vec3(0, 0, -1) : Vec3(0, 1, 0);
    cam.fovy_radians = std::min(2.0 * half * 1.08, 2.6);
    cam.width = cam.height = image_size;
    cam.near_z = 0.001;
    cam.far_z = 1000;
    return cam;
}

std::vector<Image> projective_texture_facets(GlContext& gl, const WorldScene& scene, const std::vector<Facet>& facets,
                                             const std::vector<bool>& lit, const Vec3& eye, int resolution,
                                             double near_z, double far_z) {
    gl.make_current();
    PinholeCamera cam = viewer_camera(facets, lit, eye, resolution);
    cam.near_z = near_z;
    cam.far_z = far_z;
    SceneRenderer renderer(scene);
    ShaderProgram program("virtual plane", {{ShaderStage::vertex, scene_vertex_glsl()},
                                            {ShaderStage::fragment, scene_fragment_glsl()}});
    Framebuffer fb(cam.width, cam.height);
    fb.bind();
    fb.clear(float(scene.background.x()), float(scene.background.y()), float(scene.background.z()));
    glEnable(GL_DEPTH_TEST);
    program.use();
    renderer.set_light_uniforms(program);
    const Mat4 vp = cam.projection() * cam.view();
    const Eigen::Matrix4f vpf = vp.cast<float>();
    glUniformMatrix4fv(program.uniform("u_view_projection"), 1, GL_FALSE, vpf.data());
    renderer.draw(program);
    const Image virtual_image = fb.read();
    std::vector<Image> out;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        const Facet& facet = facets[f];
        Image img(facet.width, facet.height, 3, 0.0f);
        if (lit[f]) {
            parallel_for(0, facet.height, [&](std::int64_t y) {
                for (int x = 0; x < facet.width; ++x) {
                    if (!facet.pixel_inside(x, int(y))) continue;
                    const Vec3 p = facet.rect.point_at((x + 0.5) / facet.width, (double(y) + 0.5) / facet.height);
                    const Vec4 c = vp * p.homogeneous();
                    const double u = (c.x() / c.w() + 1) / 2 * cam.width - 0.5;
                    const double v = (1 - c.y() / c.w()) / 2 * cam.height - 0.5;
                    const double cu = std::clamp(u, 0.0, cam.width - 1.0), cv = std::clamp(v, 0.0, cam.height - 1.0);
                    const int x0 = std::min(int(cu), cam.width - 2), y0 = std::min(int(cv), cam.height - 2);
                    const double ax = cu - x0, ay = cv - y0;
                    for (int k = 0; k < 3; ++k)
                        img.at(x, int(y), k) = float((1 - ay) * ((1 - ax) * virtual_image.at(x0, y0, k) + ax * virtual_image.at(x0 + 1, y0, k)) +
                                                     ay * ((1 - ax) * virtual_image.at(x0, y0 + 1, k) + ax * virtual_image.at(x0 + 1, y0 + 1, k)));
                }
            });
        }
        out.push_back(std::move(img));
    }
    return out;
}

namespace {
double psnr_from_mse(double mse) { return mse <= 0 ? 100.0 : std::min(100.0, 10 * std::log10(1.0 / mse)); }

double distance_to_segment(const Vec2& p, const Vec2& a, const Vec2& b) {
    const Vec2 ab = b - a;
    const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-300), 0.0, 1.0);
    return (p - (a + t * ab)).norm();
}
}  // namespace

FacetErrors compare_facets(const std::vector<Facet>& facets, const std::vector<bool>& lit,
                           const std::vector<Image>& test, const std::vector<Image>& truth, int band,
                           const std::vector<Image>* depths) {
    FacetErrors e;
    double radius = 0;
    for (const auto& f : facets)
        for (const auto& p : f.polygon) radius = std::max(radius, p.norm());
    const double tol = 1e-6 * std::max(radius, 1e-3);
    double psnr_sum = 0, seam_sq = 0, seam_mse = 0, reproj_sq = 0;
    std::vector<double> seam_values;
    std::size_t seam_px = 0;
    const std::vector<float> kernel = gaussian_kernel(kLucasKanadeBlur, 2);
    int lit_count = 0;
    e.psnr_min = 1e9;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        if (!lit[f]) continue;
        ++lit_count;
        const Facet& facet = facets[f];
        // Edges shared with another lit facet, in this facet's pixel coordinates.
        std::vector<std::pair<Vec2, Vec2>> seams;
        const std::size_t n = facet.polygon.size();
        for (std::size_t i = 0; i < n; ++i) {
            const Vec3& a = facet.polygon[i];
            const Vec3& b = facet.polygon[(i + 1) % n];
            bool shared = false;
            for (std::size_t g = 0; g < facets.size() && !shared; ++g) {
                if (g == f || !lit[g]) continue;
                const auto& q = facets[g].polygon;
                for (std::size_t j = 0; j < q.size() && !shared; ++j) {
                    const Vec3& c = q[j];
                    const Vec3& d = q[(j + 1) % q.size()];
                    shared = ((a - d).norm() < tol && (b - c).norm() < tol) || ((a - c).norm() < tol && (b - d).norm() < tol);
                }
            }
            if (shared) seams.push_back({facet.pixel_of(a), facet.pixel_of(b)});
        }
        double mse = 0;
        std::size_t count = 0;
        for (int y = 0; y < facet.height; ++y)
            for (int x = 0; x < facet.width; ++x) {
                if (!facet.pixel_inside(x, y)) continue;
                double sq = 0;
                for (int c = 0; c < 3; ++c) {
                    const double diff = double(test[f].at(x, y, c)) - truth[f].at(x, y, c);
                    sq += diff * diff;
                }
                mse += sq / 3;
                ++count;
                const Vec2 p(x + 0.5, y + 0.5);
                for (const auto& [a, b] : seams)
                    if (distance_to_segment(p, a, b) < band) {
                        seam_mse += sq / 3;
                        ++seam_px;
                        break;
                    }
            }
        const double p = psnr_from_mse(mse / double(std::max<std::size_t>(count, 1)));
        psnr_sum += p;
        e.psnr_min = std::min(e.psnr_min, p);
        // Point-sampled images of sharp scene edges change in whole pixels under a
        // sub-pixel shift; a slight blur of both makes LK's translation model hold.
        const Image lt = convolve_separable(luminance_image(test[f]), kernel, kernel);
        const Image lr = convolve_separable(luminance_image(truth[f]), kernel, kernel);
        const Image jumps = depths ? depth_discontinuities((*depths)[f]) : Image(facet.width, facet.height, 1, 0.0f);
        // A window's gradients read one pixel beyond it, so its rim counts too.
        auto across_discontinuity = [&](int x0, int y0, int w, int h) {
            for (int y = std::max(y0 - 1, 0); y < std::min(y0 + h + 1, facet.height); ++y)
                for (int x = std::max(x0 - 1, 0); x < std::min(x0 + w + 1, facet.width); ++x)
                    if (jumps.at(x, y, 0) > 0) return true;
            return false;
        };
        auto window_inside = [&](int x0, int y0, int w, int h) {
            if (x0 < 0 || y0 < 0 || x0 + w > facet.width || y0 + h > facet.height) return false;
            if (facet.full_rectangle) return true;
            return facet.pixel_inside(x0, y0) && facet.pixel_inside(x0 + w - 1, y0) && facet.pixel_inside(x0, y0 + h - 1) &&
                   facet.pixel_inside(x0 + w - 1, y0 + h - 1);
        };
        // Seam windows: band x band squares just inside each shared edge.
        const Vec2 centre = facet.pixel_of(facet.centroid());
        for (const auto& [a, b] : seams) {
            const double len = (b - a).norm();
            const int steps = std::max(1, int(len / band));
            Vec2 inward(-(b - a).y(), (b - a).x());
            inward.normalize();
            if (inward.dot(centre - a) < 0) inward = -inward;
            for (int s = 0; s < steps; ++s) {
                const Vec2 q = a + (b - a) * ((s + 0.5) / steps) + inward * (band / 2.0 + 1);
                const int x0 = int(std::floor(q.x() - band / 2.0)), y0 = int(std::floor(q.y() - band / 2.0));
                if (!window_inside(x0, y0, band, band)) continue;
                if (across_discontinuity(x0, y0, band, band)) {
                    ++e.seam_windows_at_discontinuities;
                    continue;
                }
                const Displacement d = lucas_kanade(lr, lt, x0, y0, band, band);
                if (!d.valid) continue;
                ++e.seam_windows;
                seam_sq += d.magnitude() * d.magnitude();
                seam_values.push_back(d.magnitude());
                e.seam_max_px = std::max(e.seam_max_px, d.magnitude());
            }
        }
        const int tile = 12;
        for (int y0 = 0; y0 + tile <= facet.height; y0 += tile)
            for (int x0 = 0; x0 + tile <= facet.width; x0 += tile) {
                if (!window_inside(x0, y0, tile, tile)) continue;
                if (across_discontinuity(x0, y0, tile, tile)) {
                    ++e.reprojection_tiles_at_discontinuities;
                    continue;
                }
                const Displacement d = lucas_kanade(lr, lt, x0, y0, tile, tile);
                if (!d.valid) continue;
                ++e.reprojection_tiles;
                reproj_sq += d.magnitude() * d.magnitude();
                e.reprojection_max_px = std::max(e.reprojection_max_px, d.magnitude());
            }
    }
    e.psnr_mean = lit_count ? psnr_sum / lit_count : 0;
    if (lit_count == 0) e.psnr_min = 0;
    if (!seam_values.empty()) {
        std::sort(seam_values.begin(), seam_values.end());
        e.seam_p95_px = seam_values[std::min(seam_values.size() - 1, std::size_t(0.95 * double(seam_values.size())))];
    }
    e.seam_rms_px = e.seam_windows ? std::sqrt(seam_sq / e.seam_windows) : 0;
    e.seam_psnr = seam_px ? psnr_from_mse(seam_mse / double(seam_px)) : 0;
    e.reprojection_rms_px = e.reprojection_tiles ? std::sqrt(reproj_sq / e.reprojection_tiles) : 0;
    return e;
}

Agreement code_agreement(const std::vector<Image>& a, const std::vector<Image>& b, int bits, int tolerance) {
    Agreement r;
    std::size_t ok = 0;
    const double scale = double((1 << bits) - 1);
    for (std::size_t f = 0; f < a.size(); ++f)
        for (int y = 0; y < a[f].height(); ++y)
            for (int x = 0; x < a[f].width(); ++x) {
                int worst = 0;
                for (int c = 0; c < 3; ++c) {
                    const long ca = std::lround(linear_to_srgb(std::clamp(a[f].at(x, y, c), 0.0f, 1.0f)) * scale);
                    const long cb = std::lround(linear_to_srgb(std::clamp(b[f].at(x, y, c), 0.0f, 1.0f)) * scale);
                    worst = std::max(worst, int(std::abs(ca - cb)));
                }
                ok += worst <= tolerance;
                r.max_difference = std::max(r.max_difference, worst);
                ++r.pixels;
            }
    r.fraction = r.pixels ? double(ok) / double(r.pixels) : 1.0;
    return r;
}

Image simulate_view(GlContext& gl, const std::vector<Facet>& facets, const std::vector<bool>& lit,
                    const std::vector<Image>& images, const PinholeCamera& camera, int ss, Image* mask) {
    gl.make_current();
    static const char* vs = R"(#version 450 core
layout(location = 0) in vec3 a_position;
layout(location = 1) in vec2 a_uv;
uniform mat4 u_view_projection;
out vec2 v_uv;
void main() { v_uv = a_uv; gl_Position = u_view_projection * vec4(a_position, 1.0); }
)";
    static const char* fs = R"(#version 450 core
in vec2 v_uv;
uniform sampler2D u_panel;
uniform float u_lit;
layout(location = 0) out vec4 o_color;
void main() { o_color = vec4(u_lit * texture(u_panel, v_uv).rgb, u_lit); }
)";
    ShaderProgram program("facet panels", {{ShaderStage::vertex, vs}, {ShaderStage::fragment, fs}});
    const int w = camera.width * ss, h = camera.height * ss;
    Framebuffer fb(w, h);
    fb.bind();
    fb.clear(0, 0, 0, 0);
    glEnable(GL_DEPTH_TEST);
    program.use();
    const Eigen::Matrix4f vp = (camera.projection() * camera.view()).cast<float>();
    glUniformMatrix4fv(program.uniform("u_view_projection"), 1, GL_FALSE, vp.data());
    glUniform1i(program.uniform("u_panel"), 0);
    GLuint vao = 0, vbo = 0;
    glCreateVertexArrays(1, &vao);
    glCreateBuffers(1, &vbo);
    glVertexArrayVertexBuffer(vao, 0, vbo, 0, 5 * sizeof(float));
    render::set_float_attribs(vao, {{3, 0}, {2, 3 * sizeof(float)}});  // position, uv
    glBindVertexArray(vao);
    std::vector<float> verts;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        const Facet& facet = facets[f];
        verts.clear();
        for (const auto& p : facet.polygon) {
            const Vec2 px = facet.pixel_of(p);
            verts.insert(verts.end(), {float(p.x()), float(p.y()), float(p.z()), float(px.x() / facet.width),
                                       float(px.y() / facet.height)});
        }
        glNamedBufferData(vbo, GLsizeiptr(verts.size() * sizeof(float)), verts.data(), GL_STREAM_DRAW);
        GLuint tex = 0;
        glCreateTextures(GL_TEXTURE_2D, 1, &tex);
        glTextureStorage2D(tex, 1, GL_RGB32F, facet.width, facet.height);
        glPixelStorei(GL_UNPACK_ALIGNMENT, 4);
        glTextureSubImage2D(tex, 0, 0, 0, facet.width, facet.height, GL_RGB, GL_FLOAT, images[f].data());
        // Nearest: a panel pixel is a uniform square of light.
        glTextureParameteri(tex, GL_TEXTURE_MIN_FILTER, GL_NEAREST);
        glTextureParameteri(tex, GL_TEXTURE_MAG_FILTER, GL_NEAREST);
        glTextureParameteri(tex, GL_TEXTURE_WRAP_S, GL_CLAMP_TO_EDGE);
        glTextureParameteri(tex, GL_TEXTURE_WRAP_T, GL_CLAMP_TO_EDGE);
        glBindTextureUnit(0, tex);
        glUniform1f(program.uniform("u_lit"), lit[f] ? 1.0f : 0.0f);
        glDrawArrays(GL_TRIANGLE_FAN, 0, GLsizei(facet.polygon.size()));
        glDeleteTextures(1, &tex);
    }
    glBindVertexArray(0);
    glDeleteBuffers(1, &vbo);
    glDeleteVertexArrays(1, &vao);
    check_gl("simulate_view");
    const Image big = fb.read(4);
    Image out(camera.width, camera.height, 3, 0.0f);
    if (mask) *mask = Image(camera.width, camera.height, 1, 0.0f);
    const float norm = 1.0f / float(ss * ss);
    for (int y = 0; y < camera.height; ++y)
        for (int x = 0; x < camera.width; ++x) {
            float acc[4] = {0, 0, 0, 0};
            for (int j = 0; j < ss; ++j)
                for (int i = 0; i < ss; ++i)
                    for (int c = 0; c < 4; ++c) acc[c] += big.at(x * ss + i, y * ss + j, c);
            for (int c = 0; c < 3; ++c) out.at(x, y, c) = acc[c] * norm;
            if (mask) mask->at(x, y, 0) = acc[3] * norm > 0.999f ? 1.0f : 0.0f;
        }
    return out;
}

}  // namespace compdisp::multiplanar
