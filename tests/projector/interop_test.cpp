// Interop of the projector family (docs/projector.md, "Interop"): the PFM
// format by its definition, MPCDI export -> import (warps, alpha codes, the
// simulated result through the imported calibration), every check of the
// reader, and the Splash import against a pinhole model written here.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

#include <Eigen/Dense>

#include "core/config.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/test_patterns.h"
#include "displays/projector/family.h"
#include "displays/projector/mpcdi.h"
#include "displays/projector/splash.h"
#include "tests/core/test_util.h"

using namespace compdisp;
using namespace compdisp::projector;

namespace {

Family::Params parse_text(const std::string& text) { return Family::parse(Config::parse(text, "setup.json").root()); }

std::string float_bytes_le(float v) {
    std::uint32_t u;
    std::memcpy(&u, &v, 4);
    std::string s(4, '\0');
    for (int k = 0; k < 4; ++k) s[std::size_t(k)] = char((u >> (8 * k)) & 0xff);
    return s;
}

// A reader over files held in memory (what the fuzz harness does too).
MpcdiReadFn reader_of(const MpcdiFiles& files) {
    return [&files](const std::string& name) {
        const auto it = files.find(name);
        if (it == files.end()) throw_file_error("mem/" + name, "no such file");
        return it->second;
    };
}

std::string error_of(const MpcdiFiles& files) {
    try {
        parse_mpcdi(reader_of(files), "mem");
    } catch (const UserError& e) {
        return e.what();
    }
    return "";
}

// The wall at a quarter size, calibrated by structured light with blending:
// the signals carry what MPCDI exports.
struct Exported {
    Family::Params params;
    Family::Content content;
    Family::Signals signals;
    MpcdiFiles files;
};
const Exported& exported_wall() {
    static const Exported e = [] {
        Exported x;
        x.params = parse_text(wall_description(0.25));
        x.params.method = Method::blending;
        x.content = {smooth_scene_image(x.params.setup.screen.width, x.params.setup.screen.height), "scene"};
        x.signals = Family::generate(x.content, x.params);
        x.files = encode_mpcdi(mpcdi_from_calibration(x.params.setup, x.signals.estimated, x.signals.projector_alpha,
                                                      x.signals.alpha_gamma));
        return x;
    }();
    return e;
}

// `files` with one text replaced in mpcdi.xml.
MpcdiFiles edited(MpcdiFiles files, const std::string& from, const std::string& to) {
    std::string& xml = files["mpcdi.xml"];
    const auto at = xml.find(from);
    EXPECT_NE(at, std::string::npos) << from;
    if (at != std::string::npos) xml.replace(at, from.size(), to);
    return files;
}

}  // namespace

TEST(ProjectorPfm, BytesFollowTheDefinition) {
    // 2 x 2, three channels: the file holds the bottom row first, little-endian (scale -1).
    const std::vector<float> top_first = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12};
    const std::string b = encode_pfm(2, 2, top_first);
    const std::string header = "PF\n2 2\n-1.0\n";
    ASSERT_EQ(b.size(), header.size() + 12 * 4);
    EXPECT_EQ(b.substr(0, header.size()), header);
    EXPECT_EQ(b.substr(header.size(), 4), float_bytes_le(7));  // bottom-left pixel, red
    EXPECT_EQ(b.substr(header.size() + 6 * 4, 4), float_bytes_le(1));  // then the top row
    const Pfm p = decode_pfm(b, "x.pfm");
    EXPECT_EQ(p.width, 2);
    EXPECT_EQ(p.channels, 3);
    EXPECT_EQ(p.values, top_first);
}

TEST(ProjectorPfm, PositiveScaleIsBigEndian) {
    std::string b = "Pf\n1 2\n1.0\n";
    for (float v : {0.25f, -3.0f}) {  // bottom row first
        std::string le = float_bytes_le(v);
        b += std::string(le.rbegin(), le.rend());
    }
    const Pfm p = decode_pfm(b, "be.pfm");
    EXPECT_EQ(p.channels, 1);
    EXPECT_EQ(p.values, (std::vector<float>{-3.0f, 0.25f}));
}

