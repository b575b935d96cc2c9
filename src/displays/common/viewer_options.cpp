#include "displays/common/viewer_options.h"
#include "core/console.h"

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "core/error.h"
#include "render/udp_track.h"

namespace compdisp {

std::vector<FamilyFlag> viewer_flags() {
    return {{"--eye", "Eye position X,Y,Z (overrides the display's viewer)"},
            {"--track", "Tracked head positions: a file (CSV t,x,y,z or JSON) or a live stream udp://HOST:PORT "
                        "(docs/formats.md); overrides the viewer"},
            {"--track-samples", "With a UDP track: stop after this many packets (0: no limit)"},
            {"--track-duration", "With a UDP track: stop after this much stream time, s (0: no limit)"},
            {"--track-timeout", "With a UDP track: give up when no packet arrives in this time, s (default 10)"}};
}

namespace {
double number_flag(const Json& extras, const char* key, const char* flag, double fallback, double lo, double hi) {
    if (!extras.contains(key)) return fallback;
    const std::string text = extras[key].get<std::string>();
    char* end = nullptr;
    const double v = std::strtod(text.c_str(), &end);
    if (end == text.c_str() || *end || !std::isfinite(v) || v < lo || v > hi)
        throw_user_error("", flag, fmt::format("a number in [{}, {}]", lo, hi), text, "bad value");
    return v;
}
std::string text_flag(const Json& extras, const char* key) {
    return extras.contains(key) ? extras[key].get<std::string>() : std::string();
}
}  // namespace

render::ViewerOverride viewer_override(const Json& extras) {
    const std::string eye = text_flag(extras, "eye"), track = text_flag(extras, "track");
    const double samples = number_flag(extras, "track_samples", "--track-samples", 0, 0, 1e7);
    if (samples != std::floor(samples))
        throw_user_error("", "--track-samples", "an integer in [0, 10000000]", extras["track_samples"].get<std::string>(),
                         "bad value");
    const double duration = number_flag(extras, "track_duration", "--track-duration", 0, 0, 86400);
    const double timeout = number_flag(extras, "track_timeout", "--track-timeout", 10, 0.001, 86400);
    if (!eye.empty() && !track.empty())
        throw_user_error("", "--eye", "one of --eye and --track", "both", "conflicting viewer options");
    render::ViewerOverride o;
    if (!eye.empty()) o.eye = render::parse_eye_text(eye);
    if (render::is_udp_url(track)) {
        // Check the address before waiting on it; record the stream, then render along it.
        render::parse_udp_url(track, "--track");
        if (samples == 0 && duration == 0)
            throw_user_error("", "--track-samples", "--track-samples N or --track-duration S with a UDP track", "neither",
                             "a UDP head-tracking stream needs an end");
        std::vector<std::string> warnings;
        o.track = render::record_head_stream(track, {int(samples), duration, timeout, 2.0}, "--track", &warnings);
        for (const auto& w : warnings) std::fprintf(console(), "compdisp: warning: %s\n", w.c_str());
    } else if (!track.empty()) {
        o.track = render::HeadTrack::load(track);
    }
    o.track_source = track;
    return o;
}

}  // namespace compdisp
