#include <cmath>
#include <sstream>

#include "apps/compdisp/commands.h"
#include "core/config.h"
#include "core/error.h"
#include "core/output_dir.h"
#include "displays/curved/family.h"

namespace compdisp::cli {

namespace {
struct CurvedArgs {
    std::string scene, display, output, eye, track;
    bool force = false;
};

render::Vec3 parse_curved_eye(const std::string& text) {
    std::stringstream in(text);
    std::string part;
    std::vector<double> v;
    while (std::getline(in, part, ',')) {
        char* end = nullptr;
        const double x = std::strtod(part.c_str(), &end);
        if (part.empty() || end == part.c_str() || *end != '\0' || !std::isfinite(x))
            throw_user_error("", "--eye", "X,Y,Z (three numbers, world units)", text, "bad eye position");
        v.push_back(x);
    }
    if (v.size() != 3) throw_user_error("", "--eye", "X,Y,Z (three numbers, world units)", text, "bad eye position");
    return {v[0], v[1], v[2]};
}
}  // namespace

void add_curved_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<CurvedArgs>();
    auto* cmd = app.add_subcommand("curved", "View-dependent base texture for a curved (parametric) display");
    cmd->add_option("scene", a->scene, "Scene: JSON description, OBJ mesh, or builtin:depths / builtin:checker_room "
                                       "(default: the display's \"scene\", else a built-in one sized to the display)");
    cmd->add_option("-d,--display", a->display, "Display description (JSON, \"type\": \"curved\")")->required();
    cmd->add_option("-o,--output", a->output, "Output directory")->required();
    cmd->add_option("--eye", a->eye, "Eye position X,Y,Z (overrides the display's viewer)");
    cmd->add_option("--track", a->track, "Tracked head positions (CSV t,x,y,z or JSON; overrides the viewer)");
    cmd->add_flag("-f,--force", a->force, "Replace a non-empty output directory");
    cmd->callback([a, &global] {
        if (!a->eye.empty() && !a->track.empty())
            throw_user_error("", "--eye", "one of --eye and --track", "both", "conflicting viewer options");
        const Config config = Config::load(a->display);
        const std::string type = config.root().require_string("type");
        if (type != "curved") config.root().fail("type", "\"curved\"", "\"" + type + "\"", "not a curved display");
        curved::RunOptions opts;
        if (!a->eye.empty()) opts.eye = parse_curved_eye(a->eye);
        if (!a->track.empty()) opts.track = a->track;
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
