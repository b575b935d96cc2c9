// The projector family's verbs called by name on the built-in wall and
// poster, against the issue's targets, and its bad descriptions.
#include <gtest/gtest.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/test_patterns.h"
#include "displays/projector/family.h"
#include "perception/pu21.h"
#include "tests/core/test_util.h"

using namespace compdisp;
using namespace compdisp::projector;

namespace {

Family::Params parse_text(const std::string& text) { return Family::parse(Config::parse(text, "setup.json").root()); }

Family::Params with_method(Family::Params p, Method m) {
    p.method = m;
    return p;
}

Family::Content scene_for(const Family::Params& p) {
    return {smooth_scene_image(p.setup.screen.width, p.setup.screen.height), "scene"};
}

Metrics run(const Family::Params& p, const Family::Content& c) {
    return Family::evaluate(Family::simulate(Family::generate(c, p), p), c, p, EvalMode::fast);
}

// Two methods on the same content, each metric recorded as a test property.
std::pair<Metrics, Metrics> before_after(const Family::Params& p, Method before, Method after, const char* key) {
    const Family::Content c = scene_for(p);
    std::pair<Metrics, Metrics> r{run(with_method(p, before), c), run(with_method(p, after), c)};
    ::testing::Test::RecordProperty(std::string(key) + "_" + method_name(before), std::to_string(r.first[key].get<double>()));
    ::testing::Test::RecordProperty(std::string(key) + "_" + method_name(after), std::to_string(r.second[key].get<double>()));
    return r;
}

// The UserError message of parsing `text` ("" when it parses).
std::string parse_error(const std::string& text) {
    try {
        parse_text(text);
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

}  // namespace

TEST(ProjectorFamily, BlendingRemovesTheSeamOfTheWall) {
    const Family::Params p = parse_text(wall_description(0.5));
    const Family::Content c = scene_for(p);
    const Family::Signals s = Family::generate(c, with_method(p, Method::blending));
    ASSERT_EQ(s.drives.size(), 2u);
    EXPECT_EQ(s.drives[0].width(), p.setup.projectors[0].width);
    // The blend weights sum to one wherever a projector lights the canvas.
    for (int x = 0; x < p.setup.screen.width; x += 7) {
        const float sum = s.alpha[0].at(x, 70, 0) + s.alpha[1].at(x, 70, 0);
        EXPECT_NEAR(sum, 1.0f, 1e-5f) << x;
    }
    // The measured responses are the projectors' gammas (2.2 and 2.4).
    EXPECT_NEAR(s.gamma[0], 2.2, 0.1);
    EXPECT_NEAR(s.gamma[1], 2.4, 0.1);
    const Family::Params blend = with_method(p, Method::blending);
    const Metrics m = Family::evaluate(Family::simulate(s, blend), c, blend, EvalMode::full);
    EXPECT_LE(m["seam_pu21_max"].get<double>(), 1.0) << m.dump();  // below one JND
    EXPECT_LE(m["calibration_rms_px"].get<double>(), 0.5);
    EXPECT_TRUE(m.contains("viewer_ssim"));
    // Without blending the overlap is twice as bright: a seam of many JNDs.
    const Metrics raw = run(with_method(p, Method::calibration), c);
    EXPECT_GT(raw["seam_pu21_max"].get<double>(), 10.0);
    EXPECT_GT(m["viewer_psnr_db"].get<double>(), raw["viewer_psnr_db"].get<double>() + 3.0);
    // Feathering alone already removes the step; the attenuation map also flattens the falloff.
    Family::Params feather = blend;
    feather.blending.uniformity = false;
    const Metrics f = run(feather, c);
    EXPECT_LT(f["seam_pu21_max"].get<double>(), raw["seam_pu21_max"].get<double>());
    EXPECT_LT(m["flat_pu21_range"].get<double>(), f["flat_pu21_range"].get<double>());
}

TEST(ProjectorFamily, CompensationOnAPosterGainsTenDecibels) {
    const Family::Params p = parse_text(poster_description(0.5));
    const Family::Content c = scene_for(p);
    const auto [plain, comp] = before_after(p, Method::calibration, Method::compensation, "viewer_psnr_db");
    EXPECT_GE(comp["viewer_psnr_db"].get<double>(), plain["viewer_psnr_db"].get<double>() + 10.0);
    // The poster's texture fades from a flat field. It does not vanish: the
    // field is shown at the content's white (its adaptation lets ~7 % of the
    // values clip), which the darkest parts of the poster cannot reach.
    EXPECT_LT(comp["flat_pu21_range"].get<double>(), 0.6 * plain["flat_pu21_range"].get<double>());
    // Without the global adaptation the dark parts of the poster clip.
    Family::Params none = with_method(p, Method::compensation);
    none.compensation.global_adaptation = false;
    EXPECT_LT(run(none, c)["viewer_psnr_db"].get<double>(), comp["viewer_psnr_db"].get<double>());
}

TEST(ProjectorFamily, ConvergenceRealignsTheColourChannels) {
    const Family::Params p = parse_text(misconverged_description(0.5));
    const auto [before, after] = before_after(p, Method::calibration, Method::convergence, "misregistration_px");
    // Red and blue sit 2 px off green; the luminance homography splits the difference.
    EXPECT_GT(before["misregistration_px"].get<double>(), 1.0);
    EXPECT_LE(after["misregistration_px"].get<double>(), 0.25);
    EXPECT_GT(after["viewer_psnr_db"].get<double>(), before["viewer_psnr_db"].get<double>());
}

TEST(ProjectorFamily, DefocusCompensationSharpensFineDetail) {
    const Family::Params p = parse_text(defocused_description(0.5));
    // Fine detail is what a 1.5-pixel PSF takes away: a grating of 8 by 10
    // pixels (the PSF halves its contrast) in the middle of the range, so
    // that the pre-filter has room to boost it.
    Family::Content rgb{Image(p.setup.screen.width, p.setup.screen.height, 3), "grating"};
    for (int y = 0; y < rgb.image.height(); ++y)
        for (int x = 0; x < rgb.image.width(); ++x)
            for (int k = 0; k < 3; ++k)
                rgb.image.at(x, y, k) = float(0.45 + 0.2 * std::sin(6.2831853 * x / 8) * std::sin(6.2831853 * y / 10));
    const Metrics plain = run(with_method(p, Method::blending), rgb);
    const Family::Params d = with_method(p, Method::defocus);
    const Family::Signals s = Family::generate(rgb, d);
    ASSERT_EQ(s.defocus_iterations.size(), 1u);
    EXPECT_EQ(s.defocus_iterations[0], d.defocus.iterations);
    const Metrics sharp = Family::evaluate(Family::simulate(s, d), rgb, d, EvalMode::fast);
    RecordProperty("viewer_psnr_db_blending", std::to_string(plain["viewer_psnr_db"].get<double>()));
    RecordProperty("viewer_psnr_db_defocus", std::to_string(sharp["viewer_psnr_db"].get<double>()));
    EXPECT_GT(sharp["viewer_psnr_db"].get<double>(), plain["viewer_psnr_db"].get<double>() + 1.0);
    // Assuming no blur, the method is plain blending.
    Family::Params none = d;
    none.defocus.psf_sigma = 0;
    EXPECT_NEAR(run(none, rgb)["viewer_psnr_db"].get<double>(), plain["viewer_psnr_db"].get<double>(), 1e-9);
}

TEST(ProjectorFamily, AdaptedPsnrAndSeamMeasureWhatTheySay) {
    Image content(40, 20, 3, 0.0f);
    for (int y = 0; y < 20; ++y)
        for (int x = 0; x < 40; ++x)
            for (int c = 0; c < 3; ++c) content.at(x, y, c) = float(x) / 40;
    // A gain and offset of the content is perfect after adaptation.
    Image viewer = content;
    for (float& v : viewer.values()) v = 3 * v + 7;
    const Image mask(40, 20, 1, 1.0f);
    EXPECT_EQ(adapted_psnr(viewer, content, mask), 100.0);
    // A doubled overlap on a flat 100 cd/m² field: the PU21 step of 100 -> 200 cd/m².
    Image flat(40, 20, 3, 100.0f), cov(40, 20, 1, 1.0f);
    for (int y = 0; y < 20; ++y)
        for (int x = 20; x < 40; ++x) {
            cov.at(x, y, 0) = 2;
            for (int c = 0; c < 3; ++c) flat.at(x, y, c) = 200.0f;
        }
    const SeamMeasure s = seam_pu21(flat, cov, 3);
    EXPECT_GT(s.edge_pixels, 0u);
    EXPECT_NEAR(s.max_pu21, pu21_encode(200.0) - pu21_encode(100.0), 1e-3);
}

TEST(ProjectorFamily, MethodsAndComparison) {
    Family::Params p = parse_text(wall_description(0.25));
    EXPECT_EQ(Family::label(p), "blending");
    Family::set_method(p, "compensation");
    EXPECT_EQ(p.method, Method::compensation);
    EXPECT_THROW(Family::set_method(p, "nothing"), UserError);
    const auto set = Family::comparison(p);
    ASSERT_EQ(set.size(), 5u);
    EXPECT_EQ(Family::label(set[0]), "calibration");
    EXPECT_EQ(Family::label(set[3]), "convergence");
    EXPECT_EQ(Family::info().methods.size(), 5u);
}

TEST(ProjectorFamily, GenerationIsDeterministic) {
    const Family::Params p = parse_text(poster_description(0.25));
    const Family::Content c = scene_for(p);
    const Family::Signals a = Family::generate(c, p), b = Family::generate(c, p);
    ASSERT_EQ(a.drives.size(), b.drives.size());
    for (std::size_t i = 0; i < a.drives.size(); ++i)
        EXPECT_TRUE(std::equal(a.drives[i].values().begin(), a.drives[i].values().end(), b.drives[i].values().begin()));
}

TEST(ProjectorFamily, BadDescriptionsNameFileFieldAndRange) {
    const std::string head = R"({"type": "projector", "screen": {"width": 64, "height": 48}, "projectors": [)";
    // A projector whose frame lands beside the canvas.
    std::string e = parse_error(head + R"({"width": 32, "height": 24, "corners": [[100,0],[140,0],[140,30],[100,30]]}]})");
    EXPECT_NE(e.find("/projectors/0/corners"), std::string::npos) << e;
    EXPECT_NE(e.find("projector does not overlap the canvas"), std::string::npos) << e;
    // A singular homography (rank 1).
    e = parse_error(head + R"({"width": 32, "height": 24, "homography": [1,2,3,2,4,6,1,2,3]}]})");
    EXPECT_NE(e.find("/projectors/0/homography"), std::string::npos) << e;
    EXPECT_NE(e.find("singular homography"), std::string::npos) << e;
    // Corners with three on a line.
    e = parse_error(head + R"({"width": 32, "height": 24, "corners": [[0,0],[10,10],[20,20],[0,40]]}]})");
    EXPECT_NE(e.find("singular homography"), std::string::npos) << e;
    // A PSF larger than the image allows.
    e = parse_error(head + R"({"width": 32, "height": 24, "corners": [[0,0],[64,0],[64,48],[0,48]], "defocus_sigma": 9}]})");
    EXPECT_NE(e.find("/projectors/0/defocus_sigma"), std::string::npos) << e;
    EXPECT_NE(e.find("out of range"), std::string::npos) << e;
    // No projector; no mapping.
    EXPECT_NE(parse_error(R"({"type": "projector", "projectors": []})").find("no projector"), std::string::npos);
    EXPECT_NE(parse_error(head + R"({"width": 32, "height": 24}]})").find("missing mapping"), std::string::npos);
}

TEST(ProjectorFamily, ReflectanceImageMustBeTheCanvasSize) {
    const auto dir = test_util::fresh_temp_dir();
    write_png(dir / "small.png", Image(30, 20, 3, 0.5f), 8);
    write_png(dir / "right.png", Image(64, 48, 3, 0.5f), 8);
    const std::string head = R"({"type": "projector", "screen": {"width": 64, "height": 48, "reflectance": ")";
    const std::string tail = R"("}, "projectors": [{"width": 64, "height": 48, "corners": [[0,0],[64,0],[64,48],[0,48]]}]})";
    const std::string e = parse_error(head + (dir / "small.png").string() + tail);
    EXPECT_NE(e.find("reflectance image of the wrong size"), std::string::npos) << e;
    EXPECT_NE(e.find("64x48"), std::string::npos) << e;
    const Family::Params ok = parse_text(head + (dir / "right.png").string() + tail);
    ASSERT_TRUE(ok.setup.screen.reflectance);
    EXPECT_NEAR(ok.setup.screen.reflectance->at(3, 3, 0), 0.214, 0.01);  // sRGB 0.5 in linear light
    std::filesystem::remove_all(dir);
}

// The examples are the built-in descriptions at full size (the demo uses the built-in ones).
TEST(ProjectorFamily, ExamplesMatchTheBuiltInDescriptions) {
    const std::string dir = std::string(COMPDISP_SOURCE_DIR) + "/examples/projector/";
    const std::pair<const char*, std::string> cases[] = {{"wall.json", wall_description(1.0)},
                                                         {"poster.json", poster_description(1.0)},
                                                         {"misconverged.json", misconverged_description(1.0)},
                                                         {"defocused.json", defocused_description(1.0)}};
    for (const auto& [file, text] : cases) {
        const Family::Params example = Family::parse(Config::load(dir + file).root());
        const Family::Params builtin = parse_text(text);
        EXPECT_EQ(to_json(example), to_json(builtin)) << file;
    }
}
