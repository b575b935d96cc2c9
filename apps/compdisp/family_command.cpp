// One grammar for every family command and for `compdisp run` (docs/cli.md):
//   compdisp FAMILY [INPUT] [-d DISPLAY.json] -o DIR [-m METHOD] [--compare-all]
//                   [--set PATH=VALUE]... [--eval full|fast|none] [-f] [--resume] [family flags]
//   compdisp run DISPLAY.json [INPUT] -o DIR [the same options]
// Each command only fills a RunRequest; the framework's runner does the rest.
#include <memory>

#include "apps/compdisp/commands.h"
#include "core/content_options.h"
#include "core/error.h"
#include "framework/runner.h"

namespace compdisp::cli {

namespace {

// What CLI11 fills; turned into a RunRequest once parsing is done.
struct RequestArgs {
    std::string input, display, output, method, eval = "full";
    std::vector<std::string> set;
    std::string encoding, fit = "refuse", negative = "clamp", scene_fit = "fit";
    bool compare_all = false, force = false, resume = false;
    std::vector<std::pair<FamilyFlag, std::shared_ptr<std::string>>> values;  // the family's flags
    std::vector<std::pair<FamilyFlag, std::shared_ptr<bool>>> switches;
};

std::string method_help(const FamilyInfo& info) {
    std::string s = "Method (snake_case; the display description's otherwise):";
    for (const auto& m : info.methods) s += "\n  " + m.name + ": " + m.summary;
    return s;
}

void add_common_options(CLI::App& cmd, RequestArgs& a, const FamilyInfo* info) {
    cmd.add_option("-o,--output", a.output, "Output directory (signals/, perceived/, report.json, report.html)");
    cmd.add_option("-m,--method", a.method, info ? method_help(*info) : "Method of the display's family (compdisp list methods FAMILY)");
    cmd.add_flag("--compare-all", a.compare_all, "Run every method on the same content and compare them");
    cmd.add_option("--set", a.set, "Override a field of the display description: PATH=VALUE, PATH a JSON pointer "
                                   "(--set /panel/bits=6); repeatable")
        ->allow_extra_args(false);  // one PATH=VALUE per --set, so INPUT is never swallowed
    cmd.add_option("--eval", a.eval, "Evaluation: full (every metric), fast (skips the slowest), none (signals only)")
        ->capture_default_str();
    cmd.add_option("--encoding", a.encoding, "How integer images (PNG, TIFF) encode light: linear, srgb, gamma:G, pq, "
                                             "hlg (default: the family's, usually srgb)");
    cmd.add_option("--fit", a.fit, "Content of another size than the display: refuse, scale, crop, pad (Lanczos)")
        ->capture_default_str();
    cmd.add_option("--negative", a.negative, "HDR values slightly below 0 (colour conversion): clamp (counted in the "
                                             "report) or error")
        ->capture_default_str();
    cmd.add_option("--scene-fit", a.scene_fit, "OBJ/glTF models: fit (scaled and centred into the display's volume) or "
                                               "none (the model's own units)")
        ->capture_default_str();
    cmd.add_flag("-f,--force", a.force, "Replace a non-empty output directory");
    cmd.add_flag("--resume", a.resume, "Continue an interrupted sequence run in the same output directory");
    if (!info) return;
    for (const auto& f : info->flags) {
        if (f.takes_value) {
            auto v = std::make_shared<std::string>();
            cmd.add_option(f.name, *v, f.help);
            a.values.emplace_back(f, v);
        } else {
            auto v = std::make_shared<bool>(false);
            cmd.add_flag(f.name, *v, f.help);
            a.switches.emplace_back(f, v);
        }
    }
}

RunRequest to_request(const RequestArgs& a, const std::string& command, const FamilyInfo& info) {
    if (a.output.empty())
        throw_user_error("", "-o/--output", "an output directory", "nothing", "compdisp " + command + " needs -o DIR");
    RunRequest r;
    r.command = command;
    if (!a.display.empty()) r.display_file = a.display;
    if (!a.input.empty()) r.content.path = a.input;
    if (!a.encoding.empty()) r.content.options.encoding = parse_encoding(a.encoding, "", "--encoding");
    r.content.options.fit = parse_fit(a.fit, "", "--fit");
    r.content.options.negative = parse_negative_policy(a.negative, "", "--negative");
    r.content.options.scene_fit = parse_scene_fit(a.scene_fit, "", "--scene-fit");
    // Shorthand flags first, so an explicit --set of the same field wins.
    for (const auto& [flag, value] : a.values) {
        if (value->empty()) continue;
        if (!flag.set_path.empty())
            r.set.push_back(flag.set_path + "=" + *value);
        else
            r.extras[flag.key()] = *value;
    }
    for (const auto& [flag, on] : a.switches)
        if (*on && !flag.eval) r.extras[flag.key()] = true;
    if (!a.method.empty()) r.method = find_method(info, a.method, "", "-m/--method").name;
    r.set.insert(r.set.end(), a.set.begin(), a.set.end());
    r.compare_all = a.compare_all;
    r.eval = parse_eval_mode(a.eval);
    // Aliases of a lower --eval (EvalMode orders none < fast < full).
    for (const auto& [flag, on] : a.switches)
        if (*on && flag.eval && *flag.eval < r.eval) r.eval = *flag.eval;
    r.output = a.output;
    r.force = a.force;
    r.resume = a.resume;
    return r;
}

}  // namespace

CLI::App* add_family_command(CLI::App& app, const FamilyEntry& family, const GlobalOptions& global) {
    const FamilyInfo& info = family.info;
    auto a = std::make_shared<RequestArgs>();
    auto* cmd = app.add_subcommand(info.type, info.summary);
    cmd->add_option("input", a->input, "Content: " + info.input);
    cmd->add_option("-d,--display", a->display, "Display: " + info.display);
    add_common_options(*cmd, *a, &info);
    cmd->callback([a, cmd, &family, &global] {
        for (const auto* sub : cmd->get_subcommands())
            if (sub->parsed()) return;  // e.g. `lightfield synth`
        ProgressReporter progress(global.progress_style());
        execute(family, to_request(*a, family.info.type, family.info), progress, global.quiet);
    });
    return cmd;
}

void add_run_command(CLI::App& app, const GlobalOptions& global) {
    auto a = std::make_shared<RequestArgs>();
    auto* cmd = app.add_subcommand("run", "Run the display family named by a display description's \"type\"");
    cmd->add_option("display", a->display, "Display description (JSON, comments allowed)")->required();
    cmd->add_option("input", a->input, "Content (image, sequence, light field or scene) when the family takes one");
    add_common_options(*cmd, *a, nullptr);
    cmd->callback([a, &global] {
        const Config config = Config::load(a->display);
        const std::string type = config.root().require_string("type");
        const FamilyEntry* family = FamilyRegistry::instance().find(type);
        if (!family)
            config.root().fail("type", join_names(FamilyRegistry::instance().types()), "\"" + type + "\"",
                               "unknown display type");
        ProgressReporter progress(global.progress_style());
        execute(*family, to_request(*a, "run", family->info), progress, global.quiet);
    });
}

void add_family_commands(CLI::App& app, const GlobalOptions& global) {
    for (const auto& family : FamilyRegistry::instance().families()) {
        CLI::App* cmd = add_family_command(app, family, global);
        if (family.info.type == "lightfield") add_lightfield_synth_command(*cmd, global);
    }
}

}  // namespace compdisp::cli
