#include "displays/hdr/params.h"

#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <fstream>
#include <numbers>
#include <sstream>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/limits.h"
#include "core/named_table.h"

namespace compdisp::hdr {

namespace fs = std::filesystem;

double LcdPanel::response_of(int code) const {
    const int max_code = (1 << bits) - 1;
    code = std::clamp(code, 0, max_code);
    if (response == Response::lut) return lut[std::size_t(code)];
    return std::pow(double(code) / max_code, gamma);
}

double LcdPanel::transmittance(int code) const { return leakage + (1.0 - leakage) * response_of(code); }

void LedLayout::resolve(int panel_width, int panel_height) {
    const bool auto_pitch_x = pitch_x <= 0, auto_pitch_y = pitch_y <= 0;
    if (auto_pitch_x) pitch_x = double(panel_width) / columns;
    if (auto_pitch_y) pitch_y = double(panel_height) / rows;
    leds.clear();
    for (int r = 0; r < rows; ++r) {
        const bool odd = grid == Grid::hex && (r % 2 == 1);
        const int n = odd && short_odd_rows ? columns - 1 : columns;
        // Hex rows alternate: odd rows sit half a pitch to the right.
        const double shift = odd ? 0.5 * pitch_x : 0.0;
        for (int c = 0; c < n; ++c) {
            Led led;
            led.x = offset_x + shift + c * pitch_x;
            led.y = offset_y + r * pitch_y;
            led.column = c;
            led.row = r;
            leds.push_back(led);
        }
    }
}

double Psf::profile(double dx, double dy) const {
    const double r2 = dx * dx + dy * dy;
    // A Gaussian is cut to the square [-radius, radius]² (so it stays separable); the others to the disc.
    if (kind == Kind::gaussian ? (std::abs(dx) > radius_px || std::abs(dy) > radius_px) : r2 > radius_px * radius_px)
        return 0.0;
    switch (kind) {
        case Kind::gaussian: return std::exp(-r2 / (2 * sigma_px * sigma_px));
        case Kind::super_gaussian: return std::exp(-std::pow(r2 / (2 * sigma_px * sigma_px), exponent / 2));
        case Kind::measured: {
            // Bilinear in the PSF image, centre pixel on the LED, zero outside.
            const double fx = dx / sample_px + (image_width - 1) / 2.0, fy = dy / sample_px + (image_height - 1) / 2.0;
            if (fx < 0 || fy < 0 || fx > image_width - 1 || fy > image_height - 1) return 0.0;
            const int x0 = std::min(int(fx), image_width - 2 < 0 ? 0 : image_width - 2);
            const int y0 = std::min(int(fy), image_height - 2 < 0 ? 0 : image_height - 2);
            const double tx = fx - x0, ty = fy - y0;
            auto at = [&](int x, int y) { return double(image[std::size_t(y) * std::size_t(image_width) + std::size_t(x)]); };
            const double top = at(x0, y0) + (at(x0 + 1, y0) - at(x0, y0)) * tx;
            const double bot = at(x0, y0 + 1) + (at(x0 + 1, y0 + 1) - at(x0, y0 + 1)) * tx;
            return top + (bot - top) * ty;
        }
    }
    return 0.0;
}

double PowerModel::led_drive_limit() const {
    return max_led_watts > 0 ? std::min(1.0, max_led_watts / led_watts) : 1.0;
}

double Viewing::reflected_nits() const { return ambient_lux * reflectivity / std::numbers::pi; }

namespace {

// One LUT entry: the whole token must be a finite number.
double lut_entry(const std::string& tok, const std::string& file, std::size_t index) {
    try {
        std::size_t used = 0;
        const double x = std::stod(tok, &used);
        if (used == tok.size() && std::isfinite(x)) return x;
    } catch (const std::exception&) {
    }
    throw_user_error(file, fmt::format("entry {}", index), "a finite number", tok, "LCD LUT entry is not a number");
}

void check_lut_shape(const std::vector<double>& v, std::size_t n, int bits, const std::string& file) {
    if (v.size() != n)
        throw_user_error(file, "entries", fmt::format("{} values (one per {}-bit code)", n, bits),
                         std::to_string(v.size()), "LCD LUT has the wrong number of entries");
    for (std::size_t i = 1; i < n; ++i)
        if (v[i] < v[i - 1])
            throw_user_error(file, fmt::format("entry {}", i), fmt::format(">= entry {} ({})", i - 1, v[i - 1]),
                             fmt::format("{}", v[i]), "LCD LUT must be non-decreasing");
    if (!(v.back() > v.front()))
        throw_user_error(file, "entries", "last entry above the first", fmt::format("{} .. {}", v.front(), v.back()),
                         "LCD LUT is flat");
}

}  // namespace

std::vector<double> parse_lut_text(const std::string& text_in, const std::string& file, int bits) {
    CD_ASSERT(bits >= 1 && bits <= 16, "LUT for {} bits", bits);
    const std::size_t n = std::size_t(1) << bits;
    std::string text = text_in;
    for (char& c : text)
        if (c == ',' || c == ';') c = ' ';
    std::istringstream in(text);
    std::vector<double> v;
    std::string tok;
    while (in >> tok) {
        if (tok[0] == '#') {  // comment to end of line
            std::string rest;
            std::getline(in, rest);
            continue;
        }
        // Checked before the entry is stored: a file of millions of numbers is refused at the first extra one.
        require_within_limit(Limit::lut_entries, v.size() + 1, file, "entries");
        if (v.size() == n)
            throw_user_error(file, "entries", fmt::format("{} values (one per {}-bit code)", n, bits),
                             fmt::format("more than {}", n), "LCD LUT has the wrong number of entries");
        v.push_back(lut_entry(tok, file, v.size()));
    }
    check_lut_shape(v, n, bits, file);
    // Relative response: 0 at code 0, 1 at the top code (the leakage carries the black level).
    const double lo = v.front(), hi = v.back();
    for (double& x : v) x = (x - lo) / (hi - lo);
    return v;
}

namespace {

constexpr Named<Method> kMethods[] = {
    {Method::seetzen2004, "seetzen2004"},
    {Method::zerman2016, "zerman2016"},
    {Method::global_dimming, "global_dimming"},
    {Method::full_backlight, "full_backlight"},
};

std::vector<double> read_lut_file(const fs::path& path, const std::string& source, const std::string& field, int bits) {
    std::error_code ec;
    if (!fs::is_regular_file(path, ec) || ::access(path.c_str(), R_OK) != 0)
        throw_user_error(source, field, "a readable text file of numbers", path.string(), "cannot read the LCD LUT file");
    return parse_lut_text(read_text_file(path), path.string(), bits);
}

void load_measured_psf(Psf& psf, const ConfigNode& node) {
    const fs::path path = node.file_path("file");
    if (path.empty()) node.fail("file", "a PSF image file", "nothing", "a measured PSF needs its image");
    register_input(path);
    const Image img = read_image(path);
    const Image lum = img.channels() == 1 ? img : luminance(img.encoding() == Encoding::linear ? img : to_linear(img));
    psf.image_width = lum.width();
    psf.image_height = lum.height();
    psf.image.assign(lum.values().begin(), lum.values().end());
    for (float v : psf.image)
        if (v < 0)
            throw_user_error(path.string(), "pixel values", ">= 0", fmt::format("{}", v), "PSF image has negative values");
    const float peak = *std::max_element(psf.image.begin(), psf.image.end());
    if (!(peak > 0)) throw_user_error(path.string(), "pixel values", "some value > 0", "all zero", "PSF image is black");
    for (float& v : psf.image) v /= peak;
}
}  // namespace

std::vector<std::string> method_names() { return names_of<Method>(kMethods); }

std::string method_name(Method m) { return name_of<Method>(kMethods, m); }

Method method_from_name(const std::string& name, const std::string& file, const std::string& field) {
    return value_of<Method>(kMethods, name, file, field, "unknown method");
}

HdrDisplay parse_display(const ConfigNode& root) {
    HdrDisplay d;
    d.source = root.source();
    root.string("type", "hdr", {"hdr"});
    d.name = root.string("name", "");

    const ConfigNode lcd = root.child("lcd");
    d.lcd.width = lcd.integer("width", d.lcd.width, 8, 16384);
    d.lcd.height = lcd.integer("height", d.lcd.height, 8, 16384);
    d.lcd.bits = lcd.integer("bits", d.lcd.bits, 1, 16);
    d.lcd.leakage = lcd.number("leakage", d.lcd.leakage, {0.0, 0.5, true});
    const ConfigNode resp = lcd.child("response");
    const std::string rtype = resp.string("type", "gamma", {"gamma", "lut"});
    d.lcd.gamma = resp.number("gamma", d.lcd.gamma, {1.0, 4.0});
    if (rtype == "lut") {
        d.lcd.response = LcdPanel::Response::lut;
        const fs::path p = resp.file_path("file");
        if (p.empty()) resp.fail("file", "a text file with one value per code", "nothing", "a LUT response needs its file");
        d.lcd.lut_file = p.string();
        d.lcd.lut = read_lut_file(p, d.source, resp.path_of("file"), d.lcd.bits);
    }

    const ConfigNode bl = root.child("backlight");
    d.backlight.peak_nits = bl.number("peak_nits", d.backlight.peak_nits, {1.0, 100000.0});
    d.backlight.bits = bl.integer("bits", d.backlight.bits, 1, 16);
    d.backlight.colour = bl.string("colour", "white", {"white", "rgb"}) == "rgb" ? LedBacklight::Colour::rgb
                                                                               : LedBacklight::Colour::white;
    const ConfigNode lay = bl.child("layout");
    LedLayout& L = d.backlight.layout;
    L.grid = lay.string("grid", "hex", {"rect", "hex"}) == "rect" ? LedLayout::Grid::rect : LedLayout::Grid::hex;
    L.columns = lay.integer("columns", L.columns, 1, 4096);
    L.rows = lay.integer("rows", L.rows, 1, 4096);
    L.short_odd_rows = lay.boolean("short_odd_rows", L.short_odd_rows);
    if (L.short_odd_rows && (L.grid != LedLayout::Grid::hex || L.columns < 2))
        lay.fail("short_odd_rows", "true only for a hex grid of at least 2 columns", "true", "short odd rows need a hex grid");
    const auto pitch = lay.numbers("pitch_px", {0.0, 0.0}, 2, {0.0, 16384.0});
    L.pitch_x = pitch[0];
    L.pitch_y = pitch[1];
    if (lay.has("offset_px")) {
        const auto off = lay.numbers("offset_px", {0.0, 0.0}, 2, {-16384.0, 16384.0});
        L.offset_x = off[0];
        L.offset_y = off[1];
        L.auto_offset = false;
    }
    L.resolve(d.lcd.width, d.lcd.height);
    if (L.auto_offset) {
        L.offset_x = 0.5 * L.pitch_x;
        L.offset_y = 0.5 * L.pitch_y;
        L.resolve(d.lcd.width, d.lcd.height);
    }
    if (lay.has("count")) {
        const int count = lay.integer("count", 0, 1, 1 << 24);
        if (count != L.count())
            lay.fail("count", fmt::format("{} (what grid, columns, rows and short_odd_rows give)", L.count()),
                     std::to_string(count), "LED count does not match the layout");
    }

    const ConfigNode psf = bl.child("psf");
    Psf& P = d.backlight.psf;
    const std::string ptype = psf.string("type", "gaussian", {"gaussian", "super_gaussian", "measured"});
    P.kind = ptype == "measured" ? Psf::Kind::measured : ptype == "super_gaussian" ? Psf::Kind::super_gaussian : Psf::Kind::gaussian;
    const double mean_pitch = 0.5 * (L.pitch_x + L.pitch_y);
    P.sigma_px = psf.number("sigma_px", 0.8 * mean_pitch, {0.0, 16384.0, true});
    P.exponent = psf.number("exponent", P.exponent, {0.5, 16.0});
    P.radius_px = psf.number("radius_px", 0.0, {0.0, 65536.0});
    if (P.kind == Psf::Kind::measured) {
        P.sample_px = psf.number("sample_px", P.sample_px, {0.01, 1024.0, true});
        load_measured_psf(P, psf);
        P.file = psf.file_path("file").string();
    }
    if (P.radius_px == 0) {
        if (P.kind == Psf::Kind::measured)
            P.radius_px = 0.5 * std::hypot(P.image_width - 1, P.image_height - 1) * P.sample_px;
        else
            P.radius_px = std::max(P.sigma_px * std::sqrt(2.0) * std::pow(std::log(1000.0), 1.0 / P.exponent), mean_pitch);
    }

    const ConfigNode pw = root.child("power");
    d.power.led_watts = pw.number("led_watts", d.power.led_watts, {0.0, 1000.0, true});
    d.power.static_watts = pw.number("static_watts", d.power.static_watts, {0.0, 100000.0});
    d.power.min_led_drive = pw.number("min_led_drive", d.power.min_led_drive, {0.0, 1.0});
    d.power.max_led_watts = pw.number("max_led_watts", d.power.max_led_watts, {0.0, 1000.0});
    d.power.max_total_watts = pw.number("max_total_watts", d.power.max_total_watts, {0.0, 1e7});

    const ConfigNode m = root.child("method");
    MethodParams& p = d.method;
    p.method = method_from_name(m.string("name", method_name(p.method)), d.source, m.path_of("name"));
    p.iterations = m.integer("iterations", p.iterations, 0, 100);
    p.lowpass_pitch = m.number("lowpass_pitch", p.lowpass_pitch, {0.0, 8.0});
    p.dilation_pitch = m.number("dilation_pitch", p.dilation_pitch, {0.0, 8.0});
    p.disk_pitch = m.number("disk_pitch", p.disk_pitch, {0.0, 8.0});
    p.headroom = m.number("headroom", p.headroom, {1.0, 4.0});
    p.step = m.number("step", p.step, {0.0, 1.0, true});
    p.tolerance_pu = m.number("tolerance_pu", p.tolerance_pu, {0.0, 100.0, true});
    p.max_iterations = m.integer("max_iterations", p.max_iterations, 1, 1000);

    const ConfigNode video = root.child("video");
    d.temporal.frame_rate_hz = video.number("frame_rate_hz", d.temporal.frame_rate_hz, {0.1, 1000.0});
    d.temporal.rise_ms = video.number("rise_ms", d.temporal.rise_ms, {0.0, 10000.0});
    d.temporal.fall_ms = video.number("fall_ms", d.temporal.fall_ms, {0.0, 10000.0});

    const ConfigNode viewer = root.child("viewer");
    d.viewing.pixels_per_degree = viewer.number("pixels_per_degree", d.viewing.pixels_per_degree, {1.0, 1000.0});
    d.viewing.ambient_lux = viewer.number("ambient_lux", d.viewing.ambient_lux, {0.0, 200000.0});
    d.viewing.reflectivity = viewer.number("reflectivity", d.viewing.reflectivity, {0.0, 1.0});

    const ConfigNode sim = root.child("simulation");
    d.simulation.grid_px = sim.integer("grid_px", d.simulation.grid_px, 0, 256);
    const ConfigNode cm = root.child("content_mapping");
    const std::string apply = cm.string("apply", "auto", {"auto", "always", "never"});
    d.content_mapping.apply = apply == "always"  ? ContentMapping::Apply::always
                              : apply == "never" ? ContentMapping::Apply::never
                                                 : ContentMapping::Apply::automatic;
    if (cm.has("operator")) {
        d.content_mapping.op = tonemap::parse_operator(cm.child("operator"));
    } else {
        d.content_mapping.op = tonemap::OperatorParams{};
        d.content_mapping.op.op = tonemap::Operator::bt2390;
    }
    d.content_mapping.black_nits = cm.number("black_nits", 0.0, Range::at_least(0.0));
    validate(d);
    return d;
}

void validate(HdrDisplay& d) {
    const std::string& f = d.source;
    const LedLayout& L = d.backlight.layout;
    const int W = d.lcd.width, H = d.lcd.height;
    CD_ASSERT(!L.leds.empty(), "LED layout not resolved");
    // The grid must reach every panel edge to within half a pitch: beyond that the
    // panel has no LED behind it.
    double x0 = 1e300, x1 = -1e300, y0 = 1e300, y1 = -1e300;
    for (const auto& led : L.leds) {
        x0 = std::min(x0, led.x), x1 = std::max(x1, led.x);
        y0 = std::min(y0, led.y), y1 = std::max(y1, led.y);
    }
    const double tol = 1e-6;
    const double hx = 0.5 * L.pitch_x, hy = 0.5 * L.pitch_y;
    if (x0 - hx > tol || x1 + hx < W - tol || y0 - hy > tol || y1 + hy < H - tol)
        throw_user_error(f, "/backlight/layout",
                         fmt::format("LED centres within half a pitch ({:.4g} x {:.4g} px) of every edge of the {}x{} panel", hx, hy, W, H),
                         fmt::format("LEDs span x {:.4g}..{:.4g}, y {:.4g}..{:.4g} px", x0, x1, y0, y1),
                         "the LED grid does not cover the panel");
    const Psf& P = d.backlight.psf;
    const double half_diag = 0.5 * std::hypot(L.pitch_x, L.pitch_y);
    if (P.kind == Psf::Kind::measured) {
        const double reach_x = 0.5 * (P.image_width - 1) * P.sample_px, reach_y = 0.5 * (P.image_height - 1) * P.sample_px;
        const bool odd = P.image_width % 2 == 1 && P.image_height % 2 == 1;
        if (!odd || P.image_width < 3 || P.image_height < 3 || reach_x < hx || reach_y < hy || reach_x > 2.0 * W ||
            reach_y > 2.0 * H)
            throw_user_error(P.file, "size",
                             fmt::format("odd width and height (the LED at the centre pixel), reaching at least half an LED "
                                         "pitch ({:.4g} x {:.4g} px) and at most twice the panel size; at sample_px {} that is "
                                         "{}..{} x {}..{} pixels",
                                         hx, hy, P.sample_px, 2 * int(std::ceil(hx / P.sample_px)) + 1,
                                         2 * int(std::floor(2.0 * W / P.sample_px)) + 1, 2 * int(std::ceil(hy / P.sample_px)) + 1,
                                         2 * int(std::floor(2.0 * H / P.sample_px)) + 1),
                             fmt::format("{}x{}", P.image_width, P.image_height), "PSF image has the wrong size");
    } else if (P.radius_px < half_diag) {
        throw_user_error(f, "/backlight/psf/radius_px", fmt::format(">= {:.4g} px (half the LED grid diagonal)", half_diag),
                         fmt::format("{}", P.radius_px), "PSF support leaves dark gaps between LEDs");
    }
    const PowerModel& pw = d.power;
    const double black_watts = pw.static_watts + L.count() * pw.min_led_drive * pw.led_watts;
    if (pw.max_total_watts > 0 && pw.max_total_watts < black_watts)
        throw_user_error(f, "/power/max_total_watts",
                         fmt::format(">= {:.4g} W (static {} W + {} LEDs at the minimum drive {})", black_watts,
                                     pw.static_watts, L.count(), pw.min_led_drive),
                         fmt::format("{} W", pw.max_total_watts), "power cap below what black needs");
    if (pw.max_led_watts > 0 && pw.max_led_watts < pw.min_led_drive * pw.led_watts)
        throw_user_error(f, "/power/max_led_watts", fmt::format(">= {:.4g} W (the minimum drive)", pw.min_led_drive * pw.led_watts),
                         fmt::format("{} W", pw.max_led_watts), "per-LED power cap below what black needs");
}

Json to_json(const HdrDisplay& d) {
    const auto& L = d.backlight.layout;
    const auto& P = d.backlight.psf;
    const auto& p = d.method;
    Json psf = {{"type", P.kind == Psf::Kind::gaussian ? "gaussian" : P.kind == Psf::Kind::super_gaussian ? "super_gaussian" : "measured"},
                {"radius_px", P.radius_px}};
    if (P.kind == Psf::Kind::measured) {
        psf["file"] = P.file;
        psf["sample_px"] = P.sample_px;
        psf["image_size"] = {P.image_width, P.image_height};
    } else {
        psf["sigma_px"] = P.sigma_px;
        if (P.kind == Psf::Kind::super_gaussian) psf["exponent"] = P.exponent;
    }
    Json resp = d.lcd.response == LcdPanel::Response::lut ? Json{{"type", "lut"}, {"file", d.lcd.lut_file}}
                                                          : Json{{"type", "gamma"}, {"gamma", d.lcd.gamma}};
    Json m = {{"name", method_name(p.method)}};
    if (p.method == Method::seetzen2004) {
        m["iterations"] = p.iterations;
        m["lowpass_pitch"] = p.lowpass_pitch;
    } else if (p.method == Method::zerman2016) {
        m["dilation_pitch"] = p.dilation_pitch;
        m["disk_pitch"] = p.disk_pitch;
        m["headroom"] = p.headroom;
        m["step"] = p.step;
        m["tolerance_pu"] = p.tolerance_pu;
        m["max_iterations"] = p.max_iterations;
    }
    return {{"type", "hdr"},
            {"name", d.name},
            {"lcd", {{"width", d.lcd.width}, {"height", d.lcd.height}, {"bits", d.lcd.bits}, {"leakage", d.lcd.leakage}, {"response", resp}}},
            {"backlight",
             {{"peak_nits", d.backlight.peak_nits},
              {"bits", d.backlight.bits},
              {"colour", d.backlight.colour == LedBacklight::Colour::rgb ? "rgb" : "white"},
              {"layout",
               {{"grid", L.grid == LedLayout::Grid::hex ? "hex" : "rect"},
                {"columns", L.columns},
                {"rows", L.rows},
                {"short_odd_rows", L.short_odd_rows},
                {"count", L.count()},
                {"pitch_px", {L.pitch_x, L.pitch_y}},
                {"offset_px", {L.offset_x, L.offset_y}}}},
              {"psf", psf}}},
            {"power",
             {{"led_watts", d.power.led_watts},
              {"static_watts", d.power.static_watts},
              {"min_led_drive", d.power.min_led_drive},
              {"max_led_watts", d.power.max_led_watts},
              {"max_total_watts", d.power.max_total_watts}}},
            {"method", m},
            {"video", {{"frame_rate_hz", d.temporal.frame_rate_hz}, {"rise_ms", d.temporal.rise_ms}, {"fall_ms", d.temporal.fall_ms}}},
            {"viewer",
             {{"pixels_per_degree", d.viewing.pixels_per_degree},
              {"ambient_lux", d.viewing.ambient_lux},
              {"reflectivity", d.viewing.reflectivity}}},
            {"simulation", {{"grid_px", d.simulation.grid_px}}},
            {"content_mapping",
             {{"apply", d.content_mapping.apply == ContentMapping::Apply::always  ? "always"
                        : d.content_mapping.apply == ContentMapping::Apply::never ? "never"
                                                                                   : "auto"},
              {"operator", tonemap::to_json(d.content_mapping.op)},
              {"black_nits", d.content_mapping.black_nits}}}};
}

}  // namespace compdisp::hdr
