// The glare illusion: the eye's PSF against diffraction theory (energy,
// symmetry, the Airy core, wavelength scaling), tone mapping unchanged when
// glare is off, and glare added only around highlights above the peak.
#include <gtest/gtest.h>

#include <cmath>

#include "core/config.h"
#include "displays/hdr/family.h"
#include "displays/perceptual/family.h"
#include "tonemap/glare.h"
#include "tonemap/tonemap.h"

using namespace compdisp;
using namespace compdisp::perceptual;

namespace {

double sum(const std::vector<float>& v) {
    double s = 0;
    for (float x : v) s += x;
    return s;
}

// Energy of channel c within `radius` pixels of the centre.
double encircled(const tonemap::GlarePsf& psf, int c, double radius) {
    double e = 0;
    for (int dy = -psf.radius; dy <= psf.radius; ++dy)
        for (int dx = -psf.radius; dx <= psf.radius; ++dx)
            if (std::hypot(dx, dy) <= radius) e += psf.at(c, dx, dy);
    return e;
}

double second_moment(const tonemap::GlarePsf& psf, int c) {
    double m = 0;
    for (int dy = -psf.radius; dy <= psf.radius; ++dy)
        for (int dx = -psf.radius; dx <= psf.radius; ++dx) m += psf.at(c, dx, dy) * (dx * dx + dy * dy);
    return m;
}

// A dim room (20 cd/m²) with one 10 000 cd/m² disc of radius 4 at (48, 32).
Image highlight_scene(bool with_highlight) {
    Image s(96, 64, 3, 20.0f);
    if (with_highlight)
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 96; ++x)
                if (std::hypot(x - 48, y - 32) <= 4)
                    for (int c = 0; c < 3; ++c) s.at(x, y, c) = 10000.0f;
    s.set_nits_per_unit(1.0f);
    return s;
}

Family::Params glare_job() {
    Family::Params p = Family::parse(Config::parse(glare_description(96, 64), "glare.json").root());
    p.glare.grid = 128;
    return p;
}

}  // namespace

TEST(Glare, PsfIsNormalizedAndPointSymmetric) {
    tonemap::GlareParams g;
    g.grid = 128;
    const tonemap::GlarePsf psf = tonemap::eye_psf(g, 60.0);
    ASSERT_GT(psf.radius, 5);
    for (int c = 0; c < 3; ++c) {
        EXPECT_NEAR(sum(psf.rgb[std::size_t(c)]), 1.0, 1e-5);
        // |F{A}|² of a real aperture is centro-symmetric.
        for (int dy = -psf.radius; dy <= psf.radius; dy += 3)
            for (int dx = -psf.radius; dx <= psf.radius; dx += 3)
                EXPECT_NEAR(psf.at(c, dx, dy), psf.at(c, -dx, -dy), 1e-6 + 1e-3 * psf.at(c, dx, dy));
    }
}

// A clear pupil of diameter D is an Airy pattern: 83.8 % of the energy lies
// within the first dark ring, 1.22 lambda / D; the scattering structures
// (fibres, particles) move energy out of the core into the corona; longer
// wavelengths spread further (red wider than blue).
TEST(Glare, ClearPupilIsTheAiryPatternAndParticlesScatter) {
    tonemap::GlareParams clear;
    clear.grid = 128, clear.fibres = 0, clear.particles = 0;
    const double ppd = 1500.0;  // the Airy disc over many pixels
    const tonemap::GlarePsf psf = tonemap::eye_psf(clear, ppd);
    const double airy_px = 1.22 * 550e-9 / (clear.pupil_mm * 1e-3) * 180.0 / 3.14159265358979 * ppd;
    ASSERT_GT(airy_px, 8.0);
    EXPECT_NEAR(encircled(psf, 1, airy_px), 0.838, 0.05);
    EXPECT_GT(second_moment(psf, 0), second_moment(psf, 2));

    tonemap::GlareParams eye = clear;
    eye.fibres = 48, eye.particles = 400;
    const tonemap::GlarePsf scattered = tonemap::eye_psf(eye, ppd);
    EXPECT_GT(1.0 - encircled(scattered, 1, 5 * airy_px), 1.0 - encircled(psf, 1, 5 * airy_px));
}

