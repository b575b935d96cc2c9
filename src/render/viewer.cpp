#include "render/viewer.h"

#include <cmath>
#include <cstdlib>
#include <sstream>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::render {

std::vector<HeadSample> ViewerSettings::frames() const {
    if (eye) {
        check_eye_offset();
        return {HeadSample(0.0, *eye)};
    }
    const HeadTrack eyes = eye_track();
    if (eyes.samples().size() == 1) return {eyes.samples().front()};
    std::vector<HeadSample> out;
    for (int i = 0; i < max_frames; ++i) {
        const double t = eyes.start() + i / fps;
        if (t > eyes.end() + 1e-9) break;
        // The frame shown at t is rendered from what the tracker reported by t,
        // predicted over the latency to when it reaches the eye.
        out.emplace_back(t, eyes.predict(t, latency_ms / 1000.0));
    }
    return out;
}

HeadTrack ViewerSettings::eye_track() const {
    if (eye_offset.isZero()) return *track;
    return track->with_eye_offset(eye_offset, eye_offset_file, eye_offset_field, track_source);
}

void ViewerSettings::check_eye_offset() const {
    if (eye_offset.isZero()) return;
    if (!track)
        throw_user_error(eye_offset_file, eye_offset_field, "[0, 0, 0] with a fixed eye (an offset needs a tracked orientation)",
                         fmt::format("[{}, {}, {}]", eye_offset.x(), eye_offset.y(), eye_offset.z()),
                         "an eye offset needs a head track with orientations");
    (void)eye_track();  // throws at the first sample without an orientation
}

void ViewerSettings::use_eye(const Vec3& e, const std::string& field) {
    track.reset();
    track_source.clear();
    eye = e;
    source_field = field;
}

void ViewerSettings::use_track(HeadTrack t, const std::string& source, const std::string& field) {
    eye.reset();
    track = std::move(t);
    track_source = source;
    source_field = field;
}

void ViewerSettings::apply(const ViewerOverride& o) {
    if (o.eye) use_eye(*o.eye);
    else if (o.track) use_track(*o.track, o.track_source);
    check_eye_offset();
}

ViewerSettings parse_viewer(const ConfigNode& v, const ViewerDefaults& defaults) {
    ViewerSettings s;
    s.source_field = v.path();
    const int sources = int(v.has("eye")) + int(v.has("track")) + int(v.has("orbit"));
    if (sources > 1)
        v.fail("eye", "one of \"eye\", \"track\", \"orbit\"", fmt::format("{} of them", sources), "conflicting viewer sources");
    s.fps = v.number("fps", s.fps, {1, 1000});
    s.latency_ms = v.number("latency_ms", s.latency_ms, {0, 1000});
    s.max_frames = v.integer("max_frames", s.max_frames, 1, 100000);
    const std::vector<double> offset = v.numbers("eye_offset", {0, 0, 0}, 3, {-1, 1});
    s.eye_offset = Vec3(offset[0], offset[1], offset[2]);
    s.eye_offset_field = v.path_of("eye_offset");
    s.eye_offset_file = v.source();
    if (v.has("track")) {
        s.track = HeadTrack::load(v.file_path("track"));
        s.track_source = v.file_path("track").string();
        s.source_field = v.path_of("track");
    } else if (v.has("orbit")) {
        const ConfigNode o = v.child("orbit");
        const double radius = o.number("radius", defaults.orbit_radius, Range::positive());
        s.track = HeadTrack::orbit(defaults.orbit_center, radius, o.number("height", defaults.orbit_height, {}),
                                   o.number("arc_deg", 60, {0, 360}), o.number("duration", 2, Range::positive()),
                                   o.integer("frames", 3, 1, 100000));
        s.track_source = "orbit";
        s.source_field = v.path_of("orbit");
    } else {
        const std::vector<double> e = v.numbers("eye", {defaults.eye.x(), defaults.eye.y(), defaults.eye.z()}, 3);
        s.eye = Vec3(e[0], e[1], e[2]);
        s.source_field = v.path_of("eye");
    }
    return s;
}

Vec3 parse_eye_text(const std::string& text, const std::string& option) {
    std::stringstream in(text);
    std::string part;
    std::vector<double> v;
    bool numbers = true;
    while (numbers && std::getline(in, part, ',')) {
        char* end = nullptr;
        const double x = std::strtod(part.c_str(), &end);
        numbers = !part.empty() && end != part.c_str() && *end == '\0' && std::isfinite(x);
        v.push_back(x);
    }
    if (!numbers || v.size() != 3) throw_user_error("", option, "X,Y,Z (three numbers, world units)", text, "bad eye position");
    return {v[0], v[1], v[2]};
}

}  // namespace compdisp::render
