// The display description of the `hdr` family: a dual-modulation display, an
// LCD in front of a locally dimmed LED backlight (docs/hdr.md). Fields map
// one-to-one onto the JSON; every default is documented there.
#pragma once

#include <string>
#include <vector>

#include "tonemap/operators.h"
#include "core/config.h"

namespace compdisp::hdr {

// The LCD: resolution, drive bit depth, response and leakage.
struct LcdPanel {
    int width = 1920, height = 1080;
    int bits = 8;                    // drive codes 0 .. 2^bits - 1
    enum class Response { gamma, lut };
    Response response = Response::gamma;
    double gamma = 2.2;              // gamma: relative transmittance r(v) = v^gamma of normalized code v
    std::vector<double> lut;         // lut: r(code) for every code, normalized to r(0) = 0, r(max) = 1
    std::string lut_file;            // where the LUT came from (for the report)
    double leakage = 0.005;          // transmittance at code 0 relative to full: black = leakage * backlight
    // Transmittance factor leak + (1 - leak) r(code) of a code.
    double transmittance(int code) const;
    double response_of(int code) const;  // r(code) in [0, 1]
};

// Where the LEDs are, in panel pixel coordinates (x right, y down, pixel
// centres at integer + 0.5).
struct LedLayout {
    enum class Grid { rect, hex };
    Grid grid = Grid::hex;
    int columns = 46, rows = 30;
    bool short_odd_rows = false;     // hex: odd rows hold columns - 1 LEDs (SIM2-style 60/59 rows)
    double pitch_x = 0, pitch_y = 0; // 0: spread the grid evenly over the panel
    double offset_x = 0, offset_y = 0;  // position of LED (0, 0)
    bool auto_offset = true;          // offset not given: half a pitch (the grid centred on the panel)
    // Filled by resolve(): one entry per LED, row-major.
    struct Led {
        double x, y;  // panel pixels
        int column, row;
    };
    std::vector<Led> leds;
    void resolve(int panel_width, int panel_height);
    int count() const { return int(leds.size()); }
};

// The light of one LED on the diffuser, as a function of the offset (panel
// pixels) from the LED. Its scale is set so that all LEDs at full drive give
// the display's peak luminance at the panel centre.
struct Psf {
    enum class Kind { gaussian, super_gaussian, measured };
    Kind kind = Kind::gaussian;
    double sigma_px = 0;            // gaussian, super_gaussian; 0: 0.8 x the mean LED pitch
    double exponent = 2.0;          // super_gaussian: exp(-(r²/(2 sigma²))^(exponent/2)); 2 is a Gaussian
    double radius_px = 0;           // support; 0: where the profile falls below 1e-3 (at least 1 pitch)
    // measured: an odd-sized image centred on the LED, `sample_px` panel pixels per PSF pixel.
    std::string file;
    double sample_px = 1.0;
    int image_width = 0, image_height = 0;
    std::vector<float> image;       // relative, peak 1
    // The unscaled profile at offset (dx, dy) (peak 1 at the centre for analytic kinds).
    double profile(double dx, double dy) const;
    bool separable() const { return kind == Kind::gaussian; }
};

struct LedBacklight {
    LedLayout layout;
    Psf psf;
    double peak_nits = 4000.0;      // full-white luminance at the panel centre (all LEDs at full drive)
    int bits = 8;                   // LED drive codes 0 .. 2^bits - 1, linear in light (PWM)
    enum class Colour { white, rgb };
    Colour colour = Colour::white;
};

struct PowerModel {
    double led_watts = 0.5;          // one LED at full drive
    double static_watts = 20.0;      // LCD, timing controller, drivers: always drawn
    double min_led_drive = 0.0;      // relative drive an LED cannot go below (0 = fully off)
    double max_led_watts = 0;        // per-LED cap; 0 = none
    double max_total_watts = 0;      // whole-display cap; 0 = none
    // Relative drive limit per LED from the per-LED cap (1 when none).
    double led_drive_limit() const;
};

// The four methods of the family, by the names used in JSON and on the command line.
enum class Method { seetzen2004, zerman2016, global_dimming, full_backlight };
std::vector<std::string> method_names();
std::string method_name(Method m);
Method method_from_name(const std::string& name, const std::string& file, const std::string& field);

struct MethodParams {
    Method method = Method::zerman2016;
    // seetzen2004
    int iterations = 0;              // overlap-correction passes led *= target(x_i) / B(x_i); 0 = the plain split
    double lowpass_pitch = 0.5;      // low-pass sigma in LED pitches before sampling
    // zerman2016
    double dilation_pitch = 0.5;     // dilation radius in LED pitches
    double disk_pitch = 1.0;         // radius of the disk blur, in LED pitches
    double headroom = 1.1;           // target gain before dilation (Zerman's 1.1)
    double step = 0.04;              // refinement: log-drive change per PU21 of footprint error
    double tolerance_pu = 0.1;       // stop when mean |ΔPU21| of the backlight between iterations is below this
    int max_iterations = 20;
};

struct TemporalFilter {
    // Exponential smoothing of LED drive values between frames: a rise (attack)
    // and a fall (release) time constant. 0 = off for that direction.
    double rise_ms = 0.0;
    double fall_ms = 120.0;
    double frame_rate_hz = 60.0;
};

struct Viewing {
    double pixels_per_degree = 60.0;  // for HDR-FLIP
    double ambient_lux = 0.0;         // illuminance on the screen
    double reflectivity = 0.01;       // diffuse screen reflectance
    double reflected_nits() const;
};

// Content outside the display's range is mapped into it first, by an operator
// of the tonemap module (docs/hdr.md, "Content mapping"): the display is asked
// to show what the operator gives, and the metrics compare against that.
struct ContentMapping {
    enum class Apply { automatic, always, never };
    Apply apply = Apply::automatic;  // automatic: when the content's maximum exceeds the display's peak
    tonemap::OperatorParams op;      // default: BT.2390 EETF (set in parse_display)
    double black_nits = 0.0;         // the range's bottom; 0: peak x leakage x 1% (an LED at 1% drive)
};

struct Simulation {
    int grid_px = 0;                 // cell size of the reduced-resolution backlight grid; 0 = about pitch / 8
};

struct HdrDisplay {
    std::string name;
    LcdPanel lcd;
    LedBacklight backlight;
    PowerModel power;
    MethodParams method;
    TemporalFilter temporal;
    Viewing viewing;
    Simulation simulation;
    ContentMapping content_mapping;
    std::string source;              // file it came from

    double peak_nits() const { return backlight.peak_nits; }
    double black_nits() const { return 0.0; }
};

// Parses and validates the display description (see docs/hdr.md); relative
// file paths (LUT, PSF image) are resolved against the file's folder.
HdrDisplay parse_display(const ConfigNode& root);
// Cross-field checks after overrides: LED grid covers the panel, PSF image size,
// power cap vs what black needs. Throws UserError naming the field.
void validate(HdrDisplay& d);
Json to_json(const HdrDisplay& d);

// An LCD response LUT from its text (`file` names it in errors): one value per
// `bits`-bit code, separated by space, ',' or ';', '#' to the end of a line is
// a comment; non-decreasing, not flat. Returns it normalized to 0 at code 0 and
// 1 at the top code. More entries than the code count (or than
// COMPDISP_MAX_LUT_ENTRIES) stop the read at the first one too many.
std::vector<double> parse_lut_text(const std::string& text, const std::string& file, int bits);

}  // namespace compdisp::hdr
