// The families compiled into this build, type-erased for the CLI. A family
// written against the contract (family.h) registers with
// `register_family<F>()` (runner.h); `compdisp <type>`, `compdisp run`,
// `compdisp list` and `compdisp demo` then work for it with no further code.
#pragma once

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "framework/family.h"
#include "report/report.h"

namespace compdisp {

// Everything the command line says about one run of a family. The grammar is
// the same for every family command and for `compdisp run` (docs/cli.md).
struct RunRequest {
    std::string command;                                // "tonemap", "run", ... (for the report)
    std::optional<std::filesystem::path> display_file;  // -d; none: the family's default display
    ContentRequest content;                             // INPUT
    std::vector<std::string> set;                       // --set PATH=VALUE, in order
    std::optional<std::string> method;                  // -m
    bool compare_all = false;                           // --compare-all
    EvalMode eval = EvalMode::full;                     // --eval
    std::filesystem::path output;                       // -o
    bool force = false;                                 // -f
    bool resume = false;                                // --resume (sequences)
    Json extras = Json::object();                       // the family's own flags (FamilyFlag::key -> value)
};

// What a family's run callback gets: the display description with the
// overrides applied, the request, and where to write. Only the runner
// creates the output directory and writes the report.
struct RunContext {
    const Config& display;
    const RunRequest& request;
    OutputDir& output;
    Report& report;
    ProgressCallback progress;
};

struct DemoContext {
    OutputDir& output;
    Report& report;
    ProgressCallback progress;
    bool quick = false;  // smaller content, for tests and CI
};

struct FamilyEntry {
    FamilyInfo info;
    std::function<void(const RunContext&)> run;
    std::function<void(DemoContext&)> demo;
};

class FamilyRegistry {
public:
    static FamilyRegistry& instance();
    void add(FamilyEntry family);  // a second family with the same type is an internal error
    const FamilyEntry* find(const std::string& type) const;
    std::vector<std::string> types() const;
    const std::vector<FamilyEntry>& families() const { return families_; }

private:
    std::vector<FamilyEntry> families_;
};

// Registers every family compiled into this build (explicit, so static
// libraries cannot drop a family's registration). Defined in
// src/displays/builtin_families.cpp.
void register_builtin_families();

// The demo section that needs no family: the metrics on built-in synthetic
// images (a smooth scene quantized to panel bit depths, blurred and noisy).
void metrics_demo(DemoContext& ctx);

// "a, b, c" for messages and help texts.
std::string join_names(const std::vector<std::string>& names, const char* separator = ", ");

}  // namespace compdisp
