#include "apps/compdisp/commands.h"
#include "framework/runner.h"

namespace compdisp::cli {

void add_demo_command(CLI::App& app, const GlobalOptions& global) {
    struct DemoArgs {
        std::string output = "out/demo";
        bool force = false, quick = false;
        std::vector<std::string> only;
    };
    auto a = std::make_shared<DemoArgs>();
    auto* cmd = app.add_subcommand("demo", "Run every display family's demo on built-in content; write one report");
    cmd->add_option("-o,--output", a->output, "Output directory (parents are created)")->capture_default_str();
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->add_flag("--quick", a->quick, "Smaller built-in content (seconds instead of minutes)");
    cmd->add_option("--only", a->only, "Run only these sections (compdisp list demo-sections)")->delimiter(',');
    cmd->callback([a, &global] {
        ProgressReporter progress(global.progress_style());
        execute_demo(a->only, a->output, a->force, a->quick, progress, global.quiet);
    });
}

}  // namespace compdisp::cli
