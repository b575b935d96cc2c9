// Content as users have it (docs/formats.md, "Content options"): how the codes
// of an integer file relate to light, what to do with content whose size is not
// the display's, what to do with the small negative values that real HDR files
// carry, and whether a user's model is fitted into a display's working volume.
// The CLI carries these as one ContentOptions; library loaders take the parts
// they need.
#pragma once

#include <cstddef>
#include <optional>
#include <string>

#include "core/config.h"
#include "core/image.h"

namespace compdisp {

// --- transfer (encoding) of stored values ---
// A text spec: "linear", "srgb", "gamma:2.2" (or "gamma2.2"), "pq", "hlg".
struct TransferSpec {
    enum class Kind { linear, srgb, gamma, pq, hlg };
    Kind kind = Kind::srgb;
    double gamma = 2.2;  // only for Kind::gamma: code -> linear is v^gamma, gamma in (0, 10]

    bool operator==(const TransferSpec&) const = default;
};

// The accepted spellings, for messages: "linear, srgb, gamma:G (G in (0, 10]), pq, hlg".
std::string encoding_choices();
// Throws UserError{file, field, encoding_choices(), text} on anything else.
TransferSpec parse_encoding(const std::string& text, const std::string& file, const std::string& field);
std::string to_string(const TransferSpec& t);

// Gives the values of `img` (as read from a file) the meaning `t`: linear, sRGB,
// PQ and HLG become the Image's encoding tag (decoded later by to_linear, as
// today); a pure power law has no tag, so its values are decoded here to linear
// light (v^gamma, alpha untouched) and tagged linear.
void apply_encoding(Image& img, const TransferSpec& t);

// --- content size against the display's ---
enum class Fit {
    refuse,  // a different size is an error that names the --fit flag (the default)
    scale,   // resize to exactly w x h (aspect ratio not kept)
    crop,    // scale uniformly to cover w x h, then cut the centre
    pad,     // scale uniformly to fit inside w x h, then centre on black
};
std::string to_string(Fit f);
Fit parse_fit(const std::string& text, const std::string& file, const std::string& field);

// An image of exactly w x h from `img` by `fit` (the same image when it already
// is w x h). Resampling is Lanczos-3 (OpenImageIO's ImageBufAlgo::resize, through the module of core/codecs/oiio_plugin.h) in
// linear light: encoded images are decoded, resampled and encoded again; the
// filter's ringing is clipped (linear values at 0, encoded values to [0, 1]).
// Encoding and nits per unit are kept; padding is black (alpha 1).
// Fit::refuse throws UserError{file, "size", "WxH (target) or --fit scale|crop|pad", found}.
Image fit_image(const Image& img, int w, int h, Fit fit, const std::string& file,
                const std::string& target = "the display's resolution");

// --- negative values in HDR (linear-light) content ---
enum class NegativePolicy {
    clamp,  // negatives within the tolerance become 0 and are counted; below it, refused (the default)
    error,  // any negative value is refused
};
std::string to_string(NegativePolicy p);
NegativePolicy parse_negative_policy(const std::string& text, const std::string& file, const std::string& field);

// Default tolerance, relative to the image's peak (its largest finite colour
// value): values in [-1e-3 * peak, 0) are colour-conversion residue and are
// clamped; anything more negative is signed data, not light, and refused.
constexpr double kNegativeTolerance = 1e-3;

struct HdrCleanReport {
    std::size_t clamped = 0;       // values set to 0
    double most_negative = 0;      // the most negative value found (0 when none)
    double peak = 0;               // the largest finite colour value
    double tolerance_abs = 0;      // tolerance * peak, in the image's units
    Json to_json() const;
};

// Checks and cleans the colour channels of a linear-light image in place (alpha
// is not light and is left alone, apart from NaN/Inf): NaN and Inf are always
// refused, negatives per `policy` and `tolerance` (relative to the peak, >= 0).
// Errors name `file`, the pixel, the channel and the value ({:.6g}).
HdrCleanReport clean_hdr_values(Image& img, NegativePolicy policy, double tolerance, const std::string& file);

// --- user models in a display's working volume ---
enum class SceneFit {
    fit,   // uniform scale and shift so the model's bounding sphere fills the volume (default for OBJ/glTF files)
    none,  // the model's own coordinates, as metres in display coordinates
};
std::string to_string(SceneFit f);
SceneFit parse_scene_fit(const std::string& text, const std::string& file, const std::string& field);

// What the CLI carries to the loaders; every member has the behaviour of today
// as its default, apart from `negative` (issue 14: clamp, not refuse).
struct ContentOptions {
    std::optional<TransferSpec> encoding;          // integer files: how codes relate to light (unset: sRGB)
    Fit fit = Fit::refuse;                         // content size differing from the display's
    NegativePolicy negative = NegativePolicy::clamp;
    double negative_tolerance = kNegativeTolerance;  // relative to the peak
    SceneFit scene_fit = SceneFit::fit;            // OBJ/glTF models (never scene JSON files)
};

}  // namespace compdisp
