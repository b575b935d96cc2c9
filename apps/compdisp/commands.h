// The subcommands of the compdisp CLI. Each add_* registers its CLI11
// subcommand and the callback that runs it; callbacks parse, call the library
// and write outputs, nothing more.
#pragma once

#include <CLI/CLI.hpp>

#include "core/config.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "report/report.h"

namespace compdisp::cli {

struct GlobalOptions {
    bool quiet = false;
    bool log_json = false;  // --log-json: progress as one JSON line per event (core/progress.h)
    int threads = 0;
    ProgressReporter::Style progress_style() const {
        return log_json ? ProgressReporter::Style::json : ProgressReporter::style_for(stderr, quiet);
    }
};

void add_info_command(CLI::App& app, const GlobalOptions& global);
void add_compare_command(CLI::App& app, const GlobalOptions& global);
void add_run_command(CLI::App& app, const GlobalOptions& global);
void add_demo_command(CLI::App& app, const GlobalOptions& global);
void add_list_command(CLI::App& app, const GlobalOptions& global);
// `compdisp FAMILY ...` for every registered family, one grammar (family_command.cpp).
void add_family_commands(CLI::App& app, const GlobalOptions& global);
void add_lightfield_synth_command(CLI::App& lightfield, const GlobalOptions& global);
void add_track_send_command(CLI::App& app, const GlobalOptions& global);
void add_view_command(CLI::App& app, const GlobalOptions& global);
void add_video_command(CLI::App& app, const GlobalOptions& global);

}  // namespace compdisp::cli
