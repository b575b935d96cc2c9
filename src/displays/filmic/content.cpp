#include "displays/filmic/content.h"

#include <algorithm>
#include <cmath>

#include <Eigen/Geometry>
#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/parallel.h"
#include "displays/filmic/lens.h"
#include "displays/filmic/motion_reference.h"
#include "render/raycaster.h"

namespace compdisp::filmic {

namespace fs = std::filesystem;
using render::Vec3;

namespace {

// Depth where a ray hits nothing (the sky): far enough to be at infinity for any lens here.
constexpr double kSkyDepth = 1e4;

std::string lower(std::string s) {
    for (char& c : s) c = char(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

// The first prefix whose "<prefix>.<suffix>" channels all exist ("" = the bare names).
template <std::size_t N>
std::optional<std::array<int, N>> find_group(const ChannelFile& f, const std::vector<std::string>& prefixes,
                                             const std::array<const char*, N>& suffixes,
                                             const std::string& any_prefix_ending) {
    auto try_prefix = [&](const std::string& prefix) -> std::optional<std::array<int, N>> {
        std::array<int, N> idx{};
        for (std::size_t k = 0; k < N; ++k) {
            idx[k] = f.find(prefix.empty() ? suffixes[k] : prefix + "." + suffixes[k]);
            if (idx[k] < 0) return std::nullopt;
        }
        return idx;
    };
    for (const auto& p : prefixes)
        if (auto r = try_prefix(p)) return r;
    if (any_prefix_ending.empty()) return std::nullopt;
    // Any render layer's pass: "<layer>.<pass>.<suffix>" (Blender names layers freely).
    for (const auto& name : f.names) {
        const auto dot = name.rfind('.');
        if (dot == std::string::npos) continue;
        const std::string prefix = name.substr(0, dot);
        if (prefix.size() >= any_prefix_ending.size() &&
            prefix.compare(prefix.size() - any_prefix_ending.size(), any_prefix_ending.size(), any_prefix_ending) == 0)
            if (auto r = try_prefix(prefix)) return r;
    }
    return std::nullopt;
}

render::Mat4 place(const Vec3& t, double yaw_deg = 0) {
    Eigen::Affine3d a = Eigen::Translation3d(t) * Eigen::AngleAxisd(yaw_deg * M_PI / 180.0, Vec3::UnitY());
    return a.matrix();
}

int add_material(render::Scene& s, const std::string& name, const Vec3& color, int texture = -1) {
    s.materials.push_back({name, color, texture});
    return int(s.materials.size()) - 1;
}

void add_object(render::Scene& s, const std::string& name, render::Mesh mesh, int material, const render::Mat4& xf) {
    s.meshes.push_back(std::move(mesh));
    render::Object o;
    o.name = name;
    o.mesh = int(s.meshes.size()) - 1;
    o.material = material;
    o.transform = xf;
    s.objects.push_back(std::move(o));
}

// The camera of the focused thin lens at the origin looking down −z: the
// pinhole through the lens centre with the lens's own field of view.
render::PinholeCamera lens_camera(const CameraParams& cam, int width, int height) {
    render::PinholeCamera c;
    c.eye = Vec3(0, 0, 0);
    c.target = Vec3(0, 0, -1);
    c.up = Vec3(0, 1, 0);
    c.width = width;
    c.height = height;
    c.fovy_radians = 2.0 * std::atan(std::tan(0.5 * horizontal_fov_rad(cam)) * height / width);
    c.near_z = 1e-3;
    return c;
}

// Missing or non-finite depth is the sky; negative depth is not a depth.
void clean_depth(Image& depth, double scale, const std::string& source) {
    for (std::size_t i = 0; i < depth.value_count(); ++i) {
        float& z = depth.data()[i];
        if (z < 0)
            throw_user_error(source, fmt::format("depth at pixel ({}, {})", i % std::size_t(depth.width()),
                                                 i / std::size_t(depth.width())),
                             "distances >= 0 (metres times content.depth_scale)", fmt::format("{}", z),
                             "negative depth");
        z = std::isfinite(z) ? float(z * scale) : float(kSkyDepth);
    }
}

}  // namespace

int ChannelFile::find(const std::string& name) const {
    for (std::size_t i = 0; i < names.size(); ++i)
        if (lower(names[i]) == lower(name)) return int(i);
    return -1;
}

Image ChannelFile::channels(const std::vector<int>& which) const {
    Image img(width, height, int(which.size()));
    const std::size_t n = names.size();
    parallel_for(0, height, [&](std::int64_t y) {
        for (int x = 0; x < width; ++x)
            for (std::size_t c = 0; c < which.size(); ++c)
                img.at(x, int(y), int(c)) = values[(std::size_t(y) * std::size_t(width) + std::size_t(x)) * n + std::size_t(which[c])];
    });
    return img;
}

std::string ChannelFile::listing() const { return fmt::format("{}", fmt::join(names, ", ")); }

ChannelFile read_channels(const fs::path& path) {
    ChannelFile f;
    static_cast<ChannelImage&>(f) = compdisp::read_channels(path);
    return f;
}

void write_channels(const ChannelFile& f) { compdisp::write_channels(f.path, f); }

std::optional<std::array<int, 3>> find_color(const ChannelFile& f) {
    static const std::array<const char*, 3> rgb{"R", "G", "B"};
    return find_group(f, {"", "rgba", "rgb", "ViewLayer.Combined", "RenderLayer.Combined"}, rgb, ".Combined");
}

std::optional<int> find_depth(const ChannelFile& f) {
    static const std::array<const char*, 1> z{"Z"};
    if (auto r = find_group(f, {"", "depth", "ViewLayer.Depth", "RenderLayer.Depth"}, z, ".Depth")) return (*r)[0];
    for (const char* name : {"depth.R", "depth"})
        if (f.find(name) >= 0) return f.find(name);
    return std::nullopt;
}

std::optional<std::array<int, 2>> find_motion(const ChannelFile& f) {
    static const std::array<const char*, 2> uv{"u", "v"}, xy{"X", "Y"};
    if (auto r = find_group(f, {"motion", "forward"}, uv, "")) return r;
    return find_group(f, {"ViewLayer.Vector", "RenderLayer.Vector"}, xy, ".Vector");
}

render::Scene builtin_street(bool night) {
    using render::make_box;
    using render::make_quad;
    using render::make_sphere;
    render::Scene s;
    s.name = night ? "night street" : "street";
    s.background = night ? Vec3(0.002, 0.003, 0.008) : Vec3(0.35, 0.5, 0.9);
    s.light.direction = Vec3(0.4, 0.8, 0.45);
    s.light.ambient = night ? 0.02 : 0.3;
    s.light.intensity = night ? 0.03 : 1.4;
    s.textures.push_back(render::make_checker_texture(256, 8, {0.8, 0.78, 0.72}, {0.25, 0.25, 0.28}, "floor"));
    s.textures.push_back(render::make_checker_texture(256, 16, {0.9, 0.7, 0.45}, {0.35, 0.18, 0.12}, "wall"));
    s.textures.push_back(render::make_checker_texture(128, 4, {0.95, 0.95, 0.95}, {0.75, 0.1, 0.1}, "box"));
    const int floor = add_material(s, "floor", {1, 1, 1}, 0), wall = add_material(s, "wall", {1, 1, 1}, 1);
    const int box = add_material(s, "box", {1, 1, 1}, 2);
    const int blue = add_material(s, "blue", {0.15, 0.3, 0.85}), green = add_material(s, "green", {0.2, 0.7, 0.3});
    // The camera stands 1 m above the floor; objects from 1.6 m to 30 m, the subject at 4 m.
    add_object(s, "floor", make_quad(30, 60, 15), floor,
               place({0, -1.0, -28}) * Eigen::Affine3d(Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX())).matrix());
    add_object(s, "back wall", make_quad(40, 16, 10), wall, place({0, 7.0, -30}));
    add_object(s, "near box", make_box({0.3, 0.3, 0.3}), box, place({-0.42, -0.28, -1.6}, 25));
    add_object(s, "subject", make_sphere(0.35, 48, 24), blue, place({0.25, -0.35, -4.0}));
    add_object(s, "post", make_box({0.1, 3.0, 0.1}), green, place({-0.9, 0.5, -6.5}));
    add_object(s, "mid box", make_box({1.0, 2.0, 1.0}), box, place({2.1, 0.0, -9.0}, -20));
    add_object(s, "far ball", make_sphere(1.2, 48, 24), green, place({-3.2, 0.2, -16.0}));
    // Lamps: small spheres far brighter than any lit surface (scene-linear 10..300),
    // one in front of the subject (near field), the rest behind it (far field).
    const double lamp = night ? 300.0 : 60.0;
    const Vec3 warm(1.0, 0.75, 0.45);
    const struct { Vec3 at; double r; } lamps[] = {
        {{-0.55, 0.35, -2.8}, 0.02}, {{0.9, 0.55, -7.0}, 0.05},   {{-0.9, 2.05, -6.5}, 0.07},
        {{-2.2, 1.6, -12.0}, 0.08},  {{2.6, 2.3, -18.0}, 0.12},   {{-4.5, 2.8, -24.0}, 0.15},
        {{0.8, 3.2, -28.0}, 0.15},   {{4.2, 1.0, -14.0}, 0.08},   {{-1.5, 1.0, -25.0}, 0.12},
        {{1.8, -0.1, -22.0}, 0.1}};
    int k = 0;
    for (const auto& l : lamps) {
        const int m = add_material(s, fmt::format("lamp{}", k), warm * lamp * (k % 2 ? 0.6 : 1.0));
        add_object(s, fmt::format("lamp {}", k++), make_sphere(l.r, 16, 8), m, place(l.at));
    }
    return s;
}

RenderedFrame render_pinhole(const render::Scene& scene, const CameraParams& cam, int width, int height) {
    const render::WorldScene world = render::flatten(scene);
    const render::RayCaster caster(world);
    auto cd = caster.render_camera_depth(lens_camera(cam, width, height), kSkyDepth);
    return {std::move(cd.color), std::move(cd.depth)};
}

Image render_accumulation(const render::Scene& scene, const CameraParams& cam, const DofParams& dof, int width,
                          int height, int samples) {
    const render::WorldScene world = render::flatten(scene);
    const render::RayCaster caster(world);
    const render::PinholeCamera pc = lens_camera(cam, width, height);
    const auto lens = aperture_samples(samples, dof.blades, dof.blade_rotation_deg);
    const double radius_m = 0.5 * cam.focal_length_mm / cam.f_number / 1000.0;
    const double zf = cam.focus_distance_m;
    Image out(width, height, 3);
    parallel_for(0, height, [&](std::int64_t y) {
        for (int x = 0; x < width; ++x) {
            const Vec3 d = pc.pixel_direction(x + 0.5, double(y) + 0.5);
            // The pixel's point on the focal plane: every lens ray passes through it.
            const Vec3 focus = pc.eye + d * (zf / -d.z());
            Vec3 acc = Vec3::Zero();
            for (const ApertureSample& s : lens) {
                // Image y runs down, world y up: the same aperture orientation as the gather's.
                const Vec3 origin = pc.eye + radius_m * Vec3(s.x, -s.y, 0);
                acc += double(s.area) * caster.trace(origin, (focus - origin).normalized());
            }
            for (int k = 0; k < 3; ++k) out.at(x, int(y), k) = float(acc[k]);
        }
    });
    return out;
}

Image truck_motion(const Image& depth_m, const CameraParams& cam, double truck_m) {
    // A pinhole moved by s along its own x axis sees a point at depth z move by
    // -f_px·s/z pixels (z does not change), f_px = (w/2) / tan(fov/2).
    const double f_px = 0.5 * depth_m.width() / std::tan(0.5 * horizontal_fov_rad(cam));
    Image m(depth_m.width(), depth_m.height(), 3);
    for (std::size_t i = 0; i < depth_m.pixel_count(); ++i) m.data()[3 * i] = float(-f_px * truck_m / depth_m.data()[i]);
    return m;
}

Image render_truck_reference(const render::Scene& scene, const CameraParams& cam, int width, int height,
                             double truck_m, const std::vector<double>& times) {
    const render::WorldScene world = render::flatten(scene);
    const render::RayCaster caster(world);
    Image out(width, height, 3);
    for (double t : times) {
        render::PinholeCamera pc = lens_camera(cam, width, height);
        const Vec3 shift(truck_m * t, 0, 0);
        pc.eye += shift;
        pc.target += shift;
        const Image frame = caster.render_camera_depth(pc, kSkyDepth).color;
        for (std::size_t i = 0; i < out.value_count(); ++i) out.data()[i] += frame.data()[i] / float(times.size());
    }
    return out;
}

const Image& FilmicContent::motion_reference(const CameraParams& cam, double truck_m, double extent,
                                             int subframes) const {
    CD_ASSERT(scene, "no scene: the temporal reference needs the built-in content");
    const std::string key = fmt::format("{} {} {} {} {} {} {} {}x{}", cam.focal_length_mm, cam.f_number,
                                        cam.focus_distance_m, cam.sensor_width_mm, truck_m, extent, subframes,
                                        color.width(), color.height());
    std::lock_guard lock(motion_cache_->mutex);
    if (motion_cache_->key != key) {
        motion_cache_->image = render_truck_reference(*scene, cam, color.width(), color.height(), truck_m,
                                                      subframe_times(extent, subframes));
        motion_cache_->key = key;
    }
    return motion_cache_->image;
}

const Image& FilmicContent::reference(const CameraParams& cam, const DofParams& dof, int samples) const {
    CD_ASSERT(scene, "no scene: the accumulation reference needs the built-in content");
    const std::string key = fmt::format("{} {} {} {} {} {} {} {}x{}", cam.focal_length_mm, cam.f_number,
                                        cam.focus_distance_m, cam.sensor_width_mm, dof.blades, dof.blade_rotation_deg,
                                        samples, color.width(), color.height());
    std::lock_guard lock(cache_->mutex);
    if (cache_->key != key) {
        cache_->image = render_accumulation(*scene, cam, dof, color.width(), color.height(), samples);
        cache_->key = key;
    }
    return cache_->image;
}

FilmicContent builtin_content(const FilmicParams& p, bool night) {
    FilmicContent c;
    c.scene = std::make_shared<const render::Scene>(builtin_street(night));
    RenderedFrame f = render_pinhole(*c.scene, p.camera, p.content.width, p.content.height);
    c.color = std::move(f.color);
    c.depth = std::move(f.depth);
    c.motion = truck_motion(c.depth, p.camera, p.content.truck_m_per_frame);
    c.label = fmt::format("built-in {} scene ({}x{}, ray cast with depth, camera trucking {} m per frame)",
                          c.scene->name, p.content.width, p.content.height, p.content.truck_m_per_frame);
    return c;
}

FilmicContent load_content_file(const fs::path& path, const FilmicParams& p) {
    FilmicContent c;
    c.label = path.filename().string();
    const std::string ext = lower(path.extension().string());
    std::optional<ChannelFile> exr;
    if (ext == ".exr") {
        exr = read_channels(path);
        const auto rgb = find_color(*exr);
        if (!rgb)
            throw_user_error(path.string(), "colour channels",
                             "R, G, B (or ViewLayer.Combined.R/G/B, rgba.R/G/B)", exr->listing(), "no colour channels");
        c.color = exr->channels({(*rgb)[0], (*rgb)[1], (*rgb)[2]});
    } else {
        Image img = to_linear(read_image(path));
        c.color = img.channels() >= 3 ? Image(img.width(), img.height(), 3) : Image();
        if (img.channels() < 3)
            throw_user_error(path.string(), "channels", "RGB or RGBA", std::to_string(img.channels()), "not a colour image");
        for (std::size_t i = 0; i < img.pixel_count(); ++i)
            for (int k = 0; k < 3; ++k) c.color.data()[3 * i + std::size_t(k)] = img.data()[i * std::size_t(img.channels()) + std::size_t(k)];
    }
    require_finite(c.color, path.string());
    // Depth: a separate file, else the input's own channel.
    if (p.content.depth_file) {
        const ChannelFile d = read_channels(*p.content.depth_file);
        const auto z = find_depth(d);
        c.depth = d.channels({z ? *z : 0});
        if (c.depth.width() != c.color.width() || c.depth.height() != c.color.height())
            throw_user_error(p.content.depth_file->string(), "size", fmt::format("{}x{} (the colour's)", c.color.width(), c.color.height()),
                             fmt::format("{}x{}", c.depth.width(), c.depth.height()), "depth of another size");
        clean_depth(c.depth, p.content.depth_scale, p.content.depth_file->string());
    } else if (exr) {
        if (const auto z = find_depth(*exr)) {
            c.depth = exr->channels({*z});
            clean_depth(c.depth, p.content.depth_scale, path.string());
        }
    }
    const bool dof_needs_depth = p.dof.enabled && p.dof.method != DofMethod::pinhole;
    if ((dof_needs_depth || p.motion.enabled) && c.depth.empty())
        throw_user_error(path.string(), "depth channel",
                         std::string("a depth channel (Z, depth.Z, ViewLayer.Depth.Z) or /content/depth_file; or ") +
                             (dof_needs_depth ? "/dof/enabled false" : "/motion/enabled false"),
                         exr ? "channels " + exr->listing() : "a " + ext + " file without channels",
                         dof_needs_depth ? "depth of field needs depth" : "motion blur needs depth");
    // Motion vectors (pixels per content frame): a separate file, else the input's own channels.
    if (p.content.motion_file) {
        const ChannelFile m = read_channels(*p.content.motion_file);
        const auto uv = find_motion(m);
        if (!uv && m.names.size() < 2)
            throw_user_error(p.content.motion_file->string(), "channels", "two motion channels (motion.u/v, "
                             "forward.u/v, ViewLayer.Vector.X/Y, or the first two)", m.listing(), "no motion vectors");
        if (m.width != c.color.width() || m.height != c.color.height())
            throw_user_error(p.content.motion_file->string(), "size",
                             fmt::format("{}x{} (the colour's)", c.color.width(), c.color.height()),
                             fmt::format("{}x{}", m.width, m.height), "motion vectors of another size");
        const std::array<int, 2> idx = uv ? *uv : std::array<int, 2>{0, 1};
        c.motion = m.channels({idx[0], idx[1], idx[1]});
    } else if (exr) {
        if (const auto uv = find_motion(*exr)) c.motion = exr->channels({(*uv)[0], (*uv)[1], (*uv)[1]});
    }
    if (p.motion.enabled && c.motion.empty())
        throw_user_error(path.string(), "motion vectors",
                         "two motion channels (motion.u/v, forward.u/v, ViewLayer.Vector.X/Y) or /content/motion_file; "
                         "or /motion/enabled false",
                         exr ? "channels " + exr->listing() : "a " + ext + " file without channels",
                         "motion blur needs motion vectors");
    if (!c.motion.empty()) {
        for (std::size_t i = 0; i < c.motion.pixel_count(); ++i) c.motion.data()[3 * i + 2] = 0.0f;
        require_finite(c.motion, p.content.motion_file ? p.content.motion_file->string() : path.string());
    }
    return c;
}

}  // namespace compdisp::filmic
