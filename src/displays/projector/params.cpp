#include "displays/projector/params.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Dense>
#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "displays/projector/splash.h"

namespace compdisp::projector {

namespace fs = std::filesystem;

std::string method_name(Method m) {
    switch (m) {
        case Method::calibration: return "calibration";
        case Method::blending: return "blending";
        case Method::compensation: return "compensation";
        case Method::convergence: return "convergence";
        case Method::defocus: return "defocus";
    }
    return "?";
}

std::vector<std::string> method_names() { return {"calibration", "blending", "compensation", "convergence", "defocus"}; }

Method method_from_name(const std::string& name, const std::string& file, const std::string& field) {
    for (Method m : {Method::calibration, Method::blending, Method::compensation, Method::convergence, Method::defocus})
        if (method_name(m) == name) return m;
    throw_user_error(file, field, "one of " + fmt::format("{}", fmt::join(method_names(), ", ")), "\"" + name + "\"",
                     "unknown projector method");
}

namespace {

// `count` points [[x, y], ...] under `key`.
template <std::size_t N>
std::array<Point2, N> read_points(const ConfigNode& node, const std::string& key) {
    const Json* v = node.raw(key);
    const std::string shape = fmt::format("an array of {} points [x, y]", N);
    if (!v || !v->is_array() || v->size() != N) node.fail(key, shape, v ? describe_json_value(*v) : "nothing", "wrong shape");
    std::array<Point2, N> out;
    for (std::size_t i = 0; i < N; ++i) {
        const Json& p = (*v)[i];
        if (!p.is_array() || p.size() != 2 || !p[0].is_number() || !p[1].is_number() ||
            !std::isfinite(p[0].get<double>()) || !std::isfinite(p[1].get<double>()))
            node.fail(key + "/" + std::to_string(i), "a point [x, y] of two finite numbers", describe_json_value(p),
                      "wrong type");
        out[i] = {p[0].get<double>(), p[1].get<double>()};
    }
    return out;
}

Mat3 matrix_from(const std::vector<double>& v) {
    Mat3 m;
    m << v[0], v[1], v[2], v[3], v[4], v[5], v[6], v[7], v[8];
    return m;
}

// A homography that is not invertible (or maps the frame through infinity)
// cannot place an image on the screen.
void require_regular(const ConfigNode& node, const std::string& key, const Mat3& h, int w, int hh) {
    const double scale = h.cwiseAbs().maxCoeff();
    bool ok = scale > 0 && std::abs(h.determinant()) > 1e-12 * scale * scale * scale;
    // The homogeneous coordinate must keep its sign over the frame (no point at infinity inside it).
    if (ok) {
        double first = 0;
        for (const auto& c : frame_corners(w, hh)) {
            const double wc = h(2, 0) * c.x + h(2, 1) * c.y + h(2, 2);
            if (first == 0) first = wc;
            ok = ok && wc * first > 0;
        }
    }
    if (!ok)
        node.fail(key, "a regular homography (non-zero determinant, no point of the frame at infinity)",
                  fmt::format("determinant {:.3g}", h.determinant()), "singular homography");
}

// How a projector's (or the camera's) frame lands: exactly one of
// "homography" (3x3, row-major), "corners" (four points, clockwise from top
// left) or "pose" with "intrinsics". Returns the key used (for messages).
std::string read_mapping(const ConfigNode& n, int w, int h, const ScreenSpec& screen, Mat3& out, bool camera) {
    const int given = int(n.has("homography")) + int(n.has("corners")) + int(!camera && n.has("pose"));
    const std::string choices = camera ? "\"homography\" or \"corners\"" : "\"homography\", \"corners\" or \"pose\"";
    if (given > 1) n.fail("", "one of " + choices, "several", "conflicting mappings");
    if (n.has("homography")) {
        out = matrix_from(n.numbers("homography", {}, 9));
        // The camera's homography maps canvas -> camera; check it over the canvas.
        require_regular(n, "homography", camera ? Mat3(out.inverse()) : out, w, h);
        if (camera) require_regular(n, "homography", out, screen.width, screen.height);
        return "homography";
    }
    if (n.has("corners")) {
        const auto pts = read_points<4>(n, "corners");
        // Projector: its frame corners -> these canvas points. Camera: the canvas corners -> these camera points.
        out = camera ? homography_from_corners(frame_corners(screen.width, screen.height), pts)
                     : homography_from_corners(frame_corners(w, h), pts);
        if (out.isZero()) n.fail("corners", "four points, no three on a line", describe_json_value(*n.raw("corners")), "singular homography");
        require_regular(n, "corners", out, camera ? screen.width : w, camera ? screen.height : h);
        return "corners";
    }
    if (!camera && n.has("pose")) {
        const ConfigNode in = n.child("intrinsics"), pose = n.child("pose");
        const double fx = in.require_number("fx", Range::positive());
        const double fy = in.number("fy", fx, Range::positive());
        const double cx = in.number("cx", 0.5 * w), cy = in.number("cy", 0.5 * h);
        const auto pos = pose.numbers("position", {}, 3);
        if (pos.empty()) pose.fail("position", "[x, y, z] in metres, z < 0 (in front of the screen)", "nothing", "missing");
        const auto look = pose.numbers("look_at", {0.5 * screen.size_m[0], 0.5 * screen.size_m[1], 0.0}, 3);
        const auto up = pose.numbers("up", {0, -1, 0}, 3);
        if (!(screen.size_m[0] > 0 && screen.size_m[1] > 0))
            n.fail("pose", "a pose with the screen's physical size (/screen/size_m)", "no /screen/size_m",
                   "the screen's size in metres is needed for a pose");
        if (!(pos[2] < 0)) pose.fail("position", "z < 0 (the projector in front of the screen)", describe_json_value(pos[2]), "value out of range");
        out = pose_homography({fx, fy, cx, cy}, {pos[0], pos[1], pos[2]}, {look[0], look[1], look[2]},
                              {up[0], up[1], up[2]}, screen.width, screen.height, screen.size_m);
        require_regular(n, "pose", out, w, h);
        return "pose";
    }
    out = Mat3::Identity();
    return "";
}

// The reflectance: a file (the canvas size), "builtin:poster", or [r, g, b].
void read_reflectance(const ConfigNode& n, ScreenSpec& s) {
    const Json* v = n.raw("reflectance");
    if (!v) return;
    if (v->is_array()) {
        const auto rgb = n.numbers("reflectance", {}, 3, {0.0, 1.0});
        s.reflectance = std::make_shared<Image>(s.width, s.height, 3);
        auto img = std::const_pointer_cast<Image>(s.reflectance);
        for (std::size_t q = 0; q < img->pixel_count(); ++q)
            for (int c = 0; c < 3; ++c) img->data()[3 * q + std::size_t(c)] = float(rgb[std::size_t(c)]);
        s.reflectance_label = fmt::format("uniform [{}, {}, {}]", rgb[0], rgb[1], rgb[2]);
        return;
    }
    const std::string text = n.string("reflectance", "");
    if (text == "builtin:poster") {
        s.reflectance = std::make_shared<Image>(poster_reflectance(s.width, s.height));
        s.reflectance_label = "built-in textured poster";
        return;
    }
    const fs::path path = n.file_path("reflectance");
    Image img = to_linear(read_image(path));
    if (img.width() != s.width || img.height() != s.height)
        throw_user_error(path.string(), n.path_of("reflectance"),
                         fmt::format("an image of {}x{} (the canvas, /screen/width x /screen/height)", s.width, s.height),
                         fmt::format("{}x{}", img.width(), img.height()), "reflectance image of the wrong size");
    auto rgb = std::make_shared<Image>(s.width, s.height, 3);
    for (std::size_t q = 0; q < rgb->pixel_count(); ++q)
        for (int c = 0; c < 3; ++c) {
            const float val = img.data()[q * std::size_t(img.channels()) + std::size_t(std::min(c, img.channels() - 1))];
            rgb->data()[3 * q + std::size_t(c)] = std::clamp(val, 0.0f, 1.0f);
        }
    s.reflectance = rgb;
    s.reflectance_label = path.filename().string();
}

ScreenSpec parse_screen(const ConfigNode& n) {
    ScreenSpec s;
    s.width = n.integer("width", 640, 16, 8192);
    s.height = n.integer("height", 400, 16, 8192);
    const Json* amb = n.raw("ambient_nits");
    if (amb && amb->is_array()) {
        const auto a = n.numbers("ambient_nits", {}, 3, {0.0, 1e4});
        s.ambient_nits = {a[0], a[1], a[2]};
    } else {
        const double a = n.number("ambient_nits", 1.0, {0.0, 1e4});
        s.ambient_nits = {a, a, a};
    }
    const auto size = n.numbers("size_m", {0, 0}, 2, {0.0, 1e4});
    s.size_m = {size[0], size[1]};
    read_reflectance(n, s);
    return s;
}

// Whether the frame of a projector lands on the canvas at all (its centre or
// any of a grid of its points).
bool overlaps_canvas(const ProjectorSpec& p, const ScreenSpec& s) {
    for (int j = 0; j <= 16; ++j)
        for (int i = 0; i <= 16; ++i) {
            const Point2 c = apply(p.to_canvas, p.width * i / 16.0, p.height * j / 16.0);
            if (c.x > 0 && c.y > 0 && c.x < s.width && c.y < s.height) return true;
        }
    return false;
}

// A Splash camera as a projector: its size, and the homography of its pose
// (Splash's world read as the screen frame: x right, y down, z towards the
// screen, the screen the plane z = 0).
void splash_mapping(const ConfigNode& n, const SplashCamera& c, const std::string& file, const ScreenSpec& screen,
                    ProjectorSpec& p) {
    p.name = c.name;
    p.width = c.width, p.height = c.height;
    if (!(screen.size_m[0] > 0 && screen.size_m[1] > 0))
        n.fail("splash", "a Splash file with the screen's physical size (/screen/size_m)", "no /screen/size_m",
               "the screen's size in metres is needed for a pose");
    if (!(c.eye[2] < 0))
        throw_user_error(file, c.path + "/eye", "z < 0 (the projector in front of the screen, which is the plane z = 0)",
                         fmt::format("{}", c.eye[2]), "value out of range");
    const Eigen::Vector3d view = Eigen::Vector3d(c.target[0] - c.eye[0], c.target[1] - c.eye[1], c.target[2] - c.eye[2]).normalized();
    const Eigen::Vector3d up(c.up[0], c.up[1], c.up[2]);
    if (view.cross(up.normalized()).norm() < 1e-6)
        throw_user_error(file, c.path + "/up", "an up vector not parallel to target - eye", fmt::format("[{}, {}, {}]", c.up[0], c.up[1], c.up[2]),
                         "degenerate pose");
    p.to_canvas = pose_homography(splash_intrinsics(c), c.eye, c.target, c.up, screen.width, screen.height, screen.size_m);
    require_regular(n, "splash", p.to_canvas, p.width, p.height);
}

ProjectorSpec parse_projector(const ConfigNode& n, std::size_t index, const ScreenSpec& screen,
                              const SplashCamera* splash = nullptr, const std::string& splash_file = "") {
    ProjectorSpec p;
    std::string key = "splash";
    if (splash) {
        splash_mapping(n, *splash, splash_file, screen, p);
    } else {
        p.name = n.string("name", fmt::format("projector {}", index));
        p.width = n.integer("width", 640, 16, 8192);
        p.height = n.integer("height", 400, 16, 8192);
        key = read_mapping(n, p.width, p.height, screen, p.to_canvas, false);
        if (key.empty()) n.fail("", "a mapping onto the canvas: \"homography\", \"corners\" or \"pose\"", "none", "missing mapping");
    }
    if (!overlaps_canvas(p, screen))
        n.fail(key, fmt::format("a mapping whose frame overlaps the {}x{} canvas", screen.width, screen.height),
               fmt::format("{}centre at ({:.1f}, {:.1f})", splash ? p.name + ": " : "", apply(p.to_canvas, p.width / 2.0, p.height / 2.0).x,
                           apply(p.to_canvas, p.width / 2.0, p.height / 2.0).y),
               "projector does not overlap the canvas");
    p.peak_nits = n.number("peak_nits", 200.0, {0.0, 1e5, true});
    p.black_level = n.number("black_level", 0.002, {0.0, 0.5});
    p.gamma = n.number("gamma", 2.2, {0.5, 5.0});
    const auto gain = n.numbers("gain", {1, 1, 1}, 3, {0.0, 10.0});
    const Mat3 prim = matrix_from(n.numbers("primaries", {1, 0, 0, 0, 1, 0, 0, 0, 1}, 9, {-1.0, 10.0}));
    p.primaries = prim * Eigen::Vector3d(gain[0], gain[1], gain[2]).asDiagonal();
    if (n.has("channel_offsets")) {
        const auto off = read_points<3>(n, "channel_offsets");
        for (int c = 0; c < 3; ++c) {
            if (std::abs(off[std::size_t(c)].x) > 64 || std::abs(off[std::size_t(c)].y) > 64)
                n.fail("channel_offsets", "offsets within ±64 projector pixels", fmt::format("[{}, {}]", off[std::size_t(c)].x, off[std::size_t(c)].y), "value out of range");
            p.channel_offset[std::size_t(c)] = off[std::size_t(c)];
        }
    }
    // A PSF must fit inside the image: 3 sigma within half the smaller side.
    const double max_sigma = std::min(p.width, p.height) / 6.0;
    p.defocus_sigma = n.number("defocus_sigma", 0.0, {0.0, max_sigma});
    p.vignetting = n.number("vignetting", 0.0, {0.0, 1.0});
    p.bits = n.integer("bits", 8, 1, 16);
    return p;
}

CameraSpec parse_camera(const ConfigNode& n, const ScreenSpec& screen) {
    CameraSpec c;
    c.width = n.integer("width", screen.width, 16, 8192);
    c.height = n.integer("height", screen.height, 16, 8192);
    // Default: the canvas fills the camera's frame.
    if (read_mapping(n, c.width, c.height, screen, c.from_canvas, true).empty())
        c.from_canvas = homography_from_corners(frame_corners(screen.width, screen.height), frame_corners(c.width, c.height));
    c.gamma = n.number("gamma", 2.2, {0.5, 5.0});
    c.white_nits = n.number("white_nits", 0.0, {0.0, 1e6});  // 0: auto
    c.noise = n.number("noise", 0.01, {0.0, 0.5});
    c.bits = n.integer("bits", 8, 1, 16);
    c.seed = unsigned(n.integer("seed", 1, 0, 1 << 30));
    c.supersample = n.integer("supersample", 2, 1, 4);
    return c;
}

HomographyFit fit_from_name(const ConfigNode& n) {
    const std::string f = n.string("fit", "ransac", {"ransac", "irls", "dlt"});
    return f == "dlt" ? HomographyFit::dlt : f == "irls" ? HomographyFit::irls : HomographyFit::ransac;
}

CalibrationParams parse_calibration(const ConfigNode& n) {
    CalibrationParams p;
    p.fit = fit_from_name(n);
    p.min_contrast = n.number("min_contrast", p.min_contrast, {0.0, 1.0});
    p.mask_contrast = n.number("mask_contrast", p.mask_contrast, {0.0, 1.0});
    p.ransac_iterations = n.integer("ransac_iterations", p.ransac_iterations, 1, 100000);
    p.inlier_px = n.number("inlier_px", p.inlier_px, {0.0, 100.0, true});
    p.irls_iterations = n.integer("irls_iterations", p.irls_iterations, 0, 100);
    p.seed = unsigned(n.integer("seed", int(p.seed), 0, 1 << 30));
    p.max_points = n.integer("max_points", p.max_points, 16, 10000000);
    return p;
}

BlendParams parse_blending(const ConfigNode& n) {
    BlendParams p;
    p.feather = n.boolean("feather", p.feather);
    p.uniformity = n.boolean("uniformity", p.uniformity);
    p.smoothness = n.number("smoothness", p.smoothness, {0.0, 1.0, true});
    p.measure_blur = n.number("measure_blur", p.measure_blur, {0.0, 32.0});
    p.repeats = n.integer("repeats", p.repeats, 1, 64);
    return p;
}

CompensationParams parse_compensation(const ConfigNode& n) {
    CompensationParams p;
    const std::string a = n.string("adaptation", "global", {"global", "none"});
    p.global_adaptation = a == "global";
    p.clip_weight = n.number("clip_weight", p.clip_weight, {0.0, 1e6, true});
    p.floor = n.number("floor", p.floor, {0.0, 1.0});
    p.repeats = n.integer("repeats", p.repeats, 1, 64);
    p.measure_blur = n.number("measure_blur", p.measure_blur, {0.0, 32.0});
    return p;
}

DefocusParams parse_defocus(const ConfigNode& n) {
    DefocusParams p;
    p.iterations = n.integer("iterations", p.iterations, 1, 10000);
    p.psf_sigma = n.number("psf_sigma", p.psf_sigma, {-1.0, 50.0});
    return p;
}

}  // namespace

Image poster_reflectance(int width, int height) {
    Image out(width, height, 3);
    // Bands of colour, a checkerboard in the lower half and dark discs: the
    // texture has sharp edges at several scales and every hue.
    const float band[6][3] = {{0.90f, 0.30f, 0.25f}, {0.95f, 0.80f, 0.30f}, {0.35f, 0.75f, 0.40f},
                              {0.30f, 0.55f, 0.90f}, {0.75f, 0.40f, 0.85f}, {0.92f, 0.92f, 0.88f}};
    for (int y = 0; y < height; ++y)
        for (int x = 0; x < width; ++x) {
            const double u = (x + 0.5) / width, v = (y + 0.5) / height;
            const float* b = band[int(u * 6) % 6];
            float f = v < 0.5 ? 1.0f : ((int(u * 16) + int(v * 10)) % 2 ? 1.0f : 0.6f);
            const double d1 = std::hypot((u - 0.3) * width / height, v - 0.3), d2 = std::hypot((u - 0.72) * width / height, v - 0.68);
            if (d1 < 0.12 || (d2 < 0.16 && d2 > 0.09)) f *= 0.45f;
            for (int c = 0; c < 3; ++c) out.at(x, y, c) = std::clamp(b[c] * f, 0.25f, 0.95f);
        }
    return out;
}

Mat3 pose_homography(const std::array<double, 4>& k, const std::array<double, 3>& pos, const std::array<double, 3>& look,
                     const std::array<double, 3>& up, int cw, int ch, const std::array<double, 2>& size_m) {
    const Eigen::Vector3d c(pos[0], pos[1], pos[2]);
    const Eigen::Vector3d z = (Eigen::Vector3d(look[0], look[1], look[2]) - c).normalized();
    const Eigen::Vector3d x = z.cross(Eigen::Vector3d(up[0], up[1], up[2])).normalized();
    const Eigen::Vector3d y = z.cross(x);
    Eigen::Matrix3d r;
    r.row(0) = x.transpose(), r.row(1) = y.transpose(), r.row(2) = z.transpose();
    const Eigen::Vector3d t = -r * c;
    Eigen::Matrix3d kk;
    kk << k[0], 0, k[2], 0, k[1], k[3], 0, 0, 1;
    // Screen metres (X, Y, 0) -> projector pixels: K [r1 r2 t]; canvas pixels -> metres: S.
    Eigen::Matrix3d rt;
    rt.col(0) = r.col(0), rt.col(1) = r.col(1), rt.col(2) = t;
    Eigen::Matrix3d s = Eigen::Matrix3d::Identity();
    s(0, 0) = size_m[0] / cw, s(1, 1) = size_m[1] / ch;
    const Mat3 canvas_to_projector = kk * rt * s;
    if (std::abs(canvas_to_projector.determinant()) < 1e-300) return Mat3::Zero();
    const Mat3 h = canvas_to_projector.inverse();
    return h / h(2, 2);
}

ProjectorJob parse_job(const ConfigNode& root) {
    ProjectorJob job;
    job.source = root.source();
    root.string("type", "projector", {"projector"});
    job.name = root.string("name", "");
    job.method = method_from_name(root.string("method", "blending", method_names()), job.source, "/method");
    Setup& s = job.setup;
    s.source = job.source;
    s.screen = parse_screen(root.child("screen"));
    if (const Json* pr = root.raw("projectors"); pr && pr->is_object()) {
        // {"splash": FILE, ...}: one projector per Splash camera, the other keys shared by all.
        const ConfigNode n = root.child("projectors");
        const fs::path file = n.file_path("splash");
        const auto cameras = parse_splash(read_text_file(file), file.string());
        for (std::size_t i = 0; i < cameras.size(); ++i)
            s.projectors.push_back(parse_projector(n, i, s.screen, &cameras[i], file.string()));
    } else {
        const auto list = root.children("projectors");
        if (list.empty() || list.size() > 16)
            root.fail("projectors", "an array of 1 to 16 projector objects, or {\"splash\": FILE}",
                      fmt::format("{} projectors", list.size()), list.empty() ? "no projector" : "too many projectors");
        for (std::size_t i = 0; i < list.size(); ++i) s.projectors.push_back(parse_projector(list[i], i, s.screen));
    }
    s.camera = parse_camera(root.child("camera"), s.screen);
    if (s.camera.white_nits <= 0) s.camera.white_nits = auto_camera_white(s);
    job.calibration = parse_calibration(root.child("calibration"));
    if (root.child("calibration").has("mpcdi")) {
        // A calibration from elsewhere: the homographies and blend maps of an MPCDI folder or archive.
        const fs::path path = root.child("calibration").file_path("mpcdi");
        job.imported = std::make_shared<const ImportedCalibration>(import_calibration(read_mpcdi(path), s, path.string()));
    }
    job.blending = parse_blending(root.child("blending"));
    job.compensation = parse_compensation(root.child("compensation"));
    job.defocus = parse_defocus(root.child("defocus"));
    return job;
}

namespace {
Json matrix_json(const Mat3& m) {
    Json a = Json::array();
    for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) a.push_back(m(r, c));
    return a;
}
}  // namespace

