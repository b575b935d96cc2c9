#include <gtest/gtest.h>

#include <array>
#include <cmath>
#include <set>

#include "core/error.h"
#include "core/quantize.h"
#include "core/color.h"
#include "displays/multiplanar/evaluate.h"
#include "displays/multiplanar/generate.h"
#include "perception/metrics.h"
#include "render/raycaster.h"
#include "tests/render/render_test_util.h"

using namespace compdisp;
using namespace compdisp::multiplanar;
using namespace compdisp::render;

namespace {
// Fraction of pixels whose 8-bit sRGB codes agree within `tolerance` in every channel.
double fraction_within(const Image& a, const Image& b, int tolerance) {
    std::size_t ok = 0;
    for (int y = 0; y < a.height(); ++y)
        for (int x = 0; x < a.width(); ++x) {
            bool same = true;
            for (int c = 0; c < 3; ++c) {
                const long ca = std::lround(linear_to_srgb(std::clamp(a.at(x, y, c), 0.0f, 1.0f)) * 255);
                const long cb = std::lround(linear_to_srgb(std::clamp(b.at(x, y, c), 0.0f, 1.0f)) * 255);
                same = same && std::abs(ca - cb) <= tolerance;
            }
            ok += same;
        }
    return double(ok) / double(a.pixel_count());
}
}  // namespace

TEST(Facets, PresetsHaveTheRightCountsAndArePlanarAndOutward) {
    const std::vector<std::pair<std::string, std::size_t>> presets = {
        {"cube", 5}, {"dodecahedron", 12}, {"icosahedron", 20}, {"sphere120", 120}, {"sphere1024", 1024}};
    for (const auto& [name, count] : presets) {
        const auto facets = make_preset(name, 0.3, Vec3(0.1, 0, 0), 16, "test", "preset");
        EXPECT_EQ(facets.size(), count) << name;
        for (const auto& f : facets) {
            EXPECT_GT(f.normal().dot(f.centroid() - Vec3(0.1, 0, 0)), 0) << name;  // outward
            for (const auto& p : f.polygon) EXPECT_NEAR(f.normal().dot(p - f.rect.pa), 0, 1e-9) << name;
            EXPECT_TRUE(f.contains(f.centroid()));
        }
    }
}

TEST(Facets, DegenerateAndNonPlanarCornersAreUserErrors) {
    const Vec3 up(0, 1, 0);
    EXPECT_THROW(make_facet({{0, 0, 0}, {1, 0, 0}, {2, 0, 0}}, 8, up, "f.json", "/facets/0"), UserError);
    EXPECT_THROW(make_facet({{0, 0, 0}, {0, 0, 0}, {0, 1, 0}}, 8, up, "f.json", "/facets/0"), UserError);
    try {
        make_facet({{0, 0, 0}, {1, 0, 0}, {1, 1, 0.01}, {0, 1, 0}}, 8, up, "f.json", "/facets/2");
        FAIL();
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "/facets/2");
        EXPECT_NE(std::string(e.what()).find("non-planar"), std::string::npos);
    }
}

TEST(Facets, EyeOnAFacetPlaneOrBehindAllIsAUserError) {
    const auto cube = make_preset("cube", 0.3, Vec3::Zero(), 16, "t", "p");
    EXPECT_THROW(visible_facets(cube, Vec3(0.1, 0.0, 0.15), "t", "eye"), UserError);  // on the front face
    const auto edge_on = visible_facets(cube, Vec3(0.15, 0.25, 0.9), "t", "eye");    // in the +x face's plane, beside it
    EXPECT_FALSE(edge_on[1]);
    EXPECT_TRUE(edge_on[0]);
    const std::vector<Facet> one = {cube.front()};
    EXPECT_THROW(visible_facets(one, Vec3(0, 0, -1), "t", "eye"), UserError);
    const auto lit = visible_facets(cube, Vec3(0.2, 0.3, 1.0), "t", "eye");
    EXPECT_TRUE(lit[0]);   // front
    EXPECT_TRUE(lit[1]);   // +x
    EXPECT_FALSE(lit[2]);  // back
    EXPECT_FALSE(lit[3]);  // -x
    EXPECT_TRUE(lit[4]);   // top
}