TEST(ProjectorPfm, BadHeadersAreClearErrors) {
    const auto err = [](const std::string& b) {
        try {
            decode_pfm(b, "w.pfm");
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(err("P6\n1 1\n255\n").find("not a PFM file"), std::string::npos);
    EXPECT_NE(err("PF\n2 2\n0\n" + std::string(48, '\0')).find("header scale"), std::string::npos);
    EXPECT_NE(err("PF\n2 2\n-1\n" + std::string(47, '\0')).find("PFM data of the wrong length"), std::string::npos);
    // A claimed size over the image limit is refused before any allocation.
    EXPECT_NE(err("PF\n16000000 16000000\n-1\n").find("over the limit"), std::string::npos);
}

TEST(ProjectorMpcdi, WarpOfAKnownMappingIsNormalizedOverItsRegion) {
    // A 100 x 50 projector doubled onto the right half of a 400 x 100 canvas:
    // its region is x = 0.5, xsize = 0.5, and node (i, j) shows (i/(n-1), j/(m-1)).
    const Family::Params p = parse_text(R"({"type": "projector", "screen": {"width": 400, "height": 100},
      "projectors": [{"width": 100, "height": 50, "homography": [2, 0, 200, 0, 2, 0, 0, 0, 1]}]})");
    const Image alpha(100, 50, 1, 0.25f);
    const Mpcdi m = mpcdi_from_calibration(p.setup, {p.setup.projectors[0].to_canvas}, {alpha}, {2.0});
    const MpcdiRegion& r = m.regions.at(0);
    EXPECT_DOUBLE_EQ(r.x, 0.5);
    EXPECT_DOUBLE_EQ(r.xsize, 0.5);
    EXPECT_DOUBLE_EQ(r.y, 0.0);
    EXPECT_DOUBLE_EQ(r.ysize, 1.0);
    EXPECT_EQ(r.grid_width, 100 / 16 + 2);  // a node every 16 pixels plus the far edge
    for (int j = 0; j < r.grid_height; ++j)
        for (int i = 0; i < r.grid_width; ++i) {
            const std::size_t n = std::size_t(j * r.grid_width + i);
            EXPECT_NEAR(r.warp[2 * n], double(i) / (r.grid_width - 1), 1e-6);
            EXPECT_NEAR(r.warp[2 * n + 1], double(j) / (r.grid_height - 1), 1e-6);
        }
    // α = 0.25 with γ = 2 embedded: 255 · 0.25^(1/2) = 127.5 -> 128.
    EXPECT_EQ(r.alpha.at(10, 10, 0), 128);
}

TEST(ProjectorMpcdi, ExportThenImportGivesTheSameWarpsAndAlphaCodes) {
    const Exported& e = exported_wall();
    ASSERT_EQ(e.signals.projector_alpha.size(), 2u);
    const Mpcdi original = mpcdi_from_calibration(e.params.setup, e.signals.estimated, e.signals.projector_alpha,
                                                  e.signals.alpha_gamma);
    // Through the folder's files, and through the zip archive.
    const MpcdiFiles unzipped = unzip_archive(zip_archive(e.files), "wall.mpcdi");
    EXPECT_EQ(unzipped, e.files);
    const Mpcdi back = parse_mpcdi(reader_of(unzipped), "wall.mpcdi");
    ASSERT_EQ(back.regions.size(), 2u);
    EXPECT_EQ(back.buffer_width, e.params.setup.screen.width);
    for (std::size_t i = 0; i < 2; ++i) {
        const MpcdiRegion &a = original.regions[i], &b = back.regions[i];
        EXPECT_EQ(b.id, a.id);
        EXPECT_NEAR(b.x, a.x, 1e-8);
        EXPECT_NEAR(b.xsize, a.xsize, 1e-8);
        ASSERT_EQ(b.warp.size(), a.warp.size());
        for (std::size_t k = 0; k < a.warp.size(); ++k) EXPECT_EQ(b.warp[k], a.warp[k]) << k;  // floats stored exactly
        ASSERT_EQ(b.alpha.value_count(), a.alpha.value_count());
        EXPECT_TRUE(std::equal(a.alpha.data(), a.alpha.data() + a.alpha.value_count(), b.alpha.data()));
        EXPECT_NEAR(b.alpha_gamma, e.signals.alpha_gamma[i], 1e-6);
    }
    // The fitted homographies put every projector pixel where the export did (canvas pixels).
    const ImportedCalibration c = import_calibration(back, e.params.setup, "wall.mpcdi");
    for (std::size_t i = 0; i < 2; ++i) {
        EXPECT_LT(c.fit_rms_px[i], 1e-3);
        const ProjectorSpec& pr = e.params.setup.projectors[i];
        for (const Point2& q : {Point2{0, 0}, Point2{double(pr.width), double(pr.height)}, Point2{37.5, 11.25}}) {
            const Point2 a = apply(e.signals.estimated[i], q.x, q.y), b = apply(c.to_canvas[i], q.x, q.y);
            EXPECT_NEAR(a.x, b.x, 2e-3);
            EXPECT_NEAR(a.y, b.y, 2e-3);
        }
    }
}

TEST(ProjectorMpcdi, TheImportedCalibrationReproducesTheSimulatedResult) {
    const Exported& e = exported_wall();
    Family::Params imported = e.params;
    imported.imported = std::make_shared<const ImportedCalibration>(
        import_calibration(parse_mpcdi(reader_of(e.files), "wall.mpcdi"), e.params.setup, "wall.mpcdi"));
    const Family::Signals s = Family::generate(e.content, imported);
    EXPECT_EQ(s.captures, 0);  // no structured light
    const Family::Perceived a = Family::simulate(e.signals, e.params), b = Family::simulate(s, imported);
    // The viewer's radiance through the imported calibration against the original:
    // the blend maps are 8-bit codes of α^(1/γ) and are applied after the warp
    // instead of before it, so the two differ by about a drive code.
    double peak = 0, se = 0, worst = 0;
    for (float v : a.flat_viewer.values()) peak = std::max(peak, double(v));
    for (std::size_t k = 0; k < a.viewer.value_count(); ++k) {
        const double d = (a.viewer.data()[k] - b.viewer.data()[k]) / peak;
        se += d * d, worst = std::max(worst, std::abs(d));
    }
    const double psnr = 10 * std::log10(double(a.viewer.value_count()) / se);
    ::testing::Test::RecordProperty("roundtrip_viewer_psnr_db", std::to_string(psnr));
    ::testing::Test::RecordProperty("roundtrip_viewer_max_diff", std::to_string(worst));
    EXPECT_GT(psnr, 50.0);
    EXPECT_LT(worst, 0.02);
    // The camera's view (codes in [0, 1], the same noise: the same capture number).
    double cam = 0;
    for (std::size_t k = 0; k < a.camera.value_count(); ++k) cam += std::abs(a.camera.data()[k] - b.camera.data()[k]);
    cam /= double(a.camera.value_count());
    ::testing::Test::RecordProperty("roundtrip_camera_mean_abs_code", std::to_string(cam));
    EXPECT_LT(cam, 0.25 / 255);  // under a quarter of an 8-bit code on average
    // And the metrics of the evaluation agree.
    const Metrics ma = Family::evaluate(a, e.content, e.params, EvalMode::fast);
    const Metrics mb = Family::evaluate(b, e.content, imported, EvalMode::fast);
    EXPECT_NEAR(mb["viewer_psnr_db"].get<double>(), ma["viewer_psnr_db"].get<double>(), 0.2);
    EXPECT_NEAR(mb["seam_pu21_max"].get<double>(), ma["seam_pu21_max"].get<double>(), 0.1);
    EXPECT_NEAR(mb["calibration_rms_px"].get<double>(), ma["calibration_rms_px"].get<double>(), 0.01);
}

TEST(ProjectorMpcdi, EveryCheckOfTheReaderNamesTheFileTheElementAndTheRange) {
    const MpcdiFiles& f = exported_wall().files;
    ASSERT_EQ(error_of(f), "");
    const std::string region0 = R"(<region id="projector0" x="0")";
    // A region outside [0, 1].
    EXPECT_NE(error_of(edited(f, region0, R"(<region id="projector0" x="0.7")")).find("mem/mpcdi.xml: /MPCDI/display/buffer/region@xsize: region outside the buffer"),
              std::string::npos) << error_of(edited(f, region0, R"(<region id="projector0" x="0.7")"));
    EXPECT_NE(error_of(edited(f, region0, R"(<region id="projector0" x="-0.1")")).find("/MPCDI/display/buffer/region@x: value out of range"),
              std::string::npos);
    // An unsupported profile.
    const std::string e3 = error_of(edited(f, R"(profile="2d")", R"(profile="3d")"));
    EXPECT_NE(e3.find("/MPCDI@profile: unsupported profile"), std::string::npos) << e3;
    EXPECT_NE(e3.find("\"2d\""), std::string::npos) << e3;
    // A missing file.
    MpcdiFiles missing = f;
    missing.erase("projector1_warp.pfm");
    EXPECT_NE(error_of(missing).find("mem/projector1_warp.pfm: no such file"), std::string::npos) << error_of(missing);
    // A PFM of the wrong channel count.
    MpcdiFiles grey = f;
    grey["projector0_warp.pfm"] = "Pf\n2 2\n-1\n" + std::string(16, '\0');
    EXPECT_NE(error_of(grey).find("warp of the wrong channel count"), std::string::npos) << error_of(grey);
    // A grid larger than the region's resolution + 1.
    MpcdiFiles big = f;
    big["projector0_warp.pfm"] = encode_pfm(200, 2, std::vector<float>(200 * 2 * 3, 0.5f));
    EXPECT_NE(error_of(big).find("warp grid of the wrong size"), std::string::npos) << error_of(big);
    // A non-finite warp value.
    MpcdiFiles nan = f;
    std::vector<float> v(4 * 3, 0.5f);
    v[4] = NAN;
    nan["projector0_warp.pfm"] = encode_pfm(2, 2, v);
    const std::string en = error_of(nan);
    EXPECT_NE(en.find("mem/projector0_warp.pfm: node (1, 0): bad warp value"), std::string::npos) << en;
    // An alpha map of the wrong size.
    MpcdiFiles small = f;
    small["projector1_alpha.png"] = encode_png_bytes(CodeImage(8, 8, 1, 8));
    EXPECT_NE(error_of(small).find("map of the wrong size"), std::string::npos) << error_of(small);
    // Malformed XML, a missing fileset, a file outside the folder.
    EXPECT_NE(error_of(edited(f, "</files>", "")).find("malformed XML"), std::string::npos);
    EXPECT_NE(error_of(edited(f, R"(<fileset region="projector1">)", R"(<fileset region="other">)")).find("missing fileset"),
              std::string::npos);
    EXPECT_NE(error_of(edited(f, "<path>projector0_warp.pfm", "<path>../projector0_warp.pfm")).find("bad file path"),
              std::string::npos);
    // A region count or resolution that does not match the description.
    const Mpcdi m = parse_mpcdi(reader_of(f), "mem");
    Family::Params one = parse_text(poster_description(0.25));
    try {
        import_calibration(m, one.setup, "mem");
        ADD_FAILURE() << "one projector against two regions";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("region count differs from the projectors"), std::string::npos) << e.what();
    }
    // Not a zip archive.
    EXPECT_THROW(unzip_archive("PK\x03\x04 damaged", "x.mpcdi"), UserError);
}

