#include "apps/compdisp/commands.h"
#include "apps/compdisp/viewer_options.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "displays/multiplanar/family.h"

namespace compdisp::cli {

namespace {
struct MultiplanarArgs {
    std::string scene, display, output, method;
    ViewerArgs viewer;
    bool force = false;
};

}  // namespace

void add_multiplanar_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<MultiplanarArgs>();
    auto* cmd = app.add_subcommand("multiplanar", "View-dependent images for a display of planar facets");
    cmd->add_option("scene", a->scene, "Scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room "
                                       "(default: the display's \"scene\", else builtin:depths)");
    cmd->add_option("-d,--display", a->display, "Display description (JSON, \"type\": \"multiplanar\")")->required();
    cmd->add_option("-o,--output", a->output, "Output directory")->required();
    add_viewer_options(*cmd, a->viewer);
    cmd->add_option("-m,--method", a->method, "single_pass (default) or multi_pass for the signals");
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->callback([a, &global] {
        const Config config = Config::load(a->display);
        const std::string type = config.root().require_string("type");
        if (type != "multiplanar") config.root().fail("type", "\"multiplanar\"", "\"" + type + "\"", "not a multi-planar display");
        multiplanar::RunOptions opts;
        opts.viewer = viewer_override(a->viewer);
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
