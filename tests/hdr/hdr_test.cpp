// The hdr family's library: layouts, PSF tables against brute-force sums over
// LEDs, the LCD encoder against the closed-form inverse, the forward model, the
// methods' defining properties, the temporal filter, contrast in closed form.
#include <gtest/gtest.h>

#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <numeric>
#include <cstdio>

#include "core/config.h"
#include "core/cpu_dispatch.h"
#include "core/error.h"
#include "core/hdr_scenes.h"
#include "core/parallel.h"
#include "displays/hdr/backlight.h"
#include "displays/hdr/dual_modulation.h"
#include "displays/hdr/evaluate.h"
#include "displays/hdr/params.h"
#include "perception/metrics.h"
#include "perception/pu21.h"

namespace compdisp::hdr {
namespace {

HdrDisplay display_from(const std::string& json) {
    const Config c = Config::parse(json, "test.json");
    HdrDisplay d = parse_display(c.root());
    c.require_all_keys_known();
    return d;
}

// A small panel: 96x64 pixels, 8x6 rectangular LEDs (12 px pitch), Gaussian PSF.
std::string small_json(const std::string& extra = "", const std::string& psf = R"("psf": {"type": "gaussian", "sigma_px": 9})",
                       int bits = 8) {
    return fmt::format(R"J({{"type": "hdr", "lcd": {{"width": 96, "height": 64, "bits": {}, "leakage": 0.01}},
        "backlight": {{"peak_nits": 1000, "bits": 8, "layout": {{"grid": "rect", "columns": 8, "rows": 6}}, {}}}{}}})J",
                       bits, psf, extra);
}

std::uint32_t hash(std::uint32_t x) {
    x ^= x >> 16;
    x *= 0x7feb352du;
    x ^= x >> 15;
    x *= 0x846ca68bu;
    x ^= x >> 16;
    return x;
}
float rnd(std::uint32_t i) { return float(hash(i * 2654435761u + 12345u) >> 8) / 16777216.0f; }

TEST(HdrScenes, DeterministicAnySizeAndWideRange) {
    const Image a = hdr_sunlit_scene(160, 90), b = hdr_sunlit_scene(160, 90);
    EXPECT_TRUE(std::equal(a.values().begin(), a.values().end(), b.values().begin()));
    const Image lum = luminance(a);
    float lo = 1e30f, hi = 0;
    for (float v : lum.values()) lo = std::min(lo, v), hi = std::max(hi, v);
    EXPECT_GT(lo, 0.0f);
    EXPECT_GE(hi / lo, 1e5f) << lo << " .. " << hi;
    EXPECT_NEAR(hi, 60000.0f, 600.0f);  // the sun disc is covered even at this size
    // The night scene: dark, with small lights far above the display range.
    for (auto [w, h] : {std::pair{64, 36}, std::pair{17, 9}, std::pair{640, 360}}) {
        const Image n = luminance(hdr_night_scene(w, h));
        std::size_t bright = 0;
        std::vector<float> v(n.values().begin(), n.values().end());
        for (float x : v) bright += x > 1000.0f;
        std::nth_element(v.begin(), v.begin() + std::ptrdiff_t(v.size() / 2), v.end());
        EXPECT_GE(bright, 4u) << w << "x" << h;  // four street lamps, at least a pixel each
        EXPECT_LT(double(bright) / double(v.size()), w < 32 ? 0.1 : 0.01) << w << "x" << h;
        EXPECT_LT(v[v.size() / 2], 1.0f) << w << "x" << h;  // a dark scene: median below 1 cd/m²
    }
}

TEST(HdrLayout, HexGridCountsAndCoverage) {
    const HdrDisplay sim2 = display_from(R"({"type": "hdr", "backlight": {"layout": {"grid": "hex", "columns": 60, "rows": 37,
        "short_odd_rows": true, "count": 2202}}})");
    EXPECT_EQ(sim2.backlight.layout.count(), 2202);
    EXPECT_DOUBLE_EQ(sim2.backlight.layout.pitch_x, 1920.0 / 60);
    // Odd rows sit half a pitch to the right and hold one LED fewer.
    const auto& leds = sim2.backlight.layout.leds;
    EXPECT_DOUBLE_EQ(leds[60].x - leds[0].x, 0.5 * 32);
    EXPECT_EQ(leds[60].row, 1);
    EXPECT_EQ(leds[60 + 59].row, 2);
    const HdrDisplay rect = display_from(small_json());
    EXPECT_EQ(rect.backlight.layout.count(), 48);
    EXPECT_DOUBLE_EQ(rect.backlight.layout.leds[0].x, 6.0);
    EXPECT_DOUBLE_EQ(rect.backlight.layout.leds.back().y, 64.0 - 64.0 / 12);
    // A grid that stops short of the panel's right edge.
    EXPECT_THROW(display_from(R"({"type": "hdr", "lcd": {"width": 96, "height": 64},
        "backlight": {"layout": {"grid": "rect", "columns": 8, "rows": 6, "pitch_px": [10, 12]}}})"),
                 UserError);
    EXPECT_THROW(display_from(R"({"type": "hdr", "backlight": {"layout": {"columns": 60, "rows": 37, "count": 2202}}})"), UserError);
}