TEST(ProjectorMpcdi, AWarpThatIsNoHomographyIsRefused) {
    Mpcdi m = parse_mpcdi(reader_of(exported_wall().files), "mem");
    // Bend the middle row of projector 0's grid by a tenth of the region.
    MpcdiRegion& r = m.regions[0];
    for (int i = 0; i < r.grid_width; ++i) r.warp[2 * std::size_t((r.grid_height / 2) * r.grid_width + i) + 1] += 0.1f;
    try {
        import_calibration(m, exported_wall().params.setup, "mem");
        ADD_FAILURE() << "a bent warp was accepted";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("warp is not a homography"), std::string::npos) << e.what();
    }
}

namespace {

// A Splash configuration of two projectors (old style: "scenes" as an array).
const char* kSplash = R"(// Splash configuration, written by the test
{
  "description": "splashConfiguration",
  "scenes": [{"name": "local", "address": "localhost", "spawn": 1}],
  "local": {
    "left": {"type": "camera", "size": [200, 150], "eye": [0.8, 0.75, -2.0], "target": [0.8, 0.75, 0.0],
             "up": [0, -1, 0], "fov": 40, "principalPoint": [0.5, 0.5]},
    "right": {"type": "camera", "size": [200, 150], "eye": [2.4, 0.7, -2.1], "target": [2.35, 0.75, 0.0],
              "up": [0, -1, 0], "fov": 38, "principalPoint": [0.48, 0.52]},
    "screen": {"type": "object", "sink": "mesh"}
  }
})";

