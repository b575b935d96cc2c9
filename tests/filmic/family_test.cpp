// The filmic family's verbs, called by name: parse (presets, ranges), load
// (EXR channels as Blender and Nuke write them, the built-in scene),
// generate, simulate, evaluate against the accumulation reference.
#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>

#include "core/error.h"
#include "displays/filmic/content.h"
#include "displays/filmic/family.h"
#include "displays/filmic/lens.h"

using namespace compdisp;
using namespace compdisp::filmic;
namespace fs = std::filesystem;

namespace {

FilmicParams parse_text(const std::string& text) {
    const Config cfg = Config::parse(text, "look.json");
    FilmicParams p = Family::parse(cfg.root());
    Family::validate(p);
    return p;
}

std::string error_of(const std::string& text) {
    try {
        parse_text(text);
    } catch (const UserError& e) {
        return e.what();
    }
    return "no error";
}

fs::path temp_dir(const std::string& name) {
    const fs::path d = fs::temp_directory_path() / ("compdisp_filmic_" + name + "_" + std::to_string(::getpid()));
    fs::remove_all(d);
    fs::create_directories(d);
    return d;
}

// A small multi-channel EXR: RGB ramps, depth 1..9 m, motion (u, v) = (1, -2).
ChannelFile channel_file(const fs::path& path, const std::vector<std::string>& names, int w = 16, int h = 8) {
    ChannelFile f;
    f.path = path;
    f.width = w;
    f.height = h;
    f.names = names;
    f.values.resize(std::size_t(w) * std::size_t(h) * names.size());
    for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x)
            for (std::size_t c = 0; c < names.size(); ++c) {
                const std::string& n = names[c];
                const char last = n.back();
                float v = 0.1f * float(c + 1) * float(x + 1);
                if (n.find("Z") != std::string::npos || n.find("depth") != std::string::npos) v = 1.0f + float(x) / 2.0f;
                if (n.find("Vector.X") != std::string::npos || last == 'u') v = 1.0f;
                if (n.find("Vector.Y") != std::string::npos || last == 'v') v = -2.0f;
                f.values[(std::size_t(y) * std::size_t(w) + std::size_t(x)) * names.size() + c] = v;
            }
    write_channels(f);
    return f;
}

}  // namespace

TEST(FilmicParams, PresetsAndFieldOverrides) {
    const FilmicParams film = parse_text(R"({"type": "filmic"})");
    EXPECT_EQ(film.look, "film_35mm");
    EXPECT_EQ(film.dof.blades, 9);
    EXPECT_EQ(film.grade.curve, ToneCurve::hable);
    const FilmicParams game = parse_text(R"({"type": "filmic", "look": "game_default", "dof": {"samples": 48}})");
    EXPECT_EQ(game.dof.samples, 48);  // the field overrides the preset
    EXPECT_EQ(game.camera.focal_length_mm, 35.0);
    const FilmicParams none = parse_text(R"({"type": "filmic", "look": "none"})");
    EXPECT_FALSE(none.dof.enabled);
    EXPECT_FALSE(none.flare.enabled);
    EXPECT_FALSE(none.grain.enabled);
    EXPECT_FALSE(none.motion.enabled);
    // Frame rate and shutter: film at 24 fps 180°, the game at 60 fps with a 90° shutter.
    EXPECT_TRUE(film.motion.enabled);
    EXPECT_EQ(film.motion.fps, 24);
    EXPECT_EQ(film.motion.shutter_angle_deg, 180.0);
    EXPECT_EQ(game.motion.fps, 60);
    EXPECT_EQ(game.motion.shutter_angle_deg, 90.0);
    EXPECT_EQ(parse_text(R"({"type": "filmic", "motion": {"fps": 48, "shutter_angle_deg": 360}})").motion.fps, 48);
}

TEST(FilmicParams, BadFieldsNameFileFieldAndRange) {
    EXPECT_EQ(error_of(R"({"type": "filmic", "camera": {"f_number": 0}})"),
              "look.json: /camera/f_number: value out of range; allowed: (0, 256]; found: 0");
    EXPECT_NE(error_of(R"({"type": "filmic", "camera": {"f_number": -2}})").find("/camera/f_number"), std::string::npos);
    EXPECT_NE(error_of(R"({"type": "filmic", "look": "vhs"})").find("/look: unknown value; allowed: one of film_35mm, game_default, none"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"type": "filmic", "dof": {"blades": 2}})").find("/dof/blades: not a polygon"), std::string::npos);
    EXPECT_NE(error_of(R"({"type": "filmic", "camera": {"focus_distance_m": 0.03}})").find("cannot focus closer"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"type": "filmic", "flare": {"bloom": 0.6, "streaks": 0.5}})").find("/flare: the flare cannot move more light"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"type": "filmic", "flare": {"streak_attenuation": 1}})").find("/flare/streak_attenuation"),
              std::string::npos);
    EXPECT_NE(error_of(R"({"type": "filmic", "grade": {"curve": "filmic"}})").find("/grade/curve: unknown value"),
              std::string::npos);
    EXPECT_EQ(error_of(R"({"type": "filmic", "motion": {"shutter_angle_deg": 400}})"),
              "look.json: /motion/shutter_angle_deg: value out of range; allowed: (0, 360]; found: 400");
    EXPECT_EQ(error_of(R"({"type": "filmic", "motion": {"fps": 50}})"),
              "look.json: /motion/fps: not a camera cadence; allowed: one of 24, 25, 30, 48, 60; found: 50");
    EXPECT_NE(error_of(R"({"type": "filmic", "motion": {"max_blur_px": 0}})").find("/motion/max_blur_px"), std::string::npos);
}