// Binning is conservative: every triangle that the ray caster sees through a
// facet's pixel is in that facet's bin.
TEST(Binning, KeepsEveryTriangleSeenThroughAFacet) {
    const Scene s = builtin_scene("depths", 0.12);
    const WorldScene w = flatten(s);
    const auto facets = make_preset("icosahedron", 0.2, Vec3::Zero(), 24, "t", "p");
    const Vec3 eye(0.15, 0.2, 0.7);
    const auto lit = visible_facets(facets, eye, "t", "eye");
    const Bins bins = bin_triangles(w, facets, lit, eye, 0.01);
    std::set<std::pair<std::uint32_t, std::uint32_t>> pairs;
    for (std::size_t i = 0; i < bins.size(); ++i) pairs.insert({bins.triangle[i], bins.facet[i]});
    EXPECT_LT(bins.size(), w.triangle_count() * 8);  // culling removes most pairs
    const RayCaster rc(w);
    int checked = 0;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        if (!lit[f]) continue;
        for (int y = 0; y < facets[f].height; ++y)
            for (int x = 0; x < facets[f].width; ++x) {
                const Vec3 p = facets[f].rect.point_at((x + 0.5) / facets[f].width, (y + 0.5) / facets[f].height);
                const auto hit = rc.intersect(eye, (p - eye).normalized());
                if (!hit) continue;
                ++checked;
                EXPECT_TRUE(pairs.count({hit->triangle, std::uint32_t(f)})) << "facet " << f << " triangle " << hit->triangle;
            }
    }
    EXPECT_GT(checked, 1000);
    // Small-primitive culling only drops pairs: without it the bins are a superset.
    const Bins all = bin_triangles(w, facets, lit, eye, 0.01, false);
    std::set<std::pair<std::uint32_t, std::uint32_t>> all_pairs;
    for (std::size_t i = 0; i < all.size(); ++i) all_pairs.insert({all.triangle[i], all.facet[i]});
    EXPECT_GE(all.size(), bins.size());
    for (const auto& p : pairs) EXPECT_TRUE(all_pairs.count(p));
}

