// The curved family: closed-form intersections and mapping round trips, the
// per-texel reference against an independent computation, and the GL
// tessellation method against the reference (PSNR, edge deviation, seam, poles).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "core/config.h"
#include "displays/curved/family.h"
#include "displays/curved/generate.h"
#include "displays/curved/params.h"
#include "displays/curved/simulate.h"
#include "displays/curved/surface.h"
#include "perception/metrics.h"
#include "render/context.h"
#include "render/raycaster.h"

using namespace compdisp;
using namespace compdisp::curved;
using compdisp::render::Vec2;
using compdisp::render::Vec3;
constexpr double kPi = std::numbers::pi;

namespace {
CurvedDisplay display(const std::string& json) { return parse_display(Config::parse(json, "test.json").root()); }

std::vector<Vec2> param_samples(int n, double lo = 0.02, double hi = 0.98) {
    std::vector<Vec2> out;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) out.emplace_back(lo + (hi - lo) * (i + 0.5) / n, lo + (hi - lo) * (j + 0.37) / n);
    return out;
}
}  // namespace

TEST(Surface, SphereHitsAtTheClosedFormRoots) {
    const SphereSurface s(Vec3(0.1, -0.2, 0.3), 0.5);
    // From outside along -z through the centre: t = d - R (near) and d + R (far).
    const Vec3 eye(0.1, -0.2, 2.3);
    const auto hits = s.intersect_all(eye, Vec3(0, 0, -1), false);
    ASSERT_EQ(hits.size(), 2u);
    EXPECT_NEAR(hits[0].t, 1.5, 1e-12);
    EXPECT_NEAR(hits[1].t, 2.5, 1e-12);
    EXPECT_NEAR(hits[0].uv.x(), 0.5, 1e-12);  // u = atan2(nx, nz)/2pi + 1/2 with n = +z
    EXPECT_NEAR(hits[0].uv.y(), 0.5, 1e-12);
    EXPECT_NEAR((hits[0].normal - Vec3(0, 0, 1)).norm(), 0, 1e-12);
    // DESIGN's formula, off axis: t = -b -+ sqrt(b^2 - c) with b = d.(E - C), c = |E - C|^2 - R^2.
    const Vec3 d = Vec3(0.1, 0.05, -1).normalized(), oc = eye - s.center();
    const double b = d.dot(oc), c = oc.squaredNorm() - 0.25;
    const auto h2 = s.first_hit(eye, d, false);
    ASSERT_TRUE(h2);
    EXPECT_NEAR(h2->t, -b - std::sqrt(b * b - c), 1e-12);
    const Vec3 n = h2->normal;
    EXPECT_NEAR(h2->uv.x(), std::atan2(n.x(), n.z()) / (2 * kPi) + 0.5, 1e-12);
    EXPECT_NEAR(h2->uv.y(), std::asin(n.y()) / kPi + 0.5, 1e-12);
    // From inside the only crossing is the far root.
    const auto inside = s.intersect_all(s.center(), Vec3(0.3, 0.4, 0.5), false);
    ASSERT_EQ(inside.size(), 1u);
    EXPECT_NEAR((inside[0].point - s.center()).norm(), 0.5, 1e-12);
    // A dome (upper hemisphere) is missed below its rim unless extended.
    const SphereSurface dome(Vec3::Zero(), 1, 0, 90);
    EXPECT_FALSE(dome.first_hit(Vec3::Zero(), Vec3(0, -1, 0.2), false));
    EXPECT_TRUE(dome.first_hit(Vec3::Zero(), Vec3(0, -1, 0.2), true));
}

TEST(Surface, CylinderWallAndCapsInClosedForm) {
    const CylinderSurface open(Vec3(0, 1, 0), 0.5, 0.8, false);
    const auto w = open.first_hit(Vec3(2, 1.1, 0), Vec3(-1, 0, 0), false);
    ASSERT_TRUE(w);
    EXPECT_NEAR(w->t, 1.5, 1e-12);
    EXPECT_NEAR(w->uv.x(), 0.75, 1e-12);           // theta = +90 degrees (facing +x)
    EXPECT_NEAR(w->uv.y(), (0.1 + 0.4) / 0.8, 1e-12);  // height fraction
    // Straight down through the open top: the rays reach the inner wall or nothing.
    EXPECT_FALSE(open.first_hit(Vec3(0, 3, 0), Vec3(0, -1, 0), false));
    const CylinderSurface capped(Vec3(0, 1, 0), 0.5, 0.8, true);
    const auto top = capped.first_hit(Vec3(0.2, 3, 0), Vec3(0, -1, 0), false);
    ASSERT_TRUE(top);
    EXPECT_NEAR(top->t, 3 - 1.4, 1e-12);
    EXPECT_NEAR((top->normal - Vec3(0, 1, 0)).norm(), 0, 1e-12);
    EXPECT_NEAR(top->uv.y(), (2 * 0.5 + 0.8 - 0.2) / (2 * 0.5 + 0.8), 1e-12);  // along the unrolled profile
    EXPECT_NEAR((capped.point(top->uv) - top->point).norm(), 0, 1e-12);
    EXPECT_LT(capped.side(Vec3(0, 1, 0)), 0);
    EXPECT_GT(capped.side(Vec3(0, 1.5, 0)), 0);
}

