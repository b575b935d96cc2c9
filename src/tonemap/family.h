// The `tonemap` family: HDR content mapped onto a display, through the CLI
// (`compdisp tonemap`, `compdisp run` with "type": "tonemap") and the demo.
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
#include "tonemap/display.h"
#include "tonemap/operators.h"

namespace compdisp {
struct DemoContext;
}

namespace compdisp::tonemap {

// A tone-mapping description (docs/tonemap.md): the display, the operator,
// how to read the content.
struct TonemapJob {
    TonemapDisplay display;
    OperatorParams op;
    std::optional<double> content_scale;  // cd/m² per unit of the input file
    bool compare = true;                  // every operator on the same content in the report
    std::string source;
};
TonemapJob parse_job(const ConfigNode& root);

// Command-line overrides.
struct RunOptions {
    std::optional<std::string> op;      // --operator
    std::optional<std::string> preset;  // --preset (replaces the description's display)
    std::optional<double> scale;        // --scale
    std::optional<bool> compare;        // --no-compare
    ContentOptions content;             // --encoding, --negative (fit does not apply: any size is mapped)
};

// An HDR file as a scene in cd/m² (RGB): a float file, or an integer one read
// with `content.encoding` pq; `scale` (else the file's whiteLuminance, else 1)
// cd/m² per unit. NaN/Inf are refused; negatives per content.negative and
// content.negative_tolerance (clean_hdr_values), and `clean` says what was clamped.
struct LoadedScene {
    Image scene;
    std::string label;
    HdrCleanReport clean;
};
LoadedScene load_scene(const std::filesystem::path& path, std::optional<double> scale, const ContentOptions& content = {});

// Loads the content (EXR / HDR / PFM in cd/m², times the scale; the built-in
// HDR scene when none), tone-maps it, writes signals/tonemapped.png,
// perceived/appearance.exr + .png, and a report section with the tone curve,
// timings and the comparison of all operators.
void run(const std::optional<Config>& description, const std::optional<std::filesystem::path>& content,
         const RunOptions& options, OutputDir& out, Report& report, const ProgressCallback& progress);

// A procedural HDR scene in cd/m²: core's smooth scene stretched over
// 10^-2 .. 10^3 cd/m² with a sun and specular highlights up to 10^4 cd/m².
Image demo_scene(int width, int height);

void demo(DemoContext& ctx);
void register_family();

}  // namespace compdisp::tonemap