std::string splash_setup(const std::string& splash_file) {
    return R"({"type": "projector", "method": "calibration", "screen": {"width": 320, "height": 150, "size_m": [3.2, 1.5]},
      "projectors": {"splash": ")" + splash_file + R"(", "peak_nits": 150, "gamma": 2.4}})";
}

}  // namespace

TEST(ProjectorSplash, CamerasBecomeProjectorsThroughAPinholeModel) {
    const auto dir = test_util::fresh_temp_dir();
    test_util::write_bytes(dir / "splash.json", kSplash);
    const Family::Params p = Family::parse(Config::parse(splash_setup((dir / "splash.json").string()), "setup.json").root());
    ASSERT_EQ(p.setup.projectors.size(), 2u);
    EXPECT_EQ(p.setup.projectors[1].name, "right");
    EXPECT_EQ(p.setup.projectors[1].width, 200);
    EXPECT_DOUBLE_EQ(p.setup.projectors[1].gamma, 2.4);  // the shared keys apply to every projector
    const auto cams = parse_splash(kSplash, "splash.json");
    for (std::size_t i = 0; i < 2; ++i) {
        const SplashCamera& c = cams[i];
        // Pinhole reference: the world point of a canvas pixel (0.01 m each),
        // in the camera's frame (z along target - eye, x = z x up, y = z x x), then K.
        const Eigen::Vector3d eye(c.eye[0], c.eye[1], c.eye[2]), tgt(c.target[0], c.target[1], c.target[2]);
        const Eigen::Vector3d z = (tgt - eye).normalized();
        const Eigen::Vector3d x = z.cross(Eigen::Vector3d(c.up[0], c.up[1], c.up[2])).normalized(), y = z.cross(x);
        const double f = 75 / std::tan(c.fov_deg / 2 * M_PI / 180);  // half the height over tan(fov / 2)
        for (const Point2 q : {Point2{80, 75}, Point2{120, 40}, Point2{250, 100}}) {
            const Eigen::Vector3d w(q.x * 0.01, q.y * 0.01, 0.0), d = w - eye;
            const double u = f * d.dot(x) / d.dot(z) + c.principal[0] * 200, v = f * d.dot(y) / d.dot(z) + c.principal[1] * 150;
            const Point2 back = apply(p.setup.projectors[i].to_canvas, u, v);
            EXPECT_NEAR(back.x, q.x, 1e-6) << i;
            EXPECT_NEAR(back.y, q.y, 1e-6) << i;
        }
    }
    std::filesystem::remove_all(dir);
}

