// The viewer options of the view-dependent displays' commands (multiplanar,
// curved): --eye, or --track with a file or a live UDP stream and the options
// that end its recording.
#pragma once

#include <string>

#include <CLI/CLI.hpp>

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

}  // namespace compdisp::cli
