// HDR-FLIP: the exposure range of the paper in closed form, the tone curves,
// scale invariance, the per-pixel maximum over exposures.
#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "core/hdr_scenes.h"
#include "perception/flip.h"

namespace compdisp {
namespace {

Image grey(int w, int h, float v) {
    Image img(w, h, 1, v);
    img.set_nits_per_unit(1.0f);
    return img;
}

TEST(HdrFlip, ExposureRangeInClosedForm) {
    for (HdrFlipToneCurve c : {HdrFlipToneCurve::aces, HdrFlipToneCurve::hable, HdrFlipToneCurve::reinhard}) {
        // 5 pixels at 10 cd/m², 4 at 1000: median 10, maximum 1000.
        Image img = grey(3, 3, 10.0f);
        for (int i = 0; i < 4; ++i) img.data()[i] = 1000.0f;
        const auto [start, stop] = hdr_flip_exposure_range(img, c);
        // The start exposure puts the maximum at t = 0.85 of the tone curve, the stop exposure the median.
        EXPECT_NEAR(hdr_flip_tone_curve(c, std::exp2(start) * 1000.0), 0.85, 1e-9);
        EXPECT_NEAR(hdr_flip_tone_curve(c, std::exp2(stop) * 10.0), 0.85, 1e-9);
        EXPECT_NEAR(stop - start, std::log2(100.0), 1e-9);
    }
    // Narkowicz's fit with the 0.6 pre-exposure: 0.6x through (x(2.51x + 0.03)) / (x(2.43x + 0.59) + 0.14).
    const double x = 1.7, e = 0.6 * x;
    EXPECT_NEAR(hdr_flip_tone_curve(HdrFlipToneCurve::aces, x), (e * (2.51 * e + 0.03)) / (e * (2.43 * e + 0.59) + 0.14), 1e-12);
    EXPECT_NEAR(hdr_flip_tone_curve(HdrFlipToneCurve::reinhard, 3.0), 0.75, 1e-12);
}

TEST(HdrFlip, IdenticalScaleInvariantAndMaximumOverExposures) {
    const Image ref = hdr_sunlit_scene(64, 36);
    EXPECT_EQ(hdr_flip(ref, ref).mean, 0.0);
    Image test = ref;
    for (std::size_t i = 0; i < test.value_count(); i += 7) test.data()[i] *= 1.5f;
    const HdrFlipResult r = hdr_flip(ref, test);
    EXPECT_GT(r.mean, 0.0);
    EXPECT_EQ(r.exposures, std::max(2, int(std::ceil(r.stop_exposure - r.start_exposure))));
    // Scaling both by 2^3 shifts the exposures by -3: the same LDR pairs, the same score.
    Image ref8 = ref, test8 = test;
    for (float& v : ref8.values()) v *= 8.0f;
    for (float& v : test8.values()) v *= 8.0f;
    const HdrFlipResult r8 = hdr_flip(ref8, test8);
    EXPECT_NEAR(r8.start_exposure, r.start_exposure - 3.0, 1e-9);
    EXPECT_NEAR(r8.mean, r.mean, 1e-6);
    // The map is the per-pixel maximum: at least the LDR-FLIP of any one of its exposures.
    HdrFlipParams one;
    one.start_exposure = one.stop_exposure = r.start_exposure + 2 * (r.stop_exposure - r.start_exposure) / (r.exposures - 1);
    one.exposures = 1;
    const HdrFlipResult single = hdr_flip(ref, test, one);
    for (std::size_t i = 0; i < r.error_map.value_count(); ++i) ASSERT_GE(r.error_map.data()[i], single.error_map.data()[i]);
    EXPECT_GT(r.mean, single.mean);
    // More error scores higher.
    Image worse = ref;
    for (std::size_t i = 0; i < worse.value_count(); i += 7) worse.data()[i] *= 3.0f;
    EXPECT_GT(hdr_flip(ref, worse).mean, r.mean);
    // Display-encoded input is refused: HDR-FLIP compares linear images.
    Image srgb = ref;
    srgb.set_encoding(Encoding::srgb);
    EXPECT_THROW(hdr_flip(srgb, srgb), UserError);
}

}  // namespace
}  // namespace compdisp
