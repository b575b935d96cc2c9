// The filmic stages one by one, against hand computations, published bounds
// and conservation laws.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <numeric>

#include "core/error.h"
#include "displays/filmic/cube_lut.h"
#include "displays/filmic/dof.h"
#include "displays/filmic/flare.h"
#include "displays/filmic/grade.h"
#include "displays/filmic/lens.h"
#include "displays/filmic/math.h"
#include "displays/filmic/pipeline.h"

using namespace compdisp;
using namespace compdisp::filmic;

namespace {

double total(const Image& img) {
    double s = 0;
    for (float v : img.values()) s += v;
    return s;
}

// A deterministic textured RGB image in [0.05, 1.05].
Image texture(int w, int h) {
    Image img(w, h, 3);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 0.05f + float(unit_from_hash(mix64(std::uint64_t(x * 7919 + y * 104729 + c))));
    return img;
}

Image constant_depth(int w, int h, float z) { return Image(w, h, 1, z); }

}  // namespace

TEST(FilmicMath, ErfWithinAbramowitzStegunBound) {
    double worst = 0;
    for (double x = -6.0; x <= 6.0; x += 1e-3) worst = std::max(worst, std::fabs(erf_as(x) - std::erf(x)));
    EXPECT_LE(worst, 1.5e-7);
    EXPECT_GT(worst, 1e-9);  // an approximation, not std::erf in disguise
    EXPECT_NEAR(erf_as(0.0), 0.0, 1.5e-7);  // A&S's coefficients sum to 0.999999999
    EXPECT_DOUBLE_EQ(erf_as(-0.7), -erf_as(0.7));  // odd, without a branch
}

TEST(FilmicMath, GaussianIntegralSumsToOne) {
    double s = 0;
    for (int i = -20; i <= 20; ++i) s += gaussian_integral(i - 0.5, i + 0.5, 2.0);
    EXPECT_NEAR(s, 1.0, 1e-6);
    EXPECT_NEAR(gaussian_integral(-1.0, 1.0, 1.0), 0.682689492, 2e-7);  // the 1-sigma mass
}

TEST(FilmicMath, HalfPrecisionStorage) {
    EXPECT_EQ(to_half_precision(1.0f), 1.0f);
    EXPECT_EQ(to_half_precision(1.0002f), 1.0f);        // below half an ulp (2^-11) of 1
    EXPECT_EQ(to_half_precision(1.0009765625f), 1.0009765625f);  // exactly 1 + 2^-10
    EXPECT_EQ(to_half_precision(1e6f), 65504.0f);       // clamped, not inf
    EXPECT_NEAR(to_half_precision(0.1f), 0.1f, 0.1f * 1e-3f);
    // Ties go to even, in normals and in subnormals (steps 2^-10 at 1, 2^-24 below 2^-14).
    EXPECT_EQ(to_half_precision(1.0f + 0x1p-11f), 1.0f);
    EXPECT_EQ(to_half_precision(1.0f + 3 * 0x1p-11f), 1.0f + 0x1p-9f);
    EXPECT_EQ(to_half_precision(0x1p-25f), 0.0f);
    EXPECT_EQ(to_half_precision(3 * 0x1p-25f), 0x1p-23f);
    EXPECT_EQ(to_half_precision(-2.5f), -2.5f);
    EXPECT_TRUE(std::isnan(to_half_precision(std::nanf(""))));
}

#if defined(__FLT16_MAX__)  // the compiler's own binary16 (gcc on x86-64), as the reference
TEST(FilmicMath, HalfPrecisionIsTheCompilersBinary16) {
    std::uint32_t state = 12345;
    for (int i = 0; i < 2000000; ++i) {
        state = state * 1664525u + 1013904223u;  // every bit pattern: normals, subnormals, both signs
        float f;
        std::memcpy(&f, &state, sizeof f);
        if (std::isnan(f)) continue;
        const float ref = float(_Float16(std::clamp(f, -kHalfMax, kHalfMax)));
        ASSERT_EQ(std::memcmp(&ref, &(const float&)to_half_precision(f), sizeof f), 0) << std::hexfloat << f;
    }
}
#endif

