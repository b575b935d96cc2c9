// multiplanar::Family's verbs called by name on a small display: a cube of
// five 64 px facets seen from one eye (and along a short orbit).
#include <gtest/gtest.h>

#include <memory>

#include "core/config.h"
#include "displays/multiplanar/family.h"
#include "tests/render/render_test_util.h"

using namespace compdisp;
using namespace compdisp::multiplanar;

namespace {

Family::Params cube(const std::string& viewer = R"({"eye": [0.15, 0.25, 0.9]})", const std::string& extra = "") {
    static std::vector<std::unique_ptr<Config>> keep;  // Params may point into their Config
    keep.push_back(std::make_unique<Config>(Config::parse(
        R"({"type": "multiplanar", "preset": "cube", "size": 0.3, "facet_pixels": 64, "viewer": )" + viewer +
            R"(, "simulate": {"image_size": 64})" + extra + "}",
        "test cube")));
    Family::Params p = Family::parse(keep.back()->root());
    Family::validate(p);
    return p;
}

// The test program's one GL context, not owned by the Content.
Family::Content content(const Family::Params& p) {
    Family::Content c;
    c.scene = std::make_shared<const render::Scene>(load_content(std::nullopt, p.center, p.radius));
    c.gl = test_util::shared_gl_context();
    return c;
}

}  // namespace

TEST(MultiplanarFamily, GenerateGivesFacetImagesAndQuiltsPerFrame) {
    const auto p = cube();
    const auto s = Family::generate(content(p), p);
    ASSERT_EQ(s.frames.size(), 1u);
    const auto& f = s.frames[0];
    ASSERT_EQ(f.facets.size(), 5u);
    int lit = 0;
    for (bool b : f.lit) lit += b;
    EXPECT_EQ(lit, 2);  // front and top from (0.15, 0.25, 0.9)
    for (std::size_t i = 0; i < f.facets.size(); ++i) {
        EXPECT_EQ(f.facets[i].width(), 64);
        EXPECT_EQ(f.facets[i].height(), 64);
        EXPECT_EQ(f.facets[i].bits(), 8);
    }
    EXPECT_GE(f.quilts.size(), 1u);
    // The single pass agrees with one pass per facet.
    EXPECT_GE(s.agreement["fraction_within_1_code"].get<double>(), 0.999);
    EXPECT_LE(s.agreement["max_code_difference"].get<int>(), 2);
    const Json d = Family::details(s, p);
    EXPECT_EQ(d["facets"].get<int>(), 5);
    EXPECT_EQ(d["frames"].size(), 1u);
}

TEST(MultiplanarFamily, MultiPassGivesTheSameImagesAsTheSinglePass) {
    auto single = cube();
    auto multi = single;
    Family::set_method(multi, "multi_pass");
    EXPECT_EQ(Family::label(multi), "multi_pass");
    const auto c = content(single);
    const auto a = Family::generate(c, single), b = Family::generate(c, multi);
    ASSERT_EQ(a.frames[0].facets.size(), b.frames[0].facets.size());
    std::size_t differ = 0, total = 0;
    for (std::size_t i = 0; i < a.frames[0].facets.size(); ++i) {
        const CodeImage& x = a.frames[0].facets[i];
        const CodeImage& y = b.frames[0].facets[i];
        ASSERT_EQ(x.value_count(), y.value_count());
        for (std::size_t k = 0; k < x.value_count(); ++k) differ += std::abs(int(x.data()[k]) - int(y.data()[k])) > 1;
        total += x.value_count();
    }
    EXPECT_LT(double(differ), 1e-3 * double(total));
}

TEST(MultiplanarFamily, SimulateSeesTheLitFacetsFromTheEyeAndAThirdPerson) {
    const auto p = cube();
    const auto s = Family::generate(content(p), p);
    const auto q = Family::simulate(s, p);
    EXPECT_EQ(q.viewer.width(), 64);
    EXPECT_GT(test_util::mean_value(q.mask), 0.05);  // the facets cover part of the view
    EXPECT_GT(test_util::mean_value(q.viewer), 0.0);
    EXPECT_GT(test_util::mean_value(q.ground_truth), 0.0);
    EXPECT_GT(test_util::mean_value(q.third_person), 0.0);
    EXPECT_TRUE(q.raskar);
    EXPECT_EQ(q.raskar_shown.size(), 5u);
}

TEST(MultiplanarFamily, EvaluateFullBeatsTheProjectiveTextureBaselineAndFastSkipsTheGroundTruth) {
    const auto p = cube();
    const auto c = content(p);
    const auto q = Family::simulate(Family::generate(c, p), p);
    const Metrics full = Family::evaluate(q, c, p, EvalMode::full);
    EXPECT_GT(full["facet_psnr_min_db"].get<double>(), 40);
    EXPECT_LT(full["seam_error_max_px"].get<double>(), 0.1);
    EXPECT_LT(full["reprojection_rms_px"].get<double>(), 0.1);
    EXPECT_GT(full["viewer_psnr_db"].get<double>(), full["projective_texture_viewer_psnr_db"].get<double>());
    EXPECT_GT(full["facet_psnr_mean_db"].get<double>(), full["projective_texture_facet_psnr_mean_db"].get<double>());
    const Metrics fast = Family::evaluate(q, c, p, EvalMode::fast);
    EXPECT_FALSE(fast.contains("facet_psnr_min_db"));
    EXPECT_FALSE(fast.contains("seam_error_max_px"));
    ASSERT_TRUE(fast.contains("viewer_psnr_vs_scene_db"));
    EXPECT_DOUBLE_EQ(fast["viewer_psnr_vs_scene_db"].get<double>(), full["viewer_psnr_vs_scene_db"].get<double>());
}

TEST(MultiplanarFamily, ApplyExtrasReplacesTheEye) {
    auto p = cube();
    Family::apply_extras(p, Json{{"eye", "-0.4,0.3,0.7"}});
    const auto s = Family::generate(content(p), p);
    EXPECT_DOUBLE_EQ(s.frames[0].eye.x(), -0.4);
    int lit = 0;
    for (bool b : s.frames[0].lit) lit += b;
    EXPECT_EQ(lit, 3);  // front, -x, top
}

TEST(MultiplanarFamily, ComparisonHasBothMethods) {
    const auto set = Family::comparison(cube());
    ASSERT_EQ(set.size(), 2u);
    EXPECT_EQ(Family::label(set[0]), "single_pass");
    EXPECT_EQ(Family::label(set[1]), "multi_pass");
}
