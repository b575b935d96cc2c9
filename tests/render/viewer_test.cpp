// The viewer description shared by the multi-planar and curved families:
// parsing (defaults, the three sources, conflicts) and the frames it yields.
#include <gtest/gtest.h>

#include <cmath>

#include "../core/test_util.h"
#include "core/config.h"
#include "core/error.h"
#include "render/viewer.h"

namespace compdisp::render {
namespace {

const ViewerDefaults kDefaults{.eye = Vec3(1, 2, 3), .orbit_center = Vec3(0, 0.5, 0), .orbit_radius = 2, .orbit_height = 0.25};

std::string fmt_rows(const std::vector<std::vector<double>>& rows) {
    std::string out = "t,x,y,z,qw,qx,qy,qz\n";
    for (const auto& r : rows) {
        for (std::size_t i = 0; i < r.size(); ++i) out += (i ? "," : "") + std::to_string(r[i]);
        out += "\n";
    }
    return out;
}

ViewerSettings parse(const std::string& viewer_json) {
    const Config c = Config::parse(R"({"viewer": )" + viewer_json + "}", "display.json");
    return parse_viewer(c.root().child("viewer"), kDefaults);
}

TEST(Viewer, NoSourceGivesTheDefaultEyeAsOneFrame) {
    const ViewerSettings v = parse("{}");
    ASSERT_TRUE(v.eye);
    EXPECT_EQ(*v.eye, Vec3(1, 2, 3));
    EXPECT_EQ(v.source_field, "/viewer/eye");
    const auto f = v.frames();
    ASSERT_EQ(f.size(), 1u);
    EXPECT_EQ(f[0].t, 0.0);
    EXPECT_EQ(f[0].eye, Vec3(1, 2, 3));
}

TEST(Viewer, OrbitSamplesAtTheFrameRateAroundTheDefaultCentre) {
    // 2 s at 10 fps: frames at 0, 0.1, ..., 2.0 (21). The 5 orbit samples
    // (every 0.5 s, -45..45 degrees) are on the circle of the orbit radius
    // around the centre, at the orbit height above it.
    const ViewerSettings v = parse(R"({"orbit": {"arc_deg": 90, "duration": 2, "frames": 5}, "fps": 10})");
    EXPECT_EQ(v.track_source, "orbit");
    EXPECT_EQ(v.source_field, "/viewer/orbit");
    const auto f = v.frames();
    ASSERT_EQ(f.size(), 21u);
    for (std::size_t i = 0; i < f.size(); ++i) EXPECT_NEAR(f[i].t, 0.1 * double(i), 1e-12);
    for (int k = 0; k < 5; ++k) {
        const Vec3 d = f[std::size_t(5 * k)].eye - Vec3(0, 0.5, 0);
        const double a = (k - 2) * M_PI / 8;
        EXPECT_NEAR(d.x(), 2 * std::sin(a), 1e-9) << k;
        EXPECT_NEAR(d.y(), 0.25, 1e-9) << k;
        EXPECT_NEAR(d.z(), 2 * std::cos(a), 1e-9) << k;
    }
}

TEST(Viewer, MaxFramesCapsATrackAndLatencyPredictsAhead) {
    // A track at constant velocity, sampled every 50 ms: each frame sees the
    // samples up to its time and predicts 100 ms ahead, which for a straight
    // line at constant speed is exact once two samples are known.
    ViewerSettings v = parse(R"({"fps": 4, "max_frames": 3, "latency_ms": 100})");
    const Vec3 a(0, 1, 2), vel(0.5, 0, -0.25);
    std::vector<HeadSample> s;
    for (int i = 0; i <= 20; ++i) s.push_back({0.05 * i, a + 0.05 * i * vel});
    v.use_track(HeadTrack(s), "line.csv");  // keeps fps, latency and the frame cap
    const auto f = v.frames();
    ASSERT_EQ(f.size(), 3u);
    EXPECT_NEAR((f[0].eye - a).norm(), 0, 1e-12);  // one sample known: no velocity yet
    for (std::size_t i = 1; i < f.size(); ++i) {
        const double t = 0.25 * double(i);
        EXPECT_NEAR(f[i].t, t, 1e-12);
        EXPECT_NEAR((f[i].eye - (a + (t + 0.1) * vel)).norm(), 0, 1e-9) << i;
    }
}

TEST(Viewer, CommandLineOverridesReplaceTheSource) {
    ViewerSettings v = parse(R"({"orbit": {}})");
    v.use_eye(Vec3(0, 0, 5));
    EXPECT_FALSE(v.track);
    EXPECT_EQ(v.source_field, "--eye");
    ASSERT_EQ(v.frames().size(), 1u);
    v.use_track(HeadTrack({{0.0, Vec3(0, 0, 1)}}), "head.csv");
    EXPECT_FALSE(v.eye);
    EXPECT_EQ(v.source_field, "--track");
    EXPECT_EQ(v.track_source, "head.csv");
    ASSERT_EQ(v.frames().size(), 1u);  // a single sample is one frame at its own time
    EXPECT_EQ(v.frames()[0].eye, Vec3(0, 0, 1));
}

TEST(Viewer, BadViewersNameTheFieldAndTheRange) {
    try {
        parse(R"({"eye": [0, 0, 1], "orbit": {}})");
        FAIL() << "two sources accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, "display.json");
        EXPECT_EQ(e.where().field, "/viewer/eye");
        EXPECT_NE(e.where().allowed.find("one of"), std::string::npos);
    }
    try {
        parse(R"({"fps": 0})");
        FAIL() << "fps 0 accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "/viewer/fps");
    }
    try {
        parse(R"({"orbit": {"radius": -1}})");
        FAIL() << "negative orbit radius accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "/viewer/orbit/radius");
    }
}

TEST(Viewer, OrbitFacesItsCentreAndAnEyeOffsetTurnsWithTheHead) {
    // The orbit's head looks at the centre's vertical axis (its -z forward);
    // an eye 4 cm to the right and 8 cm ahead of the tracked point moves with
    // the head: p + R(q)·(0.04, 0, -0.08) at every sample.
    const ViewerSettings plain = parse(R"({"orbit": {"arc_deg": 120, "frames": 4}})");
    const ViewerSettings offset = parse(R"({"orbit": {"arc_deg": 120, "frames": 4}, "eye_offset": [0.04, 0, -0.08]})");
    EXPECT_EQ(offset.eye_offset_field, "/viewer/eye_offset");
    const auto& samples = plain.track->samples();
    ASSERT_EQ(samples.size(), 4u);
    for (const HeadSample& s : samples) {
        ASSERT_TRUE(s.orientation);
        const Vec3 forward = *s.orientation * Vec3(0, 0, -1);
        const Vec3 to_axis = Vec3(0, 0.5, 0) - Vec3(s.eye.x(), 0.5, s.eye.z());
        EXPECT_NEAR((forward - to_axis.normalized()).norm(), 0, 1e-12) << s.t;
        EXPECT_NEAR((*s.orientation * Vec3(0, 1, 0) - Vec3(0, 1, 0)).norm(), 0, 1e-12) << s.t;
    }
    const auto a = plain.frames(), b = offset.frames();
    ASSERT_EQ(a.size(), b.size());
    // Frames at the sample times (every 2/3 s at 30 fps = every 20th frame).
    for (std::size_t k = 0; k < 4; ++k) {
        const HeadSample& s = samples[k];
        const std::size_t f = 20 * k;
        ASSERT_NEAR(a[f].t, s.t, 1e-9);
        const double yaw = std::atan2(s.eye.x(), s.eye.z());  // the orbit angle
        const Vec3 expect = s.eye + Vec3(0.04 * std::cos(yaw) - 0.08 * std::sin(yaw), 0,
                                         -0.04 * std::sin(yaw) - 0.08 * std::cos(yaw));
        EXPECT_NEAR((b[f].eye - expect).norm(), 0, 1e-9) << k;
        EXPECT_NEAR((b[f].eye - a[f].eye).norm(), std::hypot(0.04, 0.08), 1e-9) << k;
    }
}

TEST(Viewer, TrackFilesCarryOrientationsAndEyeOffsetsNeedThem) {
    const auto dir = test_util::fresh_temp_dir();
    // CSV rows of 8 numbers; a quarter turn about +y (w = x·... = cos 45°, y = sin 45°).
    const double c = std::sqrt(0.5);
    test_util::write_bytes(dir / "pose.csv", fmt_rows({{0, 0, 1, 2, 1, 0, 0, 0}, {0.1, 0, 1, 2, c, 0, c, 0}}));
    const HeadTrack t = HeadTrack::load(dir / "pose.csv");
    ASSERT_TRUE(t.samples()[1].orientation);
    EXPECT_NEAR((*t.samples()[1].orientation * Vec3(1, 0, 0) - Vec3(0, 0, -1)).norm(), 0, 1e-12);
    const HeadTrack moved = t.with_eye_offset(Vec3(0.05, 0, 0), "display.json", "/viewer/eye_offset", "pose.csv");
    EXPECT_NEAR((moved.samples()[0].eye - Vec3(0.05, 1, 2)).norm(), 0, 1e-12);
    EXPECT_NEAR((moved.samples()[1].eye - Vec3(0, 1, 1.95)).norm(), 0, 1e-12);
    // JSON: objects with an optional orientation, and 8-number arrays.
    test_util::write_bytes(dir / "pose.json", R"({"samples": [{"t": 0, "eye": [0, 1, 2], "orientation": [1, 0, 0, 0]},
        {"t": 0.1, "eye": [0, 1, 2]}]})");
    const HeadTrack j = HeadTrack::load(dir / "pose.json");
    EXPECT_TRUE(j.samples()[0].orientation);
    EXPECT_FALSE(j.samples()[1].orientation);
    try {
        (void)j.with_eye_offset(Vec3(0, 0, -0.1), "display.json", "/viewer/eye_offset", "pose.json");
        FAIL() << "an offset without the orientation accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, "display.json");
        EXPECT_EQ(e.where().field, "/viewer/eye_offset");
        EXPECT_NE(e.where().found.find("sample 1"), std::string::npos) << e.where().found;
    }
    test_util::write_bytes(dir / "arr.json", "[[0, 0, 1, 2, 0, 0, 1, 0], [0.1, 0, 1, 2, 0, 0, 1, 0]]");
    EXPECT_TRUE(HeadTrack::load(dir / "arr.json").samples()[1].orientation);
    // Bad orientations: not unit length, the wrong count of numbers.
    const struct {
        const char* name;
        std::string text, field;
    } bad[] = {
        {"norm.csv", "0,0,1,2,1,0,0,0\n0.1,0,1,2,0.9,0,0,0\n", "line 2"},
        {"count.csv", "0,0,1,2,1,0,0\n", "line 1"},
        {"norm.json", R"({"samples": [{"t": 0, "eye": [0, 1, 2], "orientation": [2, 0, 0, 0]}]})", "/samples/0/orientation"},
        {"count.json", "[[0, 0, 1, 2, 1, 0]]", "/0"},
    };
    for (const auto& b : bad) {
        test_util::write_bytes(dir / b.name, b.text);
        try {
            (void)HeadTrack::load(dir / b.name);
            FAIL() << b.name << " accepted";
        } catch (const UserError& e) {
            EXPECT_EQ(e.where().field, b.field) << b.name;
            EXPECT_EQ(e.where().file, (dir / b.name).string()) << b.name;
        }
    }
    // An eye offset with a fixed eye, in the description or after --eye.
    try {
        (void)parse(R"({"eye": [0, 0, 1], "eye_offset": [0, 0, -0.1]})").frames();
        FAIL() << "an eye offset with a fixed eye accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, "display.json");
        EXPECT_EQ(e.where().field, "/viewer/eye_offset");
    }
    ViewerSettings v = parse(R"({"orbit": {}, "eye_offset": [0, 0, -0.1]})");
    EXPECT_THROW(v.apply(ViewerOverride{Vec3(0, 0, 1), std::nullopt, ""}), UserError);
    // A command-line track with orientations replaces the description's fixed eye.
    ViewerSettings w = parse(R"({"eye": [0, 0, 1], "eye_offset": [0, 0, -0.1]})");
    w.apply(ViewerOverride{std::nullopt, HeadTrack::load(dir / "pose.csv"), "pose.csv"});
    EXPECT_NEAR((w.frames().front().eye - Vec3(0, 1, 1.9)).norm(), 0, 1e-12);
    try {
        w.apply(ViewerOverride{std::nullopt, j, "pose.json"});
        FAIL() << "a track with a sample without orientation accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().file, "display.json");
        EXPECT_NE(e.where().found.find("pose.json (sample 1"), std::string::npos) << e.where().found;
    }
    try {
        parse(R"({"orbit": {}, "eye_offset": [0, 0, -1.5]})");
        FAIL() << "a 1.5 m eye offset accepted";
    } catch (const UserError& e) {
        EXPECT_EQ(e.where().field, "/viewer/eye_offset/2");
    }
}

TEST(Viewer, EyeTextIsThreeFiniteNumbers) {
    EXPECT_EQ(parse_eye_text("0.5,-1,2e-1"), Vec3(0.5, -1, 0.2));
    for (const std::string bad : {"", "1,2", "1,2,3,4", "1,,3", "1,2,x", "1,2,nan", "1,2,3 ", "1;2;3"}) {
        try {
            parse_eye_text(bad);
            FAIL() << "accepted '" << bad << "'";
        } catch (const UserError& e) {
            EXPECT_EQ(e.where().field, "--eye") << bad;
            EXPECT_EQ(e.where().found, bad);
        }
    }
}

}  // namespace
}  // namespace compdisp::render
