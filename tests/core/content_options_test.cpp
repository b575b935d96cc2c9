// Content options: encoding specs, fitting content to a display, negatives in
// HDR content, and the light-field manifest's encoding and geometry keys.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include <fmt/format.h>

#include "core/color.h"
#include "core/content_options.h"
#include "core/image_io.h"
#include "core/lightfield.h"
#include "test_util.h"

using namespace compdisp;
using compdisp::test_util::fresh_temp_dir;
using compdisp::test_util::write_bytes;

using compdisp::test_util::expect_user_error;

TEST(ContentOptions, ParsesEncodingSpecs) {
    using K = TransferSpec::Kind;
    EXPECT_EQ(parse_encoding("linear", "f", "--encoding").kind, K::linear);
    EXPECT_EQ(parse_encoding("srgb", "f", "--encoding").kind, K::srgb);
    EXPECT_EQ(parse_encoding("pq", "f", "--encoding").kind, K::pq);
    EXPECT_EQ(parse_encoding("hlg", "f", "--encoding").kind, K::hlg);
    EXPECT_EQ(parse_encoding("gamma:2.4", "f", "--encoding"), (TransferSpec{K::gamma, 2.4}));
    EXPECT_EQ(parse_encoding("gamma2.2", "f", "--encoding"), (TransferSpec{K::gamma, 2.2}));
    EXPECT_EQ(to_string(parse_encoding("gamma:1.8", "", "")), "gamma:1.8");
    for (const std::string bad : {"sRGB", "gamma", "gamma:", "gamma:0", "gamma:-1", "gamma:11", "gamma:2.2x", "", "rec709"}) {
        const UserError e = expect_user_error([&] { parse_encoding(bad, "lf.json", "/encoding"); });
        EXPECT_EQ(e.where().file, "lf.json") << bad;
        EXPECT_EQ(e.where().field, "/encoding");
        EXPECT_EQ(e.where().allowed, encoding_choices());
        EXPECT_EQ(e.where().found, bad.empty() ? "nothing" : bad);
    }
}

TEST(ContentOptions, EncodingOfIntegerFilesIsChosenAtRead) {
    const auto dir = fresh_temp_dir();
    CodeImage codes(2, 1, 4, 8);
    for (std::size_t i = 0; i < codes.value_count(); ++i) codes.data()[i] = 128;
    write_png(dir / "a.png", codes);
    const float v = 128.0f / 255.0f;
    // Default unchanged: sRGB-tagged code values.
    const Image def = read_image(dir / "a.png");
    EXPECT_EQ(def.encoding(), Encoding::srgb);
    EXPECT_FLOAT_EQ(def.at(0, 0, 0), v);
    ReadOptions o;
    o.encoding = parse_encoding("pq", "", "");
    EXPECT_EQ(read_image(dir / "a.png", nullptr, o).encoding(), Encoding::pq);
    o.encoding = parse_encoding("linear", "", "");
    EXPECT_EQ(read_image(dir / "a.png", nullptr, o).encoding(), Encoding::linear);
    // A power law is decoded at read: linear light, alpha untouched.
    o.encoding = parse_encoding("gamma:2.2", "", "");
    const Image g = read_image(dir / "a.png", nullptr, o);
    EXPECT_EQ(g.encoding(), Encoding::linear);
    EXPECT_NEAR(g.at(1, 0, 2), std::pow(v, 2.2f), 1e-6);
    EXPECT_FLOAT_EQ(g.at(1, 0, 3), v);
}

