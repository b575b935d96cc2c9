// Structured-light calibration: Gray codes decode, the homography fits are
// exact on exact data and robust to outliers, and the whole procedure through
// the simulated camera meets the targets (≤ 0.1 px RMS without noise,
// ≤ 0.5 px with the default camera noise).
#include <gtest/gtest.h>

#include <random>

#include "core/config.h"
#include "displays/projector/family.h"
#include "displays/projector/structured_light.h"

using namespace compdisp;
using namespace compdisp::projector;

namespace {

ProjectorJob wall(double scale, double noise) {
    Config cfg = Config::parse(wall_description(scale), "wall");
    cfg.apply_override("/camera/noise=" + std::to_string(noise));
    return parse_job(cfg.root());
}

Mat3 some_homography() {
    return homography_from_corners(frame_corners(200, 150), {Point2{12, 3}, Point2{190, 10}, Point2{205, 160}, Point2{-4, 140}});
}

}  // namespace

TEST(StructuredLight, GrayCodesDecodeEveryColumnAndRow) {
    const int w = 37, h = 21;  // not powers of two
    for (bool columns : {true, false}) {
        const int bits = gray_bits(columns ? w : h);
        std::vector<Image> on, off;
        for (int b = 0; b < bits; ++b) {
            on.push_back(gray_code_pattern(w, h, b, columns, false));
            off.push_back(gray_code_pattern(w, h, b, columns, true));
        }
        const std::vector<std::uint8_t> mask(std::size_t(w) * h, 1);
        const std::vector<int> idx = decode_gray(on, off, mask, columns ? w : h, 0.5);
        for (int y = 0; y < h; ++y)
            for (int x = 0; x < w; ++x) ASSERT_EQ(idx[std::size_t(y) * w + x], columns ? x : y);
    }
    // Neighbouring Gray codes differ in exactly one bit.
    for (unsigned i = 0; i < 64; ++i) EXPECT_EQ(__builtin_popcount((i ^ (i >> 1)) ^ ((i + 1) ^ ((i + 1) >> 1))), 1);
    EXPECT_EQ(gray_to_binary(5u ^ (5u >> 1)), 5u);
}

TEST(StructuredLight, DltIsExactAndRansacIgnoresOutliers) {
    const Mat3 truth = some_homography();
    std::vector<Correspondence> pts;
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(0, 200);
    for (int i = 0; i < 400; ++i) {
        const double x = u(rng), y = 0.75 * u(rng);
        pts.push_back({{x, y}, apply(truth, x, y)});
    }
    const Mat3 dlt = fit_homography_dlt(pts);
    for (const auto& c : pts) EXPECT_LT(transfer_error(dlt, c), 1e-6);
    // A third of the points wrong by tens of pixels: plain DLT is pulled off, RANSAC is not.
    for (std::size_t i = 0; i < pts.size(); i += 3) pts[i].projector.x += 40 + double(i % 7) * 5;
    CalibrationParams p;
    FitReport report;
    const Mat3 robust = fit_homography(pts, p, &report);
    p.fit = HomographyFit::dlt;
    const Mat3 plain = fit_homography(pts, p, nullptr);
    double robust_err = 0, plain_err = 0;
    for (std::size_t i = 1; i < pts.size(); i += 3) {
        const Point2 t = apply(truth, pts[i].camera.x, pts[i].camera.y);
        const Point2 a = apply(robust, pts[i].camera.x, pts[i].camera.y), b = apply(plain, pts[i].camera.x, pts[i].camera.y);
        robust_err = std::max(robust_err, std::hypot(a.x - t.x, a.y - t.y));
        plain_err = std::max(plain_err, std::hypot(b.x - t.x, b.y - t.y));
    }
    EXPECT_LT(robust_err, 1e-4);
    EXPECT_GT(plain_err, 1.0);
    EXPECT_NEAR(double(report.inliers), double(pts.size()) * 2.0 / 3.0, 2.0);
}

namespace {

// Structured light for projector `index` of the half-size wall, and its error against the truth.
struct Outcome {
    ProjectorCalibration calibration;
    double rms_px = 0;
};
Outcome calibrate_wall(double noise, std::size_t index, HomographyFit fit = HomographyFit::ransac) {
    ProjectorJob job = wall(0.5, noise);
    job.calibration.fit = fit;
    std::uint64_t counter = 0;
    Outcome o{calibrate_projector(job.setup, index, job.calibration, counter), 0};
    o.rms_px = homography_error_px(o.calibration.to_canvas, job.setup.projectors[index], job.setup.screen.width,
                                   job.setup.screen.height);
    return o;
}

double inlier_share(const Outcome& o) { return double(o.calibration.fit.inliers) / double(o.calibration.fit.points); }

}  // namespace

TEST(StructuredLight, RecoversTheWallWithoutNoiseToATenthOfAPixel) {
    for (std::size_t i = 0; i < 2; ++i) {
        const Outcome o = calibrate_wall(0.0, i);
        EXPECT_LE(o.rms_px, 0.1) << "projector " << i;
        EXPECT_GT(o.calibration.decoded_pixels, 5000u);
        RecordProperty("rms_px_noise_free_" + std::to_string(i), std::to_string(o.rms_px));
    }
}

TEST(StructuredLight, RecoversTheWallWithDefaultNoiseToHalfAPixel) {
    ASSERT_EQ(wall(0.5, CameraSpec{}.noise).setup.camera.noise, 0.01);
    for (std::size_t i = 0; i < 2; ++i) {
        const Outcome o = calibrate_wall(CameraSpec{}.noise, i);
        EXPECT_LE(o.rms_px, 0.5) << "projector " << i;
        RecordProperty("rms_px_default_noise_" + std::to_string(i), std::to_string(o.rms_px));
    }
}

TEST(StructuredLight, HeavyNoiseCostsInliersAndTheRobustFitHoldsIt) {
    // Noise at a fifth of the code range flips bits, the most significant ones
    // too: many wrong correspondences, which plain DLT follows and RANSAC + IRLS reject.
    const Outcome clean = calibrate_wall(0.0, 0), noisy = calibrate_wall(0.2, 0);
    const Outcome dlt = calibrate_wall(0.2, 0, HomographyFit::dlt);
    EXPECT_LT(inlier_share(noisy), inlier_share(clean));
    EXPECT_LE(noisy.rms_px, 0.5);
    EXPECT_GT(dlt.rms_px, noisy.rms_px);
    RecordProperty("rms_px_noise_0_2_ransac", std::to_string(noisy.rms_px));
    RecordProperty("rms_px_noise_0_2_dlt", std::to_string(dlt.rms_px));
}