TEST(Surface, ParametersRoundTripOnEverySurface) {
    const SphereSurface sphere(Vec3(0.2, 0, -0.1), 0.3, -60, 80);
    const CylinderSurface open(Vec3(0, 0, 0), 0.4, 0.5, false), capped(Vec3(0, 0.1, 0), 0.4, 0.5, true);
    const TorusPatchSurface torus(Vec3(0, 0, 0), 0.5, 0.15, -50, 70);
    for (const ParametricSurface* s : std::vector<const ParametricSurface*>{&sphere, &open, &capped, &torus})
        for (const Vec2& uv : param_samples(9)) {
            const Vec3 p = s->point(uv);
            const Vec2 back = s->params(p);
            EXPECT_NEAR(back.x(), uv.x(), 1e-9) << surface_name(s->kind());
            EXPECT_NEAR(back.y(), uv.y(), 1e-9) << surface_name(s->kind());
            EXPECT_NEAR(s->side(p), 0, 1e-9) << surface_name(s->kind());
            // A ray from outside along the negative normal lands on p (first crossing: the front).
            const Vec3 n = s->normal(uv);
            const auto hits = s->intersect_all(p + 0.05 * n, -n, true);
            ASSERT_FALSE(hits.empty()) << surface_name(s->kind());
            EXPECT_NEAR((hits.front().point - p).norm(), 0, 1e-9) << surface_name(s->kind()) << " uv " << uv.transpose();
            EXPECT_NEAR(hits.front().t, 0.05, 1e-9);
        }
}

TEST(Surface, TorusNumericIntersectionMatchesDenseSampling) {
    const TorusPatchSurface torus(Vec3(0, 0.1, 0), 0.5, 0.15, -90, 90);
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(-1, 1);
    int checked = 0;
    for (int i = 0; i < 200; ++i) {
        const Vec3 o(1.5 * u(rng), 0.6 * u(rng), 1.5);
        const Vec3 target(0.6 * u(rng), 0.1 + 0.2 * u(rng), 0.6 * u(rng));
        const Vec3 d = target - o;
        // Brute force: the first sign change of the implicit function over 200k steps.
        double t_first = -1;
        double prev = torus.implicit(o);
        for (int k = 1; k <= 200000; ++k) {
            const double t = 2.0 * k / 200000, f = torus.implicit(o + t * d);
            if ((f < 0) != (prev < 0)) {
                t_first = t;
                break;
            }
            prev = f;
        }
        const auto hit = torus.first_hit(o, d, true);
        if (t_first < 0) {
            EXPECT_FALSE(hit);
            continue;
        }
        ASSERT_TRUE(hit);
        EXPECT_NEAR(hit->t, t_first, 2e-5);
        EXPECT_NEAR(torus.side(hit->point), 0, 1e-9);
        ++checked;
    }
    EXPECT_GT(checked, 40);
}