// The binning against brute force on every (triangle, lit facet) pair: a pair
// is kept when no frustum plane (four sides, near) has all three vertices
// outside, and (with culling) when the triangle's pixel bounding box on the
// facet, with the binning's 0.01 px margin, holds a pixel centre or a vertex is
// nearer than the near plane. The binning computes some pixel positions in
// float (a rounding below 1e-3 px), so it must lie between the brute force
// with the margin 2e-3 px smaller and 2e-3 px larger.
TEST(Binning, MatchesBruteForceOverEveryPair) {
    const Scene s = triangle_count_scene(20000, 0.1);
    const WorldScene w = flatten(s);
    const auto facets = make_preset("sphere120", 0.2, Vec3::Zero(), 16, "t", "p");
    const Vec3 eye(0.2, 0.25, 0.7);
    const double near_z = 0.01;
    const auto lit = visible_facets(facets, eye, "t", "eye");
    using PairSet = std::set<std::pair<std::uint32_t, std::uint32_t>>;
    auto brute_force = [&](bool cull, double margin) {
        PairSet pairs;
        for (std::size_t f = 0; f < facets.size(); ++f) {
            if (!lit[f]) continue;
            const Screen& r = facets[f].rect;
            const Vec3 n = r.normal();  // towards the eye
            const std::array<Vec3, 4> c = {r.pa, r.pb, r.corner_upper_right(), r.pc};
            const Vec3 inside = (r.pa + r.corner_upper_right()) / 2;
            std::array<Vec3, 4> side;
            for (int k = 0; k < 4; ++k) {
                side[k] = (c[k] - eye).cross(c[(k + 1) % 4] - eye);
                if (side[k].dot(inside - eye) < 0) side[k] = -side[k];
            }
            for (std::size_t t = 0; t < w.triangle_count(); ++t) {
                std::array<Vec3, 3> d;
                for (int k = 0; k < 3; ++k) d[k] = w.positions[w.indices[3 * t + std::size_t(k)]] - eye;
                bool outside = false;
                for (int k = 0; k < 4 && !outside; ++k)
                    outside = side[k].dot(d[0]) < 0 && side[k].dot(d[1]) < 0 && side[k].dot(d[2]) < 0;
                if (outside || (-n.dot(d[0]) < near_z && -n.dot(d[1]) < near_z && -n.dot(d[2]) < near_z)) continue;
                bool keep = true;
                if (cull && -n.dot(d[0]) > near_z && -n.dot(d[1]) > near_z && -n.dot(d[2]) > near_z) {
                    double lo_u = 1e300, hi_u = -1e300, lo_v = 1e300, hi_v = -1e300;
                    for (const Vec3& dk : d) {
                        const Vec3 q = eye + dk * (n.dot(r.pa - eye) / n.dot(dk)) - r.pa;  // on the facet plane
                        const double u = q.dot(r.pb - r.pa) / (r.pb - r.pa).squaredNorm() * facets[f].width;
                        const double v = q.dot(r.pc - r.pa) / (r.pc - r.pa).squaredNorm() * facets[f].height;
                        lo_u = std::min(lo_u, u), hi_u = std::max(hi_u, u), lo_v = std::min(lo_v, v), hi_v = std::max(hi_v, v);
                    }
                    keep = std::floor(hi_u + margin - 0.5) >= std::ceil(lo_u - margin - 0.5) &&
                           std::floor(hi_v + margin - 0.5) >= std::ceil(lo_v - margin - 0.5);
                }
                if (keep) pairs.insert({std::uint32_t(t), std::uint32_t(f)});
            }
        }
        return pairs;
    };
    for (bool cull : {false, true}) {
        const Bins bins = bin_triangles(w, facets, lit, eye, near_z, cull);
        PairSet got;
        for (std::size_t i = 0; i < bins.size(); ++i) got.insert({bins.triangle[i], bins.facet[i]});
        EXPECT_EQ(got.size(), bins.size()) << "a pair binned twice";
        const PairSet lower = brute_force(cull, 0.01 - 2e-3), upper = brute_force(cull, 0.01 + 2e-3);
        EXPECT_GT(lower.size(), 1000u);
        std::size_t missing = 0, extra = 0;
        for (const auto& p : lower) missing += !got.count(p);
        for (const auto& p : got) extra += !upper.count(p);
        EXPECT_EQ(missing, 0u) << "cull " << cull;
        EXPECT_EQ(extra, 0u) << "cull " << cull;
    }
}

// On a mesh much finer than the facet pixels, most triangles cover no pixel
// centre: the culling drops them, and the single pass still gives the pixels
// of one pass per facet.
TEST(Binning, SmallPrimitiveCullingIsExact) {
    auto& gl = test_util::gl_context();
    const Scene s = triangle_count_scene(60000, 0.1);
    const WorldScene w = flatten(s);
    const auto facets = make_preset("sphere120", 0.2, Vec3::Zero(), 16, "t", "p");
    const Vec3 eye(0.2, 0.25, 0.7);
    const auto lit = visible_facets(facets, eye, "t", "eye");
    const Bins culled = bin_triangles(w, facets, lit, eye, 0.01, true);
    const Bins all = bin_triangles(w, facets, lit, eye, 0.01, false);
    EXPECT_LT(double(culled.size()), 0.6 * double(all.size()));
    FacetRenderer renderer(gl, facets, w, 0.01, 10.0);
    renderer.render_multi_pass(eye, lit);
    const auto multi = renderer.read_facets(lit);
    renderer.render_single_pass(eye, lit, DepthCorrection::vertex);
    const auto single = renderer.read_facets(lit);
    renderer.set_cull_small_triangles(false);
    renderer.render_single_pass(eye, lit, DepthCorrection::vertex);
    const auto single_all = renderer.read_facets(lit);
    std::size_t n = 0;
    double agree = 0, agree_all = 0;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        if (!lit[f]) continue;
        agree += fraction_within(multi[f], single[f], 1) * double(multi[f].pixel_count());
        agree_all += fraction_within(single_all[f], single[f], 0) * double(multi[f].pixel_count());
        n += multi[f].pixel_count();
    }
    EXPECT_GE(agree / double(n), 0.999);
    EXPECT_GE(agree_all / double(n), 0.9999);
}

