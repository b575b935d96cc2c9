#include "apps/compdisp/commands.h"
#include "apps/compdisp/view_dependent_command.h"
#include "displays/curved/family.h"

namespace compdisp::cli {

void add_curved_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<ViewDependentArgs>();
    auto* cmd = add_view_dependent_command(app, "curved", "View-dependent base texture for a curved (parametric) display",
                                           "curved", "the display's \"scene\", else a built-in one sized to the display", *a);
    cmd->callback([a, &global] {
        run_view_dependent_command(*a, "curved", "curved", global,
                                   [](const Config& config, const std::optional<std::filesystem::path>& scene,
                                      const render::ViewerOverride& viewer, OutputDir& out, Report& report,
                                      ProgressCallback progress) {
                                       curved::RunOptions opts;
                                       opts.viewer = viewer;
                                       curved::run(config, scene, opts, out, report, std::move(progress));
                                   });
    });
}

}  // namespace compdisp::cli
