#include <cstdio>
#include <sstream>

#include "apps/compdisp/commands.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "displays/multiplanar/family.h"
#include "render/udp_track.h"

namespace compdisp::cli {

namespace {
struct MultiplanarArgs {
    std::string scene, display, output, eye, track, method;
    bool force = false;
    int track_samples = 0;
    double track_duration = 0, track_timeout = 10;
};

render::Vec3 parse_eye(const std::string& text) {
    std::stringstream in(text);
    std::string part;
    std::vector<double> v;
    while (std::getline(in, part, ',')) {
        char* end = nullptr;
        const double x = std::strtod(part.c_str(), &end);
        if (part.empty() || end == part.c_str() || *end != '\0' || !std::isfinite(x))
            throw_user_error("", "--eye", "X,Y,Z (three numbers, world units)", text, "bad eye position");
        v.push_back(x);
    }
    if (v.size() != 3) throw_user_error("", "--eye", "X,Y,Z (three numbers, world units)", text, "bad eye position");
    return {v[0], v[1], v[2]};
}
}  // namespace

void add_multiplanar_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<MultiplanarArgs>();
    auto* cmd = app.add_subcommand("multiplanar", "View-dependent images for a display of planar facets");
    cmd->add_option("scene", a->scene, "Scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room "
                                       "(default: the display's \"scene\", else builtin:depths)");
    cmd->add_option("-d,--display", a->display, "Display description (JSON, \"type\": \"multiplanar\")")->required();
    cmd->add_option("-o,--output", a->output, "Output directory")->required();
    cmd->add_option("--eye", a->eye, "Eye position X,Y,Z (overrides the display's viewer)");
    cmd->add_option("--track", a->track, "Tracked head positions: a file (CSV t,x,y,z or JSON) or a live stream "
                                         "udp://HOST:PORT (docs/formats.md); overrides the viewer");
    cmd->add_option("--track-samples", a->track_samples, "With a UDP track: stop after this many packets (0: no limit)")
        ->check(CLI::Range(0, 10000000));
    cmd->add_option("--track-duration", a->track_duration, "With a UDP track: stop after this much stream time, s (0: no limit)")
        ->check(CLI::Range(0.0, 86400.0));
    cmd->add_option("--track-timeout", a->track_timeout, "With a UDP track: give up when no packet arrives in this time, s")
        ->check(CLI::Range(0.001, 86400.0));
    cmd->add_option("-m,--method", a->method, "single_pass (default) or multi_pass for the signals");
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->callback([a, &global] {
        if (!a->eye.empty() && !a->track.empty())
            throw_user_error("", "--eye", "one of --eye and --track", "both", "conflicting viewer options");
        const Config config = Config::load(a->display);
        const std::string type = config.root().require_string("type");
        if (type != "multiplanar") config.root().fail("type", "\"multiplanar\"", "\"" + type + "\"", "not a multi-planar display");
        multiplanar::RunOptions opts;
        if (!a->eye.empty()) opts.eye = parse_eye(a->eye);
        if (render::is_udp_url(a->track)) {
            // Check the address before waiting on it; record the stream, then render along it.
            render::parse_udp_url(a->track, "--track");
            if (a->track_samples == 0 && a->track_duration == 0)
                throw_user_error("", "--track-samples", "--track-samples N or --track-duration S with a UDP track",
                                 "neither", "a UDP head-tracking stream needs an end");
            std::vector<std::string> warnings;
            opts.track_stream = render::record_head_stream(
                a->track, {a->track_samples, a->track_duration, a->track_timeout, 2.0}, "--track", &warnings);
            opts.track_stream_source = a->track;
            for (const auto& w : warnings) std::fprintf(stderr, "compdisp: warning: %s\n", w.c_str());
        } else if (!a->track.empty()) {
            opts.track = a->track;
        }
        if (!a->method.empty()) opts.method = a->method;
        OutputDir out(a->output, a->force);
        Report report("multiplanar: " + a->display);
        report.meta()["command"] = "multiplanar";
        report.meta()["display_file"] = a->display;
        ProgressReporter progress(global.progress_style());
        multiplanar::run(config, a->scene.empty() ? std::nullopt : std::optional<std::filesystem::path>(a->scene), opts,
                         out, report, progress.callback());
        finish_output(&config, report, out, progress, global);
    });
}

}  // namespace compdisp::cli
