// `compdisp track-send FILE --port P`: replays a head track (CSV or JSON) as
// UDP head-tracking packets (docs/formats.md) in real time, for lab set-ups
// without a tracker and for testing a receiver (`--track udp://...`).
#include <cstdio>

#include <fmt/format.h>

#include "apps/compdisp/commands.h"
#include "core/console.h"
#include "core/error.h"
#include "render/head_track.h"
#include "render/udp_track.h"

namespace compdisp::cli {

namespace {
struct TrackSendArgs {
    std::string track, host = "127.0.0.1";
    long port = -1;
    double speed = 1.0;
    int loops = 1;
};
}  // namespace

void add_track_send_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<TrackSendArgs>();
    auto* cmd = app.add_subcommand("track-send", "Replay a head track (CSV t,x,y,z or JSON) as UDP head-tracking packets");
    cmd->add_option("track", a->track, "Head track file (CSV t,x,y,z or JSON, see docs/render.md)")->required();
    cmd->add_option("-p,--port", a->port, "Destination UDP port (1..65535)")->required();
    cmd->add_option("--host", a->host, "Destination IPv4 address (default 127.0.0.1)");
    cmd->add_option("--speed", a->speed, "Replay speed: 2 sends the track twice as fast (timestamps unchanged)");
    cmd->add_option("--loops", a->loops, "Times to send the track; later loops continue its time axis");
    cmd->callback([a, &global] {
        if (a->port < 1 || a->port > 65535)
            throw_user_error("", "--port", "1..65535", fmt::format("{}", a->port), "bad UDP port");
        if (!(a->speed > 0 && a->speed <= 1000))
            throw_user_error("", "--speed", "(0, 1000]", fmt::format("{}", a->speed), "bad replay speed");
        if (a->loops < 1 || a->loops > 1000000)
            throw_user_error("", "--loops", "1..1000000", fmt::format("{}", a->loops), "bad loop count");
        const render::HeadTrack track = render::HeadTrack::load(a->track);
        const render::UdpEndpoint to = render::parse_udp_url(fmt::format("udp://{}:{}", a->host, a->port), "--host");
        render::UdpHeadSender sender(to, "--port");
        if (!global.quiet)
            std::fprintf(console(), "compdisp: sending %zu samples (%.3f s of track) x %d to %s\n", track.samples().size(),
                         track.end() - track.start(), a->loops, to.url().c_str());
        const std::size_t sent = render::replay_track(sender, track, a->speed, a->loops);
        if (!global.quiet) std::fprintf(console(), "compdisp: sent %zu packets\n", sent);
    });
}

}  // namespace compdisp::cli
