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
    int threads = 0;
    ProgressReporter::Style progress_style() const { return ProgressReporter::style_for(stderr, quiet); }
};

// The end of every command that fills an output directory: check that the
// display description had no unknown keys (when there is one), write
// report.json and report.html, move the directory into place, say where.
void finish_output(const Config* display, const Report& report, OutputDir& out, ProgressReporter& progress,
                   const GlobalOptions& global);

void add_info_command(CLI::App& app, const GlobalOptions& global);
void add_compare_command(CLI::App& app, const GlobalOptions& global);
void add_run_command(CLI::App& app, const GlobalOptions& global);
void add_demo_command(CLI::App& app, const GlobalOptions& global);
void add_bitdepth_command(CLI::App& app, const GlobalOptions& global);
void add_hdr_command(CLI::App& app, const GlobalOptions& global);
void add_tonemap_command(CLI::App& app, const GlobalOptions& global);
void add_lightfield_command(CLI::App& app, const GlobalOptions& global);
void add_multiplanar_command(CLI::App& app, const GlobalOptions& global);
void add_track_send_command(CLI::App& app, const GlobalOptions& global);
void add_view_command(CLI::App& app, const GlobalOptions& global);
void add_curved_command(CLI::App& app, const GlobalOptions& global);

}  // namespace compdisp::cli
