#include "displays/filmic/params.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::filmic {

namespace {

template <class E>
std::string name_of(E value, const std::vector<std::string>& names) {
    return names[std::size_t(value)];
}

template <class E>
E enum_of(const std::string& name, const std::vector<std::string>& names) {
    return E(std::find(names.begin(), names.end(), name) - names.begin());
}

std::array<double, 2> pair_of(const ConfigNode& n, const std::string& key, std::array<double, 2> fallback, Range r) {
    const auto v = n.numbers(key, {fallback[0], fallback[1]}, 2, r);
    return {v[0], v[1]};
}

std::array<double, 3> triple_of(const ConfigNode& n, const std::string& key, std::array<double, 3> fallback, Range r) {
    const auto v = n.numbers(key, {fallback[0], fallback[1], fallback[2]}, 3, r);
    return {v[0], v[1], v[2]};
}

const Range kShare{0.0, 1.0};

void parse_camera(const ConfigNode& n, CameraParams& c) {
    c.focal_length_mm = n.number("focal_length_mm", c.focal_length_mm, {1.0, 2000.0, true});
    c.f_number = n.number("f_number", c.f_number, {0.0, 256.0, true});
    c.focus_distance_m = n.number("focus_distance_m", c.focus_distance_m, {0.0, 1e6, true});
    c.sensor_width_mm = n.number("sensor_width_mm", c.sensor_width_mm, {0.0, 100.0, true});
}

void parse_dof(const ConfigNode& n, DofParams& d) {
    d.enabled = n.boolean("enabled", d.enabled);
    d.method = enum_of<DofMethod>(n.string("method", dof_method_name(d.method), dof_method_names()), dof_method_names());
    d.samples = n.integer("samples", d.samples, 8, 1024);
    d.max_coc_px = n.number("max_coc_px", d.max_coc_px, {1.0, 256.0});
    d.blades = n.integer("blades", d.blades, 0, 16);
    if (d.blades == 1 || d.blades == 2) n.fail("blades", "0 (circular) or 3..16", std::to_string(d.blades), "not a polygon");
    d.blade_rotation_deg = n.number("blade_rotation_deg", d.blade_rotation_deg, {-360.0, 360.0});
}

void parse_motion(const ConfigNode& n, MotionParams& m) {
    m.enabled = n.boolean("enabled", m.enabled);
    m.fps = n.integer("fps", m.fps, 1, 1000);
    const auto fps = motion_fps_values();
    if (std::find(fps.begin(), fps.end(), m.fps) == fps.end())
        n.fail("fps", fmt::format("one of {}", fmt::join(fps, ", ")), std::to_string(m.fps), "not a camera cadence");
    m.shutter_angle_deg = n.number("shutter_angle_deg", m.shutter_angle_deg, {0.0, 360.0, true});
    m.samples = n.integer("samples", m.samples, 3, 255);
    if (m.samples % 2 == 0) n.fail("samples", "an odd number in [3, 255]", std::to_string(m.samples), "the centre sample needs an odd count");
    m.max_blur_px = n.integer("max_blur_px", m.max_blur_px, 1, 128);
    m.soft_z_m = n.number("soft_z_m", m.soft_z_m, {0.0, 1e4, true});
    m.seed = std::uint32_t(n.integer("seed", int(m.seed), 0, 2147483647));
}

void parse_lens(const ConfigNode& n, LensParams& l) {
    l.chromatic = n.boolean("chromatic", l.chromatic);
    l.radial_scale = triple_of(n, "radial_scale", l.radial_scale, {0.9, 1.1});
    l.lateral_r_px = pair_of(n, "lateral_r_px", l.lateral_r_px, {-64.0, 64.0});
    l.lateral_b_px = pair_of(n, "lateral_b_px", l.lateral_b_px, {-64.0, 64.0});
    l.vignette = n.number("vignette", l.vignette, kShare);
}

void parse_flare(const ConfigNode& n, FlareParams& f) {
    f.enabled = n.boolean("enabled", f.enabled);
    f.threshold = n.number("threshold", f.threshold, {0.0, 1e4});
    f.knee = n.number("knee", f.knee, {0.0, 1e4});
    f.bloom = n.number("bloom", f.bloom, kShare);
    f.bloom_levels = n.integer("bloom_levels", f.bloom_levels, 1, 10);
    f.streaks = n.number("streaks", f.streaks, kShare);
    f.streak_count = n.integer("streak_count", f.streak_count, 1, 16);
    f.streak_rotation_deg = n.number("streak_rotation_deg", f.streak_rotation_deg, {-360.0, 360.0});
    f.streak_passes = n.integer("streak_passes", f.streak_passes, 1, 6);
    f.streak_attenuation = n.number("streak_attenuation", f.streak_attenuation, {0.0, 1.0, true});
    if (f.streak_attenuation >= 1.0)
        n.fail("streak_attenuation", "(0, 1)", fmt::format("{}", f.streak_attenuation), "value out of range");
    f.ghosts = n.number("ghosts", f.ghosts, kShare);
    f.ghost_count = n.integer("ghost_count", f.ghost_count, 1, 16);
    f.ghost_spacing = n.number("ghost_spacing", f.ghost_spacing, {0.0, 2.0, true});
    f.halo = n.number("halo", f.halo, kShare);
    f.halo_radius = n.number("halo_radius", f.halo_radius, {0.0, 1.0, true});
    f.chroma_px = triple_of(n, "chroma_px", f.chroma_px, {-64.0, 64.0});
    f.energy_conserving = n.boolean("energy_conserving", f.energy_conserving);
}

void parse_grade(const ConfigNode& n, GradeParams& g) {
    g.enabled = n.boolean("enabled", g.enabled);
    g.exposure_ev = n.number("exposure_ev", g.exposure_ev, {-20.0, 20.0});
    g.white_balance_k = n.number("white_balance_k", g.white_balance_k, {1667.0, 25000.0});
    g.tint = n.number("tint", g.tint, {-1.0, 1.0});
    g.saturation = n.number("saturation", g.saturation, {0.0, 2.0});
    g.curve = enum_of<ToneCurve>(n.string("curve", tone_curve_name(g.curve), tone_curve_names()), tone_curve_names());
    g.hable_exposure_bias = n.number("hable_exposure_bias", g.hable_exposure_bias, {0.0, 100.0, true});
    g.hable_white = n.number("hable_white", g.hable_white, {0.0, 1e4, true});
    g.reinhard_white = n.number("reinhard_white", g.reinhard_white, {0.0, 1e6, true});
    if (n.has("lut")) {
        g.lut_path = n.file_path("lut");
        g.lut = std::make_shared<const CubeLut>(read_cube(g.lut_path));
    }
    g.lut_strength = n.number("lut_strength", g.lut_strength, kShare);
}

void parse_grain(const ConfigNode& n, GrainParams& g) {
    g.enabled = n.boolean("enabled", g.enabled);
    g.intensity = n.number("intensity", g.intensity, kShare);
    g.size_px = n.number("size_px", g.size_px, {0.5, 16.0});
    g.colored = n.boolean("colored", g.colored);
    g.seed = std::uint32_t(n.integer("seed", int(g.seed), 0, 2147483647));
    g.frame = n.integer("frame", g.frame, 0, 1000000000);
}

void parse_output(const ConfigNode& n, OutputParams& o) {
    o.transfer = n.string("transfer", o.transfer, {"srgb", "bt1886"});
    o.bits = n.integer("bits", o.bits, 8, 16);
    o.peak_nits = n.number("peak_nits", o.peak_nits, {0.0, 10000.0, true});
    o.black_nits = n.number("black_nits", o.black_nits, {0.0, 10000.0});
    if (o.black_nits >= o.peak_nits)
        n.fail("black_nits", fmt::format("[0, {}) (below peak_nits)", o.peak_nits), fmt::format("{}", o.black_nits),
               "black level at or above the peak");
    o.stage_images = n.boolean("stage_images", o.stage_images);
}

void parse_content(const ConfigNode& n, ContentParams& c) {
    if (n.has("depth_file")) c.depth_file = n.file_path("depth_file");
    if (n.has("motion_file")) c.motion_file = n.file_path("motion_file");
    c.depth_scale = n.number("depth_scale", c.depth_scale, {0.0, 1e6, true});
    c.scene = n.string("scene", c.scene, {"street", "night_street"});
    c.width = n.integer("width", c.width, 16, 8192);
    c.height = n.integer("height", c.height, 16, 8192);
    c.reference_samples = n.integer("reference_samples", c.reference_samples, 0, 4096);
    c.fps = n.number("fps", c.fps, {0.0, 1000.0, true});
    c.truck_m_per_frame = n.number("truck_m_per_frame", c.truck_m_per_frame, {-10.0, 10.0});
    c.reference_subframes = n.integer("reference_subframes", c.reference_subframes, 0, 1024);
}

}  // namespace