TEST(Mapping, RoundTripsAndClosedForms) {
    const SphereSurface sphere(Vec3::Zero(), 1, -90, 90);
    const SphereSurface dome(Vec3::Zero(), 1, 0, 90);
    const CylinderSurface cyl(Vec3::Zero(), 0.4, 0.5, true);
    const TorusPatchSurface torus(Vec3::Zero(), 0.5, 0.15, -50, 70);
    struct Case {
        const ParametricSurface* s;
        MappingKind m;
        double fov;
    };
    for (const Case& c : std::vector<Case>{{&sphere, MappingKind::equirectangular, 180},
                                           {&sphere, MappingKind::cylindrical, 180},
                                           {&sphere, MappingKind::fisheye, 360},
                                           {&dome, MappingKind::fisheye, 180},
                                           {&dome, MappingKind::equirectangular, 180},
                                           {&cyl, MappingKind::cylindrical, 180},
                                           {&torus, MappingKind::equirectangular, 180}}) {
        const TextureMapping m(c.m, *c.s, c.fov);
        const Vec2 e = c.s->v_extent();
        for (const Vec2& p : param_samples(8)) {
            const Vec2 uv(p.x(), e.x() + (e.y() - e.x()) * p.y());
            const Vec2 st = m.to_texture(uv);
            EXPECT_GE(st.y(), -1e-12);
            EXPECT_LE(st.y(), 1 + 1e-12);
            const auto back = m.to_params(st);
            ASSERT_TRUE(back) << mapping_name(c.m);
            EXPECT_NEAR(back->x(), uv.x(), 1e-9) << mapping_name(c.m);
            EXPECT_NEAR(back->y(), uv.y(), 1e-9) << mapping_name(c.m);
        }
    }
    // Closed forms: the dome's zenith is the fisheye centre, its rim the inscribed circle; front (+z) at the bottom.
    const TextureMapping fish(MappingKind::fisheye, dome, 180);
    EXPECT_NEAR((fish.to_texture(Vec2(0.3, 1.0)) - Vec2(0.5, 0.5)).norm(), 0, 1e-12);
    EXPECT_NEAR((fish.to_texture(Vec2(0.5, 0.5)) - Vec2(0.5, 0.0)).norm(), 0, 1e-12);
    EXPECT_NEAR((fish.to_texture(Vec2(0.75, 0.5)) - Vec2(1.0, 0.5)).norm(), 0, 1e-12);
    EXPECT_FALSE(fish.to_params(Vec2(0.02, 0.02)));  // a corner outside the circle
    // Lambert's cylindrical equal-area: t = (sin(lat) + 1)/2.
    const TextureMapping lam(MappingKind::cylindrical, sphere);
    EXPECT_NEAR(lam.to_texture(Vec2(0.1, 0.5 + 30.0 / 180)).y(), (0.5 + 1) / 2, 1e-12);
    const TextureMapping eq(MappingKind::equirectangular, dome);
    EXPECT_NEAR(eq.to_texture(Vec2(0.1, 0.75)).y(), 0.5, 1e-12);  // 45 degrees on a 0..90 dome
}

TEST(Params, DefaultsAndRejections) {
    const CurvedDisplay d = display(R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}})");
    EXPECT_EQ(d.mapping, MappingKind::equirectangular);
    EXPECT_EQ(d.side, ViewSide::outside);
    EXPECT_EQ(d.texture_width, 1024);
    EXPECT_EQ(d.texture_height, 512);
    EXPECT_THROW(display(R"({"surface": {"shape": "sphere", "radius": 0}})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "sphere", "radius": 0.2}, "mapping": "mercator"})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "cylinder", "radius": 0.2, "height": 0.3}, "mapping": "fisheye"})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "sphere", "radius": 0.2}, "tessellation": {"threshold_px": 0}})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "sphere", "radius": 0.2}, "viewer": {"eye": [0, 0, 0.05]}})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "sphere", "radius": 0.2}, "view": "inside", "viewer": {"eye": [0, 0, 1]}})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "sphere", "radius": 0.2}, "viewer": {"eye": [0, 0, 0.2]}})"), UserError);
    EXPECT_THROW(display(R"({"surface": {"shape": "torus_patch", "ring_radius": 0.2, "tube_radius": 0.3}})"), UserError);
}

