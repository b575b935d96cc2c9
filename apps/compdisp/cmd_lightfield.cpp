// `compdisp lightfield synth SCENE.json -o LF_DIR`: a procedural light field,
// the content of `compdisp lightfield` (which itself is a family command).
#include <fmt/format.h>

#include "apps/compdisp/commands.h"
#include "core/console.h"
#include "core/config.h"
#include "core/output_dir.h"
#include "displays/lightfield/family.h"

namespace compdisp::cli {

void add_lightfield_synth_command(CLI::App& lightfield, const GlobalOptions& global) {
    struct SynthArgs {
        std::string scene, output;
        bool force = false;
    };
    auto a = std::make_shared<SynthArgs>();
    lightfield.require_subcommand(0, 1);
    auto* synth = lightfield.add_subcommand("synth", "Render a procedural light field from a scene description (JSON)");
    synth->add_option("scene", a->scene, "Scene description (\"type\": \"lightfield_scene\")")->required();
    synth->add_option("-o,--output", a->output, "Light field folder to write")->required();
    synth->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    synth->callback([a, &global] {
        const Config scene = Config::load(a->scene);
        OutputDir out(a->output, a->force);
        ProgressReporter progress(global.progress_style());
        lightfield::synth(scene, out, progress.callback());
        out.commit();
        progress.finish();
        if (!global.quiet) fmt::print(console(), "wrote {}\n", out.target().string());
    });
}

}  // namespace compdisp::cli
