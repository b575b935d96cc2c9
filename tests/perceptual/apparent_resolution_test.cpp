// Apparent resolution (Didyk et al. 2010): the retinal operator against the
// observer it must reproduce, its adjoint, the Lanczos baseline against the
// definition, and the issue's target through the family's verbs.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "core/config.h"
#include "core/error.h"
#include "displays/perceptual/apparent_resolution.h"
#include "displays/perceptual/content.h"
#include "displays/perceptual/family.h"
#include "perception/observer.h"

using namespace compdisp;
using namespace compdisp::perceptual;

namespace {

std::vector<float> random_vector(std::size_t n, unsigned seed) {
    std::mt19937 rng(seed);
    std::uniform_real_distribution<float> u(0.0f, 1.0f);
    std::vector<float> v(n);
    for (float& x : v) x = u(rng);
    return v;
}

PursuitSetup setup(double vx, double vy, double sigma) {
    PursuitSetup s;
    s.panel_width = 24, s.panel_height = 17, s.factor = 2, s.subframes = 3, s.vx = vx, s.vy = vy;
    s.eye_sigma_target_px = sigma;
    return s;
}

Family::Params parse_text(const std::string& text) { return Family::parse(Config::parse(text, "setup.json").root()); }

Family::Params resolution_job(const std::string& builtin, double v, int w = 96, int h = 64) {
    Family::Params p = parse_text(resolution_description(builtin, w, h));
    p.resolution.vx = p.resolution.vy = v;
    return p;
}

Metrics run(const Family::Params& p, const Family::Content& c) {
    return Family::evaluate(Family::simulate(Family::generate(c, p), p), c, p, EvalMode::fast);
}

Family::Params variant(Family::Params p, ResolutionVariant v) {
    p.resolution.variant = v;
    return p;
}

}  // namespace

TEST(ApparentResolution, OperatorAdjointIsExact) {
    for (const auto& s : {setup(10, 10, 1.11), setup(-7.3, 2.6, 0.8), setup(4.5, 0, 0)}) {
        const RetinalOperator op(s);
        const auto x = random_vector(op.cols(), 1), y = random_vector(op.rows(), 2);
        std::vector<float> ax(op.rows()), aty(op.cols());
        op.apply(x, ax);
        op.apply_adjoint(y, aty);
        double lhs = 0, rhs = 0;
        for (std::size_t i = 0; i < ax.size(); ++i) lhs += double(ax[i]) * y[i];
        for (std::size_t i = 0; i < aty.size(); ++i) rhs += double(aty[i]) * x[i];
        EXPECT_NEAR(lhs, rhs, 1e-5 * std::abs(lhs)) << s.vx << ", " << s.vy;
    }
}

// The operator the solver inverts is the observer's percept (perception/observer.h)
// of the box-upsampled sub-frames: pursuit at factor x v target px per frame,
// the eye's Gaussian at factor x ppd.
TEST(ApparentResolution, OperatorIsTheObserversPercept) {
    for (const auto& s : {setup(10, 10, 1.11), setup(-7.3, 2.6, 0.8), setup(20, -5, 1.11)}) {
        const RetinalOperator op(s);
        const auto x = random_vector(op.cols(), 3);
        std::vector<float> ax(op.rows());
        op.apply(x, ax);
        std::vector<Image> shown;
        const std::size_t plane = std::size_t(s.panel_width) * std::size_t(s.panel_height);
        for (int k = 0; k < s.subframes; ++k) {
            Image f(s.panel_width, s.panel_height, 1);
            std::copy(x.begin() + std::ptrdiff_t(k * plane), x.begin() + std::ptrdiff_t((k + 1) * plane), f.data());
            shown.push_back(box_upsample(f, s.factor));
        }
        ObserverParams o;
        o.pursuit_px_per_frame = s.factor * s.vx;
        o.pursuit_y_px_per_frame = s.factor * s.vy;
        o.pixels_per_degree = 120;  // sigma 0.555 arcmin -> 1.11 target px
        o.psf_sigma_arcmin = s.eye_sigma_target_px * 60.0 / o.pixels_per_degree;
        const Image seen = integrate_subframes(shown, 120.0, o);
        double worst = 0;
        for (std::size_t i = 0; i < ax.size(); ++i) worst = std::max(worst, double(std::abs(ax[i] - seen.data()[i])));
        EXPECT_LT(worst, 2e-5) << s.vx << ", " << s.vy;
    }
}

// Vertical pursuit in the observer samples row y + v k / K: a horizontal edge
// moved down by one pixel per sub-frame is seen still.
TEST(ApparentResolution, ObserverVerticalPursuitFollowsTheContent) {
    std::vector<Image> frames;
    for (int k = 0; k < 3; ++k) {
        Image f(8, 16, 1);
        for (int y = 0; y < 16; ++y)
            for (int x = 0; x < 8; ++x) f.at(x, y, 0) = y >= 6 + k ? 1.0f : 0.0f;  // content moves down 1 px per sub-frame
        frames.push_back(std::move(f));
    }
    ObserverParams o;
    o.spatial_pooling = false;
    o.pursuit_y_px_per_frame = 3.0;
    const Image seen = integrate_subframes(frames, 120.0, o);
    for (int y = 0; y < 13; ++y) EXPECT_FLOAT_EQ(seen.at(3, y, 0), y >= 6 ? 1.0f : 0.0f) << y;
    o.pursuit_y_px_per_frame = 0.0;  // a still eye sees the edge smeared over 3 rows
    const Image smeared = integrate_subframes(frames, 120.0, o);
    EXPECT_NEAR(smeared.at(3, 7, 0), 2.0 / 3.0, 1e-6);
}