// The tables reproduce the exact sum at every cell centre; gather is splat's transpose.
TEST(HdrBacklight, SplatMatchesBruteForceAndGatherIsTranspose) {
    for (const std::string psf : {R"("psf": {"type": "gaussian", "sigma_px": 9})",
                                  R"("psf": {"type": "super_gaussian", "sigma_px": 8, "exponent": 3.5})"}) {
        const HdrDisplay d = display_from(small_json("", psf));
        const BacklightModel m(d, 4);
        std::vector<float> drive(std::size_t(m.led_count()));
        for (std::size_t i = 0; i < drive.size(); ++i) drive[i] = rnd(std::uint32_t(i));
        std::vector<float> grid(m.grid_size());
        m.splat(drive, grid);
        double worst = 0;
        for (int gy = 0; gy < m.grid_height(); ++gy)
            for (int gx = 0; gx < m.grid_width(); ++gx) {
                const double exact = m.exact((gx + 0.5) * 4, (gy + 0.5) * 4, drive);
                worst = std::max(worst, std::abs(grid[std::size_t(gy * m.grid_width() + gx)] - exact));
            }
        EXPECT_LT(worst, 1e-3) << psf;  // cd/m² on a 1000 cd/m² display: float rounding only
        std::vector<float> field(m.grid_size()), back(drive.size());
        for (std::size_t k = 0; k < field.size(); ++k) field[k] = rnd(std::uint32_t(k + 999));
        m.gather(field, back);
        double lhs = 0, rhs = 0;
        for (std::size_t k = 0; k < field.size(); ++k) lhs += double(grid[k]) * field[k];
        for (std::size_t i = 0; i < drive.size(); ++i) rhs += double(drive[i]) * back[i];
        EXPECT_NEAR(lhs, rhs, 1e-5 * std::abs(lhs)) << psf;
        // All LEDs at full drive: the peak at the panel centre.
        std::vector<float> ones(drive.size(), 1.0f);
        EXPECT_NEAR(m.exact(48, 32, ones), 1000.0, 1e-9);
    }
}

// The forward model from signals against an independent per-pixel sum over all LEDs.
TEST(HdrSimulate, MatchesBruteForceSumOverLeds) {
    const HdrDisplay d = display_from(small_json(R"(, "simulation": {"grid_px": 2})"));
    const DualModulation dm(d);
    LedFrame leds;
    leds.leds = dm.simulation_model().led_count();
    leds.drive.resize(std::size_t(leds.leds));
    for (std::size_t i = 0; i < leds.drive.size(); ++i) leds.drive[i] = rnd(std::uint32_t(i) + 7);
    dm.finalize(leds);
    CodeImage lcd(96, 64, 1, 8);
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) lcd.at(x, y, 0) = std::uint16_t(hash(std::uint32_t(y * 96 + x)) % 256);
    const Image shown = dm.simulate(leds, lcd);
    double worst = 0, mean = 0;
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) {
            // Independent: the PSF formula itself, every LED, every pixel.
            double b = 0;
            for (std::size_t i = 0; i < d.backlight.layout.leds.size(); ++i) {
                const auto& led = d.backlight.layout.leds[i];
                const double dx = x + 0.5 - led.x, dy = y + 0.5 - led.y;
                if (std::abs(dx) <= d.backlight.psf.radius_px && std::abs(dy) <= d.backlight.psf.radius_px)
                    b += leds.drive[i] * std::exp(-(dx * dx + dy * dy) / (2 * 81.0));
            }
            b *= dm.simulation_model().psf_scale();
            const double t = std::pow(lcd.at(x, y, 0) / 255.0, 2.2);
            const double expect = b * (0.01 + 0.99 * t);
            const double e = std::abs(shown.at(x, y, 0) - expect) / 1000.0;
            worst = std::max(worst, e);
            mean += e;
        }
    // Bilinear upsampling of a 2-px grid (sigma 9 px = 4.5 cells), random LED values
    // (a worst case; content gives smoother backlights): within 0.3% of peak.
    EXPECT_EQ(dm.simulation_model().cell(), 2);
    EXPECT_LT(worst, 3e-3);
    EXPECT_LT(mean / (96 * 64), 5e-4);
    // At full resolution (1-px cells) the grid is exact up to float rounding.
    const HdrDisplay d1 = display_from(small_json(R"(, "simulation": {"grid_px": 1})"));
    const DualModulation dm1(d1);
    const Image shown1 = dm1.simulate(leds, lcd);
    std::vector<float> drive(leds.drive);
    for (int y = 0; y < 64; y += 5)
        for (int x = 0; x < 96; x += 7) {
            const double b = dm1.simulation_model().exact(x + 0.5, y + 0.5, drive);
            EXPECT_NEAR(shown1.at(x, y, 0), b * d1.lcd.transmittance(lcd.at(x, y, 0)), 1e-4 * 1000) << x << "," << y;
        }
}

TEST(HdrLcd, EncoderIsTheNearestCodeInCodeSpace) {
    for (int bits : {6, 8, 10, 12}) {
        LcdPanel lcd;
        lcd.bits = bits;
        lcd.gamma = 2.4;
        const LcdEncoder enc(lcd);
        const int max = (1 << bits) - 1;
        int mismatches = 0;
        for (int k = 0; k <= 200000; ++k) {
            const float u = k < 1000 ? float(k) * 1e-9f : float(std::pow(double(k) / 200000.0, 3.0));
            const double v = std::pow(double(u), 1.0 / 2.4) * max;
            const long expect = std::lround(v);
            const int got = enc.encode(u);
            // Only exact ties may differ (within float rounding of the boundary).
            if (got != expect && std::abs(v - std::floor(v) - 0.5) > 1e-4) ++mismatches;
        }
        EXPECT_EQ(mismatches, 0) << bits;
        EXPECT_EQ(enc.encode(0.0f), 0);
        EXPECT_EQ(enc.encode(1.0f), max);
        EXPECT_FLOAT_EQ(enc.transmittance()[0], float(lcd.leakage));
        EXPECT_FLOAT_EQ(enc.transmittance()[std::size_t(max)], 1.0f);
    }
    // A LUT response: inverted by linear interpolation, then rounded.
    LcdPanel lut;
    lut.bits = 2;
    lut.response = LcdPanel::Response::lut;
    lut.lut = {0.0, 0.1, 0.5, 1.0};
    const LcdEncoder e(lut);
    EXPECT_EQ(e.encode(0.04f), 0);
    EXPECT_EQ(e.encode(0.06f), 1);
    EXPECT_EQ(e.encode(0.29f), 1);
    EXPECT_EQ(e.encode(0.31f), 2);
    EXPECT_EQ(e.encode(0.76f), 3);
}