// The reference against an independent computation: a textured quad inside a
// sphere, each texel's colour from the analytic ray-plane hit and the texture.
TEST(Reference, PerTexelRayCastMatchesAnIndependentComputation) {
    const CurvedDisplay d = display(R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.3},
        "texture": {"width": 48, "height": 24}, "viewer": {"eye": [0.05, 0.1, 1.0]}})");
    render::Scene scene;
    scene.meshes.push_back(render::make_quad(0.4, 0.4, 1));
    scene.textures.push_back(render::make_checker_texture(64, 4, Vec3(0.9, 0.2, 0.1), Vec3(0.1, 0.3, 0.8), "checker"));
    render::Material mat;
    mat.texture = 0;
    scene.materials.push_back(mat);
    render::Object obj;
    obj.transform(2, 3) = -0.05;  // the quad at z = -0.05, facing +z
    scene.objects.push_back(obj);
    scene.background = Vec3(0.02, 0.03, 0.04);
    const render::WorldScene world = render::flatten(scene);
    const render::RayCaster rc(world);
    const Vec3 eye(0.05, 0.1, 1.0);
    const Image tex = ray_cast_base_texture(rc, d, eye);
    const SphereSurface sphere(Vec3::Zero(), 0.3);
    int on_quad = 0, background = 0;
    for (int y = 0; y < 24; ++y)
        for (int x = 0; x < 48; ++x) {
            const double u = (x + 0.5) / 48, v = 1 - (y + 0.5) / 24;
            const double th = 2 * kPi * (u - 0.5), ph = kPi * (v - 0.5);
            const Vec3 p = 0.3 * Vec3(std::cos(ph) * std::sin(th), std::sin(ph), std::cos(ph) * std::cos(th));
            Vec3 expect = Vec3::Zero();
            if (p.dot(eye - p) > 0) {  // the front of the sphere (convex): seen from the eye
                const Vec3 dir = p - eye;
                const double t = (-0.05 - eye.z()) / dir.z();
                const Vec3 hit = eye + t * dir;
                if (std::abs(hit.x()) <= 0.2 && std::abs(hit.y()) <= 0.2) {
                    const Vec2 quv((hit.x() + 0.2) / 0.4, (hit.y() + 0.2) / 0.4);
                    expect = render::shade(render::sample_texture(scene.textures[0], quv), Vec3(0, 0, 1), scene.light);
                    ++on_quad;
                } else {
                    expect = scene.background;
                    ++background;
                }
            }
            for (int c = 0; c < 3; ++c) EXPECT_NEAR(tex.at(x, y, c), expect[c], 2e-6) << x << "," << y;
        }
    EXPECT_GT(on_quad, 40);
    EXPECT_GT(background, 40);
}

namespace {
struct GlCase {
    CurvedDisplay d;
    render::Scene scene;
    Vec3 eye;
};
struct GlResult {
    double psnr = 0, psnr_flat = 0;
    EdgeDeviation dev, dev_flat;
    Image tess, reference, mask;
    TessellationGenerator::Stats stats;
};
GlResult run_gl(render::GlContext& gl, const GlCase& c) {
    GlResult r;
    const render::WorldScene world = render::flatten(c.scene);
    TessellationGenerator gen(gl, world, c.d);
    PatchList patches, flat_patches;
    r.stats = gen.render(c.eye, c.d.threshold_px, c.d.max_level, &r.tess, &patches);
    Image flat;
    gen.render(c.eye, c.d.threshold_px, 1, &flat, &flat_patches, 64);
    const render::RayCaster rc(world);
    r.reference = ray_cast_base_texture(rc, c.d, c.eye);
    r.mask = visibility_mask(c.d, c.eye);
    r.psnr = masked_psnr(r.reference, r.tess, r.mask);
    r.psnr_flat = masked_psnr(r.reference, flat, r.mask);
    const Projector proj(c.d, c.eye);
    r.dev = measure_edge_deviation(patches, proj, c.d.threshold_px, c.d.max_level);
    r.dev_flat = measure_edge_deviation(flat_patches, proj, c.d.threshold_px, 1);
    return r;
}
}  // namespace

TEST(Tessellation, SphereOutsideMatchesReferenceAndBoundsEdgeDeviation) {
    auto gl = render::create_headless_context();
    GlCase c{display(R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}, "texture": {"width": 256, "height": 128},
        "tessellation": {"threshold_px": 1.0}, "viewer": {"eye": [0.1, 0.15, 0.7]}})"), {}, Vec3(0.1, 0.15, 0.7)};
    c.scene = default_scene(c.d);
    const GlResult r = run_gl(*gl, c);
    EXPECT_GT(r.psnr, 30.0);
    EXPECT_GT(r.psnr, r.psnr_flat + 2.0) << "tessellation must matter on this case";
    EXPECT_LE(r.dev.max_px, c.d.threshold_px);
    EXPECT_GT(r.dev_flat.max_px, 2 * c.d.threshold_px);
    EXPECT_GT(r.dev.edges, 100u);
    EXPECT_GT(r.stats.primitives_generated, r.stats.patches);
}

