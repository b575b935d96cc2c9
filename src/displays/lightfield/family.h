// The `lightfield` display family: entry points used by the CLI and the registry.
#pragma once

#include <filesystem>
#include <optional>

#include "core/config.h"
#include "core/lightfield.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "displays/lightfield/params.h"
#include "report/report.h"

namespace compdisp {
struct DemoContext;
}

namespace compdisp::lightfield {

struct RunOptions {
    bool compare_all = false;  // every display type on the same light field
    ReadOptions read;          // --encoding for every view
};

// Loads LF_DIR (a folder of views, or a folder with lightfield.json, or a
// manifest); the built-in demo scene when none.
// The content (a manifest, a folder with lightfield.json, a folder of views, or
// the built-in scene when none), with the display's geometry reconciled
// (adopt_content_geometry); `read` goes to every view (e.g. an encoding).
LightField load_content(const std::optional<std::filesystem::path>& content, LightFieldDisplay& d, const ReadOptions& read = {});

void run(const Config& display_file, const std::optional<std::filesystem::path>& content, const RunOptions& options,
         OutputDir& out, Report& report, const ProgressCallback& progress);

// `compdisp lightfield synth SCENE.json -o LF_DIR`.
void synth(const Config& scene_file, OutputDir& out, const ProgressCallback& progress);

void demo(DemoContext& ctx);
void register_family();

}  // namespace compdisp::lightfield