// The row encoder (the single-step table where it fits, else the two-step one)
// gives encode()'s code for every u, including each boundary and its float neighbours.
TEST(HdrLcd, RowEncoderMatchesEncodeAtEveryBoundary) {
    int with_fine = 0;
    for (int bits : {1, 4, 8, 10, 12, 16})
        for (double gamma : {1.0, 2.2, 2.4, 4.0}) {
            LcdPanel lcd;
            lcd.bits = bits;
            lcd.gamma = gamma;
            const LcdEncoder enc(lcd);
            with_fine += enc.has_fine();
            const int max = (1 << bits) - 1;
            std::vector<float> u;
            for (int c = 0; c < max; c += std::max(1, max / 4096)) {
                const float t = float(std::pow((c + 0.5) / max, gamma));
                for (float v : {std::nextafter(t, 0.0f), t, std::nextafter(t, 2.0f)})
                    if (v >= 0.0f && v <= 1.0f) u.push_back(v);
            }
            for (int k = 0; k <= 20000; ++k) u.push_back(float(std::pow(double(rnd(std::uint32_t(k))), 1.0 + 6.0 * (k % 4))));
            for (float v : {0.0f, 1e-30f, 1e-12f, 1.0f}) u.push_back(v);
            std::vector<std::uint16_t> codes(u.size());
            enc.encode_row(u.data(), int(u.size()), codes.data());
            int mismatches = 0;
            for (std::size_t i = 0; i < u.size(); ++i) mismatches += codes[i] != enc.encode(u[i]);
            EXPECT_EQ(mismatches, 0) << bits << " bits, gamma " << gamma;
        }
    // The fast table exists for the usual panels (8-12 bits), not for 16 bits.
    EXPECT_GE(with_fine, 12);
    LcdPanel deep;
    deep.bits = 16;
    EXPECT_FALSE(LcdEncoder(deep).has_fine());
    deep.bits = 10;
    EXPECT_TRUE(LcdEncoder(deep).has_fine());
}

// The pair table (the fused pass's one lookup per value) gives encode()'s code and
// that code's transmittance, bit for bit, at every bin edge and every code boundary
// with their float neighbours, and on random values over the whole range.
TEST(HdrLcd, PairTableGivesTheCodeAndItsTransmittance) {
    int with_pairs = 0;
    for (int bits : {1, 4, 8, 10, 12, 16})
        for (double gamma : {1.0, 2.2, 2.4, 4.0}) {
            LcdPanel lcd;
            lcd.bits = bits;
            lcd.gamma = gamma;
            lcd.leakage = 0.005;
            const LcdEncoder enc(lcd);
            if (!enc.has_pairs()) continue;
            ++with_pairs;
            const LcdEncoder::Pairs p = enc.pairs();
            const int max = (1 << bits) - 1;
            std::vector<float> u;
            const std::uint32_t top = std::bit_cast<std::uint32_t>(1.0f) >> p.shift;
            for (std::uint32_t b = p.base; b <= top; ++b) {
                const std::uint32_t lower = b << p.shift;
                for (std::uint32_t v : {lower - 1, lower, lower + 1, lower + (1u << (p.shift - 1))}) u.push_back(std::bit_cast<float>(v));
            }
            for (int c = 0; c < max; ++c) {
                const float t = float(std::pow((c + 0.5) / max, gamma));
                for (float v : {std::nextafter(t, 0.0f), t, std::nextafter(t, 2.0f)}) u.push_back(v);
            }
            for (int k = 0; k <= 20000; ++k) u.push_back(float(std::pow(double(rnd(std::uint32_t(k))), 1.0 + 6.0 * (k % 4))));
            for (float v : {0.0f, 1e-30f, 1e-12f, 1.0f}) u.push_back(v);
            int wrong_code = 0, wrong_transmittance = 0;
            std::size_t tested = 0;
            for (float v : u) {
                if (!(v >= 0.0f && v <= 1.0f)) continue;
                ++tested;
                float t = -1;
                const std::uint16_t code = p.lookup(v, t);
                const std::uint16_t want = enc.encode(v);
                wrong_code += code != want;
                wrong_transmittance += std::bit_cast<std::uint32_t>(t) != std::bit_cast<std::uint32_t>(enc.transmittance()[want]);
            }
            EXPECT_GT(tested, std::size_t(20000));
            EXPECT_EQ(wrong_code, 0) << bits << " bits, gamma " << gamma;
            EXPECT_EQ(wrong_transmittance, 0) << bits << " bits, gamma " << gamma;
        }
    EXPECT_GE(with_pairs, 12);  // 8, 10 and 12 bits at every gamma at least
    LcdPanel sim2;
    sim2.bits = 10;
    EXPECT_TRUE(LcdEncoder(sim2).has_pairs());
}

// The fused pass and the solve's pass over RGB rows have an AVX-512 and an AVX2
// form (and a portable one); on a CPU with AVX-512 the tests below run the first
// two in one process: narrow caps the vector level at AVX2 while the form lives
// (under COMPDISP_NO_AVX2 both are the portable form).
struct CompensationForm {
    explicit CompensationForm(bool narrow) : limit(narrow ? core::SimdLevel::avx2 : core::SimdLevel::avx512) {}
    core::ScopedSimdLimit limit;
};

// One frame through the whole path: solve with method m, LED quantization, compensation.
struct Shown {
    LedFrame leds;
    FrameResult r;
};
Shown show(const DualModulation& dm, const Image& target, Method m) {
    MethodParams p;
    p.method = m;
    Shown out{dm.solve(target, p), {}};
    dm.finalize(out.leds);
    out.r = dm.compensate(target, out.leds);
    return out;
}

// A grey target from an RGB one (its green channel), for the one-channel paths.
Image green_of(const Image& rgb) {
    Image grey(rgb.width(), rgb.height(), 1);
    grey.set_nits_per_unit(1.0f);
    for (std::size_t i = 0; i < grey.pixel_count(); ++i) grey.data()[i] = rgb.data()[3 * i + 1];
    return grey;
}

