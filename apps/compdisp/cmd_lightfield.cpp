#include "apps/compdisp/commands.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "displays/lightfield/family.h"

namespace compdisp::cli {

namespace {
struct LightFieldArgs {
    std::string input, display, output;
    bool compare_all = false, force = false;
    std::string scene, synth_output;
    bool synth_force = false;
};
}  // namespace

void add_lightfield_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<LightFieldArgs>();
    auto* cmd = app.add_subcommand("lightfield", "Glasses-free 3D: layer patterns of compressive light field displays");
    cmd->add_option("input", a->input, "Light field: a folder of views (view_RR_CC.png), or one with lightfield.json, or a manifest (default: a built-in scene)");
    cmd->add_option("-d,--display", a->display, "Display description (JSON, \"type\": \"lightfield\"); default: built-in Layered 3D");
    cmd->add_option("-o,--output", a->output, "Output directory");
    cmd->add_flag("--compare-all", a->compare_all, "Every display type on the same light field, compared");
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->require_subcommand(0, 1);

    auto* synth = cmd->add_subcommand("synth", "Render a procedural light field from a scene description (JSON)");
    synth->add_option("scene", a->scene, "Scene description (\"type\": \"lightfield_scene\")")->required();
    synth->add_option("-o,--output", a->synth_output, "Light field folder to write")->required();
    synth->add_flag("-f,--force", a->synth_force, "Replace a non-empty output directory");
    synth->callback([a, &global] {
        const Config scene = Config::load(a->scene);
        OutputDir out(a->synth_output, a->synth_force);
        ProgressReporter progress(global.progress_style());
        lightfield::synth(scene, out, progress.callback());
        out.commit();
        progress.finish();
        if (!global.quiet) fmt::print(stderr, "wrote {}\n", out.target().string());
    });

    cmd->callback([a, cmd, &global] {
        if (cmd->got_subcommand("synth")) return;
        if (a->output.empty()) throw CLI::RequiredError("--output");
        const Config config = a->display.empty() ? Config::parse(R"({"type": "lightfield"})", "built-in display")
                                                 : Config::load(a->display);
        OutputDir out(a->output, a->force);
        Report report("lightfield: " + (a->input.empty() ? std::string("built-in scene") : a->input));
        report.meta()["command"] = "lightfield";
        if (!a->display.empty()) report.meta()["display_file"] = a->display;
        report.meta()["display"] = config.json();
        ProgressReporter progress(global.progress_style());
        lightfield::RunOptions opts;
        opts.compare_all = a->compare_all;
        lightfield::run(config, a->input.empty() ? std::nullopt : std::optional<std::filesystem::path>(a->input), opts, out,
                        report, progress.callback());
        finish_output(&config, report, out, progress, global);
    });
}

}  // namespace compdisp::cli
