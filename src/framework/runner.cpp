#include "framework/runner.h"
#include "core/console.h"

#include <algorithm>
#include <cctype>
#include <map>

#include <fmt/format.h>

#include "core/output_dir.h"
#include "core/parallel.h"
#include "core/image_io.h"
#include "core/sequence.h"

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

const MethodRun& run_of(const RunSummary& summary, const std::string& method) {
    const auto it = std::find_if(summary.runs.begin(), summary.runs.end(),
                                 [&](const MethodRun& r) { return r.method == method; });
    return it == summary.runs.end() ? summary.runs.front() : *it;
}

void put_run_data(Json& data, const MethodRun& own, const RunSummary& summary) {
    data["metrics"] = own.metrics;
    data["details"] = own.details;
    if (summary.comparison) {
        Json cmp = Json::object();
        for (const auto& r : summary.runs) cmp[r.method] = {{"metrics", r.metrics}, {"details", r.details}};
        data["comparison"] = cmp;
    }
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

bool ContentRequest::is_sequence() const { return path && is_sequence_path(*path); }

std::string frame_name(std::size_t index) { return fmt::format("frame_{:05d}", index); }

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
// --- sequences (run_sequence) ----------------------------------------------------

std::string partial_frame_dir(std::size_t index) { return "." + frame_name(index) + ".partial"; }

SequencePlan plan_sequence(const fs::path& input, const fs::path& root, bool resume) {
    SequencePlan plan;
    const std::vector<fs::path> files = sequence_files(input);
    // Unfinished frames of an interrupted run: written again.
    std::error_code ec;
    for (const char* kind : {"signals", "perceived"})
        if (fs::is_directory(root / kind, ec))
            for (const auto& e : fs::directory_iterator(root / kind)) {
                const std::string name = e.path().filename().string();
                if (name.starts_with(".frame_") && name.ends_with(".partial")) fs::remove_all(e.path(), ec);
            }
    for (std::size_t i = 0; i < files.size(); ++i) {
        FrameRecord r;
        r.index = i;
        r.input = files[i];
        r.resumed = resume && fs::is_directory(root / "signals" / frame_name(i), ec);
        if (!r.resumed) plan.todo.push_back(i);
        plan.frames.push_back(std::move(r));
    }
    const ImageFileInfo first = probe_image(files.front());
    plan.width = first.width;
    plan.height = first.height;
    plan.channels = first.channels;
    // Every frame's header (a millisecond each), so that a frame of another
    // size is refused before anything is written.
    for (std::size_t i = 1; i < files.size(); ++i) check_frame_shape(plan, files[i]);
    return plan;
}

void check_frame_shape(const SequencePlan& plan, const fs::path& file) {
    const ImageFileInfo info = probe_image(file);
    if (info.width != plan.width || info.height != plan.height || info.channels != plan.channels)
        throw_user_error(file.string(), "frame size",
                         fmt::format("{}x{} with {} channels, as the first frame {}", plan.width, plan.height,
                                     plan.channels, plan.frames.front().input.filename().string()),
                         fmt::format("{}x{} with {} channels", info.width, info.height, info.channels),
                         "every frame of a sequence must have the same size");
}

void commit_frame(const fs::path& root, std::size_t index) {
    const std::string partial = partial_frame_dir(index), final_name = frame_name(index);
    std::error_code ec;
    // perceived/ first: a frame counts as done when signals/frame_NNNNN/ exists.
    for (const char* kind : {"perceived", "signals"}) {
        const fs::path from = root / kind / partial, to = root / kind / final_name;
        if (!fs::exists(from, ec)) continue;
        fs::remove_all(to, ec);
        fs::rename(from, to, ec);
        if (ec) throw_file_error(to.string(), "cannot move the frame into place: " + ec.message());
    }
}

void discard_frame(const fs::path& root, std::size_t index) noexcept {
    std::error_code ec;
    for (const char* kind : {"signals", "perceived"}) fs::remove_all(root / kind / partial_frame_dir(index), ec);
}

std::vector<Figure> committed_figures(std::vector<Figure> figures, std::size_t index) {
    const std::string partial = partial_frame_dir(index), final_name = frame_name(index);
    for (auto& f : figures) {
        std::string file = f.file;
        if (auto at = file.find(partial); at != std::string::npos) file.replace(at, partial.size(), final_name);
        f.file = file;
    }
    return figures;
}

void finish_sequence(const RunContext& ctx, const std::string& family, const SequencePlan& plan, double wall_ms) {
    const fs::path root = ctx.output.root();
    StageTimes sum;
    double read_ms = 0;
    Json frames = Json::array(), mean = Json::object();
    std::map<std::string, std::pair<double, int>> sums;
    for (const auto& f : plan.frames) {
        Json j = {{"index", f.index}, {"name", frame_name(f.index)}, {"input", f.input.string()},
                  {"signals", "signals/" + frame_name(f.index)}, {"resumed", f.resumed}};
        if (!f.resumed) {
            j["timing_ms"] = {{"read", f.read_ms},           {"generate", f.generate_ms}, {"simulate", f.simulate_ms},
                              {"evaluate", f.evaluate_ms}, {"write", f.write_ms}};
            if (!f.metrics.empty()) j["metrics"] = f.metrics;
            read_ms += f.read_ms;
            sum.generate_ms += f.generate_ms;
            sum.simulate_ms += f.simulate_ms;
            sum.evaluate_ms += f.evaluate_ms;
            sum.write_ms += f.write_ms;
            for (const auto& [k, v] : f.metrics.items())
                if (v.is_number()) {
                    sums[k].first += v.get<double>();
                    sums[k].second += 1;
                }
        }
        frames.push_back(std::move(j));
    }
    for (const auto& [k, v] : sums) mean[k] = v.first / v.second;
    const std::size_t processed = plan.todo.size();
    const double fps = processed && wall_ms > 0 ? double(processed) / (wall_ms / 1000.0) : 0.0;
    Json manifest = {{"input", ctx.request.content.path->string()},
                     {"width", plan.width},
                     {"height", plan.height},
                     {"count", plan.frames.size()},
                     {"frames", frames}};
    write_text_file(root / "signals" / "frames.json", manifest.dump(2) + "\n");

    ReportSection& section = ctx.report.add_section(fmt::format("Sequence: {} frames of {}", plan.frames.size(),
                                                                ctx.request.content.path->string()));
    auto per_frame = [&](double ms) { return processed ? ms / double(processed) : 0.0; };
    section.paragraph(fmt::format(
        "{} frames ({}x{}), {} generated in this run{}, streamed: frame i+1 read while frame i is generated and "
        "frame i-1 written. {:.1f} s wall, {:.2f} frames/s. Per frame: read {:.1f} ms, generate {:.1f} ms{}, "
        "write {:.1f} ms (read and write overlap generation). Manifest: signals/frames.json.",
        plan.frames.size(), plan.width, plan.height, processed,
        processed < plan.frames.size() ? fmt::format(" ({} resumed)", plan.frames.size() - processed) : "",
        wall_ms / 1000.0, fps, per_frame(read_ms), per_frame(sum.generate_ms),
        ctx.request.eval == EvalMode::none
            ? std::string()
            : fmt::format(", simulate {:.1f} ms, evaluate {:.1f} ms", per_frame(sum.simulate_ms),
                          per_frame(sum.evaluate_ms)),
        per_frame(sum.write_ms)));
    Table table;
    table.header = {"stage", "total (ms)", "per frame (ms)"};
    const std::vector<std::pair<const char*, double>> stages = {{"read", read_ms},
                                                                {"generate", sum.generate_ms},
                                                                {"simulate", sum.simulate_ms},
                                                                {"evaluate", sum.evaluate_ms},
                                                                {"write", sum.write_ms},
                                                                {"wall (overlapped)", wall_ms}};
    for (const auto& [name, ms] : stages)
        table.rows.push_back({name, format_number(ms, 4), format_number(per_frame(ms), 4)});
    section.table(std::move(table));
    Json& data = section.data();
    data["family"] = family;
    data["frames"] = plan.frames.size();
    data["generated"] = processed;
    data["resumed"] = plan.frames.size() - processed;
    data["width"] = plan.width;
    data["height"] = plan.height;
    data["manifest"] = "signals/frames.json";
    data["timing_ms"] = {{"read", read_ms},          {"generate", sum.generate_ms}, {"simulate", sum.simulate_ms},
                         {"evaluate", sum.evaluate_ms}, {"write", sum.write_ms},       {"wall", wall_ms}};
    data["frames_per_second"] = fps;
    data["eval"] = to_string(ctx.request.eval);
    if (!mean.empty()) data["mean_metrics"] = mean;
}

}  // namespace detail

