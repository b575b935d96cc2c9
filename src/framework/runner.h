// The one runner: what every family shares around its four verbs.
//
//   execute(request)   -d (or the family's default) + --set -> Config; output
//                      directory; report.json/html; unknown-key check; commit
//   run_methods<F>()   generate -> write -> simulate -> evaluate for each
//                      method, each stage timed (report.json "timing_ms")
//   register_family<F>() the type-erased entry: `compdisp F`, `run`, `list`, `demo`
#pragma once

#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "framework/family.h"
#include "framework/registry.h"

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
}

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

// A run of F as the CLI asks for it: parse, -m, validate, load, the methods,
// the report section. The stage timings go into the section's data.
template <DisplayFamily F>
void run_family(const RunContext& ctx) {
    const FamilyInfo& info = F::info();
    typename F::Params params = F::parse(ctx.display.root());
    if (ctx.request.method) {
        const MethodInfo& m = find_method(info, *ctx.request.method, "", "-m/--method");
        F::set_method(params, m.name);
    }
    F::validate(params);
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
    FamilyRegistry::instance().add({F::info(), &run_family<F>, &run_family_demo<F>});
}

}  // namespace compdisp
