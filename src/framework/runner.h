// The one runner: what every family shares around its four verbs.
//
//   execute(request)   -d (or the family's default) + --set -> Config; output
//                      directory; report.json/html; unknown-key check; commit
//   run_methods<F>()   generate -> write -> simulate -> evaluate for each
//                      method, each stage timed (report.json "timing_ms")
//   run_sequence<F>()  the production path: a sequence INPUT streamed frame by
//                      frame into the final output directory (resumable)
//   register_family<F>() the type-erased entry: `compdisp F`, `run`, `list`, `demo`
#pragma once

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <future>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "core/interrupt.h"
#include "framework/family.h"
#include "framework/registry.h"

#include <fmt/format.h>

namespace compdisp {

// Loads the display description of a request (or the family's default) and
// applies --set overrides. A --set path that no reader asks for is an unknown
// key like any other.
Config load_display(const FamilyEntry& family, const RunRequest& request);

// Runs `family` for `request` from start to committed output directory.
// `progress` drives the bar; `quiet` suppresses the closing "wrote ..." line.
void execute(const FamilyEntry& family, const RunRequest& request, ProgressReporter& progress, bool quiet);

// Runs the demo sections named in `only` (all when empty; "metrics" is the
// family-independent one) into one output directory and report.
void execute_demo(const std::vector<std::string>& only, const std::filesystem::path& output, bool force, bool quick,
                  ProgressReporter& progress, bool quiet);

// The demo section names: "metrics" and every family type.
std::vector<std::string> demo_sections();

namespace detail {
double ms_since(std::chrono::steady_clock::time_point t0);

// One frame of a streamed sequence, as signals/frames.json and report.json list it.
struct FrameRecord {
    std::size_t index = 0;
    std::filesystem::path input;
    bool resumed = false;  // its outputs were already there (--resume): not read, not written
    double read_ms = 0, generate_ms = 0, simulate_ms = 0, evaluate_ms = 0, write_ms = 0;
    Metrics metrics = Json::object();
};

// The frames of a sequence run: every input file, and the indices still to do.
struct SequencePlan {
    std::vector<FrameRecord> frames;
    std::vector<std::size_t> todo;
    int width = 0, height = 0, channels = 0;  // of the first frame; every frame must match
};

// Lists the frames of `input`, removes unfinished frame folders left in
// `root` by an interrupted run, and marks the frames whose signals/frame_NNNNN/
// exists as resumed (with `resume`; without, the directory is empty anyway).
SequencePlan plan_sequence(const std::filesystem::path& input, const std::filesystem::path& root, bool resume);
// A UserError naming `file` when its size or channels differ from the first frame's.
void check_frame_shape(const SequencePlan& plan, const std::filesystem::path& file);
// Where a frame is written while it is incomplete (".frame_00000.partial"),
// and the move into signals/frame_NNNNN/ (perceived/ first) once it is.
std::string partial_frame_dir(std::size_t index);
void commit_frame(const std::filesystem::path& root, std::size_t index);
void discard_frame(const std::filesystem::path& root, std::size_t index) noexcept;
// Figures of a committed frame: the partial folder's name replaced by the final one.
std::vector<Figure> committed_figures(std::vector<Figure> figures, std::size_t index);
// signals/frames.json and the report section with per-stage timings and frames/s.
void finish_sequence(const RunContext& ctx, const std::string& family, const SequencePlan& plan, double wall_ms);
// F's stream state (family.h, HasStream), or nothing for a family without one.
struct NoStream {};
template <class F>
auto start_stream(const typename F::Params& params) {
    if constexpr (HasStream<F>) return F::start_stream(params);
    else return NoStream{};
}
}  // namespace detail

// The params a run executes: every method's for --compare-all, else its own.
template <DisplayFamily F>
std::vector<typename F::Params> variants_to_run(const typename F::Params& params, bool compare_all) {
    if (compare_all) return F::comparison(params);
    return {params};
}

// generate -> simulate -> write -> evaluate for each variant on one content.
// Single runs write into signals/ and perceived/ (below `subdir`),
// comparisons into signals/<subdir>/<method>/.
template <DisplayFamily F>
RunSummary run_methods(const std::vector<typename F::Params>& variants, const typename F::Content& content,
                       EvalMode eval, bool comparison, const std::filesystem::path& root, const std::string& subdir,
                       const ProgressCallback& progress) {
    using clock = std::chrono::steady_clock;
    RunSummary summary;
    summary.eval = eval;
    summary.comparison = comparison;
    for (std::size_t i = 0; i < variants.size(); ++i) {
        const typename F::Params& params = variants[i];
        MethodRun run;
        run.method = F::label(params);
        auto t0 = clock::now();
        const typename F::Signals signals = F::generate(content, params);
        run.times.generate_ms = detail::ms_since(t0);
        std::optional<typename F::Perceived> perceived;
        if (eval != EvalMode::none) {
            t0 = clock::now();
            perceived.emplace(F::simulate(signals, params));
            run.times.simulate_ms = detail::ms_since(t0);
        }
        std::string dir = subdir;
        if (comparison) dir = (subdir.empty() ? "" : subdir + "/") + file_stem(run.method);
        const RunFiles files(root, dir);
        t0 = clock::now();
        run.figures = F::write(signals, perceived ? &*perceived : nullptr, params, files);
        run.times.write_ms = detail::ms_since(t0);
        if (perceived) {
            t0 = clock::now();
            run.metrics = F::evaluate(*perceived, content, params, eval);
            run.times.evaluate_ms = detail::ms_since(t0);
        }
        run.details = F::details(signals, params);
        summary.runs.push_back(std::move(run));
        if (progress) progress(F::info().type, double(i + 1) / double(variants.size()));
    }
    return summary;
}

// The production path (docs/architecture.md, "Sequences: the production path"): INPUT is a folder
// or a %0Nd pattern. Frames are streamed, never all loaded: frame i+1 is read
// (and checked against the first frame's size) on a background thread while
// frame i is generated (and, with --eval fast/full, simulated and evaluated)
// here and frame i-1 is written on another, so at most three frames are in
// flight. Each frame's files go into signals/.frame_NNNNN.partial/ and the
// folder is renamed to signals/frame_NNNNN/ when complete, directly in the
// final output directory: an interrupted run leaves only complete frames, and
// --resume skips them. A progress line per frame; at the end
// signals/frames.json (the manifest) and the report: a sequence section
// (per-stage timings, frames per second, mean metrics) and F::report on the
// last frame generated.
template <StreamingFamily F>
void run_sequence(const RunContext& ctx, const typename F::Params& params) {
    using clock = std::chrono::steady_clock;
    const std::filesystem::path root = ctx.output.root();
    const EvalMode eval = ctx.request.eval;
    detail::SequencePlan plan = detail::plan_sequence(*ctx.request.content.path, root, ctx.request.resume);
    ctx.display.require_all_keys_known();  // before the first frame is written

    struct Loaded {
        typename F::Content content;
        double ms = 0;
    };
    struct Written {
        double ms = 0;
        std::vector<Figure> figures;
    };
    auto read = [&plan, &params, &ctx](std::size_t index) {
        return std::async(std::launch::async, [&plan, &params, &ctx, index] {
            const auto t0 = clock::now();
            const std::filesystem::path& file = plan.frames[index].input;
            detail::check_frame_shape(plan, file);
            ContentRequest frame = ctx.request.content;
            frame.path = file;
            Loaded l{F::load_frame(frame, params), 0};
            l.ms = detail::ms_since(t0);
            return l;
        });
    };
    const std::size_t total = plan.frames.size(), todo = plan.todo.size();
    std::size_t done = total - todo;
    auto frame_done = [&](std::size_t index, Written w) {
        plan.frames[index].write_ms = w.ms;
        ++done;
        if (ctx.progress)
            ctx.progress(fmt::format("{} frame {} of {} ({})", F::info().type, done, total, frame_name(index)),
                         1.0);
        return w;
    };

    // Per frame F::generate, or F::generate_next with the stream's state (family.h, HasStream).
    auto generate = [&params, stream = detail::start_stream<F>(params)](const typename F::Content& c,
                                                                       std::size_t index) mutable {
        if constexpr (HasStream<F>) return F::generate_next(c, params, stream, index);
        else return F::generate(c, params);
    };
    std::optional<std::size_t> generated;  // the index generate saw last

    std::optional<typename F::Content> last_content;
    MethodRun last;
    last.method = F::label(params);
    const auto start = clock::now();
    std::future<Written> writing;  // frame writing_index, one behind
    std::size_t writing_index = 0;
    std::future<Loaded> next;  // one ahead (declared last: joined first when unwinding)
    if (todo > 0) next = read(plan.todo[0]);
    for (std::size_t k = 0; k < todo; ++k) {
        const std::size_t index = plan.todo[k];
        Loaded cur = next.get();
        if (k + 1 < todo) next = read(plan.todo[k + 1]);
        detail::FrameRecord& rec = plan.frames[index];
        rec.read_ms = cur.ms;
        if constexpr (HasStream<F>) {
            if (index > 0 && generated != index - 1) {  // a gap: warm the state on the frame before
                ContentRequest before = ctx.request.content;
                before.path = plan.frames[index - 1].input;
                (void)generate(F::load_frame(before, params), index - 1);
            }
        }
        auto t0 = clock::now();
        typename F::Signals signals = generate(cur.content, index);
        generated = index;
        rec.generate_ms = detail::ms_since(t0);
        std::optional<typename F::Perceived> perceived;
        if (eval != EvalMode::none) {
            t0 = clock::now();
            perceived.emplace(F::simulate(signals, params));
            rec.simulate_ms = detail::ms_since(t0);
            t0 = clock::now();
            rec.metrics = F::evaluate(*perceived, cur.content, params, eval);
            rec.evaluate_ms = detail::ms_since(t0);
        }
        const bool is_last = k + 1 == todo;
        if (is_last) {
            last.details = F::details(signals, params);
            last.metrics = rec.metrics;
            last.times = {rec.generate_ms, rec.simulate_ms, 0, rec.evaluate_ms};
        }
        if (writing.valid()) frame_done(writing_index, writing.get());
        writing_index = index;
        writing = std::async(std::launch::async, [&root, &params, index, s = std::move(signals),
                                                  q = std::move(perceived)]() {
            const auto w0 = clock::now();
            // An interruption lets the frame finish: it is then complete or absent.
            const InterruptCleanup::Write in_flight;
            Written w;
            try {
                w.figures = F::write(s, q ? &*q : nullptr, params, RunFiles(root, detail::partial_frame_dir(index)));
                detail::commit_frame(root, index);
            } catch (...) {
                detail::discard_frame(root, index);
                throw;
            }
            w.figures = detail::committed_figures(std::move(w.figures), index);
            w.ms = detail::ms_since(w0);
            return w;
        });
        if (is_last) last_content.emplace(std::move(cur.content));
    }
    if (writing.valid()) {
        Written w = frame_done(writing_index, writing.get());
        last.figures = std::move(w.figures);
        last.times.write_ms = w.ms;
    }
    detail::finish_sequence(ctx, F::info().type, plan, detail::ms_since(start));
    if (last_content) {
        RunSummary summary;
        summary.eval = eval;
        summary.load_ms = plan.frames[plan.todo.back()].read_ms;
        summary.runs.push_back(std::move(last));
        ReportSection& section = ctx.report.add_section(F::info().type);
        F::report(params, *last_content, summary, section);
        section.data()["frame"] = frame_name(plan.todo.back());
    }
}

// A run of F as the CLI asks for it: parse, -m, validate, load, the methods,
// the report section. The stage timings go into the section's data.
template <DisplayFamily F>
void run_family(const RunContext& ctx) {
    const FamilyInfo& info = F::info();
    typename F::Params params = F::parse(ctx.display.root());
    // The optional hook (family.h, "apply_extras"): the family's own flags
    // that are no --set shorthand (RunRequest::extras) folded into the params.
    if constexpr (HasApplyExtras<F>)
        F::apply_extras(params, ctx.request.extras);
    if (ctx.request.method) {
        const MethodInfo& m = find_method(info, *ctx.request.method, "", "-m/--method");
        F::set_method(params, m.name);
    }
    F::validate(params);
    // parse reads every key of the description, so a typo is refused before any work.
    ctx.display.require_all_keys_known();
    if constexpr (StreamingFamily<F>) {
        if (ctx.request.content.is_sequence()) return run_sequence<F>(ctx, params);
    }
    const auto t0 = std::chrono::steady_clock::now();
    const typename F::Content content = F::load(ctx.request.content, params);
    const double load_ms = detail::ms_since(t0);
    RunSummary summary = run_methods<F>(variants_to_run<F>(params, ctx.request.compare_all), content,
                                        ctx.request.eval, ctx.request.compare_all, ctx.output.root(),
                                        ctx.request.compare_all ? "compare" : "", ctx.progress);
    summary.load_ms = load_ms;
    ReportSection& section = ctx.report.add_section(info.type);
    F::report(params, content, summary, section);  // may retitle the section
    Json timing = Json::object();
    timing["load_ms"] = load_ms;
    for (const auto& r : summary.runs) timing[r.method] = r.times.to_json();
    section.data()["timing_ms"] = timing;
    section.data()["eval"] = to_string(ctx.request.eval);
}

template <DisplayFamily F>
void run_family_demo(DemoContext& ctx) {
    for (auto& c : F::demo_cases(ctx.quick)) {
        ReportSection& section = ctx.report.add_section(c.title);
        const RunSummary summary = run_methods<F>(variants_to_run<F>(c.params, c.compare_all), c.content,
                                                  c.eval, c.compare_all, ctx.output.root(), c.subdir,
                                                  ctx.progress);
        F::report(c.params, c.content, summary, section);
    }
}

template <DisplayFamily F>
void register_family() {
    FamilyEntry entry{F::info(), &run_family<F>, &run_family_demo<F>};
    entry.info.streams_sequences = StreamingFamily<F>;
    FamilyRegistry::instance().add(std::move(entry));
}

}  // namespace compdisp