// Lanczos-3 with symmetric taps reproduces a linear ramp: panel pixel i sees
// the ramp at (i + 1/2) factor - d.
TEST(ApparentResolution, LanczosDownsampleSamplesTheMovedContent) {
    Image ramp(64, 32, 1);
    for (int y = 0; y < 32; ++y)
        for (int x = 0; x < 64; ++x) ramp.at(x, y, 0) = 0.01f * (float(x) + 0.5f) + 0.002f * (float(y) + 0.5f);
    const Image d = lanczos_downsample(ramp, 2, 4.0, -2.0);
    ASSERT_EQ(d.width(), 32);
    ASSERT_EQ(d.height(), 16);
    for (int j = 5; j < 11; ++j)
        for (int i = 6; i < 24; ++i)
            EXPECT_NEAR(d.at(i, j, 0), 0.01 * ((i + 0.5) * 2 - 4.0) + 0.002 * ((j + 0.5) * 2 + 2.0), 1e-5) << i << "," << j;
}

// The issue's target: 2x the panel, 3 sub-frames at 120 Hz, pursuit at 10 and
// 20 px per frame, on text and on a natural texture: >= 1.5 dB over Lanczos.
TEST(ApparentResolution, BeatsLanczosByOneAndAHalfDecibels) {
    for (const std::string builtin : {"text", "texture"})
        for (double v : {10.0, 20.0}) {
            const Family::Params p = resolution_job(builtin, v);
            const Family::Content c = Family::load(ContentRequest{}, p);
            const Metrics solved = run(variant(p, ResolutionVariant::subframes), c);
            const Metrics lanczos = run(variant(p, ResolutionVariant::lanczos), c);
            const Metrics sharp = run(variant(p, ResolutionVariant::sharpened), c);
            const double gain = solved["tracking_psnr_db"].get<double>() - lanczos["tracking_psnr_db"].get<double>();
            ::testing::Test::RecordProperty(builtin + "_v" + std::to_string(int(v)) + "_gain_db", std::to_string(gain));
            EXPECT_GE(gain, 1.5) << builtin << " v=" << v << ": " << solved.dump() << " vs " << lanczos.dump();
            EXPECT_GT(solved["tracking_psnr_db"].get<double>(), sharp["tracking_psnr_db"].get<double>()) << builtin;
        }
}

// The failure case: sub-frames made for a tracking eye, seen by a still one,
// are worse than Lanczos (by more than 3 dB), and they flicker more on the
// tracking retina.
TEST(ApparentResolution, WithoutPursuitTheSubframesFail) {
    const Family::Params p = resolution_job("text", 10.0);
    const Family::Content c = Family::load(ContentRequest{}, p);
    const Metrics solved = run(variant(p, ResolutionVariant::subframes), c);
    const Metrics lanczos = run(variant(p, ResolutionVariant::lanczos), c);
    EXPECT_LT(solved["fixation_psnr_db"].get<double>(), solved["tracking_psnr_db"].get<double>());
    EXPECT_LT(solved["fixation_psnr_db"].get<double>(), lanczos["fixation_psnr_db"].get<double>() - 3.0);
    EXPECT_GT(solved["flicker_tracking"].get<double>(), lanczos["flicker_tracking"].get<double>());
}

TEST(ApparentResolution, SignalsAreAtPanelResolutionAndBitDepth) {
    Family::Params p = resolution_job("text", 10.0, 48, 32);
    p.panel.bits = 6;
    const Family::Content c = Family::load(ContentRequest{}, p);
    const Family::Signals s = Family::generate(c, p);
    ASSERT_EQ(s.subframes.size(), 3u);
    for (const auto& f : s.subframes) {
        EXPECT_EQ(f.width(), 48);
        EXPECT_EQ(f.height(), 32);
        EXPECT_EQ(f.bits(), 6);
    }
    // Deterministic: the same input gives the same bits.
    const Family::Signals again = Family::generate(c, p);
    for (std::size_t k = 0; k < 3; ++k) EXPECT_TRUE(s.subframes[k] == again.subframes[k]);
}

TEST(ApparentResolution, BadDescriptionsAreRefused) {
    auto error_of = [](const std::string& patch_key, const std::string& text) {
        try {
            Family::Params p = parse_text(text);
            Family::validate(p);
            (void)Family::load(ContentRequest{}, p);
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string("no error for ") + patch_key;
    };
    EXPECT_NE(error_of("refresh", R"({"type": "perceptual", "panel": {"refresh_hz": 30}})").find("refresh rate below the content rate"),
              std::string::npos);
    EXPECT_NE(error_of("ratio", R"({"type": "perceptual", "panel": {"refresh_hz": 100}})").find("/panel/refresh_hz"),
              std::string::npos);
    const std::string fast = error_of(
        "velocity", R"({"type": "perceptual", "panel": {"width": 64}, "apparent_resolution": {"velocity_px_per_frame": [70, 0]}})");
    EXPECT_NE(fast.find("velocity moves more than the panel per frame"), std::string::npos) << fast;
    EXPECT_NE(fast.find("/apparent_resolution/velocity_px_per_frame"), std::string::npos) << fast;
    EXPECT_NE(error_of("method", R"({"type": "perceptual", "method": "magic"})").find("unknown perceptual method"),
              std::string::npos);
}
