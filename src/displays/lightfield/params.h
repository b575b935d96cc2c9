// The display description of the `lightfield` family (docs/lightfield.md):
// a stack of layers in front of a backlight, optionally time-multiplexed.
#pragma once

#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/lightfield.h"

namespace compdisp::lightfield {

enum class Method {
    layered3d,         // attenuation layers, log-domain SART (Wetzstein et al. 2011)
    polarization,      // polarization-rotating layers between crossed polarizers, SART on angles (2011)
    hr3d,              // two attenuation layers x T frames, weighted NMF (Lanman et al. 2010)
    tensor,            // N layers x M frames (+ directional backlight), weighted NTF (Wetzstein et al. 2012)
    parallax_barrier,  // conventional: rear interlaced views behind a slit mask
    lenslet,           // conventional: integral imaging, a lens per n x n panel pixels
};
std::vector<std::string> method_names();
std::string method_name(Method m);
Method method_from_name(const std::string& name, const std::string& file, const std::string& field);

struct SolverParams {
    std::string name = "sart";    // layered3d: sart | projected_gradient; polarization: sart; hr3d/tensor: ntf
    int iterations = 15;          // [1, 10000]
    double tolerance_db = 0.0;    // stop when an iteration gains less (0: never)
    double brightness = 1.0;      // β: the display reproduces β·L, (0, 1]
    double min_transmittance = 0.001;  // layered3d: lower box constraint t_min, (0, 1)
    unsigned seed = 1;            // hr3d/tensor: the seeded random start
    // Linear-light PSNR of every iterate (the report's "PSNR per iteration").
    // Layered 3D and polarization fields solve in another domain (log
    // transmittance, angle), so tracking costs one extra forward pass per
    // iteration (it doubled the solve): opt-in. Off, the solver records its own
    // residual PSNR in its domain (free) and the tolerance applies to that.
    // HR3D / tensor always track linear light (their residual is linear).
    bool track_psnr = false;
};

struct LightFieldDisplay {
    std::string source;
    Method method = Method::layered3d;
    std::vector<double> depths_mm;     // layer depths, rear to front, positive towards the viewer
    double pitch_mm = 0.25;            // layer pixel pitch (default only when neither display nor content gives one)
    bool pitch_given = false;          // /layers/pitch_mm was in the description
    std::optional<std::pair<int, int>> resolution;  // layer width, height; default: the light field's views
    int frames = 1;                    // time-multiplexed frames (hr3d, tensor)
    bool directional_backlight = false;  // tensor: a directional backlight mode
    int backlight_angular = 4;         // its angular samples per axis (lens cells of n x n layer pixels), [2, 16]
    double backlight_gap_mm = 0.0;     // its plane lies this far behind the rear layer, [0, 1000]
    double backlight_depth_mm() const { return depths_mm.empty() ? -backlight_gap_mm : depths_mm.front() - backlight_gap_mm; }
    int layer_bits = 8;                // drive signal bit depth
    double layer_gamma = 1.0;          // response: transmittance (or rotation / (π/2)) = code^gamma
    double fov_x_deg = 10.0, fov_y_deg = 10.0;  // field of view spanned by the views
    bool fov_given = false;
    // Where pitch_mm and fov_*_deg came from, once content is loaded (adopt_content_geometry):
    // "display", "content" or "default" — for the report.
    std::string pitch_from = "default", fov_from = "default";
    std::optional<std::pair<int, int>> views;   // rows, cols the display is designed for (must match the light field)
    int barrier_views = 8;             // parallax barrier: views per slit; lenslet: pixels per lens (each axis)
    std::optional<double> peak_nits;   // backlight luminance; enables PU21-PSNR
    SolverParams solver;
    bool dof_curve = false;            // evaluate.dof_curve: measure the depth-of-field curve (extra small solves)
    // layers.pad_px: the layers extend this many pixels beyond the views on
    // every side, so the border rays of oblique views hit the layers and are
    // trained and scored; layer images are (W + 2 pad) x (H + 2 pad). 0 keeps
    // layers the size of the views. [0, 256]; the solved methods only.
    int pad_px = 0;

    // Not in the description: how a run of the family names and writes itself
    // (set by Family::comparison and the demo).
    std::string label;             // table row and folder name ("" : the method's name)
    bool write_all_views = true;   // every trained view as EXR + PNG (else the central one)
    bool write_extras = true;      // the untrained views and the target / reconstruction grid
    int compare_ntf_iterations = 0;  // --compare-all: hr3d / tensor iterations (0: max(iterations, 50))
    bool fit_backlight = false;    // shrink backlight_angular to the layers (the comparison's directional entry)

    int layer_count() const { return int(depths_mm.size()); }
    double thickness_mm() const;
};

LightFieldDisplay parse_display(const ConfigNode& root);
Json to_json(const LightFieldDisplay& d);

// Checks the display against a light field (view grid, resolution, how far the
// outer views shift the outer layers); throws UserError naming the field.
void validate(const LightFieldDisplay& d, const LightField& lf);

// Reconciles the display's geometry with what the content (a manifest) gives:
// a value only the content gives is used, one only the description gives is
// kept, one that both give must agree (pitch within 1 %, fields of view within
// 0.01°) or it is a UserError naming both files and both values; one that
// neither gives keeps its documented default, and pitch_from / fov_from say
// which happened.
void adopt_content_geometry(LightFieldDisplay& d, const LightFieldGeometry& content, const std::string& content_file);

// The defaults of a method (what the compare table runs).
LightFieldDisplay default_display(Method m, int layers, int frames);
// The layer count and frames a description gets without "layers"/"count" and "frames".
int default_layer_count(Method m);
int default_frame_count(Method m);
// Solved by an iterative method (layered3d, polarization, hr3d, tensor), not in closed form.
bool is_solved(Method m);

}  // namespace compdisp::lightfield