std::vector<std::string> dof_method_names() { return {"gather", "gaussian", "pinhole"}; }
std::string dof_method_name(DofMethod m) { return name_of(m, dof_method_names()); }

std::vector<std::string> tone_curve_names() {
    return {"clamp", "reinhard", "reinhard_extended", "aces_narkowicz", "aces_hill", "hable", "agx",
            "khronos_pbr_neutral"};
}
std::string tone_curve_name(ToneCurve c) { return name_of(c, tone_curve_names()); }

std::vector<int> motion_fps_values() { return {24, 25, 30, 48, 60}; }

std::vector<std::string> look_names() { return {"film_35mm", "game_default", "none"}; }

FilmicParams look_preset(const std::string& name, const std::string& file, const std::string& field) {
    FilmicParams p;
    p.look = name;
    if (name == "film_35mm") {
        // A 50 mm prime at f/2.8 on a full-frame (36 mm) gate, nine rounded-ish blades,
        // a filmic shoulder (Hable), visible grain and a soft natural vignette.
        p.camera = {50.0, 2.8, 4.0, 36.0};
        p.dof.blades = 9;
        p.lens.vignette = 0.6;
        p.flare.bloom = 0.04;
        p.flare.ghosts = 0.004;
        p.flare.halo = 0.002;
        p.grade.curve = ToneCurve::hable;
        p.grain.intensity = 0.02;
        p.grain.size_px = 1.5;
        p.motion.fps = 24;  // film's cadence with the classic 180° shutter: 1/48 s
        p.motion.shutter_angle_deg = 180.0;
    } else if (name == "game_default") {
        // A real-time default: a 35 mm lens at f/4, 32 samples, a hexagonal aperture,
        // ACES (Narkowicz fit), light bloom, faint grain, no lens colour.
        p.camera = {35.0, 4.0, 5.0, 36.0};
        p.dof.samples = 32;
        p.dof.blades = 6;
        p.lens.chromatic = false;
        p.lens.vignette = 0.3;
        p.flare.bloom = 0.05;
        p.grade.curve = ToneCurve::aces_narkowicz;
        p.grain.intensity = 0.01;
        p.grain.size_px = 1.0;
        // 60 fps with a short 90° shutter (1/240 s): a game keeps motion crisp, a
        // hint of blur on fast pans only; fewer samples for the frame budget.
        p.motion.fps = 60;
        p.motion.shutter_angle_deg = 90.0;
        p.motion.samples = 9;
    } else if (name == "none") {
        // No look: every stage off, values clamped to the display and encoded.
        p.dof.enabled = false;
        p.motion.enabled = false;
        p.lens.chromatic = false;
        p.flare.enabled = false;
        p.grade.curve = ToneCurve::clamp;
        p.grain.enabled = false;
    } else {
        throw_user_error(file, field, fmt::format("one of {}", fmt::join(look_names(), ", ")), '"' + name + '"',
                         "unknown look preset");
    }
    return p;
}

