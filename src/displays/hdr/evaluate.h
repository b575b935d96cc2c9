// Evaluation of a dual-modulation result against its target, in absolute
// luminance (docs/hdr.md, "Metrics").
#pragma once

#include "core/config.h"
#include "core/image.h"
#include "displays/hdr/dual_modulation.h"

namespace compdisp::hdr {

struct FrameMetrics {
    double pu21_psnr = 0, pu21_ssim = 0, hdr_flip = 0;
    double clipped_fraction = 0;       // pixels where the LCD clips (too little backlight) or cannot block (too much)
    double clipped_bright_fraction = 0, raised_black_fraction = 0;
    double above_peak_fraction = 0;    // content brighter than the display: a content-mapping matter
    double halo_energy = 0;            // excess light in the dark surround of bright features / light of those features
    double halo_pu = 0;                // mean PU21 excess over that surround
    double halo_region_fraction = 0;
    double power_watts = 0;
    double mean_led_drive = 0;
    Json to_json() const;
};

// Metrics of one frame. `hdr_flip`: false skips HDR-FLIP (the slowest metric).
FrameMetrics evaluate_frame(const DualModulation& dm, const Image& target, const FrameResult& result,
                            const LedFrame& leds, bool with_hdr_flip = true);

// Contrast of the display under a method: sequential (full white / full black
// frames) and ANSI (4x4 checkerboard, patch centres). Infinite ratios (black at
// 0 cd/m²) are +inf.
struct ContrastResult {
    double white_nits = 0, black_nits = 0, sequential = 0;
    double ansi_white_nits = 0, ansi_black_nits = 0, ansi = 0;
};
ContrastResult measure_contrast(const DualModulation& dm, const MethodParams& method);

// Accuracy of the reduced-resolution backlight: upsampled grid vs the exact sum
// over LEDs at a lattice of panel points (every `stride` pixels).
struct BacklightAccuracy {
    double max_abs_error_of_peak = 0;  // max |B_grid - B_exact| / peak
    double mean_rel_error = 0;         // mean |B_grid - B_exact| / B_exact where B_exact > 1% of peak
    int points = 0;
    int cell = 0;
};
BacklightAccuracy backlight_accuracy(const DualModulation& dm, const LedFrame& leds, const std::vector<float>& grid,
                                     int stride = 29);

// A fixed preview mapping for people (not a tone curve for content): per channel
// log10 of cd/m² from 0.01 to 10 000 mapped linearly to [0, 1].
Image log_preview(const Image& nits);

// JSON number, or null for non-finite values (JSON has no infinity).
Json finite_or_null(double v);

}  // namespace compdisp::hdr
