#include "apps/compdisp/commands.h"
#include "apps/compdisp/view_dependent_command.h"
#include "displays/multiplanar/family.h"

namespace compdisp::cli {

void add_multiplanar_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<ViewDependentArgs>();
    auto method = std::make_shared<std::string>();
    auto* cmd = add_view_dependent_command(app, "multiplanar", "View-dependent images for a display of planar facets",
                                           "multiplanar", "the display's \"scene\", else builtin:depths", *a);
    cmd->add_option("-m,--method", *method, "single_pass (default) or multi_pass for the signals");
    cmd->callback([a, method, &global] {
        run_view_dependent_command(*a, "multiplanar", "multiplanar", global,
                                   [method](const Config& config, const std::optional<std::filesystem::path>& scene,
                                             const render::ViewerOverride& viewer, OutputDir& out, Report& report,
                                             ProgressCallback progress) {
                                       multiplanar::RunOptions opts;
                                       opts.viewer = viewer;
                                       if (!method->empty()) opts.method = *method;
                                       multiplanar::run(config, scene, opts, out, report, std::move(progress));
                                   });
    });
}

}  // namespace compdisp::cli
