// The `hdr` display family: entry points used by the CLI and the registry.
#pragma once

#include <filesystem>
#include <optional>
#include <string>

#include "core/config.h"
#include "core/content_options.h"
#include "core/image.h"
#include "core/output_dir.h"
#include "core/progress.h"
#include "report/report.h"

namespace compdisp {
struct DemoContext;
}

namespace compdisp::hdr {

struct HdrDisplay;

// Command-line overrides and choices.
struct RunOptions {
    std::optional<std::string> method;
    std::string scene = "sunlit";            // built-in content when no file is given: sunlit | night
    std::optional<double> content_nits;      // PNG etc.: peak of the SDR display they are shown on; EXR: cd/m² per unit
    ContentOptions content;                  // --encoding, --fit, --negative (core/content_options.h)
    bool compare_all = false;                // every method on the same content
    bool hdr_flip = true;                    // HDR-FLIP is the slowest metric
};

std::vector<std::string> scene_names();
// A built-in scene at the panel's resolution, cd/m².
Image builtin_scene(const std::string& name, int width, int height);

// Reads the display description, loads the content (an image, folder or frame
// pattern in cd/m²; a built-in scene when none), runs, fills the output
// directory and the report.
void run(const Config& display_file, const std::optional<std::filesystem::path>& content, const RunOptions& options,
         OutputDir& out, Report& report, const ProgressCallback& progress);

// The demo section: both built-in scenes on a SIM2-like display, every method compared.
void demo(DemoContext& ctx);

void register_family();

}  // namespace compdisp::hdr