// Values whose LCD code in `r` differs from encode(clamp(Y / B, leak, 1)),
// B the upsampled backlight: the fused pass against the scalar definition.
int codes_unlike_the_encoder(const HdrDisplay& d, const DualModulation& dm, const Image& target, const FrameResult& r) {
    const Image B = dm.backlight_image(r.backlight_grid);
    const LcdEncoder enc(d.lcd);
    const float leak = float(d.lcd.leakage), peak = float(d.backlight.peak_nits);
    int mismatches = 0;
    for (int y = 0; y < target.height(); ++y)
        for (int x = 0; x < target.width(); ++x) {
            const float b = B.at(x, y, 0);
            const float ib = b > 0.0f ? 1.0f / b : 1e30f;
            for (int c = 0; c < target.channels(); ++c) {
                const float T = std::min(std::max(target.at(x, y, c), 0.0f), peak) * ib;
                const float u = (std::min(std::max(T, leak), 1.0f) - leak) * (1.0f / (1.0f - leak));
                mismatches += r.lcd.at(x, y, c) != enc.encode(u);
            }
        }
    return mismatches;
}

// The fused pass's LCD codes (vectorized where the CPU allows) are encode() of
// clamp(Y / B, leak, 1) with B the upsampled backlight, value by value.
TEST(HdrCompensate, CodesAreTheEncoderOfTheCompensation) {
    const HdrDisplay d = display_from(small_json("", R"("psf": {"type": "gaussian", "sigma_px": 9})", 10));
    const DualModulation dm(d);
    const Image target = hdr_sunlit_scene(96, 64);
    for (const bool narrow : {false, true})
        for (Method m : {Method::seetzen2004, Method::zerman2016}) {
            const CompensationForm form(narrow);
            EXPECT_EQ(codes_unlike_the_encoder(d, dm, target, show(dm, target, m).r), 0) << method_name(m) << " narrow " << narrow;
        }
}

// The solve's pass over RGB rows has an AVX-512 form (channels pulled apart by
// permutes): the same LED drives and statistics as the AVX2 form, bit for bit,
// for white LEDs (max of R, G, B) and RGB LEDs (one channel each), on a width
// with a scalar tail.
TEST(HdrSolve, VectorFormsOfThePassGiveTheSameLeds) {
    for (const char* colour : {"white", "rgb"}) {
        const std::string json = fmt::format(R"J({{"type": "hdr", "lcd": {{"width": 235, "height": 40, "bits": 10, "leakage": 0.005}},
            "backlight": {{"peak_nits": 1000, "bits": 8, "colour": "{}", "layout": {{"grid": "rect", "columns": 8, "rows": 2}},
                          "psf": {{"type": "gaussian", "sigma_px": 12}}}}}})J",
                                             colour);
        const HdrDisplay d = display_from(json);
        const DualModulation dm(d);
        const Image target = hdr_sunlit_scene(235, 40);
        for (Method m : {Method::seetzen2004, Method::zerman2016, Method::global_dimming}) {
            MethodParams p;
            p.method = m;
            std::vector<float> drive[3];  // AVX-512, AVX2, portable (each where the CPU has it)
            for (const core::SimdLevel l : {core::SimdLevel::avx512, core::SimdLevel::avx2, core::SimdLevel::portable}) {
                const core::ScopedSimdLimit limit(l);
                drive[2 - int(l)] = dm.solve(target, p).drive;
            }
            EXPECT_EQ(drive[0].size(), d.backlight.layout.leds.size() * (std::string(colour) == "rgb" ? 3 : 1));
            for (int f : {1, 2})
                EXPECT_TRUE(std::equal(drive[0].begin(), drive[0].end(), drive[f].begin(), drive[f].end(),
                                       [](float a, float b) { return std::bit_cast<std::uint32_t>(a) == std::bit_cast<std::uint32_t>(b); }))
                    << colour << " " << method_name(m) << " form " << f;
        }
    }
}

// The fused pass's clipping counts (folded into the AVX-512 form, a pass of their
// own elsewhere) against their definition, pixel by pixel: a pixel clips bright
// when any channel's Y / B exceeds 1 (any light on B = 0 too), raises black when
// any channel's falls below the leakage where B > 0, and is above the peak when
// any channel is; on a width with a tail of every vector form (16, 8 and 1 pixel
// steps), grey and RGB, with LEDs that the night scene leaves off (B = 0).
TEST(HdrCompensate, ClippingCountsMatchTheirDefinition) {
    const std::string json = R"({"type": "hdr", "lcd": {"width": 235, "height": 40, "bits": 10, "leakage": 0.005},
        "backlight": {"peak_nits": 1000, "bits": 8, "layout": {"grid": "rect", "columns": 8, "rows": 2},
                      "psf": {"type": "gaussian", "sigma_px": 6}}})";
    const HdrDisplay d = display_from(json);
    const DualModulation dm(d);
    const float leak = float(d.lcd.leakage), peak = float(d.backlight.peak_nits), tol = 1e-3f;
    std::size_t total_black = 0, total_bright = 0, total_off = 0, total_above = 0;
    for (const Image& rgb : {hdr_sunlit_scene(235, 40), hdr_night_scene(235, 40)}) {
        const Image grey = green_of(rgb);
        for (const Image* target : {static_cast<const Image*>(&grey), &rgb})
            for (const auto& [m, narrow] : {std::pair{Method::seetzen2004, false}, {Method::zerman2016, false},
                                            {Method::full_backlight, false}, {Method::seetzen2004, true},
                                            {Method::zerman2016, true}, {Method::full_backlight, true}}) {
                const CompensationForm form(narrow);
                const FrameResult r = show(dm, *target, m).r;
                const Image B = dm.backlight_image(r.backlight_grid);
                CompensationStats want;
                for (int y = 0; y < target->height(); ++y)
                    for (int x = 0; x < target->width(); ++x) {
                        const float b = B.at(x, y, 0);
                        bool bright = false, black = false, above = false;
                        for (int c = 0; c < target->channels(); ++c) {
                            const float Y = target->at(x, y, c);
                            const float T = std::min(std::max(Y, 0.0f), peak) * (b > 0.0f ? 1.0f / b : 1e30f);
                            bright |= T > 1.0f + tol;
                            black |= b > 0.0f && T < leak * (1.0f - tol);
                            above |= Y > peak * (1.0f + tol);
                        }
                        want.clipped_bright += bright;
                        want.raised_black += black;
                        want.clipped_any += bright || black;
                        want.above_peak += above;
                        total_off += b == 0.0f;
                    }
                const std::string what = method_name(m) + " channels " + std::to_string(target->channels()) + (narrow ? " AVX2" : "");
                EXPECT_EQ(r.stats.pixels, target->pixel_count()) << what;
                EXPECT_EQ(r.stats.clipped_bright, want.clipped_bright) << what;
                EXPECT_EQ(r.stats.raised_black, want.raised_black) << what;
                EXPECT_EQ(r.stats.clipped_any, want.clipped_any) << what;
                EXPECT_EQ(r.stats.above_peak, want.above_peak) << what;
                total_black += want.raised_black;
                total_bright += want.clipped_bright;
                total_above += want.above_peak;
            }
    }
    // The cases are all exercised.
    EXPECT_GT(total_black, 0u);
    EXPECT_GT(total_bright, 0u);
    EXPECT_GT(total_above, 0u);
    EXPECT_GT(total_off, 0u);
}

