// The wall family's verbs by name with the GL renderer (EGL, llvmpipe): the
// stitched wall against a single view, bezel-corrected and not, and every
// method giving the same image.
#include <gtest/gtest.h>

#include "core/config.h"
#include "displays/wall/family.h"

using namespace compdisp;
using namespace compdisp::wall;

namespace {

Family::Params small_monitors(bool corrected) {
    Family::Params p = Family::parse(Config::parse(monitors_description(), "monitors_2x2.json").root());
    p.grid.tile_width = 160, p.grid.tile_height = 100;  // 3.25 mm pixels: the 13 mm bezels are 4 px
    p.path.frames = 2;
    p.bezel_corrected = corrected;
    p.tiles = layout_tiles(p);
    return p;
}

}  // namespace

TEST(WallFamily, StitchedWallMatchesTheSingleViewAndUncorrectedDoesNot) {
    const Family::Params p = small_monitors(true);
    const Family::Content c = Family::load({}, p);
    const Family::Signals s = Family::generate(c, p);
    ASSERT_FALSE(s.session.fault);
    ASSERT_EQ(s.session.frames.size(), 2u);
    const Family::Perceived q = Family::simulate(s, p);
    // Canvas: two tiles and the two bezels between them, at 3.25 mm.
    EXPECT_EQ(q.canvas.width, 2 * 160 + 2 * 4);
    const Metrics m = Family::evaluate(q, c, p, EvalMode::full);
    RecordProperty("psnr_db_min_corrected", std::to_string(m["psnr_db_min"].get<double>()));
    EXPECT_GT(m["psnr_db_min"].get<double>(), 35.0);
    EXPECT_LE(m["seam_discontinuity_px"].get<double>(), 1.0);
    // The bezels are masked: black in the stitched image, 0 in the mask.
    const int bezel_x = 160 + 2;  // between the columns
    EXPECT_EQ(q.mask.at(bezel_x, 50, 0), 0.0f);
    EXPECT_EQ(q.stitched[0].at(bezel_x, 50, 1), 0.0f);
    EXPECT_EQ(q.mask.at(20, 50, 0), 1.0f);

    const Family::Params u = small_monitors(false);
    const Family::Signals su = Family::generate(c, u);
    const Metrics mu = Family::evaluate(Family::simulate(su, u), c, u, EvalMode::full);
    RecordProperty("psnr_db_min_uncorrected", std::to_string(mu["psnr_db_min"].get<double>()));
    EXPECT_LT(mu["psnr_db_min"].get<double>(), m["psnr_db_min"].get<double>() - 5.0);
    EXPECT_NEAR(mu["seam_discontinuity_px"].get<double>(), 8.0, 1e-6);  // two 4 px bezels
}

TEST(WallFamily, EveryMethodShowsTheSameWall) {
    const Family::Params p = small_monitors(true);
    const Family::Content c = Family::load({}, p);
    std::vector<Family::Perceived> views;
    std::vector<Family::Signals> signals;
    signals.reserve(4);
    for (const Family::Params& v : Family::comparison(p)) {
        signals.push_back(Family::generate(c, v));
        ASSERT_FALSE(signals.back().session.fault);
        views.push_back(Family::simulate(signals.back(), v));
    }
    ASSERT_EQ(views.size(), 4u);
    for (std::size_t k = 1; k < views.size(); ++k) {
        const double psnr = masked_psnr(views[k].stitched[1], views[0].stitched[1], views[0].mask);
        EXPECT_GT(psnr, 40.0) << method_name(signals[k].method);
    }
}