FilmicParams parse_look(const ConfigNode& root) {
    root.string("type", "filmic", {"filmic"});
    root.string("name", "");  // free-form label
    const std::string look = root.string("look", "film_35mm", look_names());
    FilmicParams p = look_preset(look, root.source());
    p.source = root.source();
    p.half_buffers = root.string("buffers", p.half_buffers ? "half" : "float", {"half", "float"}) == "half";
    parse_camera(root.child("camera"), p.camera);
    parse_dof(root.child("dof"), p.dof);
    parse_motion(root.child("motion"), p.motion);
    parse_lens(root.child("lens"), p.lens);
    parse_flare(root.child("flare"), p.flare);
    parse_grade(root.child("grade"), p.grade);
    parse_grain(root.child("grain"), p.grain);
    parse_output(root.child("output"), p.output);
    parse_content(root.child("content"), p.content);
    return p;
}

void validate(const FilmicParams& p) {
    const CameraParams& c = p.camera;
    if (!(c.f_number > 0) || !std::isfinite(c.f_number))
        throw_user_error(p.source, "/camera/f_number", "(0, 256]", fmt::format("{}", c.f_number), "f-number must be positive");
    if (!(c.focus_distance_m * 1000.0 > c.focal_length_mm))
        throw_user_error(p.source, "/camera/focus_distance_m",
                         fmt::format("more than the focal length ({} m)", c.focal_length_mm / 1000.0),
                         fmt::format("{}", c.focus_distance_m), "a thin lens cannot focus closer than its focal length");
    const FlareParams& f = p.flare;
    const double shares = f.bloom + f.streaks + f.ghosts + f.halo;
    if (f.enabled && f.energy_conserving && shares > 1.0 + 1e-12)
        throw_user_error(p.source, "/flare", "bloom + streaks + ghosts + halo <= 1 with energy_conserving",
                         fmt::format("{}", shares), "the flare cannot move more light than the bright pass holds");
}

