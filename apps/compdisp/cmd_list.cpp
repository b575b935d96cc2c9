// `compdisp list [families | methods FAMILY | presets | metrics | demo-sections]`:
// what this build offers, one item a line (name, two spaces, summary).
#include <fmt/format.h>

#include "apps/compdisp/commands.h"
#include "core/error.h"
#include "framework/runner.h"
#include "perception/metrics.h"

namespace compdisp::cli {

void add_list_command(CLI::App& app, const GlobalOptions&) {
    auto what = std::make_shared<std::string>("families");
    auto family = std::make_shared<std::string>();
    auto* cmd = app.add_subcommand("list", "List families, a family's methods, display presets, metrics or demo sections");
    cmd->add_option("what", *what, "families (default), methods, presets, metrics, demo-sections")->capture_default_str();
    cmd->add_option("family", *family, "The family, for `list methods`");
    cmd->callback([what, family] {
        const auto& registry = FamilyRegistry::instance();
        const std::string kinds = "families, methods FAMILY, presets, metrics, demo-sections";
        if (*what == "families") {
            for (const auto& f : registry.families()) fmt::print("{}  {}\n", f.info.type, f.info.summary);
        } else if (*what == "methods") {
            if (family->empty())
                throw_user_error("", "list methods", join_names(registry.types()), "nothing", "which family?");
            const FamilyEntry* f = registry.find(*family);
            if (!f) throw_user_error("", "list methods", join_names(registry.types()), *family, "unknown family");
            for (const auto& m : f->info.methods) fmt::print("{}  {}\n", m.name, m.summary);
        } else if (*what == "presets") {
            for (const auto& f : registry.families())
                for (const auto& p : f.info.presets) fmt::print("{}  {}\n", p, f.info.type);
        } else if (*what == "metrics") {
            for (const auto& m : known_metrics()) fmt::print("{}\n", m);
        } else if (*what == "demo-sections") {
            for (const auto& s : demo_sections()) fmt::print("{}\n", s);
        } else {
            throw_user_error("", "list", kinds, *what, "nothing of that kind to list");
        }
    });
}

}  // namespace compdisp::cli
