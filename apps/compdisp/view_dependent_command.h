// What the view-dependent displays' commands (multiplanar, curved) share: a
// scene, a display description of the family's type, the viewer options
// (--eye, or --track with a file or a live UDP stream and the options that end
// its recording), an output directory; and the run that ties them together.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>

#include <CLI/CLI.hpp>

#include "apps/compdisp/commands.h"
#include "render/viewer.h"

namespace compdisp::cli {

struct ViewerArgs {
    std::string eye, track;
    int track_samples = 0;
    double track_duration = 0, track_timeout = 10;
};

void add_viewer_options(CLI::App& cmd, ViewerArgs& args);

// Parses --eye, loads a --track file or records a --track udp:// stream (its
// warnings go to stderr). UserError for both options at once, a bad eye, a bad
// file, or a stream without an end.
render::ViewerOverride viewer_override(const ViewerArgs& args);

struct ViewDependentArgs {
    std::string scene, display, output;
    ViewerArgs viewer;
    bool force = false;
};

// Adds the subcommand `name` with the positional scene, --display (a JSON of
// "type": `type`), --output, the viewer options and --force; the caller adds
// its own options and sets the callback.
CLI::App* add_view_dependent_command(CLI::App& app, const std::string& name, const std::string& description,
                                     const std::string& type, const std::string& default_scene, ViewDependentArgs& args);

// The family's run with the parsed viewer, the scene (none when not given), a
// staged output directory and the report; `run` must not write elsewhere.
using ViewDependentRun = std::function<void(const Config& display, const std::optional<std::filesystem::path>& scene,
                                            const render::ViewerOverride& viewer, OutputDir& out, Report& report,
                                            ProgressCallback progress)>;

// Loads the display (UserError unless its "type" is `type`), then runs and
// finishes the output like every other command.
void run_view_dependent_command(const ViewDependentArgs& args, const std::string& command, const std::string& type,
                                const GlobalOptions& global, const ViewDependentRun& run);

}  // namespace compdisp::cli