TEST(Quilt, TilesDoNotOverlapAndFit) {
    const auto facets = make_preset("sphere120", 0.3, Vec3::Zero(), 20, "t", "p");
    const QuiltLayout q = layout_quilts(facets, 128);
    EXPECT_GT(q.sizes.size(), 1u);
    for (std::size_t i = 0; i < q.tiles.size(); ++i) {
        const auto& a = q.tiles[i];
        EXPECT_LE(a.rect.x + a.rect.width, q.sizes[a.quilt].first);
        EXPECT_LE(a.rect.y + a.rect.height, q.sizes[a.quilt].second);
        for (std::size_t j = i + 1; j < q.tiles.size(); ++j) {
            const auto& b = q.tiles[j];
            if (a.quilt != b.quilt) continue;
            const bool apart = a.rect.x + a.rect.width <= b.rect.x || b.rect.x + b.rect.width <= a.rect.x ||
                               a.rect.y + a.rect.height <= b.rect.y || b.rect.y + b.rect.height <= a.rect.y;
            EXPECT_TRUE(apart) << i << " " << j;
        }
    }
}

class FacetGeneration : public ::testing::TestWithParam<std::string> {};

// The single pass (binning + homography pre-warp + depth correction) and one
// pass per facet give the same pixels, and both match the ray caster.
TEST_P(FacetGeneration, SinglePassMatchesMultiPassAndRayCaster) {
    auto& gl = test_util::gl_context();
    const std::string preset = GetParam();
    const Scene s = builtin_scene("depths", 0.12);
    const WorldScene w = flatten(s, 0.3);
    const int pixels = preset == "cube" ? 64 : preset == "dodecahedron" ? 40 : 24;
    const auto facets = make_preset(preset, preset == "cube" ? 0.3 : 0.2, Vec3::Zero(), pixels, "t", "p");
    const Vec3 eye(0.25, 0.3, 0.8);
    const auto lit = visible_facets(facets, eye, "t", "eye");
    FacetRenderer renderer(gl, facets, w, 0.01, 10.0);
    renderer.render_multi_pass(eye, lit);
    const auto multi = renderer.read_facets(lit);
    const FrameTiming t = renderer.render_single_pass(eye, lit);
    const auto single = renderer.read_facets(lit);
    EXPECT_EQ(t.passes, 1u);
    renderer.render_single_pass(eye, lit, DepthCorrection::vertex);
    const auto single_vertex_depth = renderer.read_facets(lit);
    const RayCaster rc(w);
    std::size_t pixels_total = 0;
    double agree = 0, min_psnr = 1e9;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        if (!lit[f]) continue;
        const double frac = fraction_within(multi[f], single[f], 1);
        EXPECT_GE(fraction_within(multi[f], single_vertex_depth[f], 1), 0.999) << preset << " facet " << f;
        agree += frac * double(multi[f].pixel_count());
        pixels_total += multi[f].pixel_count();
        Image truth = rc.render_screen(facets[f].rect, facets[f].width, facets[f].height, eye, 0.01);
        for (int y = 0; y < truth.height(); ++y)
            for (int x = 0; x < truth.width(); ++x)
                if (!facets[f].pixel_inside(x, y))
                    for (int c = 0; c < 3; ++c) truth.at(x, y, c) = 0;
        const double p = psnr(truth, single[f], 1.0);
        min_psnr = std::min(min_psnr, p);
        EXPECT_GT(p, 28.0) << preset << " facet " << f;
    }
    std::printf("%s: %.5f of pixels within 1 code, min facet PSNR vs ray caster %.2f dB\n", preset.c_str(),
                agree / double(pixels_total), min_psnr);
    EXPECT_GE(agree / double(pixels_total), 0.999) << preset;
}

INSTANTIATE_TEST_SUITE_P(Presets, FacetGeneration, ::testing::Values("cube", "dodecahedron", "sphere120"));