TEST(Glare, OffLeavesToneMappingUnchanged) {
    const Image scene = highlight_scene(true);
    const tonemap::TonemapDisplay display = tonemap::preset_display("lcd");
    tonemap::OperatorParams plain;
    plain.op = tonemap::Operator::reinhard;
    const Config cfg = Config::parse(R"({"name": "reinhard", "glare": {"enabled": false, "strength": 3}})", "op.json");
    const tonemap::OperatorParams off = tonemap::parse_operator(cfg.root());
    EXPECT_FALSE(off.glare.enabled);
    EXPECT_EQ(off.label(), plain.label());
    EXPECT_FALSE(tonemap::to_json(off).contains("glare"));
    const auto a = tonemap::tonemap(scene, plain, display), b = tonemap::tonemap(scene, off, display);
    EXPECT_TRUE(a.codes == b.codes);
    tonemap::OperatorParams on = plain;
    on.glare.enabled = true;
    on.glare.grid = 128;
    EXPECT_EQ(on.label(), "reinhard (global) + glare");
    EXPECT_FALSE(tonemap::tonemap(scene, on, display).codes == a.codes);
    // No pixel above the peak: glare on changes nothing.
    const Image dim = highlight_scene(false);
    EXPECT_TRUE(tonemap::tonemap(dim, on, display).codes == tonemap::tonemap(dim, plain, display).codes);
}

// The painted glare: never darker, brighter near the highlight, falling off
// with distance, nothing beyond the PSF; the measures see a brightness gain
// and a surround cost only with glare.
TEST(Glare, AddsLightAroundTheHighlightOnly) {
    const Family::Params p = glare_job();
    Family::Params base = p;
    base.glare_variant = GlareVariant::tonemapped;
    const Family::Content c{Image(), highlight_scene(true), "disc"};
    const Family::Perceived q = Family::simulate(Family::generate(c, p), p);
    const Image& with = q.appearance;
    const Image& without = q.plain_appearance;
    auto ring_gain = [&](double r0, double r1) {
        double s = 0;
        int n = 0;
        for (int y = 0; y < 64; ++y)
            for (int x = 0; x < 96; ++x) {
                const double d = std::hypot(x - 48, y - 32);
                if (d >= r0 && d < r1) s += with.at(x, y, 1) - without.at(x, y, 1), ++n;
            }
        return s / n;
    };
    for (std::size_t i = 0; i < with.value_count(); ++i) EXPECT_GE(with.data()[i], without.data()[i] - 1e-4f);
    const double near = ring_gain(5, 7), mid = ring_gain(10, 14), far = ring_gain(20, 26);
    EXPECT_GT(near, mid);
    EXPECT_GT(mid, far);
    EXPECT_GT(near, 1.0);  // cd/m², against a 20 cd/m² surround
    const Metrics mg = Family::evaluate(q, c, p, EvalMode::fast);
    const Metrics mb = Family::evaluate(Family::simulate(Family::generate(c, base), base), c, base, EvalMode::fast);
    EXPECT_GT(mg["brightness_gain"].get<double>(), 0.05);
    EXPECT_GT(mg["surround_pu21_change"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(mb["brightness_gain"].get<double>(), 0.0);
    EXPECT_DOUBLE_EQ(mb["surround_pu21_change"].get<double>(), 0.0);
    EXPECT_EQ(mg["highlight_pixels"].get<double>(), mb["highlight_pixels"].get<double>());
}

// The hdr family's content mapping takes the same option: with glare the
// mapped sunlit scene gains light around its highlights, never loses any;
// without it (the default) the mapping is the operator alone.
TEST(Glare, HdrContentMappingTakesTheOption) {
    auto job = [](const std::string& op) {
        const std::string text = R"({"type": "hdr", "lcd": {"width": 160, "height": 96, "bits": 8, "leakage": 0.005},
            "backlight": {"peak_nits": 1500, "layout": {"grid": "hex", "columns": 10, "rows": 6}},
            "content_mapping": {"operator": )" + op + "}}";
        return hdr::Family::parse(Config::parse(text, "hdr.json").root());
    };
    const auto plain = hdr::Family::load(ContentRequest{}, job(R"({"name": "reinhard"})"));
    const auto off = hdr::Family::load(ContentRequest{}, job(R"({"name": "reinhard", "glare": {"enabled": false}})"));
    const auto on = hdr::Family::load(ContentRequest{}, job(R"({"name": "reinhard", "glare": {"enabled": true, "grid": 128}})"));
    ASSERT_TRUE(plain.mapping["applied"].get<bool>());
    const Image &a = plain.frame(0), &b = off.frame(0), &c = on.frame(0);
    ASSERT_TRUE(a.same_shape(c));
    std::size_t brighter = 0;
    for (std::size_t i = 0; i < a.value_count(); ++i) {
        EXPECT_EQ(a.data()[i], b.data()[i]);
        EXPECT_GE(c.data()[i], a.data()[i] - 1e-3f);
        brighter += c.data()[i] > a.data()[i] + 1.0f;
    }
    EXPECT_GT(brighter, 0u);
}
