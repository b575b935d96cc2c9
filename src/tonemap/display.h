// The target display of tone mapping: a gain-gamma-offset display seen under
// ambient light (core/color.h GainGammaOffset), its bit depth, and how large
// its pixels look to the viewer (docs/tonemap.md, "The display description").
#pragma once

#include <string>
#include <vector>

#include "core/color.h"
#include "core/config.h"

namespace compdisp::tonemap {

struct TonemapDisplay {
    GainGammaOffset model{200.0, 0.8, 2.2, 60.0, 0.01};  // pfstmo_mantiuk08's default "lcd"
    int bits = 8;                     // code values 0 .. 2^bits - 1, [1, 16]
    double pixels_per_degree = 30.0;  // viewer: picks the frequency bands of the display-adaptive operator
    double viewing_distance_m = 0.5;  // viewer: enters the CSF's accommodation term
    std::string preset;               // the preset the values started from ("" = none)
    std::string source;               // file it came from ("" for built-in)

    // Darkest and brightest luminance the viewer can see on the screen:
    // emitted plus reflected ambient light, cd/m².
    double min_nits() const { return model.luminance(0.0); }
    double max_nits() const { return model.luminance(1.0); }
    int max_code() const { return (1 << bits) - 1; }
};

// pfstmo_mantiuk08's predefined displays (pfstools display_function.cpp and the
// pfstmo_mantiuk08(1) man page): gamma, peak, black, ambient lux, reflectivity.
//   lcd_office  2.2, 100 cd/m², 0.8, 400 lux, 0.01   an LCD in "office" mode, bright room
//   lcd         2.2, 200 cd/m², 0.8,  60 lux, 0.01   a typical LCD, dim room (pfstmo's default)
//   lcd_bright  2.6, 500 cd/m², 0.5,  10 lux, 0.01   a newer LCD TV, dark room
//   crt         2.2,  80 cd/m², 1.0,  60 lux, 0.02   a CRT monitor, dim room
std::vector<std::string> preset_names();
// Throws UserError naming `file` and `field` for an unknown name.
TonemapDisplay preset_display(const std::string& name, const std::string& file = "", const std::string& field = "preset");

// Reads the "display" object of a tone-mapping description: an optional
// "preset", then any of peak_nits, black_nits, gamma, ambient_lux,
// reflectivity, bits, pixels_per_degree, viewing_distance_m overriding it.
TonemapDisplay parse_display(const ConfigNode& node);
// Cross-field checks (black below peak, peak positive) after any override;
// throws UserError naming the field.
void validate(const TonemapDisplay& d, const std::string& field_prefix = "/display");
Json to_json(const TonemapDisplay& d);

// The pfstmo_mantiuk08 --display-function argument for the same display
// ("g=2.2:l=200:b=0.8:k=0.01:a=60"), for the comparison benchmark.
std::string pfstmo_display_function(const TonemapDisplay& d);

}  // namespace compdisp::tonemap