TEST(FilmicContent, ReadsBlenderNukeAndPlainChannelNames) {
    const fs::path dir = temp_dir("channels");
    struct Case {
        std::vector<std::string> names;
        bool motion;
    };
    const std::vector<Case> cases = {
        {{"ViewLayer.Combined.R", "ViewLayer.Combined.G", "ViewLayer.Combined.B", "ViewLayer.Combined.A",
          "ViewLayer.Depth.Z", "ViewLayer.Vector.X", "ViewLayer.Vector.Y", "ViewLayer.Vector.Z", "ViewLayer.Vector.W"},
         true},
        {{"R", "G", "B", "A", "depth.Z", "motion.u", "motion.v"}, true},
        {{"R", "G", "B", "depth.Z", "forward.u", "forward.v"}, true},
        {{"R", "G", "B", "Z"}, false},
        {{"Shot.Combined.R", "Shot.Combined.G", "Shot.Combined.B", "Shot.Depth.Z"}, false},  // a renamed Blender layer
    };
    FilmicParams p = look_preset("film_35mm");
    int k = 0;
    for (const Case& c : cases) {
        const fs::path file = dir / ("in" + std::to_string(k++) + ".exr");
        channel_file(file, c.names);
        p.motion.enabled = c.motion;  // motion blur needs the vectors (refused below)
        const FilmicContent content = load_content_file(file, p);
        ASSERT_EQ(content.color.width(), 16) << file;
        ASSERT_FALSE(content.depth.empty()) << file;
        EXPECT_FLOAT_EQ(content.depth.at(4, 2, 0), 3.0f) << file;  // 1 + x/2 metres
        EXPECT_EQ(content.motion.empty(), !c.motion) << file;
        if (c.motion) {
            EXPECT_FLOAT_EQ(content.motion.at(3, 3, 0), 1.0f);
            EXPECT_FLOAT_EQ(content.motion.at(3, 3, 1), -2.0f);
        }
        EXPECT_GT(content.color.at(5, 1, 0), 0.0f);
    }
    fs::remove_all(dir);
}

TEST(FilmicContent, MissingDepthAndWrongSizedMotionAreRefused) {
    const fs::path dir = temp_dir("bad");
    channel_file(dir / "rgb.exr", {"R", "G", "B"});
    FilmicParams p = look_preset("film_35mm");
    try {
        load_content_file(dir / "rgb.exr", p);
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("rgb.exr: depth channel: depth of field needs depth"), std::string::npos) << e.what();
        EXPECT_NE(std::string(e.what()).find("found: channels R, G, B"), std::string::npos) << e.what();
    }
    p.dof.enabled = false;  // motion blur needs depth too
    try {
        load_content_file(dir / "rgb.exr", p);
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("rgb.exr: depth channel: motion blur needs depth; allowed: a depth channel "
                                             "(Z, depth.Z, ViewLayer.Depth.Z) or /content/depth_file; or /motion/enabled false"),
                  std::string::npos)
            << e.what();
    }
    // Depth but no motion vectors, with motion blur on.
    channel_file(dir / "rgbz.exr", {"R", "G", "B", "Z"});
    try {
        load_content_file(dir / "rgbz.exr", p);
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("rgbz.exr: motion vectors: motion blur needs motion vectors; allowed: two "
                                             "motion channels"),
                  std::string::npos)
            << e.what();
        EXPECT_NE(std::string(e.what()).find("found: channels R, G, B, Z"), std::string::npos) << e.what();
    }
    p.motion.enabled = false;  // with both stages off the colour alone is enough
    EXPECT_NO_THROW(load_content_file(dir / "rgb.exr", p));
    channel_file(dir / "motion.exr", {"motion.u", "motion.v"}, 8, 8);
    p.content.motion_file = dir / "motion.exr";
    try {
        load_content_file(dir / "rgb.exr", p);
        ADD_FAILURE() << "no error";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("motion.exr: size: motion vectors of another size; allowed: 16x8 (the colour's); found: 8x8"),
                  std::string::npos)
            << e.what();
    }
    fs::remove_all(dir);
}