// The single pass selects each facet's tile by viewport arrays (more lit
// facets than viewports: several blocks of draws) or, on drivers without a
// viewport index from the vertex stage, maps into the tile itself and cuts with
// clip distances; both give the pixels of one pass per facet.
TEST(SinglePass, ViewportArraysAndClipDistancesGiveTheSamePixels) {
    auto& gl = test_util::gl_context();
    const Scene s = builtin_scene("depths", 0.12);
    const WorldScene w = flatten(s, 0.3);
    const auto facets = make_preset("sphere120", 0.2, Vec3::Zero(), 24, "t", "p");
    const Vec3 eye(0.25, 0.3, 0.8);
    const auto lit = visible_facets(facets, eye, "t", "eye");
    int lit_count = 0;
    for (bool b : lit) lit_count += b;
    ASSERT_GT(lit_count, 16);  // more than one block of viewports
    FacetRenderer renderer(gl, facets, w, 0.01, 10.0);
    if (!renderer.viewport_arrays_available()) GTEST_SKIP() << "no GL_ARB_shader_viewport_layer_array";
    renderer.render_multi_pass(eye, lit);
    const auto multi = renderer.read_facets(lit);
    for (const auto depth : {DepthCorrection::fragment, DepthCorrection::vertex}) {
        renderer.set_viewport_arrays(true);
        renderer.render_single_pass(eye, lit, depth);
        const auto viewports = renderer.read_facets(lit);
        renderer.set_viewport_arrays(false);
        renderer.render_single_pass(eye, lit, depth);
        const auto clip = renderer.read_facets(lit);
        std::size_t n = 0;
        double agree_multi = 0, agree_clip = 0;
        for (std::size_t f = 0; f < facets.size(); ++f) {
            if (!lit[f]) continue;
            agree_multi += fraction_within(multi[f], viewports[f], 1) * double(multi[f].pixel_count());
            agree_clip += fraction_within(clip[f], viewports[f], 1) * double(multi[f].pixel_count());
            n += multi[f].pixel_count();
        }
        EXPECT_GE(agree_multi / double(n), 0.999);
        EXPECT_GE(agree_clip / double(n), 0.999);
    }
}

// The seam measure can fail: facet images rendered through pixel grids moved by
// a known sub-pixel amount give a seam error near that amount, and the ground
// truth against itself gives zero.
TEST(SeamMeasure, ShiftedFacetImagesGiveTheShift) {
    const Scene s = builtin_scene("depths", 0.12);
    const WorldScene w = flatten(s, 0.0);
    const RayCaster rc(w);
    const auto facets = make_preset("cube", 0.3, Vec3::Zero(), 128, "t", "p");
    const Vec3 eye(0.25, 0.3, 0.8);
    const auto lit = visible_facets(facets, eye, "t", "eye");
    const auto truth = ray_cast_facets(rc, facets, lit, eye, 0.01);
    const auto depth = ray_cast_facet_depths(rc, facets, lit, eye, 0.01);
    const FacetErrors same = compare_facets(facets, lit, truth, truth, 6, &depth);
    EXPECT_GT(same.seam_windows, 10);
    EXPECT_LT(same.seam_max_px, 1e-3);
    for (const double shift : {0.25, 0.5}) {
        // Every pixel grid moved by `shift` px along its rows: facet pixel x shows what x + shift shows.
        auto moved = facets;
        for (auto& f : moved) {
            const Vec3 step = (f.rect.pb - f.rect.pa) * (shift / f.width);
            f.rect.pa += step;
            f.rect.pb += step;
            f.rect.pc += step;
            f.full_rectangle = true;  // masked below with the facet's own mask
        }
        auto shifted = ray_cast_facets(rc, moved, lit, eye, 0.01);
        for (std::size_t f = 0; f < facets.size(); ++f)
            for (int y = 0; y < facets[f].height; ++y)
                for (int x = 0; x < facets[f].width; ++x)
                    if (!facets[f].pixel_inside(x, y))
                        for (int c = 0; c < 3; ++c) shifted[f].at(x, y, c) = 0;
        const FacetErrors e = compare_facets(facets, lit, shifted, truth, 6, &depth);
        std::printf("shift %.2f px: seam rms %.3f max %.3f p95 %.3f over %d windows (%d at depth jumps)\n", shift,
                    e.seam_rms_px, e.seam_max_px, e.seam_p95_px, e.seam_windows, e.seam_windows_at_discontinuities);
        EXPECT_GT(e.seam_windows, 10) << shift;
        EXPECT_NEAR(e.seam_rms_px, shift, 0.1 + 0.2 * shift) << shift;
        EXPECT_GT(e.seam_max_px, 0.8 * shift) << shift;
    }
}

