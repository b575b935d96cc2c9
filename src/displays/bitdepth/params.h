// The display description of the `bitdepth` family: an M-bit panel asked to
// show N-bit content (docs/bitdepth.md). Fields map one-to-one onto the JSON.
#pragma once

#include <string>
#include <vector>

#include "core/color.h"
#include "core/config.h"

namespace compdisp::bitdepth {

// The panel's electro-optical transfer function: code -> cd/m².
// The panel: core's gain-gamma-offset model (peak, black, gamma, ambient
// light, reflectivity), or the same with the sRGB curve in place of the power law.
struct PanelEotf : GainGammaOffset {
    enum class Kind { gog, srgb };
    Kind kind = Kind::gog;
    PanelEotf() {
        peak_nits = 200.0;  // full white, cd/m²
        black_nits = 0.2;   // full black in a dark room, cd/m²
    }
    // Luminance of normalized drive value v in [0, 1].
    double luminance(double v) const;
};

// Every method of the family, by the name used in JSON and on the command line.
enum class Method {
    rounding,              // nearest code, in code space: what "showing it directly" does
    temporal,              // source: K sub-frames per content frame, round(K f) of them at b+1
    spatial,               // source: w x w sub-pixel window, round(w² f) of them at b+1
    spatio_temporal,       // source: window values rotated one position per display clock
    bayer,                 // ordered dither, n x n Bayer matrix
    blue_noise,            // void-and-cluster mask
    error_diffusion,       // Floyd–Steinberg and relatives
    white_noise,           // independent uniform threshold per pixel and sub-frame
    frc,                   // 4-phase panel FRC: 2x2 pattern, code space, as a timing controller does
    temporal_blue_noise,   // one mask rotated / mirrored over 8 phases
    spatiotemporal_blue_noise,
};
std::vector<std::string> method_names();
std::string method_name(Method m);
Method method_from_name(const std::string& name, const std::string& file, const std::string& field);

struct MethodParams {
    Method method = Method::spatio_temporal;
    int window = 2;              // spatial, spatio_temporal: window size w in [1, 8] (w = 1 and temporal_levels = 1 is rounding in linear light)
    int temporal_levels = 1;     // spatio_temporal: extra temporal levels T in [1, 16]; levels per code step = w²·T
    int bayer_size = 8;          // bayer: 2, 4, 8 or 16
    int mask_size = 64;          // blue-noise masks: 16..128
    int mask_phases = 16;        // spatiotemporal_blue_noise: depth in [2, 64]
    int phases = 8;              // temporal_blue_noise: [1, 8]
    std::string kernel = "floyd-steinberg";  // error_diffusion
    bool serpentine = false;     // error_diffusion: raster order by default (a multi-threaded wavefront)
    unsigned seed = 1;           // masks and white noise
};

struct ObserverSettings {
    std::string filter = "box";   // box | exponential
    double tau_ms = 0;            // exponential time constant; 0 = the observer model's default
    double pursuit_px_per_frame = 4.0;  // smooth-pursuit velocity used for the pursuit metric
};

struct BitDepthDisplay {
    int panel_bits = 8;          // M: the panel's bit depth, [2, 12]
    int content_bits = 10;       // N: the content's bit depth, [panel_bits + 1, 16]
    double refresh_hz = 240.0;   // panel refresh rate, >= content_hz
    double content_hz = 60.0;    // content frame rate
    PanelEotf eotf;
    double pixels_per_degree = 60.0;  // of the viewer
    MethodParams method;
    ObserverSettings observer;
    std::string source;          // file it came from ("" for built-in)

    // Sub-frames per content frame: refresh / content rate, an integer.
    int subframes_per_frame() const;
};

// Parses the display description (validating every field; see docs/bitdepth.md).
BitDepthDisplay parse_display(const ConfigNode& root);
// Checks cross-field constraints (content bits above panel bits, integer refresh
// ratio, ...) after command-line overrides; throws UserError naming the field.
void validate(const BitDepthDisplay& d);
Json to_json(const BitDepthDisplay& d);

}  // namespace compdisp::bitdepth