TEST(FilmicContent, TinyApertureReferenceIsThePinholeImage) {
    FilmicParams p = look_preset("film_35mm");
    p.content.width = 64;
    p.content.height = 36;
    const FilmicContent c = builtin_content(p);
    ASSERT_EQ(c.depth.width(), 64);
    // f/100000: the lens is a pinhole, so the average over the aperture is the pinhole image.
    CameraParams pin = p.camera;
    pin.f_number = 1e5;
    const Image ref = render_accumulation(*c.scene, pin, p.dof, 64, 36, 16);
    double worst = 0;
    for (std::size_t i = 0; i < ref.value_count(); ++i)
        worst = std::max(worst, std::fabs(double(ref.data()[i]) - c.color.data()[i]) / (1.0 + c.color.data()[i]));
    EXPECT_LT(worst, 1e-3);
    // Depth is along the axis and within the street (1.5 m .. 30 m) or the sky.
    const auto [lo, hi] = std::minmax_element(c.depth.data(), c.depth.data() + c.depth.value_count());
    EXPECT_GT(*lo, 1.0f);
    EXPECT_LE(*hi, 1e4f);
}

TEST(FilmicFamily, GenerateSimulateEvaluateByName) {
    FilmicParams p = look_preset("film_35mm");
    p.source = "test";
    p.content.width = 160;
    p.content.height = 90;
    p.content.reference_samples = 48;
    p.camera = {85.0, 1.4, 4.0, 36.0};  // a shallow portrait lens: large CoCs
    const FilmicContent content = Family::load(ContentRequest{}, p);
    std::map<std::string, Metrics> by_method;
    for (const FilmicParams& v : Family::comparison(p)) {
        const Family::Signals s = Family::generate(content, v);
        ASSERT_EQ(s.result.codes.width(), 160);
        const Family::Perceived q = Family::simulate(s, v);
        const auto [lo, hi] = std::minmax_element(q.appearance.data(), q.appearance.data() + q.appearance.value_count());
        EXPECT_GE(*lo, float(v.output.black_nits) - 1e-4f);
        EXPECT_LE(*hi, float(v.output.peak_nits) + 1e-3f);
        by_method[Family::label(v)] = Family::evaluate(q, content, v, EvalMode::fast);
    }
    ASSERT_EQ(by_method.size(), 3u);
    for (const auto& [m, metrics] : by_method) {
        EXPECT_TRUE(metrics.contains("dof_psnr_db")) << m;
        // Occlusion moves light between near and far; the stack should move as much as the lens does.
        EXPECT_NEAR(metrics["dof_energy_ratio"].get<double>(), metrics["reference_energy_ratio"].get<double>(), 0.04) << m;
    }
    // The thesis's claim: rejection beats the naive blur, and both beat no depth of field.
    const double gather = by_method["gather"]["dof_psnr_db"], gauss = by_method["gaussian"]["dof_psnr_db"],
                 pinhole = by_method["pinhole"]["dof_psnr_db"];
    EXPECT_GT(gather, gauss);
    EXPECT_GT(gauss, pinhole);
    // In focus every method is close to the reference.
    EXPECT_GT(by_method["gather"]["dof_psnr_db_coc_0_1"].get<double>(), 30.0);
    // Motion blur of the camera truck (0.05 m per frame: 2 to 7 px/frame over the
    // street at this size) against its temporal reference beats no blur.
    EXPECT_GT(by_method["gather"]["motion_psnr_db"].get<double>(),
              by_method["gather"]["motion_psnr_db_none"].get<double>() + 0.5);  // measured: 30.7 against 29.6 dB
    const Json d = Family::details(Family::generate(content, p), p);
    EXPECT_GT(d["timing_ms"]["depth_of_field"].get<double>(), 0.0);
    EXPECT_NEAR(std::fabs(d["lens"]["coc_at_infinity_px"].get<double>()),
                0.5 * (85.0 / 1.4) * 85.0 / (4000.0 - 85.0) / 36.0 * 160, 1e-6);
}

TEST(FilmicFamily, FileInputHasNoGroundTruthButIsEvaluated) {
    const fs::path dir = temp_dir("file");
    channel_file(dir / "shot.exr", {"R", "G", "B", "Z", "motion.u", "motion.v"});
    FilmicParams p = look_preset("game_default");
    ContentRequest req;
    req.path = dir / "shot.exr";
    const FilmicContent c = Family::load(req, p);
    const Family::Signals s = Family::generate(c, p);
    EXPECT_TRUE(s.result.timing_ms.contains("motion_blur"));  // the file's motion vectors drive the blur
    const auto q = Family::simulate(s, p);
    const Metrics m = Family::evaluate(q, c, p, EvalMode::full);
    EXPECT_FALSE(m.contains("dof_psnr_db"));
    EXPECT_FALSE(m.contains("motion_psnr_db"));  // no temporal reference for a file
    EXPECT_TRUE(m.contains("dof_energy_ratio"));
    fs::remove_all(dir);
}