TEST(Tessellation, DomeInsideHandlesTheSeamAndThePole) {
    auto gl = render::create_headless_context();
    // Inside a sphere with the equirectangular mapping: every direction is on the
    // texture, the seam (behind, -z) and both poles are crossed by scene triangles.
    GlCase c{display(R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.5}, "view": "inside",
        "texture": {"width": 256, "height": 128}, "tessellation": {"threshold_px": 1.0}, "viewer": {"eye": [0.05, -0.1, 0.08]}})"),
             {}, Vec3(0.05, -0.1, 0.08)};
    c.scene = default_scene(c.d);
    const GlResult r = run_gl(*gl, c);
    EXPECT_GT(r.psnr, 28.0);
    EXPECT_LE(r.dev.max_px, c.d.threshold_px);
    // The seam columns and the polar rows agree with the reference too.
    auto region_psnr = [&](int x0, int x1, int y0, int y1) {
        Image m = r.mask;
        for (int y = 0; y < m.height(); ++y)
            for (int x = 0; x < m.width(); ++x)
                if (x < x0 || x >= x1 || y < y0 || y >= y1) m.at(x, y, 0) = 0;
        return masked_psnr(r.reference, r.tess, m);
    };
    Image seam = r.mask;
    for (int y = 0; y < seam.height(); ++y)
        for (int x = 4; x < seam.width() - 4; ++x) seam.at(x, y, 0) = 0;
    EXPECT_GT(masked_psnr(r.reference, r.tess, seam), 25.0);
    EXPECT_GT(region_psnr(0, 256, 0, 12), 22.0);     // around the north pole
    EXPECT_GT(region_psnr(0, 256, 116, 128), 22.0);  // around the south pole
}

TEST(Tessellation, CylinderAndFisheyeDome) {
    auto gl = render::create_headless_context();
    struct Named {
        std::string json;
        Vec3 eye;
        double min_psnr;
        double max_dev_px;
    };
    for (const Named& n : std::vector<Named>{
             {R"({"surface": {"shape": "cylinder", "radius": 0.2, "height": 0.3}, "mapping": "cylindrical",
                 "texture": {"width": 256, "height": 64}, "viewer": {"eye": [0.1, 0.1, 0.8]}})", {0.1, 0.1, 0.8}, 30, 1.0},
             {R"({"surface": {"shape": "sphere", "radius": 0.5, "latitude_range_deg": [0, 90]}, "mapping": "fisheye",
                 "view": "inside", "texture": {"width": 160, "height": 160}, "viewer": {"eye": [0.05, 0.1, 0.1]}})", {0.05, 0.1, 0.1}, 26, 1.0}}) {
        GlCase c{display(n.json), {}, n.eye};
        c.scene = default_scene(c.d);
        const GlResult r = run_gl(*gl, c);
        EXPECT_GT(r.psnr, n.min_psnr) << n.json;
        EXPECT_LE(r.dev.max_px, n.max_dev_px) << n.json;
        EXPECT_LT(r.dev.max_px, 0.25 * r.dev_flat.max_px) << n.json;
        EXPECT_GT(r.psnr, r.psnr_flat + 3.0) << n.json;
        EXPECT_GT(r.dev.edges, 20u) << n.json;
    }
}

// The edge deviation counts only points that land on the display: a fisheye
// texture is not periodic, so an edge projected past s = 1 (the dome's extension
// below its rim) is off the texture, not on its far side. (Wrapping it once made
// the dome's maximum read 2.27 px at a 1 px threshold from such points.)
TEST(EdgeDeviationMetric, IgnoresFisheyePointsOffTheTexture) {
    const CurvedDisplay d = display(R"({"surface": {"shape": "sphere", "radius": 0.5, "latitude_range_deg": [0, 90]}, "mapping": "fisheye",
        "view": "inside", "texture": {"width": 160, "height": 160}, "viewer": {"eye": [0.05, 0.1, 0.1]}})");
    const Vec3 eye(0.05, 0.1, 0.1);
    const Projector proj(d, eye);
    auto patch = [](const std::array<Vec3, 3>& p) {
        PatchList list;
        for (const Vec3& v : p) {
            PatchVertex pv{};
            for (int c = 0; c < 3; ++c) pv.position[c] = float(v[c]);
            list.vertices.push_back(pv);
        }
        list.patches = 1;
        return list;
    };
    // A floor triangle 1.1 m below the eye: every point projects below the rim, at s > 1 in part.
    const std::array<Vec3, 3> floor = {Vec3(-0.04, -1, -0.085), Vec3(0.21, -1, -0.2), Vec3(0.3, -1, 0.25)};
    bool past_right_edge = false;
    for (const Vec3& p : floor) {
        const auto st = proj.st(p);
        ASSERT_TRUE(st);
        EXPECT_FALSE(proj.on_display(*st));
        past_right_edge |= st->x() > 1;
    }
    EXPECT_TRUE(past_right_edge);
    const EdgeDeviation off = measure_edge_deviation(patch(floor), proj, 1.0, 8);
    EXPECT_EQ(off.samples, 0u);
    EXPECT_EQ(off.max_px, 0.0);
    // A triangle in the dome's view (above the eye) is measured.
    const EdgeDeviation on = measure_edge_deviation(patch({Vec3(-0.3, 0.6, -0.2), Vec3(0.4, 0.6, -0.1), Vec3(0.1, 0.6, 0.5)}), proj, 1.0, 8);
    EXPECT_GT(on.samples, 100u);
    EXPECT_LE(on.max_px, 1.0);
}