TEST(SeamMeasure, DepthDiscontinuitiesMarkBothSidesOfAJumpOnly) {
    Image depth(6, 4, 1, 0.0f);
    for (int y = 0; y < 4; ++y)
        for (int x = 0; x < 6; ++x) depth.at(x, y, 0) = x < 3 ? 1.0f + 0.01f * float(x) : 1.5f;  // a ramp, then a step
    depth.at(5, 3, 0) = 0.0f;                                                                   // a miss
    const Image m = depth_discontinuities(depth);
    for (int y = 0; y < 4; ++y) {
        EXPECT_EQ(m.at(0, y, 0), 0.0f);
        EXPECT_EQ(m.at(1, y, 0), 0.0f);
        EXPECT_EQ(m.at(2, y, 0), 1.0f);
        EXPECT_EQ(m.at(3, y, 0), 1.0f);
    }
    EXPECT_EQ(m.at(4, 0, 0), 0.0f);
    EXPECT_EQ(m.at(4, 3, 0), 1.0f);  // beside the miss
    EXPECT_EQ(m.at(5, 2, 0), 1.0f);  // above the miss
    EXPECT_EQ(m.at(5, 3, 0), 1.0f);
}

// On small facets (sphere1024, 16 px), the generated pixels are the ray
// caster's away from silhouettes: the facet images differ only at pixels
// beside a depth discontinuity, and the seam error there is sub-pixel.
TEST(SeamMeasure, Sphere1024GenerationMatchesTheRayCasterAwayFromSilhouettes) {
    auto& gl = test_util::gl_context();
    const Scene s = builtin_scene("depths", 0.12);
    const WorldScene w = flatten(s, 0.0);
    const auto facets = make_preset("sphere1024", 0.15, Vec3::Zero(), 16, "t", "p");
    const Vec3 eye(0.0, 0.1, 0.6);
    const auto lit = visible_facets(facets, eye, "t", "eye");
    FacetRenderer renderer(gl, facets, w, 0.01, 100.0);
    renderer.render_single_pass(eye, lit);
    const auto single = renderer.read_facets(lit);
    const RayCaster rc(w);
    const auto truth = ray_cast_facets(rc, facets, lit, eye, 0.01);
    const auto depth = ray_cast_facet_depths(rc, facets, lit, eye, 0.01);
    std::size_t smooth = 0, smooth_ok = 0, at_jumps = 0;
    for (std::size_t f = 0; f < facets.size(); ++f) {
        if (!lit[f]) continue;
        const Image jumps = depth_discontinuities(depth[f]);
        for (int y = 0; y < facets[f].height; ++y)
            for (int x = 0; x < facets[f].width; ++x) {
                if (!facets[f].pixel_inside(x, y)) continue;
                if (jumps.at(x, y, 0) > 0) {
                    ++at_jumps;
                    continue;
                }
                bool ok = true;
                for (int c = 0; c < 3; ++c) {
                    const long a = std::lround(linear_to_srgb(std::clamp(single[f].at(x, y, c), 0.0f, 1.0f)) * 255);
                    const long b = std::lround(linear_to_srgb(std::clamp(truth[f].at(x, y, c), 0.0f, 1.0f)) * 255);
                    ok = ok && std::abs(a - b) <= 1;
                }
                ++smooth;
                smooth_ok += ok;
            }
    }
    std::printf("sphere1024/16 px: %.5f of %zu pixels away from depth jumps within 1 code; %zu pixels at jumps\n",
                double(smooth_ok) / double(smooth), smooth, at_jumps);
    EXPECT_GT(at_jumps, 0u);
    EXPECT_GE(double(smooth_ok) / double(smooth), 0.999);
    const FacetErrors e = compare_facets(facets, lit, single, truth, 6, &depth);
    EXPECT_GT(e.seam_windows, 100);
    EXPECT_GT(e.seam_windows_at_discontinuities, 0);
    EXPECT_LT(e.seam_max_px, 0.5);
}
