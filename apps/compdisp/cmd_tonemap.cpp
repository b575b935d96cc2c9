#include "apps/compdisp/commands.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "tonemap/display.h"
#include "tonemap/family.h"
#include "tonemap/operators.h"

namespace compdisp::cli {

namespace {
struct TonemapArgs {
    std::string input, display, output, op, preset;
    double scale = 0;
    bool no_compare = false, force = false;
};

std::string joined(const std::vector<std::string>& names) {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : ", ") + n;
    return s;
}
}  // namespace

void add_tonemap_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<TonemapArgs>();
    auto* cmd = app.add_subcommand("tonemap", "Tone-map an HDR image (cd/m²) for a display seen under ambient light");
    cmd->add_option("input", a->input, "HDR image in cd/m² (OpenEXR, Radiance HDR, PFM); default: the built-in HDR scene");
    cmd->add_option("-d,--display", a->display,
                    "Tone-mapping description (JSON, \"type\": \"tonemap\"); default: pfstmo's \"lcd\" display, display_adaptive");
    cmd->add_option("-o,--output", a->output, "Output directory")->required();
    cmd->add_option("--operator", a->op, "Override the operator: " + joined(tonemap::operator_names()));
    cmd->add_option("--preset", a->preset, "Use a predefined display: " + joined(tonemap::preset_names()));
    cmd->add_option("--scale", a->scale, "cd/m² per unit of the input file (for relative HDR files)");
    cmd->add_flag("--no-compare", a->no_compare, "Skip the comparison of all operators in the report");
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->callback([a, cmd, &global] {
        std::optional<Config> config;
        if (!a->display.empty()) config = Config::load(a->display);
        tonemap::RunOptions opts;
        if (!a->op.empty()) opts.op = a->op;
        if (!a->preset.empty()) opts.preset = a->preset;
        if (cmd->count("--scale")) opts.scale = a->scale;
        if (a->no_compare) opts.compare = false;
        OutputDir out(a->output, a->force);
        Report report("tonemap: " + (a->input.empty() ? std::string("built-in HDR scene") : a->input));
        report.meta()["command"] = "tonemap";
        if (!a->display.empty()) {
            report.meta()["display_file"] = a->display;
            report.meta()["display"] = config->json();
        }
        ProgressReporter progress(global.progress_style());
        tonemap::run(config, a->input.empty() ? std::nullopt : std::optional<std::filesystem::path>(a->input), opts, out,
                     report, progress.callback());
        finish_output(config ? &*config : nullptr, report, out, progress, global);
    });
}

}  // namespace compdisp::cli
