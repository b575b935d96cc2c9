// The `filmic` look description: one params struct per stage of the
// post-processing stack (docs/filmic.md), in production order
// (DESIGN §2.6): depth of field -> motion blur -> lens (chromatic aberration, vignette) ->
// lens flare (bright-pass, bloom, streaks, ghosts, halo) -> tone curve and
// grading (exposure, white balance, curve, 3D LUT) -> film grain -> output
// encoding. Every stage has an `enabled` switch; a "look" preset
// (`film_35mm`, `game_default`, `none`) gives the defaults that the JSON's
// own fields then override.
#pragma once

#include <array>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "core/config.h"
#include "displays/filmic/cube_lut.h"

namespace compdisp::filmic {

// A thin lens on a sensor. The circle of confusion (lens.h) and the
// accumulation reference (reference.h) both derive from these four numbers.
struct CameraParams {
    double focal_length_mm = 50.0;   // f, (1, 2000]
    double f_number = 2.8;           // N, (0, 256]: aperture diameter A = f / N
    double focus_distance_m = 4.0;   // the plane in focus, > f
    double sensor_width_mm = 36.0;   // full-frame 35 mm still / large-format cine width, (0, 100]
};

// How the depth of field is computed (the family's methods, `-m`).
enum class DofMethod {
    gather,    // the thesis's technique: gather over the aperture with per-sample rejection by CoC and depth
    gaussian,  // the naive baseline: a Gaussian blur by each pixel's own CoC, no rejection
    pinhole,   // no depth of field at all (everything sharp)
};
std::vector<std::string> dof_method_names();
std::string dof_method_name(DofMethod m);

struct DofParams {
    bool enabled = true;
    DofMethod method = DofMethod::gather;
    int samples = 64;                // aperture samples per pixel, centre included, [8, 1024]
    double max_coc_px = 32.0;        // largest blur radius gathered (pixels), [1, 256]
    int blades = 6;                  // aperture polygon: 0 = circular, else 3..16 blades
    double blade_rotation_deg = 0.0; // rotation of the polygon, [-360, 360]
};

// The camera's frame rate and shutter, and the motion blur they drive
// (McGuire et al. 2012, motion_blur.h). The shutter is open for
// exposure = shutter_angle_deg / 360 / fps seconds of every frame; a motion
// vector of v pixels per content frame (content.fps) moves a point by
// v · content.fps · exposure pixels while it is open.
struct MotionParams {
    bool enabled = true;
    int fps = 24;                    // the camera's cadence: one of 24, 25, 30, 48, 60
    double shutter_angle_deg = 180;  // (0, 360]: 180° is film's classic half-frame exposure
    int samples = 15;                // S, gathered along the neighbourhood's velocity, [3, 255], odd
    int max_blur_px = 20;            // K: the largest half-extent of a blur and the tile size, [1, 128]
    double soft_z_m = 0.1;           // SOFT_Z_EXTENT: depth over which fore/background blend (metres), (0, 1e4]
    std::uint32_t seed = 1;          // the per-pixel jitter of the sample positions
};
std::vector<int> motion_fps_values();

// Per-channel lens aberration and the natural (cos^4) vignetting of the lens.
struct LensParams {
    bool chromatic = true;
    // Radial magnification of R, G, B at the image corner, relative: 1.002 is 0.2 % larger.
    std::array<double, 3> radial_scale{1.0015, 1.0, 0.9985};
    // Lateral (transverse) offsets of R and B in pixels, [x, y]; G is the reference.
    std::array<double, 2> lateral_r_px{0.0, 0.0}, lateral_b_px{0.0, 0.0};
    double vignette = 0.0;  // [0, 1]: blend towards the cos^4 fall-off of the lens's field angle
};

// Lens flare: everything is driven by the bright pass and, with
// `energy_conserving`, redistributes its energy instead of adding to it.
struct FlareParams {
    bool enabled = true;
    double threshold = 1.0;   // bright-pass threshold on max(R, G, B), scene-linear, [0, 1e4]
    double knee = 0.5;        // soft knee half-width around the threshold, [0, 1e4]
    double bloom = 0.04;      // share of the bright energy spread by bloom, [0, 1]
    int bloom_levels = 6;     // downsample chain length (13-tap down, tent up), [1, 10]
    double streaks = 0.0;     // share spread into Kawase light streaks, [0, 1]
    int streak_count = 4;     // directions (evenly spaced), [1, 16]
    double streak_rotation_deg = 45.0;
    int streak_passes = 3;    // passes; pass p steps b = 4^(p-1) texels, [1, 6]
    double streak_attenuation = 0.9;  // a in the weights a^(b·s), (0, 1)
    double ghosts = 0.0;      // share into ghosts, [0, 1]
    int ghost_count = 4;      // [1, 16]
    double ghost_spacing = 0.35;  // of uv towards the centre per ghost, (0, 2]
    double halo = 0.0;        // share into the halo ring, [0, 1]
    double halo_radius = 0.45;    // in uv units, (0, 1]
    std::array<double, 3> chroma_px{-3.0, 0.0, 3.0};  // per-channel offsets of ghosts and halo along their axis
    bool energy_conserving = true;
};

// The tone curves: the tonemap module's closed forms (src/tonemap/operators.h).
enum class ToneCurve { clamp, reinhard, reinhard_extended, aces_narkowicz, aces_hill, hable, agx, khronos_pbr_neutral };
std::vector<std::string> tone_curve_names();
std::string tone_curve_name(ToneCurve c);

struct GradeParams {
    bool enabled = true;
    double exposure_ev = 0.0;           // stops, [-20, 20]
    double white_balance_k = 6504.0;    // the scene illuminant mapped to D65 (6504 K: no change), [1667, 25000]
    double tint = 0.0;                  // green (-) / magenta (+) shift of the white point, [-1, 1]
    double saturation = 1.0;            // around luminance, after the curve, [0, 2]
    ToneCurve curve = ToneCurve::aces_narkowicz;
    double hable_exposure_bias = 2.0;   // as in the tonemap module
    double hable_white = 11.2;
    double reinhard_white = 4.0;        // reinhard_extended's white point, scene-linear, > 0
    std::shared_ptr<const CubeLut> lut; // a .cube 3D LUT on the output-encoded values; null: none
    std::filesystem::path lut_path;
    double lut_strength = 1.0;          // [0, 1] blend of the LUT's result
};

struct GrainParams {
    bool enabled = true;
    double intensity = 0.03;   // standard deviation at mid grey in display-linear units, [0, 1]
    double size_px = 1.5;      // grain cell size in pixels, [0.5, 16]
    bool colored = false;      // independent noise per channel (else one monochrome field)
    std::uint32_t seed = 1;
    int frame = 0;             // frame index: the grain changes from frame to frame, [0, 10^9]
};

// The display the look is encoded for and shown on (simulate).
struct OutputParams {
    std::string transfer = "srgb";   // "srgb" or "bt1886" (gamma 2.4)
    int bits = 8;                    // [8, 16]
    double peak_nits = 100.0;        // (0, 10000]
    double black_nits = 0.1;         // [0, peak)
    bool stage_images = false;       // also write a preview of the buffer after every stage
};

// Where the content comes from (INPUT, or the built-in scene).
struct ContentParams {
    std::optional<std::filesystem::path> depth_file;   // a separate depth EXR (else channels of INPUT)
    std::optional<std::filesystem::path> motion_file;  // a separate motion-vector EXR
    double depth_scale = 1.0;   // metres per unit of the depth channel, (0, 1e6]
    std::string scene = "street";   // the built-in scene: "street" or "night_street"
    int width = 640, height = 360;  // the built-in scene's size, [16, 8192]
    int reference_samples = 0;  // lens samples of the accumulation reference; 0: by --eval (fast 48, full 128)
    double fps = 24.0;          // the frame rate the motion vectors are measured at (pixels per frame), (0, 1000]
    // The built-in scene's camera trucks sideways by this much per content frame
    // (metres, to the right): exact motion vectors -f·s/z and a temporal reference.
    double truck_m_per_frame = 0.05;  // [-10, 10]: 1.2 m/s at 24 fps, a walking-pace dolly
    int reference_subframes = 0;  // sub-frames of the temporal reference; 0: by --eval (fast 16, full 32)
};

struct FilmicParams {
    std::string look = "film_35mm";
    bool half_buffers = true;  // fp16 between stages, as a real-time engine's RGBA16F targets
    CameraParams camera;
    DofParams dof;
    MotionParams motion;
    LensParams lens;
    FlareParams flare;
    GradeParams grade;
    GrainParams grain;
    OutputParams output;
    ContentParams content;
    std::string source;  // the description's file name, for messages
};

std::vector<std::string> look_names();
// The preset's params (UserError naming `file`/`field` for an unknown one).
FilmicParams look_preset(const std::string& name, const std::string& file = "", const std::string& field = "/look");

// Reads the description field by field over the preset named by "look".
FilmicParams parse_look(const ConfigNode& root);
// Cross-field checks after --set and -m (aperture, focus beyond the focal length, flare shares).
void validate(const FilmicParams& p);
Json to_json(const FilmicParams& p);

}  // namespace compdisp::filmic
