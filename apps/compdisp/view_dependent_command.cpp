#include "apps/compdisp/view_dependent_command.h"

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

CLI::App* add_view_dependent_command(CLI::App& app, const std::string& name, const std::string& description,
                                     const std::string& type, const std::string& default_scene, ViewDependentArgs& a) {
    auto* cmd = app.add_subcommand(name, description);
    cmd->add_option("scene", a.scene, "Scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room (default: " +
                                          default_scene + ")");
    cmd->add_option("-d,--display", a.display, "Display description (JSON, \"type\": \"" + type + "\")")->required();
    cmd->add_option("-o,--output", a.output, "Output directory")->required();
    add_viewer_options(*cmd, a.viewer);
    cmd->add_flag("-f,--force", a.force, "Replace a non-empty output directory");
    return cmd;
}

void run_view_dependent_command(const ViewDependentArgs& a, const std::string& command, const std::string& type,
                                const GlobalOptions& global, const ViewDependentRun& run) {
    const Config config = Config::load(a.display);
    const std::string found = config.root().require_string("type");
    if (found != type) config.root().fail("type", "\"" + type + "\"", "\"" + found + "\"", "not a " + command + " display");
    const render::ViewerOverride viewer = viewer_override(a.viewer);
    OutputDir out(a.output, a.force);
    Report report(command + ": " + a.display);
    report.meta()["command"] = command;
    report.meta()["display_file"] = a.display;
    ProgressReporter progress(global.progress_style());
    run(config, a.scene.empty() ? std::nullopt : std::optional<std::filesystem::path>(a.scene), viewer, out, report,
        progress.callback());
    finish_output(&config, report, out, progress, global);
}

}  // namespace compdisp::cli