// The vectorized backlight row (8 pixels on at most two grid intervals: cells of
// 8 pixels or more) and the vectorized histogram (cells a multiple of 8 pixels
// wide) against the scalar forward model and encoder, bit for bit, on a panel
// whose width is not a multiple of 8 (a scalar tail) for grey and RGB targets.
TEST(HdrCompensate, WideCellsMatchSimulateAndEncodeBitForBit) {
    for (int grid_px : {8, 12}) {
        const std::string json = fmt::format(R"J({{"type": "hdr", "lcd": {{"width": 203, "height": 48, "bits": 10, "leakage": 0.005}},
            "backlight": {{"peak_nits": 2000, "bits": 8, "layout": {{"grid": "rect", "columns": 4, "rows": 1}},
                          "psf": {{"type": "gaussian", "sigma_px": 30}}}}, "simulation": {{"grid_px": {}}}}})J",
                                             grid_px);
        const HdrDisplay d = display_from(json);
        const DualModulation dm(d);
        const Image rgb = hdr_sunlit_scene(203, 48);
        const Image grey = green_of(rgb);
        for (const Image* target : {static_cast<const Image*>(&grey), &rgb})
            for (Method m : {Method::seetzen2004, Method::zerman2016, Method::global_dimming})
                for (const bool narrow : {false, true}) {
                    const CompensationForm form(narrow);
                    const auto [leds, r] = show(dm, *target, m);
                    const Image again = dm.simulate(leds, r.lcd);
                    EXPECT_TRUE(std::equal(again.values().begin(), again.values().end(), r.perceived.values().begin()))
                        << method_name(m) << " grid " << grid_px << " channels " << target->channels() << " narrow " << narrow;
                    EXPECT_EQ(codes_unlike_the_encoder(d, dm, *target, r), 0) << method_name(m) << " grid " << grid_px;
                }
    }
}

// The vectorized splat and gather (the gather: separable PSF, footprints of at most
// 16 grid rows, as on the solver grid) against the portable loops, bit for bit, on
// random drives and fields; the gather also for LED ranges split as the
// refinement's threads split them.
TEST(HdrBacklight, VectorizedSplatAndGatherMatchPortableBitForBit) {
    const HdrDisplay sim2 = display_from(R"({"type": "hdr", "lcd": {"width": 960, "height": 540},
        "backlight": {"layout": {"grid": "hex", "columns": 60, "rows": 37, "short_odd_rows": true, "count": 2202},
                      "psf": {"type": "gaussian", "sigma_px": 13}}})");
    for (int cell : {8, 4}) {
        const BacklightModel m(sim2, cell);
        if (core::simd_enabled(core::SimdLevel::avx2)) {  // the AVX2 forms run here (not forced off by COMPDISP_NO_AVX2)
            EXPECT_EQ(m.gather_vectorized(), cell == 8) << cell;  // 4 px cells: footprints over 16 rows
        }
        std::vector<float> field(m.grid_size());
        for (std::size_t k = 0; k < field.size(); ++k) field[k] = rnd(std::uint32_t(k) * 7u + 3u) * (k % 5 == 0 ? -1.0f : 1.0f);
        std::vector<float> fast(std::size_t(m.led_count())), split(fast.size(), -1.0f), slow(fast.size());
        m.gather(field, fast);
        m.gather_leds(field, split, 0, 700);
        m.gather_leds(field, split, 700, m.led_count());
        m.gather_portable(field, slow);
        // The splat's vectorized rows (8 cells at a time, a masked tail) against the portable loop.
        std::vector<float> drive(std::size_t(m.led_count()));
        for (std::size_t i = 0; i < drive.size(); ++i) drive[i] = i % 7 == 0 ? 0.0f : rnd(std::uint32_t(i) + 77u);
        std::vector<float> grid_fast(m.grid_size()), grid_slow(m.grid_size());
        m.splat(drive, grid_fast);
        m.splat_portable(drive, grid_slow);
        int grid_differ = 0;
        for (std::size_t k = 0; k < grid_fast.size(); ++k)
            grid_differ += std::bit_cast<std::uint32_t>(grid_fast[k]) != std::bit_cast<std::uint32_t>(grid_slow[k]);
        EXPECT_EQ(grid_differ, 0) << cell;
        int differ = 0;
        for (std::size_t i = 0; i < fast.size(); ++i)
            differ += (std::bit_cast<std::uint32_t>(fast[i]) != std::bit_cast<std::uint32_t>(slow[i])) +
                      (std::bit_cast<std::uint32_t>(split[i]) != std::bit_cast<std::uint32_t>(slow[i]));
        EXPECT_EQ(differ, 0) << cell;
    }
}