TEST(FilmicLens, CircleOfConfusionAgainstHandComputation) {
    const CameraParams cam{50.0, 2.0, 2.0, 36.0};
    // A = 25 mm; c = A f |z − zf| / (z (zf − f)) = 25·50·2000 / (4000·1950) mm.
    EXPECT_NEAR(coc_diameter_mm(cam, 4.0), 25.0 * 50.0 * 2000.0 / (4000.0 * 1950.0), 1e-12);
    EXPECT_NEAR(coc_radius_px(cam, 4.0, 1000), 0.5 * 0.32051282051 / 36.0 * 1000.0, 1e-8);
    EXPECT_LT(coc_radius_px(cam, 1.0, 1000), 0.0);  // the near field is negative
    EXPECT_EQ(coc_diameter_mm(cam, 2.0), 0.0);
    EXPECT_NEAR(coc_diameter_mm(cam, 1e12), 25.0 * 50.0 / 1950.0, 1e-6);  // A f / (zf − f) at infinity
    EXPECT_NEAR(image_distance_mm(cam), 50.0 * 2000.0 / 1950.0, 1e-12);
}

TEST(FilmicLens, AperturePatternCoversThePolygonEvenly) {
    for (int blades : {0, 5, 6, 9}) {
        const auto s = aperture_samples(64, blades, 10.0);
        double area = 0;
        for (const auto& p : s) {
            area += p.area;
            EXPECT_LE(p.rho, 1.0f);
            // Every point lies inside the polygon of its gauge: |p| = rho · boundary(angle).
            const double r = std::hypot(p.x, p.y);
            if (r > 0) {
                EXPECT_NEAR(r, p.rho * aperture_boundary(std::atan2(p.y, p.x), blades, 10.0 * M_PI / 180.0), 1e-5);
            }
        }
        EXPECT_NEAR(area, 1.0, 1e-5);
        EXPECT_EQ(s[0].x, 0.0f);
    }
    // A hexagon's boundary: 1 at a vertex, cos 30° mid-edge.
    EXPECT_NEAR(aperture_boundary(0.0, 6, 0.0), 1.0, 1e-12);
    EXPECT_NEAR(aperture_boundary(M_PI / 6, 6, 0.0), std::cos(M_PI / 6), 1e-12);
}

TEST(FilmicDof, InFocusPlaneIsIdentity) {
    const Image img = texture(48, 32);
    const CameraParams cam{50.0, 1.4, 3.0, 36.0};
    DofParams dof;
    for (DofMethod m : {DofMethod::gather, DofMethod::gaussian}) {
        dof.method = m;
        const Image out = depth_of_field(img, constant_depth(48, 32, 3.0f), cam, dof);
        for (std::size_t i = 0; i < img.value_count(); ++i) ASSERT_NEAR(out.data()[i], img.data()[i], 4e-6) << i;  // float rounding of the weight sums only
    }
}

