#include <gtest/gtest.h>

#include <cmath>

#include "core/image_io.h"
#include "core/lightfield.h"
#include "core/sequence.h"
#include "test_util.h"

using namespace compdisp;
using compdisp::test_util::fresh_temp_dir;

namespace {
void write_view(const std::filesystem::path& p, int r, int c, int w = 6, int h = 4) {
    CodeImage img(w, h, 3, 8);
    for (std::size_t i = 0; i < img.value_count(); ++i) img.data()[i] = std::uint16_t(r * 40 + c);
    write_png(p, img);
}
}  // namespace

TEST(LightField, ParsesViewNames) {
    EXPECT_EQ(parse_view_name("view_03_05.png"), std::make_pair(3, 5));
    EXPECT_EQ(parse_view_name("r03_c05.png"), std::make_pair(3, 5));
    EXPECT_EQ(parse_view_name("02-11.exr"), std::make_pair(2, 11));
    EXPECT_EQ(parse_view_name("out_01_02_-381.787109_1131.567383_.png"), std::make_pair(1, 2));
    EXPECT_FALSE(parse_view_name("image.png").has_value());
    EXPECT_FALSE(parse_view_name("view_3.png").has_value());
}

TEST(LightField, LoadsAFolderGridInRowColumnOrder) {
    const auto dir = fresh_temp_dir();
    for (int r = 0; r < 2; ++r)
        for (int c = 0; c < 3; ++c) write_view(dir / fmt::format("view_{:02}_{:02}.png", r, c), r, c);
    LightFieldGeometry g;
    g.fov_x_deg = 20;
    const LightField lf = load_lightfield_folder(dir, g);
    EXPECT_EQ(lf.rows(), 2);
    EXPECT_EQ(lf.cols(), 3);
    EXPECT_EQ(lf.width(), 6);
    EXPECT_NEAR(lf.view(1, 2).at(0, 0, 0), (40 + 2) / 255.0f, 1e-6);
    // Views evenly spaced over the field of view, symmetric about the centre.
    EXPECT_NEAR(lf.view_slope_x(0), -std::tan(10.0 * M_PI / 180), 1e-12);
    EXPECT_NEAR(lf.view_slope_x(1), 0.0, 1e-12);
    EXPECT_NEAR(lf.view_slope_x(2), std::tan(10.0 * M_PI / 180), 1e-12);
}

TEST(LightField, MissingViewAndSizeMismatchAreErrors) {
    const auto dir = fresh_temp_dir();
    write_view(dir / "view_00_00.png", 0, 0);
    write_view(dir / "view_01_01.png", 1, 1);
    EXPECT_THROW(load_lightfield_folder(dir), UserError);  // (0,1) and (1,0) missing
    write_view(dir / "view_00_01.png", 0, 1);
    write_view(dir / "view_01_00.png", 1, 0, 7, 4);
    try {
        load_lightfield_folder(dir);
        FAIL();
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("view_01_00.png"), std::string::npos);
    }
}

TEST(LightField, LoadsAJsonManifest) {
    const auto dir = fresh_temp_dir();
    std::filesystem::create_directories(dir / "v");
    for (int i = 0; i < 4; ++i) write_view(dir / "v" / fmt::format("img{}.png", i), i / 2, i % 2);
    compdisp::test_util::write_bytes(dir / "lf.json", R"({
        "type": "lightfield", "rows": 2, "cols": 2, "fov_deg": [12, 8], "size_mm": [120, 80],
        "views": ["v/img0.png", "v/img1.png", "v/img2.png", "v/img3.png"] })");
    const LightField lf = load_lightfield(dir / "lf.json");
    EXPECT_EQ(lf.rows(), 2);
    EXPECT_DOUBLE_EQ(lf.geometry().fov_y_deg, 8);
    EXPECT_DOUBLE_EQ(*lf.geometry().width_mm, 120);
    EXPECT_DOUBLE_EQ(*lf.geometry().pitch_mm, 20);  // size_mm / the views' 6 pixels
    EXPECT_NEAR(lf.view(1, 0).at(0, 0, 0), 40 / 255.0f, 1e-6);
    compdisp::test_util::write_bytes(dir / "bad.json", R"({"rows": 2, "cols": 2, "views": ["v/img0.png"]})");
    EXPECT_THROW(load_lightfield(dir / "bad.json"), UserError);
    compdisp::test_util::write_bytes(dir / "typo.json", R"({"rows": 2, "cols": 2, "fovdeg": 3,
        "views": ["v/img0.png", "v/img1.png", "v/img2.png", "v/img3.png"]})");
    EXPECT_THROW(load_lightfield(dir / "typo.json"), UserError);
}

TEST(Sequence, LoadsFolderAndPatternAndChecksSizes) {
    const auto dir = fresh_temp_dir();
    for (int i = 0; i < 3; ++i) write_view(dir / fmt::format("frame_{:04}.png", i), 0, i);
    const ImageSequence a = load_sequence(dir, 24.0);
    EXPECT_EQ(a.size(), 3);
    EXPECT_DOUBLE_EQ(a.duration_s(), 3 / 24.0);
    const ImageSequence b = load_sequence(dir / "frame_%04d.png", 60.0);
    EXPECT_EQ(b.size(), 3);
    EXPECT_NEAR(b.frames[2].at(0, 0, 0), 2 / 255.0f, 1e-6);
    write_view(dir / "frame_0003.png", 0, 3, 9, 9);
    EXPECT_THROW(load_sequence(dir, 24.0), UserError);
    EXPECT_THROW(load_sequence(dir, 0.0), UserError);
}