Json to_json(const FilmicParams& p) {
    Json j;
    j["look"] = p.look;
    j["buffers"] = p.half_buffers ? "half" : "float";
    const CameraParams& c = p.camera;
    j["camera"] = {{"focal_length_mm", c.focal_length_mm}, {"f_number", c.f_number},
                   {"focus_distance_m", c.focus_distance_m}, {"sensor_width_mm", c.sensor_width_mm}};
    const DofParams& d = p.dof;
    j["dof"] = {{"enabled", d.enabled}, {"method", dof_method_name(d.method)}, {"samples", d.samples},
                {"max_coc_px", d.max_coc_px}, {"blades", d.blades}, {"blade_rotation_deg", d.blade_rotation_deg}};
    const MotionParams& m = p.motion;
    j["motion"] = {{"enabled", m.enabled}, {"fps", m.fps}, {"shutter_angle_deg", m.shutter_angle_deg},
                   {"samples", m.samples}, {"max_blur_px", m.max_blur_px}, {"soft_z_m", m.soft_z_m}, {"seed", m.seed}};
    const LensParams& l = p.lens;
    j["lens"] = {{"chromatic", l.chromatic}, {"radial_scale", l.radial_scale}, {"lateral_r_px", l.lateral_r_px},
                 {"lateral_b_px", l.lateral_b_px}, {"vignette", l.vignette}};
    const FlareParams& f = p.flare;
    j["flare"] = {{"enabled", f.enabled}, {"threshold", f.threshold}, {"knee", f.knee}, {"bloom", f.bloom},
                  {"bloom_levels", f.bloom_levels}, {"streaks", f.streaks}, {"streak_count", f.streak_count},
                  {"streak_rotation_deg", f.streak_rotation_deg}, {"streak_passes", f.streak_passes},
                  {"streak_attenuation", f.streak_attenuation}, {"ghosts", f.ghosts}, {"ghost_count", f.ghost_count},
                  {"ghost_spacing", f.ghost_spacing}, {"halo", f.halo}, {"halo_radius", f.halo_radius},
                  {"chroma_px", f.chroma_px}, {"energy_conserving", f.energy_conserving}};
    const GradeParams& g = p.grade;
    j["grade"] = {{"enabled", g.enabled}, {"exposure_ev", g.exposure_ev}, {"white_balance_k", g.white_balance_k},
                  {"tint", g.tint}, {"saturation", g.saturation}, {"curve", tone_curve_name(g.curve)},
                  {"hable_exposure_bias", g.hable_exposure_bias}, {"hable_white", g.hable_white},
                  {"reinhard_white", g.reinhard_white}, {"lut", g.lut ? g.lut_path.string() : ""},
                  {"lut_strength", g.lut_strength}};
    const GrainParams& r = p.grain;
    j["grain"] = {{"enabled", r.enabled}, {"intensity", r.intensity}, {"size_px", r.size_px}, {"colored", r.colored},
                  {"seed", r.seed}, {"frame", r.frame}};
    const OutputParams& o = p.output;
    j["output"] = {{"transfer", o.transfer}, {"bits", o.bits}, {"peak_nits", o.peak_nits},
                   {"black_nits", o.black_nits}, {"stage_images", o.stage_images}};
    return j;
}

}  // namespace compdisp::filmic
