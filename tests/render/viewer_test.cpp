// The viewer description shared by the multi-planar and curved families:
// parsing (defaults, the three sources, conflicts) and the frames it yields.
#include <gtest/gtest.h>

#include <cmath>

#include "core/config.h"
#include "core/error.h"
#include "render/viewer.h"

namespace compdisp::render {
namespace {

const ViewerDefaults kDefaults{.eye = Vec3(1, 2, 3), .orbit_center = Vec3(0, 0.5, 0), .orbit_radius = 2, .orbit_height = 0.25};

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
