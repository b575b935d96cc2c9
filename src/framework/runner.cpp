#include "framework/runner.h"

#include <algorithm>
#include <cctype>

#include <fmt/format.h>

#include "core/output_dir.h"
#include "core/parallel.h"

namespace compdisp {

namespace fs = std::filesystem;

// --- registry ---------------------------------------------------------------

FamilyRegistry& FamilyRegistry::instance() {
    static FamilyRegistry registry;
    return registry;
}

void FamilyRegistry::add(FamilyEntry family) {
    CD_ASSERT(!find(family.info.type), "display family '{}' registered twice", family.info.type);
    CD_ASSERT(!family.info.methods.empty(), "display family '{}' has no methods", family.info.type);
    for (const auto& m : family.info.methods)
        CD_ASSERT(canonical_name(m.name) == m.name, "method '{}' of '{}' is not snake_case", m.name, family.info.type);
    families_.push_back(std::move(family));
}

const FamilyEntry* FamilyRegistry::find(const std::string& type) const {
    auto it = std::find_if(families_.begin(), families_.end(), [&](const FamilyEntry& f) { return f.info.type == type; });
    return it == families_.end() ? nullptr : &*it;
}

std::vector<std::string> FamilyRegistry::types() const {
    std::vector<std::string> t;
    for (const auto& f : families_) t.push_back(f.info.type);
    return t;
}

std::string join_names(const std::vector<std::string>& names, const char* separator) {
    std::string s;
    for (const auto& n : names) s += (s.empty() ? "" : separator) + n;
    return s;
}

// --- names, modes -------------------------------------------------------------

std::string canonical_name(std::string_view name) {
    std::string s;
    for (char c : name) s += c == '-' ? '_' : char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

std::string FamilyFlag::key() const {
    std::string k = name.substr(name.find_first_not_of('-'));
    std::replace(k.begin(), k.end(), '-', '_');
    return k;
}

std::string file_stem(std::string_view label) {
    std::string s;
    for (char c : label) {
        if (c == ' ' || c == '(' || c == '/' || c == ',') {
            if (!s.empty() && s.back() != '_') s += '_';
        } else if (c != ')') {
            s += c;
        }
    }
    while (!s.empty() && s.back() == '_') s.pop_back();
    return s;
}

const MethodInfo& find_method(const FamilyInfo& info, std::string_view name, const std::string& file,
                              const std::string& field) {
    const std::string wanted = canonical_name(name);
    for (const auto& m : info.methods)
        if (m.name == wanted) return m;
    std::vector<std::string> names;
    for (const auto& m : info.methods) names.push_back(m.name);
    throw_user_error(file, field, join_names(names), "\"" + std::string(name) + "\"",
                     "unknown " + info.type + " method");
}

EvalMode parse_eval_mode(const std::string& text, const std::string& field) {
    if (text == "full") return EvalMode::full;
    if (text == "fast") return EvalMode::fast;
    if (text == "none") return EvalMode::none;
    throw_user_error("", field, "one of full, fast, none", "\"" + text + "\"", "unknown evaluation mode");
}

const char* to_string(EvalMode mode) {
    switch (mode) {
        case EvalMode::none: return "none";
        case EvalMode::fast: return "fast";
        case EvalMode::full: return "full";
    }
    return "full";
}

// --- files and times ------------------------------------------------------------

RunFiles::RunFiles(fs::path root, std::string subdir) : root_(std::move(root)), subdir_(std::move(subdir)) {}

fs::path RunFiles::under(const char* kind, const std::string& name) const {
    const fs::path p = (subdir_.empty() ? root_ / kind : root_ / kind / subdir_) / name;
    std::error_code ec;
    fs::create_directories(p.parent_path(), ec);
    if (ec) throw_file_error(p.parent_path().string(), "cannot create output folder: " + ec.message());
    return p;
}

fs::path RunFiles::signal(const std::string& name) const { return under("signals", name); }
fs::path RunFiles::perceived(const std::string& name) const { return under("perceived", name); }

std::string RunFiles::relative(const fs::path& file) const { return file.lexically_relative(root_).generic_string(); }

Json StageTimes::to_json() const {
    return {{"generate", generate_ms}, {"simulate", simulate_ms}, {"write", write_ms}, {"evaluate", evaluate_ms}};
}

namespace detail {
double ms_since(std::chrono::steady_clock::time_point t0) {
    return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}
}  // namespace detail

// --- execution --------------------------------------------------------------------

Config load_display(const FamilyEntry& family, const RunRequest& request) {
    const FamilyInfo& info = family.info;
    if (!request.display_file && info.default_display.empty())
        throw_user_error("", "-d/--display", "a display description (JSON, \"type\": \"" + info.type + "\")",
                         "nothing", "compdisp " + info.type + " needs a display description");
    Config config = request.display_file ? Config::load(*request.display_file)
                                         : Config::parse(info.default_display, "built-in " + info.type + " display");
    for (const auto& s : request.set) config.apply_override(s);
    const ConfigNode root = config.root();
    const std::string type = root.string("type", info.type);
    if (type != info.type)
        root.fail("type", "\"" + info.type + "\" (compdisp " + info.type + "), or use compdisp run",
                  "\"" + type + "\"", "display description of another family");
    return config;
}

void execute(const FamilyEntry& family, const RunRequest& request, ProgressReporter& progress, bool quiet) {
    if (request.eval == EvalMode::none && !family.info.eval_none)
        throw_user_error("", "--eval", "full or fast (compdisp " + family.info.type + " always simulates)", "none",
                         "not supported by this family yet");
    const Config display = load_display(family, request);
    OutputDir out(request.output, request.force);
    Report report(family.info.type + ": " +
                  (request.content.path ? request.content.path->string() : std::string("built-in content")));
    report.meta()["command"] = request.command;
    if (request.display_file) report.meta()["display_file"] = request.display_file->string();
    report.meta()["display"] = display.json();
    if (!request.set.empty()) report.meta()["overrides"] = request.set;
    report.meta()["eval"] = to_string(request.eval);
    report.meta()["threads"] = thread_count();
    RunContext ctx{display, request, out, report, progress.callback()};
    family.run(ctx);
    display.require_all_keys_known();
    report.write(out.root());
    out.commit();
    progress.finish();
    if (!quiet) fmt::print(stderr, "wrote {} (open report.html)\n", out.target().string());
}

std::vector<std::string> demo_sections() {
    std::vector<std::string> s{"metrics"};
    for (const auto& t : FamilyRegistry::instance().types()) s.push_back(t);
    return s;
}

void execute_demo(const std::vector<std::string>& only, const fs::path& output, bool force, bool quick,
                  ProgressReporter& progress, bool quiet) {
    const auto sections = demo_sections();
    for (const auto& name : only)
        if (std::find(sections.begin(), sections.end(), name) == sections.end())
            throw_user_error("", "--only", join_names(sections), name, "unknown demo section");
    auto wanted = [&](const std::string& name) {
        return only.empty() || std::find(only.begin(), only.end(), name) != only.end();
    };
    OutputDir out(output, force);
    Report report("compdisp demo");
    report.meta()["command"] = "demo";
    report.meta()["quick"] = quick;
    DemoContext ctx{out, report, progress.callback(), quick};
    if (wanted("metrics")) metrics_demo(ctx);
    for (const auto& family : FamilyRegistry::instance().families())
        if (family.demo && wanted(family.info.type)) family.demo(ctx);
    report.write(out.root());
    out.commit();
    progress.finish();
    if (!quiet) fmt::print(stderr, "wrote {} (open report.html)\n", out.target().string());
}

}  // namespace compdisp