TEST(FilmicDof, UniformBlurConservesEnergy) {
    // A bright spot on black, far behind the focal plane: a pure aperture convolution.
    Image img(96, 96, 3, 0.0f);
    for (int y = 44; y < 52; ++y)
        for (int x = 44; x < 52; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 10.0f;
    const CameraParams cam{50.0, 1.0, 2.0, 9.6};  // a small sensor: a CoC of several pixels
    DofParams dof;
    const Image depth = constant_depth(96, 96, 20.0f);
    const double r = coc_radius_px(cam, 20.0, 96);
    ASSERT_GT(r, 4.0);
    for (DofMethod m : {DofMethod::gather, DofMethod::gaussian}) {
        dof.method = m;
        const Image out = depth_of_field(img, depth, cam, dof);
        EXPECT_NEAR(total(out) / total(img), 1.0, 2e-3) << dof_method_name(m);
        EXPECT_LT(out.at(48, 48, 0), 8.0f);   // it did spread (64 px over a disk of about 105)
        EXPECT_GT(out.at(48 + int(r) - 2, 48, 0), 0.0f);
    }
}

TEST(FilmicDof, RejectionKeepsSharpForegroundOutOfTheBlurredBackground) {
    // An in-focus bright square (1 m) in front of a textured background at 30 m.
    const int w = 96, h = 64;
    Image img = texture(w, h), depth = constant_depth(w, h, 30.0f);
    for (int y = 20; y < 44; ++y)
        for (int x = 36; x < 60; ++x) {
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 50.0f;
            depth.at(x, y, 0) = 1.0f;
        }
    const CameraParams cam{50.0, 1.4, 1.0, 9.6};  // background CoC radius about 9 px
    DofParams dof;
    dof.method = DofMethod::gather;
    const Image gather = depth_of_field(img, depth, cam, dof);
    dof.method = DofMethod::gaussian;
    const Image gauss = depth_of_field(img, depth, cam, dof);
    // Two pixels left of the square: the background there must not show the sharp square.
    EXPECT_LT(gather.at(33, 32, 0), 2.0f);
    EXPECT_GT(gauss.at(33, 32, 0), 5.0f);  // the naive blur bleeds it (the halo the rejection removes)
    // Inside the square, both keep it sharp (the gather's full path: the tile holds blurred pixels too).
    EXPECT_NEAR(gather.at(48, 32, 0), 50.0f, 1e-3f);
    EXPECT_NEAR(gauss.at(48, 32, 0), 50.0f, 1e-3f);
}

TEST(FilmicDof, NearFieldSpreadsOverTheFocusedBackground) {
    // A blurred bright foreground (0.8 m) over an in-focus dark background (3 m).
    const int w = 96, h = 64;
    Image img(w, h, 3, 0.1f), depth = constant_depth(w, h, 3.0f);
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < 40; ++x) {
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 5.0f;
            depth.at(x, y, 0) = 0.8f;
        }
    const CameraParams cam{50.0, 1.4, 3.0, 18.0};
    DofParams dof;
    const Image gather = depth_of_field(img, depth, cam, dof);
    dof.method = DofMethod::gaussian;
    const Image gauss = depth_of_field(img, depth, cam, dof);
    // 1.5 px into the background (CoC radius 4.4 px) the foreground's blur covers it partly.
    ASSERT_NEAR(coc_radius_px(cam, 0.8, w), -4.44, 0.01);
    EXPECT_GT(gather.at(41, 32, 0), 0.8f);
    EXPECT_NEAR(gauss.at(41, 32, 0), 0.1f, 1e-4f);  // the naive blur leaves a hard silhouette
}

TEST(FilmicFlare, SoftKneeBrightPass) {
    Image img(3, 1, 3);
    const float v[3] = {0.2f, 1.0f, 4.0f};
    for (int x = 0; x < 3; ++x)
        for (int c = 0; c < 3; ++c) img.at(x, 0, c) = v[x];
    const Image b = bright_pass(img, 1.0, 0.5);
    EXPECT_EQ(b.at(0, 0, 0), 0.0f);                              // below the knee
    EXPECT_NEAR(b.at(1, 0, 0), 1.0f * (0.5f * 0.5f / 2.0f), 1e-6f);  // at the threshold: k²/(4k) = k/4, times c/m
    EXPECT_NEAR(b.at(2, 0, 0), 3.0f, 1e-6f);                     // above the knee: m − T
}

