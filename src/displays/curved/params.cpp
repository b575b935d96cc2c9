#include "displays/curved/params.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::curved {

std::string method_name(Method m) { return m == Method::tessellation ? "tessellation" : "ray_cast"; }

namespace {
Vec3 vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }
std::string fmt_vec(const Vec3& e) { return fmt::format("[{:.6g}, {:.6g}, {:.6g}]", e.x(), e.y(), e.z()); }
}  // namespace

CurvedDisplay parse_display(const ConfigNode& root) {
    CurvedDisplay d;
    d.source = root.source();
    const ConfigNode s = root.child("surface");
    const std::string shape = s.require_string("shape", {"sphere", "cylinder", "torus_patch"});
    const Vec3 center = vec3(s.numbers("center", {0, 0, 0}, 3));
    if (shape == "sphere") {
        const double r = s.require_number("radius", Range::positive());
        const auto lat = s.numbers("latitude_range_deg", {-90, 90}, 2, {-90, 90});
        if (lat[1] <= lat[0])
            s.fail("latitude_range_deg", "[lo, hi] with -90 <= lo < hi <= 90", fmt::format("[{}, {}]", lat[0], lat[1]),
                   "degenerate sphere band");
        d.surface = std::make_shared<SphereSurface>(center, r, lat[0], lat[1]);
    } else if (shape == "cylinder") {
        const double r = s.require_number("radius", Range::positive());
        const double h = s.require_number("height", Range::positive());
        const bool caps = s.string("caps", "none", {"none", "both"}) == "both";
        d.surface = std::make_shared<CylinderSurface>(center, r, h, caps);
    } else {
        const double ring = s.require_number("ring_radius", Range::positive());
        const double tube = s.require_number("tube_radius", Range::positive());
        if (tube >= ring)
            s.fail("tube_radius", fmt::format("< ring_radius ({})", ring), fmt::format("{}", tube),
                   "a self-intersecting (spindle) torus");
        const auto psi = s.numbers("tube_angle_range_deg", {-60, 60}, 2, {-90, 90});
        if (psi[1] <= psi[0])
            s.fail("tube_angle_range_deg", "[lo, hi] with -90 <= lo < hi <= 90", fmt::format("[{}, {}]", psi[0], psi[1]),
                   "degenerate torus patch");
        d.surface = std::make_shared<TorusPatchSurface>(center, ring, tube, psi[0], psi[1]);
    }
    std::vector<std::string> allowed;
    for (auto m : d.surface->supported_mappings()) allowed.push_back(mapping_name(m));
    const std::string mapping = root.string("mapping", allowed.front(), {"equirectangular", "cylindrical", "fisheye"});
    if (std::find(allowed.begin(), allowed.end(), mapping) == allowed.end())
        root.fail("mapping", fmt::format("{} (for a {})", fmt::join(allowed, ", "), shape), "\"" + mapping + "\"",
                  "a mapping this surface does not have");
    d.mapping = mapping == "equirectangular" ? MappingKind::equirectangular
                : mapping == "cylindrical"   ? MappingKind::cylindrical
                                             : MappingKind::fisheye;
    d.fisheye_fov_deg = root.number("fisheye_fov_deg", 180, {90, 360});
    const std::vector<std::string> sides = shape == "torus_patch" ? std::vector<std::string>{"outside"}
                                                                  : std::vector<std::string>{"outside", "inside"};
    d.side = root.string("view", mapping == "fisheye" ? "inside" : "outside", sides) == "inside" ? ViewSide::inside
                                                                                                   : ViewSide::outside;
    const ConfigNode tex = root.child("texture");
    d.texture_width = tex.integer("width", 1024, 8, 8192);
    d.texture_height = tex.integer("height", d.mapping == MappingKind::fisheye ? d.texture_width : d.texture_width / 2, 8, 8192);
    d.panel_bits = root.integer("panel_bits", 8, 1, 16);
    const ConfigNode tess = root.child("tessellation");
    d.threshold_px = tess.number("threshold_px", 1.0, {0.1, 64});
    d.max_level = tess.integer("max_level", 8, 1, 64);
    d.near_z = root.number("near", 0.01, Range::positive());
    d.far_z = root.number("far", 100.0, Range::positive());
    if (d.far_z <= d.near_z) root.fail("far", fmt::format("> near ({})", d.near_z), fmt::format("{}", d.far_z), "far plane before the near plane");
    d.method = root.string("method", "tessellation", {"tessellation", "ray_cast"}) == "tessellation" ? Method::tessellation
                                                                                                  : Method::ray_cast;

    const double r = d.surface->bounding_radius();
    const bool inside = d.side == ViewSide::inside;
    d.viewer = render::parse_viewer(
        root.child("viewer"),
        {.eye = center + (inside ? Vec3(0.1 * r, -0.2 * r, 0.15 * r) : Vec3(0.5 * r, 0.8 * r, 3.5 * r)),
         .orbit_center = center,
         .orbit_radius = inside ? 0.3 * r : 4 * r,
         .orbit_height = inside ? 0 : r});
    const ConfigNode sim = root.child("simulate");
    d.simulate_size = sim.integer("image_size", 256, 16, 4096);
    d.supersample = sim.integer("supersample", 2, 1, 4);
    d.mesh_segments = sim.integer("mesh_segments", 256, 8, 4096);
    if (sim.has("third_person_eye")) d.third_person_eye = vec3(sim.numbers("third_person_eye", {}, 3));
    d.scene = root.raw("scene");
    if (d.scene && d.scene->is_object()) d.scene_node = root.child("scene");
    if (d.scene_node) d.inline_scene = std::make_shared<const render::Scene>(render::parse_scene(*d.scene_node));
    else if (d.scene && d.scene->is_string()) d.scene_file = root.file_path("scene");
    if (d.viewer.eye) check_eye(d, *d.viewer.eye, d.viewer.source_field);
    return d;
}

void check_eye(const CurvedDisplay& d, const Vec3& eye, const std::string& field) {
    const double side = d.surface->side(eye), size = d.surface->bounding_radius();
    const std::string wanted = d.side == ViewSide::inside ? "inside" : "outside";
    if (!eye.allFinite()) throw_user_error(d.source, field, "finite numbers", fmt_vec(eye), "bad eye position");
    if (std::abs(side) <= 1e-4 * size)
        throw_user_error(d.source, field, fmt::format("an eye off the surface ({} it, by more than {:.3g})", wanted, 1e-4 * size),
                         fmt_vec(eye), "the eye is on the surface of the display");
    if ((side < 0) != (d.side == ViewSide::inside))
        throw_user_error(d.source, field,
                         fmt::format("an eye {} the {} (\"view\": \"{}\")", wanted, surface_name(d.surface->kind()), wanted),
                         fmt::format("{}, {} it", fmt_vec(eye), side < 0 ? "inside" : "outside"),
                         "the eye is on the wrong side of the display");
}

std::vector<render::HeadSample> viewer_frames(const CurvedDisplay& d) {
    std::vector<render::HeadSample> frames = d.viewer.frames();
    for (const auto& f : frames) check_eye(d, f.eye, d.viewer.source_field);
    return frames;
}

}  // namespace compdisp::curved
