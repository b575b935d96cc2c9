#include "displays/multiplanar/params.h"

#include <cmath>

#include <fmt/format.h>

#include "core/error.h"

namespace compdisp::multiplanar {

std::string method_name(Method m) { return m == Method::single_pass ? "single_pass" : "multi_pass"; }

namespace {
Vec3 vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

std::vector<Vec3> corners_of(const ConfigNode& f, const std::string& key) {
    const Json* raw = f.raw(key);
    if (!raw) f.fail(key, "an array of 3 or more corners [x, y, z]", "missing", "facet without corners");
    if (!raw->is_array() || raw->size() < 3)
        f.fail(key, "an array of 3 or more corners [x, y, z]", describe_json_value(*raw), "bad facet corners");
    std::vector<Vec3> out;
    for (std::size_t i = 0; i < raw->size(); ++i) {
        const Json& c = (*raw)[i];
        if (!c.is_array() || c.size() != 3 || !c[0].is_number() || !c[1].is_number() || !c[2].is_number())
            f.fail(fmt::format("{}/{}", key, i), "[x, y, z] (numbers)", describe_json_value(c), "bad facet corner");
        out.emplace_back(c[0].get<double>(), c[1].get<double>(), c[2].get<double>());
        if (!out.back().allFinite())
            f.fail(fmt::format("{}/{}", key, i), "finite numbers", describe_json_value(c), "bad facet corner");
    }
    return out;
}
}  // namespace

MultiplanarDisplay parse_display(const ConfigNode& root) {
    MultiplanarDisplay d;
    d.source = root.source();
    const std::string file = root.source();
    d.panel_bits = root.integer("panel_bits", 8, 1, 16);
    d.near_z = root.number("near", 0.01, Range::positive());
    d.far_z = root.number("far", 100.0, Range::positive());
    if (d.far_z <= d.near_z) root.fail("far", fmt::format("> near ({})", d.near_z), fmt::format("{}", d.far_z), "far plane before the near plane");
    d.method = root.string("method", "single_pass", {"single_pass", "multi_pass"}) == "single_pass" ? Method::single_pass
                                                                                                   : Method::multi_pass;
    const bool has_preset = root.has("preset"), has_facets = root.has("facets");
    if (has_preset == has_facets)
        root.fail(has_preset ? "facets" : "preset", "exactly one of \"preset\" and \"facets\"",
                  has_preset ? "both" : "neither", "the display needs its facets");
    if (has_preset) {
        d.preset = root.require_string("preset", preset_names());
        const double size = root.number("size", 0.3, Range::positive());
        d.center = vec3(root.numbers("center", {0, 0, 0}, 3));
        const int pixels = root.integer("facet_pixels", d.preset == "sphere1024" ? 32 : d.preset == "sphere120" ? 64 : 256, 1, 8192);
        d.facets = make_preset(d.preset, size, d.center, pixels, file, root.path_of("preset"));
    } else {
        const auto list = root.children("facets");
        if (list.empty()) root.fail("facets", "at least one facet", "[]", "the display has no facets");
        for (std::size_t i = 0; i < list.size(); ++i) {
            const ConfigNode& f = list[i];
            const auto corners = corners_of(f, "corners");
            const std::string field = f.path_of("corners");
            if (corners.size() == 3) {
                const auto res = f.numbers("resolution", {}, 2, {1, 8192});
                if (res.empty()) f.fail("resolution", "[width, height] in pixels, 1..8192", "missing", "a 3-corner (rectangle) facet needs its resolution");
                for (double r : res)
                    if (r != std::floor(r)) f.fail("resolution", "whole pixels", fmt::format("{}", r), "bad resolution");
                d.facets.push_back(make_rect_facet({corners[0], corners[1], corners[2]}, int(res[0]), int(res[1]), file, field));
            } else {
                const int pixels = f.integer("pixels", 256, 1, 8192);
                d.facets.push_back(make_facet(corners, pixels, vec3(f.numbers("up", {0, 1, 0}, 3)), file, field));
            }
        }
        Vec3 c = Vec3::Zero();
        for (const auto& f : d.facets) c += f.centroid();
        d.center = c / double(d.facets.size());
    }
    d.radius = 0;
    for (const auto& f : d.facets)
        for (const auto& p : f.polygon) d.radius = std::max(d.radius, (p - d.center).norm());

    d.viewer = render::parse_viewer(root.child("viewer"),
                                    {.eye = d.center + d.radius * Vec3(0.6, 1.2, 4),
                                     .orbit_center = d.center,
                                     .orbit_radius = 4 * d.radius,
                                     .orbit_height = d.radius});
    const ConfigNode s = root.child("simulate");
    d.simulate.image_size = s.integer("image_size", 256, 16, 4096);
    d.simulate.supersample = s.integer("supersample", 2, 1, 4);
    if (s.has("third_person_eye")) d.simulate.third_person_eye = vec3(s.numbers("third_person_eye", {}, 3));
    const ConfigNode e = root.child("evaluate");
    d.evaluate.raskar = e.boolean("raskar", true);
    d.evaluate.virtual_resolution = e.integer("virtual_resolution", 0, 0, 8192);
    d.evaluate.seam_band = e.integer("seam_band", 6, 3, 32);
    d.scene = root.raw("scene");
    if (d.scene && d.scene->is_object()) d.scene_node = root.child("scene");
    if (d.scene_node) d.inline_scene = std::make_shared<const render::Scene>(render::parse_scene(*d.scene_node));
    else if (d.scene && d.scene->is_string()) d.scene_file = root.file_path("scene");
    return d;
}

std::vector<render::HeadSample> viewer_frames(const MultiplanarDisplay& d) { return d.viewer.frames(); }

}  // namespace compdisp::multiplanar