Json to_json(const ProjectorJob& job) {
    const Setup& s = job.setup;
    Json projectors = Json::array();
    for (const auto& p : s.projectors)
        projectors.push_back({{"name", p.name}, {"width", p.width}, {"height", p.height},
                              {"homography", matrix_json(p.to_canvas)}, {"peak_nits", p.peak_nits},
                              {"black_level", p.black_level}, {"gamma", p.gamma}, {"primaries", matrix_json(p.primaries)},
                              {"channel_offsets", Json::array({{p.channel_offset[0].x, p.channel_offset[0].y},
                                                               {p.channel_offset[1].x, p.channel_offset[1].y},
                                                               {p.channel_offset[2].x, p.channel_offset[2].y}})},
                              {"defocus_sigma", p.defocus_sigma}, {"vignetting", p.vignetting}, {"bits", p.bits}});
    const CameraSpec& c = s.camera;
    return {{"method", method_name(job.method)},
            {"screen", {{"width", s.screen.width}, {"height", s.screen.height}, {"reflectance", s.screen.reflectance_label},
                        {"ambient_nits", s.screen.ambient_nits}}},
            {"projectors", projectors},
            {"camera", {{"width", c.width}, {"height", c.height}, {"homography", matrix_json(c.from_canvas)},
                        {"gamma", c.gamma}, {"white_nits", c.white_nits}, {"noise", c.noise}, {"bits", c.bits},
                        {"seed", c.seed}, {"supersample", c.supersample}}},
            {"calibration", {{"fit", to_string(job.calibration.fit)}, {"min_contrast", job.calibration.min_contrast},
                             {"mask_contrast", job.calibration.mask_contrast},
                             {"ransac_iterations", job.calibration.ransac_iterations},
                             {"inlier_px", job.calibration.inlier_px}, {"irls_iterations", job.calibration.irls_iterations},
                             {"mpcdi", job.imported ? job.imported->source : ""}}},
            {"blending", {{"feather", job.blending.feather}, {"uniformity", job.blending.uniformity},
                          {"smoothness", job.blending.smoothness}, {"measure_blur", job.blending.measure_blur},
                          {"repeats", job.blending.repeats}}},
            {"compensation", {{"adaptation", job.compensation.global_adaptation ? "global" : "none"},
                              {"clip_weight", job.compensation.clip_weight}, {"floor", job.compensation.floor},
                              {"repeats", job.compensation.repeats}, {"measure_blur", job.compensation.measure_blur}}},
            {"defocus", {{"iterations", job.defocus.iterations}, {"psf_sigma", job.defocus.psf_sigma}}}};
}

}  // namespace compdisp::projector
