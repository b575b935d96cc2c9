// The bitdepth family's content (N-bit code frames) and the helpers of its
// verbs: luminance of codes, the observer's settings, the metric columns
// (docs/bitdepth.md, "Evaluate"). The verbs themselves: family.h.
#pragma once

#include <filesystem>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/image.h"
#include "core/quantize.h"
#include "displays/bitdepth/params.h"
#include "perception/observer.h"

namespace compdisp::bitdepth {

// N-bit content: frames of codes, plus what kind it is (ramps get ramp metrics).
struct Content {
    std::string name;             // file-name friendly
    std::string label;            // for people
    std::vector<CodeImage> frames;
    bool ramp = false;            // horizontal ramp: every column holds one code
};

// Built-in content for demos and tests.
Content full_ramp(int content_bits, int height);                 // one column per code, 0 .. 2^N - 1
Content dark_ramp(int content_bits, int columns_per_code, int codes, int height);  // codes 0 .. codes-1
Content smooth_gradient(int content_bits, int width, int height);  // the smooth scene, N-bit RGB
// Loads an image or an image sequence and quantizes it to N-bit codes.
Content load_content(const std::filesystem::path& source, const BitDepthDisplay& d);

// The metrics of the comparison table, in order (Family::evaluate, plus ms_per_subframe from
// Family::details): key, column title, true when larger is better.
struct MetricColumn {
    const char* key;
    const char* title;
    bool higher_is_better;
};
const std::vector<MetricColumn>& metric_columns(bool ramp);

// cd/m² of every value of `codes` through `table` (a LuminanceTables entry).
Image to_luminance(const CodeImage& codes, const std::vector<double>& table);
// The continuous content code whose luminance is `nits` (inverse of `table`, clamped to its codes).
double code_of(double nits, const std::vector<double>& table);
// The observer of the display description, pursuing at `pursuit` px per content frame.
ObserverParams observer_params(const BitDepthDisplay& d, double pursuit);
// The plain time average of sub-frames' light: box filter, no blur, no pursuit.
Image time_average(const std::vector<Image>& light, const BitDepthDisplay& d);
// Ramps: one value per column of `nits` (column means), as continuous content codes.
std::vector<double> ramp_profile(const Image& nits, const std::vector<double>& content_table);

}  // namespace compdisp::bitdepth