// Zerman's refinement split over threads (grid rows for the splat and error, LEDs
// for the gather and update) gives the one-thread drive values bit for bit, and the
// same iteration count and final change.
TEST(HdrMethods, ZermanRefinementSplitMatchesOneThread) {
    const HdrDisplay d = display_from(small_json("", R"("psf": {"type": "gaussian", "sigma_px": 9})", 10));
    const DualModulation dm(d);
    const Image target = hdr_sunlit_scene(96, 64);
    MethodParams p;
    p.method = Method::zerman2016;
    set_thread_count(1);
    const LedFrame one = dm.solve(target, p);
    set_thread_count(2);
    ::setenv("COMPDISP_HDR_REFINE_SPLIT", "always", 1);
    const LedFrame split = dm.solve(target, p);
    ::setenv("COMPDISP_HDR_REFINE_SPLIT", "never", 1);
    const LedFrame serial = dm.solve(target, p);
    ::unsetenv("COMPDISP_HDR_REFINE_SPLIT");
    set_thread_count(0);
    EXPECT_GE(one.iterations, 3);
    for (const LedFrame* f : {&split, &serial}) {
        EXPECT_EQ(f->iterations, one.iterations);
        EXPECT_EQ(f->final_change_pu, one.final_change_pu);
        ASSERT_EQ(f->drive.size(), one.drive.size());
        int differ = 0;
        for (std::size_t i = 0; i < one.drive.size(); ++i)
            differ += std::bit_cast<std::uint32_t>(f->drive[i]) != std::bit_cast<std::uint32_t>(one.drive[i]);
        EXPECT_EQ(differ, 0);
    }
}

// The solve pass's cell-row histogram: the AVX-512 form against the portable
// one, bit for bit, and both against a direct count and a double-precision sum,
// on rows that share one octave, straddle two or more, sit at the clamped ends
// or are zero, for lengths that fill whole and partial 16-sample steps.
TEST(HdrSolvePass, CellRowHistogramFormsAgreeBitForBit) {
    const bool wide = core::cpu_simd_level() >= core::SimdLevel::avx512;
    constexpr int kOctaves = 24;
    std::vector<float> dv(200);
    int multi = 0;
    for (std::uint32_t trial = 0; trial < 3000; ++trial) {
        const int n = 1 + int(trial % 131);
        const float base = std::ldexp(1.0f, int(trial % 40) - 14);  // octaves below, inside and above the histogram
        const int spread = int(trial % 4);                            // 0: one octave; up to 3 more
        for (int i = 0; i < n; ++i) {
            const float r = rnd(trial * 256u + std::uint32_t(i));
            const float octaves = std::ldexp(1.0f, int(rnd(trial * 256u + std::uint32_t(i) + 7777u) * float(spread + 1)));
            dv[std::size_t(i)] = trial % 7 == 0 ? 0.0f : base * (1.0f + 0.999f * r) * octaves;
        }
        std::vector<float> sum(kOctaves, 1.5f), sum_wide(kOctaves, 1.5f);  // added to: start from a non-zero sum
        std::vector<std::uint32_t> count(kOctaves, 3u), count_wide(kOctaves, 3u);
        detail::cell_row_histogram(dv.data(), n, sum.data(), count.data());
        std::vector<double> want_sum(kOctaves, 1.5);
        std::vector<std::uint32_t> want_count(kOctaves, 3u);
        for (int i = 0; i < n; i += 2) {
            want_sum[std::size_t(detail::octave_of(dv[std::size_t(i)]))] += dv[std::size_t(i)];
            ++want_count[std::size_t(detail::octave_of(dv[std::size_t(i)]))];
        }
        int present = 0;
        for (int b = 0; b < kOctaves; ++b) {
            EXPECT_EQ(count[std::size_t(b)], want_count[std::size_t(b)]) << trial << " octave " << b;
            EXPECT_NEAR(sum[std::size_t(b)], want_sum[std::size_t(b)], 1e-5 * want_sum[std::size_t(b)]) << trial << " octave " << b;
            present += want_count[std::size_t(b)] > 3u;
        }
        multi += present > 1;
        if (!wide) continue;
        detail::cell_row_histogram_avx512(dv.data(), n, sum_wide.data(), count_wide.data());
        for (int b = 0; b < kOctaves; ++b) {
            EXPECT_EQ(count_wide[std::size_t(b)], count[std::size_t(b)]) << trial << " octave " << b;
            EXPECT_EQ(std::bit_cast<std::uint32_t>(sum_wide[std::size_t(b)]), std::bit_cast<std::uint32_t>(sum[std::size_t(b)]))
                << trial << " octave " << b;
        }
    }
    EXPECT_GT(multi, 1000);  // rows over several octaves are exercised
    if (!wide) GTEST_SKIP() << "no AVX-512: the portable form was checked alone";
}