// --- execution --------------------------------------------------------------------

namespace {
// The end of every run: the report, then the staged directory moved into place.
void finish_output(const Report& report, OutputDir& out, ProgressReporter& progress, bool quiet) {
    report.write(out.root());
    out.commit();
    progress.finish();
    if (!quiet) fmt::print(console(), "wrote {} (open report.html)\n", out.target().string());
}
}  // namespace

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
    if (request.eval == EvalMode::none && !family.info.eval_none)
        throw_user_error("", "--eval", "full or fast (compdisp " + family.info.type + " always simulates)", "none",
                         "not supported by this family yet");
    // A sequence INPUT of a streaming family: written in place, resumable (run_sequence).
    const bool sequence = family.info.streams_sequences && request.content.is_sequence();
    if (request.resume && !sequence)
        throw_user_error("", "--resume",
                         family.info.streams_sequences ? "a sequence INPUT (a folder or a %0Nd pattern)"
                                                       : "no --resume (compdisp " + family.info.type +
                                                             " does not stream sequences yet)",
                         request.content.path ? request.content.path->string() : "built-in content",
                         "--resume continues an interrupted sequence run");
    if (sequence && request.compare_all)
        throw_user_error("", "--compare-all", "one method per sequence run (-m)", "--compare-all",
                         "a sequence is streamed with one method");
    OutputDir out(request.output, request.force, sequence ? OutputDir::Mode::in_place : OutputDir::Mode::staged,
                  request.resume);
    Report report(family.info.type + ": " +
                  (request.content.path ? request.content.path->string() : std::string("built-in content")));
    report.meta()["command"] = request.command;
    if (request.display_file) report.meta()["display_file"] = request.display_file->string();
    report.meta()["display"] = display.json();
    if (!request.set.empty()) report.meta()["overrides"] = request.set;
    report.meta()["eval"] = to_string(request.eval);
    report.meta()["threads"] = thread_count();
    if (sequence) report.meta()["sequence"] = true;
    RunContext ctx{display, request, out, report, progress.callback()};
    family.run(ctx);
    display.require_all_keys_known();
    finish_output(report, out, progress, quiet);
    // A family that stopped on a fault after completing part of its work (wall: a client that died) puts
    // "fault" {field, problem} in its section: what was completed is committed above, then the run fails.
    for (const auto& section : report.sections())
        if (section.data().contains("fault"))
            throw_user_error(request.output.string(), section.data()["fault"].value("field", family.info.type), "a run without faults",
                             "", section.data()["fault"].value("problem", "a fault"));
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
    finish_output(report, out, progress, quiet);
}

}  // namespace compdisp
