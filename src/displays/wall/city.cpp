#include "displays/wall/city.h"

#include <algorithm>
#include <cmath>

#include <fmt/format.h>

namespace compdisp::wall {

using render::Mat4;
using render::Vec3;

namespace {

// SplitMix64: the same stream on every platform (std distributions are not).
struct Random {
    std::uint64_t state;
    std::uint64_t next() {
        std::uint64_t z = (state += 0x9E3779B97F4A7C15ull);
        z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
        z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
        return z ^ (z >> 31);
    }
    double uniform(double lo, double hi) { return lo + (hi - lo) * double(next() >> 11) * 0x1.0p-53; }
};

// A unit tower (x, z in [-0.5, 0.5], y in [0, 1]): a box, or with more
// triangles a sphere squashed into the unit box.
render::Mesh tower_mesh(int triangles) {
    if (triangles <= 12) {
        render::Mesh m = render::make_box({1, 1, 1});
        for (Vec3& p : m.positions) p.y() += 0.5;
        return m;
    }
    const int segments = std::max(4, int(std::lround(std::sqrt(double(triangles)))));
    const int rings = std::max(3, (triangles + 2 * segments - 1) / (2 * segments) + 1);
    render::Mesh m = render::make_sphere(0.5, segments, rings);
    for (Vec3& p : m.positions) p.y() += 0.5;
    return m;
}

}  // namespace

render::Scene city_scene(int objects, int triangles_per_object, std::uint64_t seed, double animated_fraction) {
    render::Scene s;
    s.name = fmt::format("city of {} buildings (seed {})", objects, seed);
    Random rng{seed * 0x2545F4914F6CDD1Dull + 1};
    // A few mesh variants shared by the buildings (the server stores each once;
    // every object message still carries its mesh: objects are self-contained).
    for (int v = 0; v < 4; ++v) s.meshes.push_back(tower_mesh(triangles_per_object + 8 * v * (triangles_per_object > 12)));
    const Vec3 palette[] = {{0.8, 0.75, 0.7}, {0.55, 0.6, 0.7}, {0.7, 0.45, 0.35}, {0.35, 0.55, 0.4},
                            {0.85, 0.8, 0.45}, {0.5, 0.5, 0.55}};
    for (const Vec3& c : palette) s.materials.push_back({fmt::format("facade {}", s.materials.size()), c, -1});
    s.textures.push_back(render::make_checker_texture(16, 4, {0.9, 0.9, 0.85}, {0.25, 0.3, 0.4}, "windows"));
    s.materials.push_back({"windows", {1, 1, 1}, 0});
    s.materials.push_back({"ground", {0.3, 0.32, 0.3}, -1});
    const int side = std::max(1, int(std::ceil(std::sqrt(double(objects)))));
    const double spacing = 4.0, half = 0.5 * side * spacing;
    // The ground: one quad under the whole city.
    s.meshes.push_back(render::make_quad(2 * half + spacing, 2 * half + spacing));
    render::Object ground;
    ground.name = "ground";
    ground.mesh = int(s.meshes.size()) - 1;
    ground.material = int(s.materials.size()) - 1;
    ground.transform.block<3, 3>(0, 0) = Eigen::AngleAxisd(-M_PI / 2, Vec3::UnitX()).toRotationMatrix();
    s.objects.push_back(ground);
    for (int i = 0; i < objects; ++i) {
        const int gx = i % side, gz = i / side;
        const double w = rng.uniform(1.0, 3.0), d = rng.uniform(1.0, 3.0), h = rng.uniform(2.0, 14.0);
        render::Object o;
        o.name = fmt::format("building {}", i);
        o.mesh = int(rng.next() % 4);
        o.material = int(rng.next() % (s.materials.size() - 1));  // any but the ground
        const Vec3 at(-half + (gx + 0.5) * spacing + rng.uniform(-0.4, 0.4), 0, -half + (gz + 0.5) * spacing + rng.uniform(-0.4, 0.4));
        o.transform = Mat4::Identity();
        o.transform.block<3, 1>(0, 3) = at;
        o.transform.block<3, 3>(0, 0) =
            Eigen::AngleAxisd(rng.uniform(0, M_PI / 2), Vec3::UnitY()).toRotationMatrix() * Vec3(w, h, d).asDiagonal();
        if (rng.uniform(0, 1) < animated_fraction) {
            // Bobs up and down by a fifth of its height over two seconds (in its scaled frame).
            o.animation = {{0.0, {0, 0, 0}, {0, 0, 0}}, {1.0, {0, 0.2, 0}, {0, 0, 0}}, {2.0, {0, 0, 0}, {0, 0, 0}}};
        }
        s.objects.push_back(std::move(o));
    }
    return s;
}

}  // namespace compdisp::wall
