// curved::Family's verbs called by name on a small display: a 0.2 m sphere
// with a 128 x 64 equirectangular base texture seen from outside.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>

#include "core/config.h"
#include "displays/curved/family.h"
#include "tests/render/render_test_util.h"

using namespace compdisp;
using namespace compdisp::curved;

namespace {

Family::Params sphere() {
    static std::vector<std::unique_ptr<Config>> keep;  // Params may point into their Config
    keep.push_back(std::make_unique<Config>(Config::parse(
        R"({"type": "curved", "surface": {"shape": "sphere", "radius": 0.2}, "mapping": "equirectangular",
            "texture": {"width": 128, "height": 64}, "viewer": {"eye": [0.1, 0.15, 0.7]},
            "simulate": {"image_size": 64, "mesh_segments": 64}})",
        "test sphere")));
    Family::Params p = Family::parse(keep.back()->root());
    Family::validate(p);
    return p;
}

// The test program's one GL context, not owned by the Content.
Family::Content content(const Family::Params& p) {
    Family::Content c;
    c.scene = std::make_shared<const render::Scene>(default_scene(p));
    c.gl = test_util::shared_gl_context();
    return c;
}

}  // namespace

TEST(CurvedFamily, GenerateGivesOneBaseTexturePerFrameAndTheUntessellatedBaseline) {
    const auto p = sphere();
    const auto s = Family::generate(content(p), p);
    ASSERT_EQ(s.textures.size(), 1u);
    EXPECT_EQ(s.textures[0].width(), 128);
    EXPECT_EQ(s.textures[0].height(), 64);
    EXPECT_EQ(s.textures[0].bits(), 8);
    ASSERT_TRUE(s.first);
    EXPECT_GT(s.first->patches.patches, 0u);
    // Tessellation draws more triangles than the straight-edged baseline.
    EXPECT_GT(s.first->stats.primitives_generated, s.first->flat_stats.primitives_generated);
    EXPECT_EQ(s.first->untessellated.width(), 128);
    const Json d = Family::details(s, p);
    EXPECT_EQ(d["surface"], "sphere");
    EXPECT_EQ(d["frames"].size(), 1u);
}

TEST(CurvedFamily, SimulateSeesTheSphereFromTheEyeAndAThirdPerson) {
    const auto p = sphere();
    const auto q = Family::simulate(Family::generate(content(p), p), p);
    EXPECT_EQ(q.viewer.width(), 64);
    EXPECT_GT(test_util::mean_value(q.mask), 0.05);
    EXPECT_GT(test_util::mean_value(q.viewer), 0.0);
    EXPECT_GT(test_util::mean_value(q.ground_truth), 0.0);
    EXPECT_GT(test_util::mean_value(q.third_person), 0.0);
    EXPECT_EQ(q.reference.width(), 128);
}

TEST(CurvedFamily, EvaluateFullShowsWhatTessellationGainsAndFastSkipsEdgeDeviation) {
    const auto p = sphere();
    const auto c = content(p);
    const auto q = Family::simulate(Family::generate(c, p), p);
    const Metrics full = Family::evaluate(q, c, p, EvalMode::full);
    EXPECT_GT(full["base_texture_psnr_db"].get<double>(), full["base_texture_psnr_untessellated_db"].get<double>());
    EXPECT_LT(full["edge_deviation_max_px"].get<double>(), full["edge_deviation_untessellated_max_px"].get<double>());
    EXPECT_LT(full["edge_deviation_max_px"].get<double>(), 2.0);  // threshold 1 px
    EXPECT_GT(full["visible_texels"].get<double>(), 0);
    EXPECT_GT(full["viewer_psnr_db"].get<double>(), 20);
    const Metrics fast = Family::evaluate(q, c, p, EvalMode::fast);
    EXPECT_FALSE(fast.contains("edge_deviation_max_px"));
    EXPECT_FALSE(fast.contains("viewer_psnr_db"));
    EXPECT_DOUBLE_EQ(fast["base_texture_psnr_db"].get<double>(), full["base_texture_psnr_db"].get<double>());
}

TEST(CurvedFamily, RayCastMethodMatchesTheReference) {
    auto p = sphere();
    Family::set_method(p, "ray_cast");
    EXPECT_EQ(Family::label(p), "ray_cast");
    const auto c = content(p);
    const auto s = Family::generate(c, p);
    const auto q = Family::simulate(s, p);
    // The method's texture is the per-texel ray cast, as the reference.
    const auto a = s.first->method.values(), b = q.reference.values();
    ASSERT_EQ(a.size(), b.size());
    EXPECT_TRUE(std::equal(a.begin(), a.end(), b.begin()));
}

TEST(CurvedFamily, ApplyExtrasReplacesTheEye) {
    auto p = sphere();
    Family::apply_extras(p, Json{{"eye", "-0.3,0.2,0.6"}});
    const auto s = Family::generate(content(p), p);
    EXPECT_DOUBLE_EQ(s.first->eye.x(), -0.3);
}