TEST(ContentOptions, FitRefuseNamesTheFlag) {
    EXPECT_EQ(parse_fit("crop", "", "--fit"), Fit::crop);
    const UserError bad = expect_user_error([] { parse_fit("stretch", "d.json", "--fit"); });
    EXPECT_EQ(bad.where().allowed, "refuse, scale, crop, pad");
    EXPECT_EQ(bad.where().found, "stretch");
    const Image img(8, 4, 3, 0.5f);
    const UserError e = expect_user_error([&] { fit_image(img, 16, 16, Fit::refuse, "in.png"); });
    EXPECT_EQ(e.where().file, "in.png");
    EXPECT_EQ(e.where().field, "size");
    EXPECT_NE(e.where().allowed.find("16x16"), std::string::npos);
    EXPECT_NE(e.where().allowed.find("--fit scale|crop|pad"), std::string::npos);
    EXPECT_EQ(e.where().found, "8x4");
    // The right size passes whatever the fit.
    EXPECT_TRUE(fit_image(img, 8, 4, Fit::refuse, "in.png").same_shape(img));
}

TEST(ContentOptions, FitScaleCropPadKeepMetadata) {
    // A linear image in cd/m²: left half 10, right half 100.
    Image img(40, 20, 3, 10.0f);
    img.set_nits_per_unit(1.0f);
    for (int y = 0; y < 20; ++y)
        for (int x = 20; x < 40; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = 100.0f;
    const Image s = fit_image(img, 20, 20, Fit::scale, "x.exr");
    ASSERT_EQ(s.width(), 20);
    ASSERT_EQ(s.height(), 20);
    EXPECT_EQ(s.nits_per_unit(), std::optional<float>(1.0f));
    EXPECT_NEAR(s.at(2, 10, 0), 10.0f, 1e-3);
    EXPECT_NEAR(s.at(17, 10, 0), 100.0f, 1e-3);
    for (float v : s.values()) EXPECT_GE(v, 0.0f);  // ringing clipped
    // Crop: scale to cover 20x20 (40x20 stays), cut the centre 20 columns: half 10, half 100.
    const Image c = fit_image(img, 20, 20, Fit::crop, "x.exr");
    ASSERT_EQ(c.width(), 20);
    EXPECT_NEAR(c.at(0, 0, 1), 10.0f, 1e-3);
    EXPECT_NEAR(c.at(19, 19, 1), 100.0f, 1e-3);
    // Pad: scaled to 20x10 inside 20x20, black above and below.
    const Image p = fit_image(img, 20, 20, Fit::pad, "x.exr");
    ASSERT_EQ(p.height(), 20);
    EXPECT_EQ(p.at(10, 0, 0), 0.0f);
    EXPECT_EQ(p.at(10, 19, 0), 0.0f);
    EXPECT_NEAR(p.at(2, 10, 0), 10.0f, 1e-2);
    EXPECT_NEAR(p.at(17, 10, 0), 100.0f, 1e-2);
    // Encoded content keeps its encoding, values stay in [0, 1]; pad alpha is opaque.
    Image srgb(30, 10, 4, 1.0f, Encoding::srgb);
    const Image q = fit_image(srgb, 10, 10, Fit::pad, "y.png");
    EXPECT_EQ(q.encoding(), Encoding::srgb);
    EXPECT_EQ(q.at(5, 0, 0), 0.0f);
    EXPECT_EQ(q.at(5, 0, 3), 1.0f);
    EXPECT_NEAR(q.at(5, 5, 0), 1.0f, 1e-4);
    const Image scaled = fit_image(srgb, 7, 13, Fit::scale, "y.png");  // named: a span of a temporary would dangle
    for (float v : scaled.values()) {
        EXPECT_GE(v, 0.0f);
        EXPECT_LE(v, 1.0f);
    }
}

TEST(ContentOptions, SmallNegativesAreClampedAndCounted) {
    Image img(4, 2, 3, 1.0f);
    img.at(3, 1, 0) = 1000.0f;      // peak: tolerance 1 at 1e-3
    img.at(0, 0, 1) = -2.0e-4f;     // colour-conversion residue
    img.at(1, 0, 2) = -0.999f;
    Image copy = img;
    const HdrCleanReport r = clean_hdr_values(img, NegativePolicy::clamp, kNegativeTolerance, "photo.exr");
    EXPECT_EQ(r.clamped, 2u);
    EXPECT_DOUBLE_EQ(r.peak, 1000.0);
    EXPECT_NEAR(r.most_negative, -0.999, 1e-6);
    EXPECT_NEAR(r.tolerance_abs, 1.0, 1e-12);
    EXPECT_EQ(img.at(0, 0, 1), 0.0f);
    EXPECT_EQ(img.at(1, 0, 2), 0.0f);
    EXPECT_EQ(r.to_json()["negatives_clamped"], 2);
    // --negative error refuses the first negative, printed readably.
    const UserError e = expect_user_error([&] { clean_hdr_values(copy, NegativePolicy::error, kNegativeTolerance, "photo.exr"); });
    EXPECT_EQ(e.where().file, "photo.exr");
    EXPECT_EQ(e.where().field, "pixel (0, 0) channel 1");
    EXPECT_EQ(e.where().found, "-0.0002");
    EXPECT_NE(e.where().allowed.find(">= 0"), std::string::npos);
    EXPECT_EQ(e.problem(), "negative luminance");
    // No negatives: nothing to report.
    Image clean(2, 2, 1, 0.5f);
    EXPECT_EQ(clean_hdr_values(clean, NegativePolicy::error, kNegativeTolerance, "c.exr").clamped, 0u);
}

TEST(ContentOptions, NegativesBelowTheToleranceAndNonFiniteAreRefused) {
    Image img(3, 3, 4, 1.0f);  // RGBA: alpha is not light
    img.at(2, 2, 3) = -5.0f;   // ignored (alpha)
    img.at(1, 2, 0) = -0.0123456789f;
    const Image before = img;
    const UserError e = expect_user_error([&] { clean_hdr_values(img, NegativePolicy::clamp, kNegativeTolerance, "bad.exr"); });
    EXPECT_EQ(e.where().file, "bad.exr");
    EXPECT_EQ(e.where().field, "pixel (1, 2) channel 0");
    EXPECT_EQ(e.where().found, "-0.0123457");
    EXPECT_NE(e.where().allowed.find(">= -0.001"), std::string::npos);
    EXPECT_EQ(img.at(2, 2, 3), -5.0f);
    for (std::size_t i = 0; i < img.value_count(); ++i) EXPECT_EQ(img.data()[i], before.data()[i]);  // untouched
    // A larger tolerance takes it.
    EXPECT_EQ(clean_hdr_values(img, NegativePolicy::clamp, 0.05, "bad.exr").clamped, 1u);
    for (float poison : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
        Image p(3, 2, 3, 1.0f);
        p.at(2, 1, 1) = poison;
        const UserError n = expect_user_error([&] { clean_hdr_values(p, NegativePolicy::clamp, 1.0, "p.exr"); });
        EXPECT_EQ(n.where().field, "pixel (2, 1) channel 1");
        EXPECT_EQ(n.where().allowed, "finite values");
        EXPECT_NE(n.problem().find(std::isnan(poison) ? "NaN" : "infinite"), std::string::npos);
    }
    EXPECT_EQ(parse_negative_policy("error", "", "--negative"), NegativePolicy::error);
    const UserError b = expect_user_error([] { parse_negative_policy("ignore", "", "--negative"); });
    EXPECT_EQ(b.where().field, "--negative");
    EXPECT_EQ(b.where().allowed, "clamp, error");
    EXPECT_EQ(parse_scene_fit("none", "", "--scene-fit"), SceneFit::none);
    EXPECT_EQ(expect_user_error([] { parse_scene_fit("auto", "", "--scene-fit"); }).where().allowed, "fit, none");
    // The defaults the framework carries.
    const ContentOptions defaults;
    EXPECT_FALSE(defaults.encoding);
    EXPECT_EQ(defaults.fit, Fit::refuse);
    EXPECT_EQ(defaults.negative, NegativePolicy::clamp);
    EXPECT_EQ(defaults.scene_fit, SceneFit::fit);
}

namespace {
void write_views(const std::filesystem::path& dir, int w, int h) {
    std::filesystem::create_directories(dir / "v");
    CodeImage img(w, h, 3, 8);
    for (std::size_t i = 0; i < img.value_count(); ++i) img.data()[i] = 128;
    for (int i = 0; i < 4; ++i) write_png(dir / "v" / fmt::format("view_{}_{}.png", i / 2, i % 2), img);
}
std::string manifest(const std::string& extra) {
    return R"({"type": "lightfield", "folder": "v")" + extra + "}";
}
}  // namespace

TEST(ContentOptions, ManifestEncodingAndGeometry) {
    const auto dir = fresh_temp_dir();
    write_views(dir, 8, 4);
    write_bytes(dir / "plain.json", manifest(""));
    const LightField plain = load_lightfield(dir / "plain.json");
    EXPECT_EQ(plain.view(0, 0).encoding(), Encoding::srgb);
    EXPECT_FALSE(plain.geometry().pitch_mm);
    EXPECT_FALSE(plain.geometry().fov_given);

    write_bytes(dir / "gamma.json", manifest(R"(, "encoding": "gamma:2.0", "fov_deg": 12, "size_mm": [4, 2])"));
    const LightField g = load_lightfield(dir / "gamma.json");
    EXPECT_EQ(g.view(1, 1).encoding(), Encoding::linear);
    EXPECT_NEAR(g.view(1, 1).at(0, 0, 0), std::pow(128.0f / 255.0f, 2.0f), 1e-6);
    EXPECT_DOUBLE_EQ(*g.geometry().pitch_mm, 0.5);
    EXPECT_TRUE(g.geometry().fov_given);
    // An explicit encoding (a flag) overrides the manifest's.
    ReadOptions flag;
    flag.encoding = parse_encoding("pq", "", "--encoding");
    EXPECT_EQ(load_lightfield(dir / "gamma.json", flag).view(0, 0).encoding(), Encoding::pq);

    write_bytes(dir / "pitch.json", manifest(R"(, "pitch_mm": 0.3)"));
    EXPECT_DOUBLE_EQ(*load_lightfield(dir / "pitch.json").geometry().pitch_mm, 0.3);
    write_bytes(dir / "agree.json", manifest(R"(, "pitch_mm": 0.501, "size_mm": [4, 2])"));
    EXPECT_DOUBLE_EQ(*load_lightfield(dir / "agree.json").geometry().pitch_mm, 0.501);

    write_bytes(dir / "enc.json", manifest(R"(, "encoding": "rec709")"));
    UserError e = expect_user_error([&] { load_lightfield(dir / "enc.json"); });
    EXPECT_EQ(e.where().file, (dir / "enc.json").string());
    EXPECT_EQ(e.where().field, "/encoding");
    EXPECT_EQ(e.where().found, "rec709");
    write_bytes(dir / "contra.json", manifest(R"(, "pitch_mm": 0.25, "size_mm": [4, 2])"));
    e = expect_user_error([&] { load_lightfield(dir / "contra.json"); });
    EXPECT_EQ(e.where().field, "/pitch_mm");
    EXPECT_NE(e.where().allowed.find("0.5"), std::string::npos);
    EXPECT_EQ(e.where().found, "0.25");
    write_bytes(dir / "aspect.json", manifest(R"(, "size_mm": [4, 4])"));
    e = expect_user_error([&] { load_lightfield(dir / "aspect.json"); });
    EXPECT_EQ(e.where().field, "/size_mm");
    EXPECT_NE(e.where().allowed.find("square pixels"), std::string::npos);
    write_bytes(dir / "neg.json", manifest(R"(, "pitch_mm": -1)"));
    EXPECT_EQ(expect_user_error([&] { load_lightfield(dir / "neg.json"); }).where().field, "/pitch_mm");
}
