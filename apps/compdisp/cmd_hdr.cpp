#include "apps/compdisp/commands.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "displays/hdr/family.h"
#include "displays/hdr/params.h"

namespace compdisp::cli {

namespace {
struct HdrArgs {
    std::string input, display, output, method, scene = "sunlit";
    double content_nits = 0;
    bool compare_all = false, no_flip = false, force = false;
};
}  // namespace

void add_hdr_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<HdrArgs>();
    auto* cmd = app.add_subcommand("hdr", "Dual-modulation HDR display: LED drive values + LCD image, simulated and measured");
    cmd->add_option("input", a->input,
                    "HDR image (EXR/HDR in cd/m²), folder of frames or frame pattern (default: a built-in scene)");
    cmd->add_option("-d,--display", a->display, "Display description (JSON, \"type\": \"hdr\")")->required();
    cmd->add_option("-o,--output", a->output, "Output directory")->required();
    std::string methods;
    for (const auto& m : hdr::method_names()) methods += (methods.empty() ? "" : ", ") + m;
    cmd->add_option("-m,--method", a->method, "Override the method: " + methods);
    cmd->add_option("--scene", a->scene, "Built-in content when no input is given: sunlit, night");
    cmd->add_option("--content-nits", a->content_nits,
                    "Linear input: cd/m² per unit (default: the file's whiteLuminance, else 1); display-encoded input: peak "
                    "of the SDR display it was graded on (default 100)")
        ->check(CLI::PositiveNumber);
    cmd->add_flag("--compare-all", a->compare_all, "Run every method on the same content and compare them");
    cmd->add_flag("--no-flip", a->no_flip, "Skip HDR-FLIP (the slowest metric)");
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->callback([a, &global] {
        const Config config = Config::load(a->display);
        hdr::RunOptions opts;
        if (!a->method.empty()) opts.method = a->method;
        if (a->content_nits > 0) opts.content_nits = a->content_nits;
        bool known_scene = false;
        for (const auto& s : hdr::scene_names()) known_scene |= s == a->scene;
        if (!known_scene) throw_user_error("", "--scene", "sunlit, night", a->scene, "unknown built-in scene");
        opts.scene = a->scene;
        opts.compare_all = a->compare_all;
        opts.hdr_flip = !a->no_flip;
        OutputDir out(a->output, a->force);
        Report report("hdr: " + (a->input.empty() ? "built-in " + a->scene + " scene" : a->input));
        report.meta()["command"] = "hdr";
        report.meta()["display_file"] = a->display;
        report.meta()["display"] = config.json();
        ProgressReporter progress(global.progress_style());
        hdr::run(config, a->input.empty() ? std::nullopt : std::optional<std::filesystem::path>(a->input), opts, out, report,
                 progress.callback());
        finish_output(&config, report, out, progress, global);
    });
}

}  // namespace compdisp::cli