TEST(FilmicFlare, BloomAndTheWholeFlareConserveEnergy) {
    Image img(128, 96, 3, 0.05f);
    for (int y = 44; y < 50; ++y)
        for (int x = 60; x < 66; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 200.0f;
    const Image bright = bright_pass(img, 1.0, 0.5);
    EXPECT_NEAR(total(bloom(bright, 5)) / total(bright), 1.0, 0.01);
    FlareParams p;
    p.bloom = 0.3;
    p.streaks = 0.2;
    p.ghosts = 0.1;
    p.halo = 0.05;
    Image out = img;
    lens_flare(out, p, nullptr);
    EXPECT_NEAR(total(out) / total(img), 1.0, 0.02);
    EXPECT_GT(out.at(64, 20, 0), img.at(64, 20, 0));  // light did move away from the highlight
    // Without energy conservation the flare adds light.
    p.energy_conserving = false;
    Image added = img;
    lens_flare(added, p, nullptr);
    EXPECT_GT(total(added) / total(img), 1.1);
}

TEST(FilmicFlare, KawaseStreakRunsOneWayWithPowerWeights) {
    Image impulse(64, 8, 3, 0.0f);
    for (int c = 0; c < 3; ++c) impulse.at(32, 4, c) = 1.0f;
    // One direction (+x), one pass: taps at s = 0..3, weights a^s normalised.
    const Image s = kawase_streaks(impulse, 1, 0.0, 1, 0.5);
    const double norm = 1 + 0.5 + 0.25 + 0.125;
    EXPECT_NEAR(s.at(32, 4, 0), 1.0 / norm, 1e-6);
    EXPECT_NEAR(s.at(31, 4, 0), 0.5 / norm, 1e-6);    // x + 1 reaches the impulse: weight a^1
    EXPECT_NEAR(s.at(29, 4, 0), 0.125 / norm, 1e-6);  // x + 3: a^3
    EXPECT_NEAR(s.at(35, 4, 0), 0.0, 1e-9);
    // Pass 2 steps b = 4 texels with weights a^(4s).
    const Image s2 = kawase_streaks(impulse, 1, 0.0, 2, 0.5);
    EXPECT_GT(s2.at(20, 4, 0), 0.0f);   // reaches 12 + 3 texels
    EXPECT_NEAR(total(s2), 3.0, 1e-5);  // normalised passes keep the energy
}

TEST(FilmicGrade, WhiteBalanceIdentityAndNeutralisation) {
    const auto id = white_balance_matrix(6504.0, 0.0);
    for (int i = 0; i < 9; ++i) EXPECT_NEAR(id[std::size_t(i)], i % 4 == 0 ? 1.0 : 0.0, 1e-6);  // core's matrices have 7 digits
    // A 3200 K white, in linear Rec. 709, becomes neutral.
    const auto xy = white_point_xy(3200.0);
    const double X = xy[0] / xy[1], Z = (1 - xy[0] - xy[1]) / xy[1];
    const double r = 3.2404542 * X - 1.5371385 - 0.4985314 * Z, g = -0.9692660 * X + 1.8760108 + 0.0415560 * Z,
                 b = 0.0556434 * X - 0.2040259 + 1.0572252 * Z;
    const auto m = white_balance_matrix(3200.0, 0.0);
    const double R = m[0] * r + m[1] * g + m[2] * b, G = m[3] * r + m[4] * g + m[5] * b, B = m[6] * r + m[7] * g + m[8] * b;
    EXPECT_NEAR(R / G, 1.0, 2e-3);
    EXPECT_NEAR(B / G, 1.0, 2e-3);
    EXPECT_GT(r, b);  // it was warm
}

TEST(FilmicGrade, CubeLutIdentityRoundTripAndErrors) {
    const CubeLut id = CubeLut::identity(17);
    const CubeLut back = parse_cube(format_cube(id), "identity.cube");
    EXPECT_EQ(back.size, 17);
    for (float r : {0.0f, 0.13f, 0.5f, 0.77f, 1.0f}) {
        const auto o = back.apply({r, 1 - r, 0.3f});
        EXPECT_NEAR(o[0], r, 1e-6f);
        EXPECT_NEAR(o[1], 1 - r, 1e-6f);
        EXPECT_NEAR(o[2], 0.3f, 1e-6f);
    }
    // A LUT that swaps red and blue, trilinear between the lattice points.
    CubeLut swap = CubeLut::identity(2);
    for (std::size_t i = 0; i < swap.table.size(); i += 3) std::swap(swap.table[i], swap.table[i + 2]);
    const auto o = swap.apply({0.25f, 0.5f, 0.75f});
    EXPECT_NEAR(o[0], 0.75f, 1e-6f);
    EXPECT_NEAR(o[2], 0.25f, 1e-6f);
    auto message = [](const std::string& text) {
        try {
            parse_cube(text, "bad.cube");
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_EQ(message("LUT_3D_SIZE 2\n0 0 0\n1 0 x\n"), "bad.cube: line 3: bad triple; allowed: three finite numbers; found: \"1 0 x\"");
    EXPECT_NE(message("LUT_3D_SIZE 2\n0 0 0\n").find("table ends early"), std::string::npos);
    EXPECT_NE(message("0 0 0\n").find("table before its size"), std::string::npos);
    EXPECT_NE(message("LUT_1D_SIZE 4\n").find("1D LUTs are not supported"), std::string::npos);
    EXPECT_NE(message("TITLE \"x\"\n").find("not a 3D .cube LUT"), std::string::npos);
}

TEST(FilmicGrain, ZeroMeanUnitVarianceSeededAndPerFrame) {
    GrainParams g;
    g.size_px = 1.0;
    const Image a = grain_field(256, 256, g);
    double mean = 0, var = 0;
    for (float v : a.values()) mean += v;
    mean /= double(a.value_count());
    for (float v : a.values()) var += (v - mean) * (v - mean);
    var /= double(a.value_count());
    EXPECT_NEAR(mean, 0.0, 0.01);
    EXPECT_NEAR(var, 1.0, 0.03);
    const Image again = grain_field(256, 256, g);
    EXPECT_TRUE(std::equal(a.values().begin(), a.values().end(), again.values().begin()));
    g.frame = 1;
    const Image next = grain_field(256, 256, g);
    double corr = 0;
    for (std::size_t i = 0; i < a.value_count(); ++i) corr += a.data()[i] * next.data()[i];
    EXPECT_LT(std::fabs(corr / double(a.value_count())), 0.02);  // a new frame, new grain
    // Larger grain: neighbours correlate.
    g.size_px = 4.0;
    const Image big = grain_field(256, 256, g);
    double nc = 0;
    for (int y = 0; y < 256; ++y)
        for (int x = 0; x + 1 < 256; ++x) nc += big.at(x, y, 0) * big.at(x + 1, y, 0);
    EXPECT_GT(nc / (256.0 * 255.0), 0.5);
}

TEST(FilmicGrain, LuminanceDependentAmplitude) {
    GrainParams g;
    g.intensity = 0.1;
    Image img(64, 64, 3, 0.0f);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = y < 32 ? 0.0f : 0.2f;
    film_grain(img, g, "srgb");
    double black = 0, mid = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 64; ++x) (y < 32 ? black : mid) += std::fabs(img.at(x, y, 1) - (y < 32 ? 0.0f : 0.2f));
    EXPECT_EQ(black, 0.0);  // no grain in black
    EXPECT_GT(mid, 0.0);
}

TEST(FilmicPipeline, NoneLookEncodesOnlyAndHalfBuffersRound) {
    FilmicParams p = look_preset("none");
    Image img(8, 4, 3, 0.5f);
    img.at(1, 1, 0) = 2.0f;
    const PipelineResult r = run_pipeline(img, Image(), Image(), p, true);
    EXPECT_EQ(r.codes.bits(), 8);
    EXPECT_EQ(r.codes.at(0, 0, 0), 188);  // sRGB(0.5) = 0.7354 -> 187.5 rounds up
    EXPECT_EQ(r.codes.at(1, 1, 0), 255);  // clamped
    EXPECT_EQ(r.stages.size(), 2u);       // input, tone_and_grade
    // Every buffer is half precision.
    Image odd(4, 4, 3, 1.0002f);
    const PipelineResult h = run_pipeline(odd, Image(), Image(), p, true);
    EXPECT_EQ(h.stages.front().image.at(0, 0, 0), 1.0f);
    p.half_buffers = false;
    EXPECT_EQ(run_pipeline(odd, Image(), Image(), p, true).stages.front().image.at(0, 0, 0), 1.0002f);
}

TEST(FilmicLens, VignetteIsCosFourOfTheFieldAngle) {
    Image img(200, 100, 3, 1.0f);
    LensParams lens;
    lens.vignette = 1.0;
    const CameraParams cam{50.0, 2.8, 4.0, 36.0};
    vignette(img, lens, cam);
    // The corner pixel's centre: (99.5, 49.5) px from the centre at 0.18 mm per pixel, v = 50·4000/3950 mm.
    const double v = 50.0 * 4000.0 / 3950.0, r = std::hypot(99.5, 49.5) * 36.0 / 200.0;
    const double cos2 = v * v / (v * v + r * r);
    EXPECT_NEAR(img.at(0, 0, 1), cos2 * cos2, 1e-6);
    EXPECT_NEAR(img.at(100, 50, 1), 1.0, 1e-4);
    lens.vignette = 0.5;  // halfway towards the fall-off
    Image half(200, 100, 3, 1.0f);
    vignette(half, lens, cam);
    EXPECT_NEAR(half.at(0, 0, 1), 0.5 + 0.5 * cos2 * cos2, 1e-6);
}

TEST(FilmicLens, ChromaticAberrationMagnifiesRedOutwardsAndBlueInwards) {
    // A one-pixel white column at x = 150 of 200 (50 px right of the centre).
    Image img(200, 20, 3, 0.0f);
    for (int y = 0; y < 20; ++y)
        for (int c = 0; c < 3; ++c) img.at(150, y, c) = 1.0f;
    LensParams lens;
    lens.radial_scale = {1.04, 1.0, 0.96};
    chromatic_aberration(img, lens);
    auto centroid = [&](int c) {
        double s = 0, sx = 0;
        for (int x = 0; x < 200; ++x) {
            s += img.at(x, 10, c);
            sx += img.at(x, 10, c) * (x + 0.5);
        }
        return sx / s;
    };
    EXPECT_NEAR(centroid(1), 150.5, 1e-6);                 // green is the reference
    EXPECT_NEAR(centroid(0), 100 + 50.5 * 1.04, 0.05);     // red magnified 4 % about the centre
    EXPECT_NEAR(centroid(2), 100 + 50.5 * 0.96, 0.05);     // blue reduced
}

TEST(FilmicDof, NearBokehIsTheFarBokehTurnedForOddBlades) {
    // A bright 5x5 spot at the same |CoC| (about 11 px) behind (4 m) and in front (4/3 m) of the focal plane (2 m).
    const int n = 81, c = 40;
    Image img(n, n, 3, 0.0f);
    for (int y = c - 2; y <= c + 2; ++y)
        for (int x = c - 2; x <= c + 2; ++x)
            for (int k = 0; k < 3; ++k) img.at(x, y, k) = 100.0f;
    const CameraParams cam{50.0, 1.0, 2.0, 2.4};
    ASSERT_NEAR(coc_radius_px(cam, 4.0, n), -coc_radius_px(cam, 4.0 / 3.0, n), 1e-9);
    DofParams dof;
    dof.blades = 5;
    dof.samples = 256;
    const Image far = depth_of_field(img, constant_depth(n, n, 4.0f), cam, dof);
    const Image near = depth_of_field(img, constant_depth(n, n, float(4.0 / 3.0)), cam, dof);
    double diff = 0, mirrored = 0;
    for (int y = 0; y < n; ++y)
        for (int x = 0; x < n; ++x) {
            diff += std::fabs(near.at(x, y, 0) - far.at(x, y, 0));
            mirrored += std::fabs(near.at(x, y, 0) - far.at(2 * c - x, 2 * c - y, 0));
        }
    EXPECT_GT(diff, 3.0 * mirrored);  // the same pentagon turned by 180° (up to the sampling pattern)
    EXPECT_GT(total(far), 0.0);
}
