// The family contract (docs/architecture.md, "The framework as code").
//
// Every computational display in compdisp has the shape of Harish's framework:
//
//   content + display description (+ viewer) --generate--> signals (what the hardware shows)
//   signals --simulate--> perceived (what the viewer or a camera sees)
//   perceived + intent --evaluate--> metrics
//
// A family is a struct of types and static functions that the compiler checks
// against `DisplayFamily`. The four verbs are ordinary library functions with
// typed inputs and outputs, so each can be called and tested on its own; the
// runner (runner.h) does everything else once for every family: content
// loading, --set overrides, -m, --compare-all, --eval, stage timing, the
// output directory, the report, the demo.
#pragma once

#include <concepts>
#include <filesystem>
#include <optional>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "core/config.h"
#include "core/content_options.h"
#include "report/report.h"

namespace compdisp {

// How much evaluation a run does. `none` is the production path: signals only,
// at the speed of the kernels. `fast` skips the slowest metrics (each family
// documents which); `full` computes everything.
enum class EvalMode { none, fast, full };
EvalMode parse_eval_mode(const std::string& text, const std::string& field = "--eval");
const char* to_string(EvalMode mode);

// Metrics are a flat JSON object: snake_case key -> number (docs/metrics.md).
using Metrics = Json;

struct MethodInfo {
    std::string name;     // snake_case, as in display descriptions and -m
    std::string summary;  // one line for --help and `compdisp list methods`
};

// A family's own command-line flag beyond the common grammar. With `set_path`
// it is a shorthand for `--set set_path=VALUE` (--panel-bits 6 is --set
// /panel/bits=6); without, its value lands in RunRequest::extras under `key`.
// An `eval_alias` is a switch that lowers --eval to at most `eval` (hdr's
// --no-flip is --eval fast); it lands in no extras.
struct FamilyFlag {
    FamilyFlag(std::string name_, std::string help_, std::string set_path_ = "", bool takes_value_ = true)
        : name(std::move(name_)), help(std::move(help_)), set_path(std::move(set_path_)), takes_value(takes_value_) {}
    static FamilyFlag eval_alias(std::string name_, std::string help_, EvalMode mode) {
        FamilyFlag f(std::move(name_), std::move(help_), "", false);
        f.eval = mode;
        return f;
    }
    std::string name;      // "--panel-bits"
    std::string help;
    std::string set_path;  // "/panel/bits", or "" for an extra
    bool takes_value = true;
    std::optional<EvalMode> eval;  // eval_alias: the --eval it stands for
    std::string key() const;  // "panel_bits"
};

struct FamilyInfo {
    std::string type;            // the display description's "type" and the CLI command
    std::string summary;         // one line
    std::string input;           // what INPUT is and what runs without one
    std::string display;         // what -d takes and what runs without one
    std::string default_display; // JSON text used without -d ("" : -d is required)
    std::vector<MethodInfo> methods;
    std::vector<std::string> presets;  // named built-in displays, if any (`compdisp list presets`)
    std::vector<FamilyFlag> flags;     // the family's own flags (shorthands and extras)
    bool eval_none = true;             // supports --eval none (signals only)
    // Streams image sequences (a folder or a %0Nd pattern as INPUT): set by
    // register_family<F>() for a StreamingFamily, never by hand.
    bool streams_sequences = false;
};

// A label as a file or folder name: "reinhard (extended)" -> "reinhard_extended".
std::string file_stem(std::string_view label);

// Method and metric names are snake_case; kebab-case and upper case are
// accepted too ("spatio-temporal" == "spatio_temporal").
std::string canonical_name(std::string_view name);
// The method of `info` called `name` (after canonical_name), or a UserError
// naming `file` and `field` with the list of methods.
const MethodInfo& find_method(const FamilyInfo& info, std::string_view name, const std::string& file,
                              const std::string& field);

// The content given on the command line (or in the demo): a path, or none for
// the family's built-in content. A folder or a path with '%' is a sequence
// (core/sequence.h); a StreamingFamily streams it frame by frame.
struct ContentRequest {
    std::optional<std::filesystem::path> path;
    ContentOptions options;  // --encoding, --fit, --negative, --scene-fit (core/content_options.h)
    bool is_sequence() const;
};

// The folder name of frame `index` of a streamed sequence: "frame_00000"
// (signals/frame_00000/, perceived/frame_00000/).
std::string frame_name(std::size_t index);

// Where one method of one run writes. The runner decides the folders
// (`signals/` and `perceived/`, or `signals/<case>/<method>/` in comparisons);
// a family only names its files.
class RunFiles {
public:
    RunFiles(std::filesystem::path root, std::string subdir);
    // root/signals/<subdir>/name (parent folders created).
    std::filesystem::path signal(const std::string& name) const;
    std::filesystem::path perceived(const std::string& name) const;
    // The path of `file` relative to the output root (for report figures).
    std::string relative(const std::filesystem::path& file) const;
    const std::filesystem::path& root() const { return root_; }

private:
    std::filesystem::path under(const char* kind, const std::string& name) const;
    std::filesystem::path root_;
    std::string subdir_;
};

// Milliseconds per stage of one method's run, as report.json's "timing_ms".
struct StageTimes {
    double generate_ms = 0, simulate_ms = 0, write_ms = 0, evaluate_ms = 0;
    Json to_json() const;
};

// One method's results, what a family's report() receives.
struct MethodRun {
    std::string method;
    Metrics metrics = Json::object();  // empty with --eval none
    Json details = Json::object();     // F::details(): what generate derived (for reports)
    std::vector<Figure> figures;       // files written, for the report
    StageTimes times;
};

// What the report of one run sees: the methods it ran, in order, and how.
struct RunSummary {
    std::vector<MethodRun> runs;
    EvalMode eval = EvalMode::full;
    bool comparison = false;  // --compare-all (or a demo comparison)
    double load_ms = 0;       // reading and preparing the content
};

// The run of `method` in `summary`: the report's own method (the first run
// when none has that name).
const MethodRun& run_of(const RunSummary& summary, const std::string& method);
// report.json data of a run: its "metrics" and "details", and in a
// comparison "comparison": {method: {metrics, details}} of every run.
void put_run_data(Json& data, const MethodRun& own, const RunSummary& summary);

// One section of a family's demo: built-in content on a built-in display,
// every method compared (or only params' own method when !compare_all).
template <class Params, class Content>
struct DemoCaseOf {
    std::string title;   // the report section's title
    std::string subdir;  // signals/<subdir>/<method>/, perceived/<subdir>/<method>/
    Params params;
    Content content;
    bool compare_all = true;
    EvalMode eval = EvalMode::full;  // how much the demo evaluates (fast: e.g. the quick demo skips the slowest metrics)
};

template <class F>
concept DisplayFamily =
    requires(const ConfigNode& node, typename F::Params& params, const typename F::Params& cparams,
             const ContentRequest& request, const typename F::Content& content, const typename F::Signals& signals,
             const typename F::Perceived& perceived, const typename F::Perceived* maybe_perceived, EvalMode mode,
             const RunFiles& files, const RunSummary& summary, ReportSection& section, bool quick,
             const std::string& method) {
        { F::info() } -> std::same_as<const FamilyInfo&>;
        // display JSON -> params: every field named, ranged and documented.
        { F::parse(node) } -> std::same_as<typename F::Params>;
        // -m: choose a method (its parameters reset to their defaults unless it is the current one).
        { F::set_method(params, method) } -> std::same_as<void>;
        // The method's name with its variant ("reinhard (extended)"): table rows, folder names.
        { F::label(cparams) } -> std::convertible_to<std::string>;
        // --compare-all: the params of every method to compare, each with its own defaults.
        { F::comparison(cparams) } -> std::same_as<std::vector<typename F::Params>>;
        // Checks the whole params after overrides; throws UserError.
        { F::validate(cparams) } -> std::same_as<void>;
        { F::load(request, cparams) } -> std::same_as<typename F::Content>;
        // The four verbs.
        { F::generate(content, cparams) } -> std::same_as<typename F::Signals>;
        { F::simulate(signals, cparams) } -> std::same_as<typename F::Perceived>;
        { F::evaluate(perceived, content, cparams, mode) } -> std::same_as<Metrics>;
        // Writes the signals (and the simulation, when there is one) through
        // `files`; returns the figures for the report.
        { F::write(signals, maybe_perceived, cparams, files) } -> std::same_as<std::vector<Figure>>;
        { F::details(signals, cparams) } -> std::same_as<Json>;
        // The report section of a run, single method or comparison.
        { F::report(cparams, content, summary, section) } -> std::same_as<void>;
        // Built-in content for the demo (`quick`: small, for tests and CI).
        { F::demo_cases(quick) } -> std::same_as<std::vector<typename F::DemoCase>>;
    };

// The verbs of DisplayFamily, declared once for every family: a family struct
// defines Params, Content, Signals, Perceived and DemoCase, says
// COMPDISP_FAMILY_VERBS; and defines each function in its family.cpp (what the
// verbs mean for that family is a comment above the macro). The optional parts
// (apply_extras, load_frame, start_stream / generate_next) stay written out.
#define COMPDISP_FAMILY_VERBS                                                                                    \
    static const ::compdisp::FamilyInfo& info();                                                                \
    static Params parse(const ::compdisp::ConfigNode& root);                                                    \
    static void set_method(Params& p, const std::string& method);                                               \
    static std::string label(const Params& p);                                                                  \
    static std::vector<Params> comparison(const Params& p);                                                     \
    static void validate(const Params& p);                                                                      \
    static Content load(const ::compdisp::ContentRequest& request, const Params& p);                            \
    static Signals generate(const Content& content, const Params& p);                                           \
    static Perceived simulate(const Signals& s, const Params& p);                                               \
    static ::compdisp::Metrics evaluate(const Perceived& q, const Content& content, const Params& p,            \
                                        ::compdisp::EvalMode mode);                                             \
    static std::vector<::compdisp::Figure> write(const Signals& s, const Perceived* q, const Params& p,         \
                                                 const ::compdisp::RunFiles& files);                            \
    static ::compdisp::Json details(const Signals& s, const Params& p);                                         \
    static void report(const Params& p, const Content& content, const ::compdisp::RunSummary& summary,          \
                       ::compdisp::ReportSection& section);                                                     \
    static std::vector<DemoCase> demo_cases(bool quick)

// An optional hook: a family whose own flags land in RunRequest::extras (a
// FamilyFlag without set_path, e.g. --eye / --track of the view-dependent
// families) declares
//
//   static void apply_extras(Params& params, const Json& extras);
//
// and run_family<F> calls it right after F::parse (before -m and validate),
// so the typed path sees those flags as part of the params. Families without
// such flags leave it out.
template <class F>
concept HasApplyExtras = requires(typename F::Params& params, const Json& extras) {
    { F::apply_extras(params, extras) } -> std::same_as<void>;
};

// The optional part of the contract for the production path: a family that
// can read one frame of a sequence (one image file) into its Content. With it,
// run_family<F> streams a sequence INPUT (runner.h, run_sequence): frames are
// read one ahead on a background thread, generated, and written one behind on
// another, each frame's files written by F::write into signals/frame_NNNNN/
// (and perceived/frame_NNNNN/) of the final output directory. load_frame is
// called on the reader thread; F::write on the writer thread, concurrently
// with F::generate of the next frame, so neither may touch shared state.
// A streaming family must read its whole display description in F::parse
// (unknown keys are reported before the first frame).
template <class F>
concept StreamingFamily =
    DisplayFamily<F> && requires(const ContentRequest& frame, const typename F::Params& cparams) {
        // `frame`: the run's request with the path of one frame (its content options kept).
        { F::load_frame(frame, cparams) } -> std::same_as<typename F::Content>;
    };

// The optional state of a stream, for a StreamingFamily whose frame depends on
// the frames before it (hdr's temporal LED filter) or on its place in the
// sequence (bitdepth's pattern phase, counted in sub-frames from frame 0).
// Without it run_sequence calls F::generate per frame. With it, start_stream
// makes the state once per run (what is costly to build per frame, too: a
// model, tables) and generate_next generates frame `index` with it; frames
// come in order. After a gap (--resume regenerating frame i but not i - 1),
// the runner first passes frame i - 1 through generate_next, its signals
// discarded, so that a filter starts from its neighbour (for a recursive
// filter that is close to, not the same as, the uninterrupted run).
template <class F>
concept HasStream = StreamingFamily<F> && requires(const typename F::Content& c, const typename F::Params& cparams,
                                                   typename F::Stream& stream, std::size_t index) {
    { F::start_stream(cparams) } -> std::same_as<typename F::Stream>;
    { F::generate_next(c, cparams, stream, index) } -> std::same_as<typename F::Signals>;
};

}  // namespace compdisp
