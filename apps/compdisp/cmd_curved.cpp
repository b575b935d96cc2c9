#include "apps/compdisp/commands.h"
#include "apps/compdisp/viewer_options.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "displays/curved/family.h"

namespace compdisp::cli {

namespace {
struct CurvedArgs {
    std::string scene, display, output;
    ViewerArgs viewer;
    bool force = false;
};

}  // namespace

void add_curved_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<CurvedArgs>();
    auto* cmd = app.add_subcommand("curved", "View-dependent base texture for a curved (parametric) display");
    cmd->add_option("scene", a->scene, "Scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room "
                                       "(default: the display's \"scene\", else a built-in one sized to the display)");
    cmd->add_option("-d,--display", a->display, "Display description (JSON, \"type\": \"curved\")")->required();
    cmd->add_option("-o,--output", a->output, "Output directory")->required();
    add_viewer_options(*cmd, a->viewer);
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->callback([a, &global] {
        const Config config = Config::load(a->display);
        const std::string type = config.root().require_string("type");
        if (type != "curved") config.root().fail("type", "\"curved\"", "\"" + type + "\"", "not a curved display");
        curved::RunOptions opts;
        opts.viewer = viewer_override(a->viewer);
        OutputDir out(a->output, a->force);
        Report report("curved: " + a->display);
        report.meta()["command"] = "curved";
        report.meta()["display_file"] = a->display;
        ProgressReporter progress(global.progress_style());
        curved::run(config, a->scene.empty() ? std::nullopt : std::optional<std::filesystem::path>(a->scene), opts, out,
                    report, progress.callback());
        finish_output(&config, report, out, progress, global);
    });
}

}  // namespace compdisp::cli
