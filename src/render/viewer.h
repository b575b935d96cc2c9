// The viewer of a view-dependent display (multi-planar, curved): one fixed
// eye, or a head track (a file, a live stream or a scripted orbit) sampled at
// the display's frame rate and predicted over the tracker-to-display latency.
// Both families read it from the same "viewer" object and override it with
// the same command-line options, so it is parsed and sampled here once.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "render/head_track.h"

namespace compdisp::render {

// A viewer given on the command line (--eye, or --track: a file or a recorded
// UDP stream), replacing the description's.
struct ViewerOverride {
    std::optional<Vec3> eye;
    std::optional<HeadTrack> track;
    std::string track_source;  // the file or the stream URL
};

struct ViewerSettings {
    // Exactly one source of eye positions.
    std::optional<Vec3> eye;                 // "eye": [x, y, z]
    std::optional<HeadTrack> track;          // "track": file (CSV or JSON), "orbit": {...}, or --track
    std::string track_source;                // the file, the stream URL or "orbit"
    double fps = 30;                         // frames per second rendered along a track, [1, 1000]
    double latency_ms = 0;                   // tracker-to-display latency the eye is predicted over, [0, 1000]
    int max_frames = 120;                    // cap on frames along a track, [1, 100000]
    Vec3 eye_offset{0, 0, 0};                // the eye in the tracker's frame, m; non-zero needs orientations
    std::string eye_offset_field;            // its JSON path and file, named in messages
    std::string eye_offset_file;
    std::string source_field;                // JSON path (or --eye / --track) named in messages

    // The eye of every frame to render: the fixed eye; a track's only sample;
    // or the track from its start at 1/fps steps up to its end (at most
    // max_frames), each predicted from what the tracker had reported by then.
    // With an eye offset the track's samples are first moved to the eye.
    std::vector<HeadSample> frames() const;

    // Command-line overrides replace whatever the description gave; then the
    // eye offset is checked against the source.
    void use_eye(const Vec3& e, const std::string& field = "--eye");
    void use_track(HeadTrack t, const std::string& source, const std::string& field = "--track");
    void apply(const ViewerOverride& o);

    // A UserError unless the eye offset is zero or the track has an
    // orientation in every sample.
    void check_eye_offset() const;

private:
    HeadTrack eye_track() const;  // the track's samples moved to the eye (a track is set)
};

// Where the eye is when the description says nothing, and the orbit's
// defaults; these depend on the display's size and on which side it is seen from.
struct ViewerDefaults {
    Vec3 eye;
    Vec3 orbit_center;
    double orbit_radius = 1;
    double orbit_height = 0;
};

// Reads `viewer` ({"eye": [...]} | {"track": FILE} | {"orbit": {"radius",
// "height", "arc_deg", "duration", "frames"}}, plus "fps", "latency_ms",
// "max_frames", "eye_offset"). More than one source is a UserError naming the
// object. An eye offset is checked against the source by apply() and frames()
// (a command-line track may bring the orientations).
ViewerSettings parse_viewer(const ConfigNode& viewer, const ViewerDefaults& defaults);

// An eye given on the command line as "X,Y,Z": three finite numbers, else a
// UserError naming `option`.
Vec3 parse_eye_text(const std::string& text, const std::string& option = "--eye");

}  // namespace compdisp::render