// The refinement's PU21 of a row of cells (scaled: its black, B * leak), in its
// AVX-512 form, against pu21_fast value by value, bit for bit: below, inside and
// above PU21's range, its ends exactly, zero, and a length with a scalar tail.
TEST(HdrPu21Fast, RowFormsMatchTheScalarBitForBit) {
    std::vector<float> in;
    for (int k = 0; k <= 4000; ++k) in.push_back(float(std::pow(10.0, -4.0 + 9.0 * k / 4000.0)));  // 1e-4 ... 1e5 cd/m²
    for (float v : {0.0f, 0.005f, 10000.0f, std::nextafter(0.005f, 1.0f), std::nextafter(10000.0f, 0.0f)}) in.push_back(v);
    const bool wide = core::cpu_simd_level() >= core::SimdLevel::avx512;
    for (const float scale : {1.0f, 0.005f})
        for (const bool w : {false, wide}) {
            std::vector<float> out(in.size(), -1.0f);
            detail::pu21_fast_row(in.data(), int(in.size()), scale, out.data(), w);
            int wrong = 0;
            for (std::size_t i = 0; i < in.size(); ++i)
                wrong += std::bit_cast<std::uint32_t>(out[i]) != std::bit_cast<std::uint32_t>(pu21_fast(in[i] * scale));
            EXPECT_EQ(wrong, 0) << "scale " << scale << " wide " << w;
        }
    EXPECT_EQ(in.size() % 16, 6u);  // a scalar tail
}

// The table PU21 used by the solver and the halo metric, against the formula.
TEST(HdrPu21Fast, WithinOneHundredthOfPu21) {
    double worst = 0;
    for (int k = 0; k <= 100000; ++k) {
        const double nits = std::pow(10.0, -3.0 + 8.0 * k / 100000.0);  // 0.001 ... 100000 cd/m², beyond both ends
        worst = std::max(worst, std::abs(double(pu21_fast(float(nits))) - pu21_encode(nits)));
    }
    EXPECT_LT(worst, 0.01);
    EXPECT_FLOAT_EQ(pu21_fast(0.0f), float(pu21_encode(0.0)));
    EXPECT_FLOAT_EQ(pu21_fast(1e6f), float(pu21_encode(1e6)));
}

TEST(HdrCompensate, ReproducesInRangeTargetsAndAgreesWithSimulate) {
    const HdrDisplay d = display_from(small_json("", R"("psf": {"type": "gaussian", "sigma_px": 9})", 12));
    const DualModulation dm(d);
    // A smooth target inside the display's range: local dimming shows it within the 12-bit step.
    Image target(96, 64, 3);
    target.set_nits_per_unit(1.0f);
    // A smooth bump away from the edges (where the full-on backlight falls off).
    for (int y = 0; y < 64; ++y)
        for (int x = 0; x < 96; ++x) {
            const double r2 = (x - 47.5) * (x - 47.5) + (y - 31.5) * (y - 31.5);
            for (int c = 0; c < 3; ++c) target.at(x, y, c) = float((2.0 + 400.0 * std::exp(-r2 / (2 * 20.0 * 20.0))) * (1.0 - 0.2 * c));
        }
    for (Method m : {Method::seetzen2004, Method::zerman2016, Method::global_dimming, Method::full_backlight}) {
        MethodParams p;
        p.method = m;
        LedFrame leds = dm.solve(target, p);
        dm.finalize(leds);
        const FrameResult r = dm.compensate(target, leds);
        if (m != Method::seetzen2004) {
            EXPECT_EQ(r.stats.clipped_bright, 0u) << method_name(m);
        }
        EXPECT_GT(pu21_psnr(target, r.perceived), m == Method::full_backlight ? 30.0 : 40.0) << method_name(m);
        // The fused pass and the forward model from the signals give the same bits.
        const Image again = dm.simulate(leds, r.lcd);
        EXPECT_TRUE(std::equal(again.values().begin(), again.values().end(), r.perceived.values().begin())) << method_name(m);
    }
}

TEST(HdrMethods, BaselinesPowerCapAndZermanBeatsSeetzen) {
    const std::string json = small_json(R"(, "power": {"led_watts": 1, "static_watts": 5, "max_total_watts": 25})");
    const HdrDisplay d = display_from(json);
    const DualModulation dm(d);
    const Image night = hdr_night_scene(96, 64);
    MethodParams p;
    p.method = Method::full_backlight;
    LedFrame full = dm.solve(night, p);
    dm.finalize(full);
    // 48 LEDs at 1 W would draw 53 W; the cap scales them to 20 W of LED power.
    EXPECT_NEAR(full.power_watts, 25.0, 48 * 0.5 / 255 + 1e-6);
    for (float v : full.drive) EXPECT_NEAR(v, 20.0 / 48, 1.0 / 255);
    p.method = Method::global_dimming;
    const HdrDisplay uncapped = display_from(small_json());
    const DualModulation du(uncapped);
    // One 500 cd/m² pixel at the centre of a black frame: the lowest uniform drive
    // that shows it is 500 / (full-on backlight there), everywhere.
    Image dot(96, 64, 1, 0.0f);
    dot.at(48, 32, 0) = 500.0f;
    LedFrame g = du.solve(dot, p);
    const std::vector<float> ones(g.drive.size(), 1.0f);
    const double level = 500.0 / du.solver_model().exact(49, 33, ones);  // the dot's solver cell centre
    for (float v : g.drive) {
        EXPECT_NEAR(v, level, 1.0 / 255);
        EXPECT_FLOAT_EQ(v, g.drive.front());
    }
    // On the night scene (lights far above peak, dark surround), Zerman's dilated
    // target keeps the lights and the dark; Seetzen's square-root split loses one or the other.
    const Image n = hdr_night_scene(192, 128);
    const HdrDisplay big = display_from(R"({"type": "hdr", "lcd": {"width": 192, "height": 128, "bits": 8, "leakage": 0.005},
        "backlight": {"peak_nits": 4000, "layout": {"grid": "hex", "columns": 16, "rows": 11}}})");
    const DualModulation db(big);
    double psnr[2];
    for (int k = 0; k < 2; ++k) {
        p.method = k == 0 ? Method::seetzen2004 : Method::zerman2016;
        LedFrame l = db.solve(n, p);
        db.finalize(l);
        psnr[k] = pu21_psnr(n, db.compensate(n, l).perceived);
        if (k == 1) {
            EXPECT_LE(l.iterations, p.max_iterations);
        }
    }
    EXPECT_GT(psnr[1], psnr[0]);
}