TEST(ProjectorSplash, NewStyleScenesAndBadFiles) {
    const auto cams = parse_splash(R"({"scenes": {"local": {"objects": {"p": {"type": "camera", "size": [64, 48],
        "eye": [0, 0, -1], "target": [0, 0, 0]}}}}})", "new.json");
    ASSERT_EQ(cams.size(), 1u);
    EXPECT_DOUBLE_EQ(cams[0].fov_deg, 35);  // Splash's default
    const auto err = [](const std::string& text) {
        try {
            parse_splash(text, "s.json");
        } catch (const UserError& e) {
            return std::string(e.what());
        }
        return std::string();
    };
    EXPECT_NE(err(R"({"scenes": [{"name": "local"}], "local": {"c": {"type": "camera", "size": [64, 48], "target": [0, 0, 0]}}})")
                  .find("s.json: /local/c/eye: missing"), std::string::npos);
    EXPECT_NE(err(R"({"scenes": [{"name": "local"}], "local": {"c": {"type": "camera", "size": [64, 48], "eye": [0, 0, -1],
        "target": [0, 0, 0], "fov": 200}}})").find("/local/c/fov: value out of range"), std::string::npos);
    EXPECT_NE(err(R"({"scenes": [{"name": "local"}], "local": {}})").find("no camera"), std::string::npos);
    EXPECT_NE(err("{not json").find("malformed JSON"), std::string::npos);
    // A camera behind the screen, named by its path in the Splash file.
    const auto dir = test_util::fresh_temp_dir();
    std::string behind = kSplash;
    behind.replace(behind.find("-2.0]"), 4, " 2.0");
    test_util::write_bytes(dir / "behind.json", behind);
    try {
        Family::parse(Config::parse(splash_setup((dir / "behind.json").string()), "setup.json").root());
        ADD_FAILURE() << "a projector behind the screen was accepted";
    } catch (const UserError& e) {
        EXPECT_NE(std::string(e.what()).find("behind.json: /local/left/eye: value out of range"), std::string::npos) << e.what();
    }
    std::filesystem::remove_all(dir);
}