// The GL stage draws the second, shifted instance only for the patches at the end
// of each group: every patch whose projection reaches past s = 0 or 1 must be there.
TEST(Prepass, PatchesAcrossTheSeamAreInTheTwiceDrawnRange) {
    const CurvedDisplay d = display(R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.5}, "view": "inside",
        "texture": {"width": 256, "height": 128}, "viewer": {"eye": [0.05, -0.1, 0.08]}})");
    const Vec3 eye(0.05, -0.1, 0.08);
    const render::Scene scene = default_scene(d);
    const render::WorldScene world = render::flatten(scene);
    const Projector proj(d, eye);
    const PatchList list = build_patches(world, proj, d.threshold_px, d.max_level, d.near_z);
    std::size_t across = 0, twice = 0;
    for (const auto& g : list.groups) {
        ASSERT_LE(g.first, g.seam_first);
        ASSERT_LE(g.seam_first, g.first + g.count);
        twice += (g.first + g.count - g.seam_first) / 3;
        for (std::size_t v = g.first; v < g.first + g.count; v += 3) {
            std::array<double, 3> s{};
            for (int k = 0; k < 3; ++k) {
                const PatchVertex& pv = list.vertices[v + std::size_t(k)];
                const Vec3 p(pv.position[0], pv.position[1], pv.position[2]);
                const auto st = k == 0 && pv.apex > 0.5f
                                    ? proj.apex_st(p, 0.5 * (Vec3(list.vertices[v + 1].position[0], list.vertices[v + 1].position[1],
                                                                  list.vertices[v + 1].position[2]) +
                                                             Vec3(list.vertices[v + 2].position[0], list.vertices[v + 2].position[1],
                                                                  list.vertices[v + 2].position[2])))
                                    : proj.st(p);
                ASSERT_TRUE(st);
                s[std::size_t(k)] = st->x();
            }
            for (int k = 1; k < 3; ++k) s[std::size_t(k)] -= std::round(s[std::size_t(k)] - s[0]);
            const bool crosses = *std::min_element(s.begin(), s.end()) < 0 || *std::max_element(s.begin(), s.end()) > 1;
            if (!crosses) continue;
            ++across;
            EXPECT_GE(v, g.seam_first) << "a patch across the seam is drawn only once";
        }
    }
    EXPECT_GT(across, 10u);  // the eye inside sees the seam: patches cross it
    EXPECT_LT(twice, list.patches / 4);  // and most patches are drawn once
}

TEST(Simulate, TheEyeSeesTheSceneThroughTheDisplay) {
    auto gl = render::create_headless_context();
    const CurvedDisplay d = display(R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}, "texture": {"width": 512, "height": 256},
        "simulate": {"image_size": 64, "mesh_segments": 128}, "viewer": {"eye": [0.1, 0.15, 0.7]}})");
    const Vec3 eye(0.1, 0.15, 0.7);
    const render::Scene scene = default_scene(d);
    const render::WorldScene world = render::flatten(scene);
    const render::RayCaster rc(world);
    const Image reference = ray_cast_base_texture(rc, d, eye);
    const render::PinholeCamera cam = viewer_camera(d, eye, world, 64);
    Image mask;
    const Image seen = simulate_view(*gl, d, reference, cam, 2, &mask);
    const Image truth = rc.render_masked_view(cam, mask, 2, d.near_z);
    std::size_t covered = 0;
    for (float v : mask.values()) covered += v > 0.5f;
    EXPECT_GT(covered, 64u * 64u / 4);
    // The display at 512 px around shows the scene to within its resampling.
    EXPECT_GT(masked_psnr(truth, seen, mask), 22.0);
}
