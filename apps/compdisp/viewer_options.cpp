#include "apps/compdisp/viewer_options.h"

#include <cstdio>
#include <vector>

#include "core/error.h"
#include "render/udp_track.h"

namespace compdisp::cli {

void add_viewer_options(CLI::App& cmd, ViewerArgs& a) {
    cmd.add_option("--eye", a.eye, "Eye position X,Y,Z (overrides the display's viewer)");
    cmd.add_option("--track", a.track, "Tracked head positions: a file (CSV t,x,y,z or JSON) or a live stream "
                                       "udp://HOST:PORT (docs/formats.md); overrides the viewer");
    cmd.add_option("--track-samples", a.track_samples, "With a UDP track: stop after this many packets (0: no limit)")
        ->check(CLI::Range(0, 10000000));
    cmd.add_option("--track-duration", a.track_duration, "With a UDP track: stop after this much stream time, s (0: no limit)")
        ->check(CLI::Range(0.0, 86400.0));
    cmd.add_option("--track-timeout", a.track_timeout, "With a UDP track: give up when no packet arrives in this time, s")
        ->check(CLI::Range(0.001, 86400.0));
}

render::ViewerOverride viewer_override(const ViewerArgs& a) {
    if (!a.eye.empty() && !a.track.empty())
        throw_user_error("", "--eye", "one of --eye and --track", "both", "conflicting viewer options");
    render::ViewerOverride o;
    if (!a.eye.empty()) o.eye = render::parse_eye_text(a.eye);
    if (render::is_udp_url(a.track)) {
        // Check the address before waiting on it; record the stream, then render along it.
        render::parse_udp_url(a.track, "--track");
        if (a.track_samples == 0 && a.track_duration == 0)
            throw_user_error("", "--track-samples", "--track-samples N or --track-duration S with a UDP track", "neither",
                             "a UDP head-tracking stream needs an end");
        std::vector<std::string> warnings;
        o.track = render::record_head_stream(a.track, {a.track_samples, a.track_duration, a.track_timeout, 2.0}, "--track",
                                             &warnings);
        for (const auto& w : warnings) std::fprintf(stderr, "compdisp: warning: %s\n", w.c_str());
    } else if (!a.track.empty()) {
        o.track = render::HeadTrack::load(a.track);
    }
    o.track_source = a.track;
    return o;
}

}  // namespace compdisp::cli
