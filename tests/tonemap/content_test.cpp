// Loading HDR scenes as users have them: small negatives from colour conversion.
#include <gtest/gtest.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "tests/core/test_util.h"
#include "displays/tonemap/family.h"

using namespace compdisp;
using namespace compdisp::tonemap;

namespace {
std::filesystem::path write_photo(const std::filesystem::path& dir, const std::string& name, float poison) {
    Image img(16, 8, 3, 50.0f);
    img.at(15, 7, 1) = 4000.0f;
    img.at(3, 2, 2) = poison;
    img.at(4, 2, 0) = -1e-5f;
    write_exr(dir / name, img, ExrPixelType::float32);
    return dir / name;
}
}  // namespace

TEST(TonemapContent, TinyNegativesAreClampedAndCounted) {
    const auto dir = test_util::fresh_temp_dir();
    const auto p = write_photo(dir, "photo.exr", -0.0004f);
    const LoadedScene s = load_scene(p, std::nullopt);
    EXPECT_EQ(s.clean.clamped, 2u);
    EXPECT_EQ(s.scene.at(3, 2, 2), 0.0f);
    EXPECT_EQ(s.scene.at(4, 2, 0), 0.0f);
    EXPECT_EQ(s.scene.channels(), 3);
    // --negative error: refused, the value printed readably.
    ContentOptions strict;
    strict.negative = NegativePolicy::error;
    try {
        load_scene(p, std::nullopt, strict);
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, p.string());
        EXPECT_EQ(e.where().field, "pixel (3, 2) channel 2");
        EXPECT_EQ(e.where().found, "-0.0004");
    }
}

TEST(TonemapContent, NegativesBelowTheToleranceAreRefused) {
    const auto dir = test_util::fresh_temp_dir();
    const auto p = write_photo(dir, "signed.exr", -40.0f);  // 1 % of the 4000 cd/m² peak
    try {
        load_scene(p, std::nullopt);
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "pixel (3, 2) channel 2");
        EXPECT_EQ(e.where().found, "-40");
        EXPECT_NE(e.where().allowed.find(">= -4 "), std::string::npos) << e.what();
        EXPECT_EQ(e.problem(), "negative luminance");
    }
}

TEST(TonemapContent, IntegerFilesNeedAnAbsoluteEncoding) {
    const auto dir = test_util::fresh_temp_dir();
    CodeImage codes(4, 2, 3, 16);
    for (std::size_t i = 0; i < codes.value_count(); ++i) codes.data()[i] = 40000;
    write_png(dir / "pq.png", codes);
    EXPECT_THROW(load_scene(dir / "pq.png", std::nullopt), UserError);
    ContentOptions pq;
    pq.encoding = parse_encoding("pq", "", "--encoding");
    const LoadedScene s = load_scene(dir / "pq.png", std::nullopt, pq);
    EXPECT_NEAR(s.scene.at(0, 0, 0), pq_eotf(40000.0 / 65535.0), 1e-2);
}