// The demo's display (a SIM2-like grid of 2202 LEDs, 8-bit drive) at a quarter of
// its size, night scene: the ground is lit by less than half an LED code's worth
// of backlight. Zerman's refinement measures its error on the drive rounded to
// LED codes; on float drives it settled those LEDs below half a code, the
// rounding turned them off and the ground went black (PU21-PSNR 26 vs Seetzen's
// 32 dB at the demo's size).
TEST(HdrMethods, ZermanKeepsDimRegionsLitThroughLedQuantization) {
    const HdrDisplay d = display_from(R"({"type": "hdr", "lcd": {"width": 480, "height": 270, "bits": 8, "leakage": 0.005},
        "backlight": {"peak_nits": 4250, "bits": 8, "layout": {"grid": "hex", "columns": 60, "rows": 37, "short_odd_rows": true},
                      "psf": {"type": "gaussian"}}})");
    const DualModulation dm(d);
    const Image night = hdr_night_scene(480, 270);
    double psnr[2];
    std::size_t dark[2];
    for (int k = 0; k < 2; ++k) {
        const FrameResult r = show(dm, night, k == 0 ? Method::seetzen2004 : Method::zerman2016).r;
        psnr[k] = pu21_psnr(night, r.perceived);
        // Pixels of visible content (above 0.01 cd/m²) shown at less than a tenth of it.
        dark[k] = 0;
        for (std::size_t i = 0; i < night.values().size(); ++i) dark[k] += night.values()[i] > 0.01f && r.perceived.values()[i] < 0.1f * night.values()[i];
    }
    EXPECT_GT(psnr[1], psnr[0]) << "zerman " << psnr[1] << " seetzen " << psnr[0];
    EXPECT_LT(dark[1], night.values().size() / 1000) << dark[1];
}

TEST(HdrVideo, TemporalFilterTimeConstants) {
    TemporalFilter f;
    f.frame_rate_hz = 100.0;
    f.rise_ms = 0;
    f.fall_ms = 50;
    std::vector<float> prev{1.0f, 0.0f}, d{0.0f, 1.0f};
    // A step down decays as exp(-t / tau): after 5 frames (50 ms) at 1/e.
    std::vector<float> cur = prev;
    for (int k = 0; k < 5; ++k) {
        std::vector<float> next{0.0f, 1.0f};
        temporal_filter(f, cur, next);
        cur = next;
    }
    EXPECT_NEAR(cur[0], std::exp(-1.0), 1e-5);
    EXPECT_FLOAT_EQ(cur[1], 1.0f);  // rise 0: immediate (no clipping when content brightens)
}

TEST(HdrContrast, ClosedFormForTheBaselines) {
    const HdrDisplay d = display_from(small_json());
    const DualModulation dm(d);
    MethodParams p;
    p.method = Method::full_backlight;
    const ContrastResult full = measure_contrast(dm, p);
    EXPECT_NEAR(full.sequential, 100.0, 1e-3);  // 1 / leakage
    EXPECT_NEAR(full.ansi, 100.0, 1e-3);
    p.method = Method::zerman2016;
    const ContrastResult local = measure_contrast(dm, p);
    EXPECT_TRUE(std::isinf(local.sequential));  // LEDs off for black, no ambient light
    EXPECT_GT(local.ansi, 100.0);
    // Ambient light adds its reflection to black: finite contrast.
    const HdrDisplay lit = display_from(small_json(R"(, "viewer": {"ambient_lux": 100, "reflectivity": 0.02})"));
    const DualModulation dl(lit);
    const ContrastResult c = measure_contrast(dl, p);
    EXPECT_NEAR(c.black_nits, 100 * 0.02 / 3.14159265358979, 1e-4);
}

// The 4K mini-LED example (10-bit panel with a measured LUT, super-Gaussian PSF,
// power caps) through the whole generate + simulate pipeline at full size.
TEST(HdrExamples, MiniLedTvAtFullSize) {
    const Config c = Config::load(std::string(COMPDISP_SOURCE_DIR) + "/examples/hdr/miniled_tv_512.json");
    const HdrDisplay d = parse_display(c.root());
    c.require_all_keys_known();
    EXPECT_EQ(d.backlight.layout.count(), 512);
    ASSERT_EQ(d.lcd.lut.size(), 1024u);
    EXPECT_DOUBLE_EQ(d.lcd.lut.front(), 0.0);
    EXPECT_DOUBLE_EQ(d.lcd.lut.back(), 1.0);
    const DualModulation dm(d);
    const Image scene = hdr_sunlit_scene(3840, 2160);
    LedFrame leds = dm.solve(scene, d.method);
    dm.finalize(leds);
    EXPECT_LE(leds.power_watts, 260.0 + 512 * 0.6 / 4095);  // the whole-set cap (within one LED code each)
    for (float v : leds.drive) EXPECT_LE(v, 0.5f / 0.6f + 1.0f / 4095);  // the per-zone cap
    const FrameResult r = dm.compensate(scene, leds);
    EXPECT_EQ(r.lcd.bits(), 10);
    EXPECT_GT(pu21_psnr(scene, r.perceived), 14.0);  // much of the sky is above this TV's 1500 cd/m² and the cap dims it further
}

TEST(HdrParams, BadValuesNameTheField) {
    auto message = [](const std::string& json) {
        try {
            display_from(json);
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string("no error");
    };
    EXPECT_NE(message(small_json(R"(, "power": {"static_watts": 30, "min_led_drive": 0.1, "led_watts": 1, "max_total_watts": 30})"))
                  .find("/power/max_total_watts: power cap below what black needs"),
              std::string::npos);
    EXPECT_NE(message(small_json("", R"("psf": {"type": "gaussian", "sigma_px": 2, "radius_px": 3})")).find("/backlight/psf/radius_px"),
              std::string::npos);
    EXPECT_NE(message(R"({"type": "hdr", "method": {"name": "magic"}})").find("unknown method"), std::string::npos);
}

}  // namespace
}  // namespace compdisp::hdr
