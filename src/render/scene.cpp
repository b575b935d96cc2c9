#include "render/scene.h"

#include <algorithm>
#include <cmath>
#include <numbers>

#include <fmt/format.h>
#include <tiny_obj_loader.h>

#include "core/color.h"
#include "core/config.h"
#include "core/error.h"
#include "core/image_io.h"
#include "core/limits.h"
#include "render/gltf_loader.h"

namespace compdisp::render {

namespace {

Mat4 translation(const Vec3& t) {
    Mat4 m = Mat4::Identity();
    m.block<3, 1>(0, 3) = t;
    return m;
}
Mat4 rotation_xyz_deg(const Vec3& deg) {
    const double k = std::numbers::pi / 180;
    const Eigen::Matrix3d r = (Eigen::AngleAxisd(deg.z() * k, Vec3::UnitZ()) *
                               Eigen::AngleAxisd(deg.y() * k, Vec3::UnitY()) *
                               Eigen::AngleAxisd(deg.x() * k, Vec3::UnitX()))
                                  .toRotationMatrix();
    Mat4 m = Mat4::Identity();
    m.block<3, 3>(0, 0) = r;
    return m;
}
Mat4 scaling(const Vec3& s) {
    Mat4 m = Mat4::Identity();
    m(0, 0) = s.x();
    m(1, 1) = s.y();
    m(2, 2) = s.z();
    return m;
}

// sRGB code (0..255) to linear, as the GL sRGB texture decode does.
const std::array<double, 256>& srgb_decode_table() {
    static const std::array<double, 256> table = [] {
        std::array<double, 256> t{};
        for (int i = 0; i < 256; ++i) {
            const double v = i / 255.0;
            t[i] = v <= 0.04045 ? v / 12.92 : std::pow((v + 0.055) / 1.055, 2.4);
        }
        return t;
    }();
    return table;
}

std::uint8_t to_byte(double v) { return static_cast<std::uint8_t>(std::clamp(std::lround(v * 255.0), 0L, 255L)); }

Texture texture_from_file(const std::filesystem::path& path, const std::string& file, const std::string& field) {
    Image img;
    try {
        img = read_image(path);
    } catch (const UserError& e) {
        throw_user_error(file, field, "a readable image (PNG, JPEG, TIFF, EXR)", path.string(),
                         std::string("texture does not load: ") + e.problem());
    }
    Texture t;
    t.name = path.filename().string();
    t.width = img.width();
    t.height = img.height();
    t.srgb8.resize(static_cast<std::size_t>(t.width) * t.height * 4);
    const bool linear = img.encoding() == Encoding::linear;
    for (int y = 0; y < t.height; ++y) {
        // Image row 0 is the top; OpenGL's v = 0 is the bottom row of the file.
        const int src_y = t.height - 1 - y;
        for (int x = 0; x < t.width; ++x) {
            const float* p = img.pixel(x, src_y);
            std::uint8_t* d = &t.srgb8[(static_cast<std::size_t>(y) * t.width + x) * 4];
            for (int c = 0; c < 3; ++c) {
                const float v = p[img.channels() >= 3 ? c : 0];
                d[c] = to_byte(linear ? linear_to_srgb(std::clamp(v, 0.0f, 1.0f)) : v);
            }
            d[3] = 255;
        }
    }
    return t;
}

void append(Mesh& m, const Vec3& p, const Vec3& n, const Vec2& uv) {
    m.positions.push_back(p);
    m.normals.push_back(n);
    m.uvs.push_back(uv);
}

}  // namespace

Mat4 Object::transform_at(double t) const {
    if (animation.empty()) return transform;
    const Keyframe* a = &animation.front();
    const Keyframe* b = a;
    if (t <= animation.front().t) {
        b = a;
    } else if (t >= animation.back().t) {
        a = b = &animation.back();
    } else {
        for (std::size_t i = 0; i + 1 < animation.size(); ++i)
            if (t >= animation[i].t && t <= animation[i + 1].t) {
                a = &animation[i];
                b = &animation[i + 1];
                break;
            }
    }
    const double span = b->t - a->t;
    const double w = span > 0 ? (t - a->t) / span : 0.0;
    const Vec3 tr = (1 - w) * a->translate + w * b->translate;
    const Vec3 rot = (1 - w) * a->rotate_deg + w * b->rotate_deg;
    return translation(tr) * rotation_xyz_deg(rot) * transform;
}

std::size_t Scene::triangle_count() const {
    std::size_t n = 0;
    for (const auto& o : objects) n += meshes[o.mesh].triangle_count();
    return n;
}

WorldScene flatten(const Scene& scene, double time) {
    WorldScene w;
    w.materials = scene.materials;
    w.textures = &scene.textures;
    w.light = scene.light;
    w.background = scene.background;
    std::vector<std::vector<std::uint32_t>> by_material(scene.materials.size());
    for (const auto& o : scene.objects) {
        const Mesh& m = scene.meshes[o.mesh];
        const Mat4 xf = o.transform_at(time);
        const Mat3 normal_xf = xf.block<3, 3>(0, 0).inverse().transpose();
        const auto base = static_cast<std::uint32_t>(w.positions.size());
        for (std::size_t i = 0; i < m.positions.size(); ++i) {
            w.positions.push_back((xf * m.positions[i].homogeneous()).head<3>());
            w.normals.push_back((normal_xf * m.normals[i]).normalized());
            w.uvs.push_back(m.uvs[i]);
        }
        auto& dst = by_material[o.material];
        for (auto idx : m.indices) dst.push_back(base + idx);
    }
    for (std::size_t mat = 0; mat < by_material.size(); ++mat) {
        if (by_material[mat].empty()) continue;
        w.groups.push_back({int(mat), w.indices.size(), by_material[mat].size()});
        w.indices.insert(w.indices.end(), by_material[mat].begin(), by_material[mat].end());
    }
    if (!w.positions.empty()) {
        w.bounds_min = w.bounds_max = w.positions.front();
        for (const auto& p : w.positions) {
            w.bounds_min = w.bounds_min.cwiseMin(p);
            w.bounds_max = w.bounds_max.cwiseMax(p);
        }
    }
    return w;
}

Vec3 shade(const Vec3& albedo, const Vec3& n, const Light& light) {
    const double lambert = std::max(0.0, n.dot(light.direction.normalized()));
    return albedo * (light.ambient + (1 - light.ambient) * light.intensity * lambert);
}

Vec3 sample_texture(const Texture& tex, const Vec2& uv) {
    const auto& lut = srgb_decode_table();
    const double x = uv.x() * tex.width - 0.5, y = uv.y() * tex.height - 0.5;
    const double fx = std::floor(x), fy = std::floor(y);
    const double ax = x - fx, ay = y - fy;
    auto wrap = [](long i, int n) { return int(((i % n) + n) % n); };
    const int x0 = wrap(long(fx), tex.width), x1 = wrap(long(fx) + 1, tex.width);
    const int y0 = wrap(long(fy), tex.height), y1 = wrap(long(fy) + 1, tex.height);
    auto texel = [&](int tx, int ty) {
        const std::uint8_t* p = &tex.srgb8[(static_cast<std::size_t>(ty) * tex.width + tx) * 4];
        return Vec3(lut[p[0]], lut[p[1]], lut[p[2]]);
    };
    return (1 - ay) * ((1 - ax) * texel(x0, y0) + ax * texel(x1, y0)) +
           ay * ((1 - ax) * texel(x0, y1) + ax * texel(x1, y1));
}

Mesh make_box(const Vec3& size, bool inward, double uv_repeat) {
    Mesh m;
    m.name = inward ? "room" : "box";
    const Vec3 h = size / 2;
    // Each face: normal n, in-face axes u (right) and v (up) with u × v = n.
    const std::array<std::array<Vec3, 3>, 6> faces = {{
        {Vec3(1, 0, 0), Vec3(0, 0, -1), Vec3(0, 1, 0)},
        {Vec3(-1, 0, 0), Vec3(0, 0, 1), Vec3(0, 1, 0)},
        {Vec3(0, 1, 0), Vec3(1, 0, 0), Vec3(0, 0, -1)},
        {Vec3(0, -1, 0), Vec3(1, 0, 0), Vec3(0, 0, 1)},
        {Vec3(0, 0, 1), Vec3(1, 0, 0), Vec3(0, 1, 0)},
        {Vec3(0, 0, -1), Vec3(-1, 0, 0), Vec3(0, 1, 0)},
    }};
    for (const auto& [n, u, v] : faces) {
        const auto base = static_cast<std::uint32_t>(m.positions.size());
        const Vec3 c = n.cwiseProduct(h), du = u.cwiseProduct(h).cwiseAbs().norm() * u,
                   dv = v.cwiseProduct(h).cwiseAbs().norm() * v;
        const Vec3 normal = inward ? Vec3(-n) : n;
        append(m, c - du - dv, normal, {0, 0});
        append(m, c + du - dv, normal, {uv_repeat, 0});
        append(m, c + du + dv, normal, {uv_repeat, uv_repeat});
        append(m, c - du + dv, normal, {0, uv_repeat});
        if (inward) m.indices.insert(m.indices.end(), {base, base + 2, base + 1, base, base + 3, base + 2});
        else m.indices.insert(m.indices.end(), {base, base + 1, base + 2, base, base + 2, base + 3});
    }
    return m;
}

Mesh make_sphere(double radius, int segments, int rings, double uv_repeat) {
    Mesh m;
    m.name = "sphere";
    for (int r = 0; r <= rings; ++r) {
        const double theta = std::numbers::pi * r / rings;  // from +y down
        for (int s = 0; s <= segments; ++s) {
            const double phi = 2 * std::numbers::pi * s / segments;
            const Vec3 n(std::sin(theta) * std::sin(phi), std::cos(theta), std::sin(theta) * std::cos(phi));
            append(m, radius * n, n, {uv_repeat * s / segments, uv_repeat * (1.0 - double(r) / rings)});
        }
    }
    const auto row = static_cast<std::uint32_t>(segments + 1);
    for (int r = 0; r < rings; ++r)
        for (int s = 0; s < segments; ++s) {
            const std::uint32_t a = std::uint32_t(r) * row + std::uint32_t(s), b = a + row;
            if (r != 0) m.indices.insert(m.indices.end(), {a, b, a + 1});
            if (r != rings - 1) m.indices.insert(m.indices.end(), {a + 1, b, b + 1});
        }
    return m;
}

Mesh make_quad(double width, double height, double uv_repeat) {
    Mesh m;
    m.name = "quad";
    const Vec3 n(0, 0, 1);
    append(m, {-width / 2, -height / 2, 0}, n, {0, 0});
    append(m, {width / 2, -height / 2, 0}, n, {uv_repeat, 0});
    append(m, {width / 2, height / 2, 0}, n, {uv_repeat, uv_repeat});
    append(m, {-width / 2, height / 2, 0}, n, {0, uv_repeat});
    m.indices = {0, 1, 2, 0, 2, 3};
    return m;
}

Texture make_checker_texture(int size, int squares, const Vec3& a, const Vec3& b, std::string name) {
    Texture t;
    t.name = std::move(name);
    t.width = t.height = size;
    t.srgb8.resize(static_cast<std::size_t>(size) * size * 4);
    for (int y = 0; y < size; ++y)
        for (int x = 0; x < size; ++x) {
            const bool odd = ((x * squares / size) + (y * squares / size)) % 2;
            const Vec3& c = odd ? b : a;
            std::uint8_t* d = &t.srgb8[(static_cast<std::size_t>(y) * size + x) * 4];
            for (int k = 0; k < 3; ++k) d[k] = to_byte(c[k]);
            d[3] = 255;
        }
    return t;
}

Scene load_obj(const std::filesystem::path& path) {
    tinyobj::ObjReaderConfig config;
    config.triangulate = true;
    config.mtl_search_path = path.parent_path().string();
    tinyobj::ObjReader reader;
    const bool ok = std::filesystem::is_regular_file(path) && reader.ParseFromFile(path.string(), config);
    if (!ok || reader.GetShapes().empty()) {
        std::string why = reader.Error();
        while (!why.empty() && (why.back() == '\n' || why.back() == ' ')) why.pop_back();
        for (auto& c : why)
            if (c == '\n') c = ' ';
        if (!std::filesystem::is_regular_file(path)) why = "no such file";
        else if (why.empty()) why = "no shapes (faces) in the file";
        throw_user_error(path.string(), "mesh", "a Wavefront OBJ file with at least one face", "",
                         "mesh does not load: " + why);
    }
    // Every face corner becomes a vertex of ours; checked before any Mesh grows.
    std::uint64_t corners = 0;
    for (const auto& shape : reader.GetShapes()) corners += shape.mesh.indices.size();
    require_within_limit(Limit::mesh_vertices, corners, path.string(), "mesh vertices (face corners)");
    const auto& attrib = reader.GetAttrib();
    for (std::size_t i = 0; i < attrib.vertices.size(); ++i)
        if (!std::isfinite(attrib.vertices[i]))
            throw_user_error(path.string(), fmt::format("mesh: vertex {} (the file's v lines, from 1)", i / 3 + 1),
                             "finite coordinates",
                             fmt::format("{} = {}", "xyz"[i % 3], attrib.vertices[i]),
                             "mesh does not load: a vertex position is not finite");
    Scene scene;
    scene.name = path.filename().string();
    for (const auto& mat : reader.GetMaterials()) {
        Material m;
        m.name = mat.name;
        m.base_color = Vec3(mat.diffuse[0], mat.diffuse[1], mat.diffuse[2]);
        if (!mat.diffuse_texname.empty()) {
            scene.textures.push_back(texture_from_file(path.parent_path() / mat.diffuse_texname, path.string(),
                                                       "material " + mat.name + "/map_Kd"));
            m.texture = int(scene.textures.size()) - 1;
        }
        scene.materials.push_back(m);
    }
    const int default_material = int(scene.materials.size());
    scene.materials.push_back({"default", Vec3(0.8, 0.8, 0.8), -1});
    for (const auto& shape : reader.GetShapes()) {
        // One mesh per (shape, material) so that objects stay single-material.
        std::vector<Mesh> per_material(scene.materials.size());
        const auto& idx = shape.mesh.indices;
        for (std::size_t f = 0; f < shape.mesh.num_face_vertices.size(); ++f) {
            int mat = shape.mesh.material_ids.empty() ? -1 : shape.mesh.material_ids[f];
            if (mat < 0 || mat >= default_material) mat = default_material;
            Mesh& m = per_material[mat];
            Vec3 p[3];
            for (int k = 0; k < 3; ++k) {
                const auto& i = idx[f * 3 + k];
                const auto vertex_count = attrib.vertices.size() / 3;
                if (i.vertex_index < 0 || std::size_t(i.vertex_index) >= vertex_count ||
                    (i.normal_index >= 0 && std::size_t(i.normal_index) >= attrib.normals.size() / 3) ||
                    (i.texcoord_index >= 0 && std::size_t(i.texcoord_index) >= attrib.texcoords.size() / 2))
                    throw_user_error(path.string(), fmt::format("mesh: shape {} face {}", shape.name, f),
                                     fmt::format("vertex indices 1..{}", vertex_count), fmt::format("{}", i.vertex_index + 1),
                                     "mesh does not load: a face refers to a vertex that does not exist");
                p[k] = Vec3(attrib.vertices[3 * i.vertex_index], attrib.vertices[3 * i.vertex_index + 1],
                            attrib.vertices[3 * i.vertex_index + 2]);
            }
            const Vec3 face_n = (p[1] - p[0]).cross(p[2] - p[0]).normalized();
            for (int k = 0; k < 3; ++k) {
                const auto& i = idx[f * 3 + k];
                Vec3 n = face_n;
                if (i.normal_index >= 0)
                    n = Vec3(attrib.normals[3 * i.normal_index], attrib.normals[3 * i.normal_index + 1],
                             attrib.normals[3 * i.normal_index + 2])
                            .normalized();
                Vec2 uv(0, 0);
                if (i.texcoord_index >= 0)
                    uv = Vec2(attrib.texcoords[2 * i.texcoord_index], attrib.texcoords[2 * i.texcoord_index + 1]);
                m.indices.push_back(static_cast<std::uint32_t>(m.positions.size()));
                append(m, p[k], n.allFinite() ? n : Vec3(0, 0, 1), uv);
            }
        }
        for (std::size_t mat = 0; mat < per_material.size(); ++mat) {
            if (per_material[mat].indices.empty()) continue;
            per_material[mat].name = shape.name;
            scene.meshes.push_back(std::move(per_material[mat]));
            scene.objects.push_back({shape.name, int(scene.meshes.size()) - 1, int(mat), Mat4::Identity(), {}});
        }
    }
    if (scene.objects.empty())
        throw_user_error(path.string(), "mesh", "a Wavefront OBJ file with at least one face", "",
                         "mesh does not load: no faces");
    return scene;
}

namespace {

Vec3 vec3(const std::vector<double>& v) { return {v[0], v[1], v[2]}; }

int add_checker(Scene& s, int squares, const Vec3& a, const Vec3& b) {
    s.textures.push_back(make_checker_texture(256, squares, a, b, fmt::format("checker{}", squares)));
    return int(s.textures.size()) - 1;
}

int add_material(Scene& s, std::string name, Vec3 color, int texture) {
    s.materials.push_back({std::move(name), color, texture});
    return int(s.materials.size()) - 1;
}

void add_object(Scene& s, std::string name, Mesh mesh, int material, const Mat4& xf,
                std::vector<Keyframe> anim = {}) {
    s.meshes.push_back(std::move(mesh));
    s.objects.push_back({std::move(name), int(s.meshes.size()) - 1, material, xf, std::move(anim)});
}

// Vertices of every mesh so far, for the limit on a scene's size.
std::uint64_t vertex_count(const Scene& s) {
    std::uint64_t n = 0;
    for (const Mesh& m : s.meshes) n += m.positions.size();
    return n;
}

}  // namespace

Scene parse_scene(const ConfigNode& node) {
    Scene scene;
    const std::string builtin = node.string("builtin", "", builtin_scene_names());
    const double extent = node.number("extent", 0.5, Range::positive());
    if (!builtin.empty()) scene = builtin_scene(builtin, extent);
    else scene.name = node.source();
    if (node.has("background")) scene.background = vec3(node.numbers("background", {0, 0, 0}, 3, {0, 1e6}));
    if (node.has("light")) {
        const ConfigNode l = node.child("light");
        scene.light.direction = vec3(l.numbers("direction", {0.3, 0.8, 0.5}, 3));
        if (scene.light.direction.norm() < 1e-12)
            l.fail("direction", "a non-zero vector", "[0, 0, 0]", "light direction is zero");
        scene.light.ambient = l.number("ambient", scene.light.ambient, {0, 1});
        scene.light.intensity = l.number("intensity", scene.light.intensity, {0, 1e6});
    }
    for (const ConfigNode& o : node.children("objects")) {
        const Vec3 translate = vec3(o.numbers("translate", {0, 0, 0}, 3));
        const Vec3 rotate = vec3(o.numbers("rotate_deg", {0, 0, 0}, 3));
        Vec3 scale(1, 1, 1);
        if (o.raw("scale") && o.raw("scale")->is_number()) scale = Vec3::Constant(o.number("scale", 1, Range::positive()));
        else scale = vec3(o.numbers("scale", {1, 1, 1}, 3, Range::positive()));
        const Mat4 xf = translation(translate) * rotation_xyz_deg(rotate) * scaling(scale);
        std::vector<Keyframe> anim;
        for (const ConfigNode& k : o.children("animation")) {
            Keyframe kf;
            kf.t = k.require_number("t", Range::at_least(0));
            kf.translate = vec3(k.numbers("translate", {0, 0, 0}, 3));
            kf.rotate_deg = vec3(k.numbers("rotate_deg", {0, 0, 0}, 3));
            if (!anim.empty() && kf.t <= anim.back().t)
                k.fail("t", fmt::format("> {} (keyframes in increasing time)", anim.back().t), fmt::format("{}", kf.t),
                       "animation keyframes out of order");
            anim.push_back(kf);
        }
        const std::string name = o.string("name", fmt::format("object{}", scene.objects.size()));
        if (o.has("mesh")) {
            Scene loaded = load_mesh(o.file_path("mesh"));
            const int mesh0 = int(scene.meshes.size()), mat0 = int(scene.materials.size()),
                      tex0 = int(scene.textures.size());
            for (auto& t : loaded.textures) scene.textures.push_back(std::move(t));
            for (auto m : loaded.materials) {
                if (m.texture >= 0) m.texture += tex0;
                scene.materials.push_back(m);
            }
            for (auto& m : loaded.meshes) scene.meshes.push_back(std::move(m));
            for (auto ob : loaded.objects) {
                ob.mesh += mesh0;
                ob.material += mat0;
                ob.transform = xf * ob.transform;
                ob.animation = anim;
                ob.name = name + "/" + ob.name;
                scene.objects.push_back(ob);
            }
            continue;
        }
        const std::string shape = o.require_string("shape", {"box", "sphere", "quad", "room"});
        const double uv_repeat = o.number("uv_repeat", 1, Range::positive());
        Mesh mesh;
        if (shape == "box" || shape == "room") mesh = make_box(vec3(o.numbers("size", {1, 1, 1}, 3, Range::positive())), shape == "room", uv_repeat);
        else if (shape == "sphere") {
            const int segments = o.integer("segments", 48, 3, 4096), rings = o.integer("rings", 24, 2, 4096);
            // 4096 x 4096 spheres are 16.8M vertices each: count before building.
            require_within_limit(Limit::mesh_vertices, vertex_count(scene) + std::uint64_t(segments + 1) * (rings + 1),
                                 node.source(), o.path() + ": scene vertices");
            mesh = make_sphere(o.number("radius", 0.5, Range::positive()), segments, rings, uv_repeat);
        } else {
            const auto wh = o.numbers("size", {1, 1}, 2, Range::positive());
            mesh = make_quad(wh[0], wh[1], uv_repeat);
        }
        const Vec3 color = vec3(o.numbers("color", {0.8, 0.8, 0.8}, 3, {0, 1e6}));
        int texture = -1;
        if (o.has("texture")) {
            const Json* t = o.raw("texture");
            if (t->is_string() && t->get<std::string>() == "checker") {
                texture = add_checker(scene, o.integer("checker_squares", 8, 1, 128), {0.9, 0.9, 0.9}, {0.15, 0.15, 0.15});
            } else {
                scene.textures.push_back(texture_from_file(o.file_path("texture"), o.source(), o.path_of("texture")));
                texture = int(scene.textures.size()) - 1;
            }
        }
        add_object(scene, name, std::move(mesh), add_material(scene, name, color, texture), xf, std::move(anim));
    }
    if (scene.objects.empty())
        node.fail("objects", "at least one object (or \"builtin\": " + fmt::format("{}", fmt::join(builtin_scene_names(), ", ")) + ")",
                  "none", "the scene is empty");
    return scene;
}

namespace {
std::string lower_extension(const std::filesystem::path& path) {
    std::string ext = path.extension().string();
    std::transform(ext.begin(), ext.end(), ext.begin(), [](unsigned char c) { return char(std::tolower(c)); });
    return ext;
}
}  // namespace

void validate_mesh(const Mesh& m, const std::string& file, const std::string& label) {
    for (std::size_t v = 0; v < m.positions.size(); ++v)
        if (!m.positions[v].allFinite())
            throw_user_error(file, fmt::format("mesh: {} vertex {}", label, v), "finite coordinates",
                             fmt::format("({}, {}, {})", m.positions[v].x(), m.positions[v].y(), m.positions[v].z()),
                             "mesh does not load: a vertex position is not finite");
    if (m.indices.size() % 3 != 0)
        throw_user_error(file, fmt::format("mesh: {} indices", label), "a multiple of 3 (triangles)",
                         std::to_string(m.indices.size()), "mesh does not load: incomplete triangle");
    for (std::size_t i = 0; i < m.indices.size(); ++i)
        if (m.indices[i] >= m.positions.size())
            throw_user_error(file, fmt::format("mesh: {} index {} (triangle {})", label, i, i / 3),
                             fmt::format("vertex indices 0..{}", m.positions.size() ? m.positions.size() - 1 : 0),
                             std::to_string(m.indices[i]), "mesh does not load: an index refers to a vertex that does not exist");
}

void translate_scene(Scene& scene, const Vec3& offset) {
    const Mat4 t = translation(offset);
    for (Object& o : scene.objects) o.transform = t * o.transform;
}

SceneFitResult fit_scene_to_volume(Scene& scene, const Vec3& center, double radius, double fill) {
    CD_ASSERT(radius > 0 && fill > 0, "fit_scene_to_volume: radius {} fill {}", radius, fill);
    const WorldScene w = flatten(scene, 0.0);
    SceneFitResult r;
    if (w.positions.empty()) return r;
    r.model_center = 0.5 * (w.bounds_min + w.bounds_max);
    r.model_radius = 0.5 * (w.bounds_max - w.bounds_min).norm();
    r.scale = r.model_radius > 0 ? fill * radius / r.model_radius : 1.0;
    const Mat4 fit = translation(center) * scaling(Vec3::Constant(r.scale)) * translation(-r.model_center);
    for (Object& o : scene.objects) o.transform = fit * o.transform;
    return r;
}

Scene load_mesh(const std::filesystem::path& path) {
    const std::string ext = lower_extension(path);
    if (ext == ".obj") return load_obj(path);
    if (ext == ".gltf" || ext == ".glb") return load_gltf(path);
    throw_user_error(path.string(), "mesh", "a mesh file: .obj, .gltf or .glb", ext.empty() ? "no extension" : ext,
                     "unsupported mesh format");
}

bool is_model_file(const std::filesystem::path& path) {
    const std::string ext = lower_extension(path);
    return ext == ".obj" || ext == ".gltf" || ext == ".glb";
}

Scene load_scene(const std::filesystem::path& path) {
    if (is_model_file(path)) return load_mesh(path);
    const Config config = Config::load(path);
    Scene s = parse_scene(config.root());
    config.require_all_keys_known();
    return s;
}

std::vector<std::string> builtin_scene_names() { return {"depths", "checker_room"}; }

Scene builtin_scene(const std::string& name, double e) {
    Scene s;
    s.name = name;
    s.background = Vec3(0.02, 0.02, 0.03);
    if (name == "depths") {
        // A checkered floor and back wall, textured boxes and spheres at several depths.
        const int floor_tex = add_checker(s, 8, {0.85, 0.85, 0.8}, {0.2, 0.25, 0.3});
        const int wall_tex = add_checker(s, 16, {0.9, 0.75, 0.5}, {0.35, 0.2, 0.15});
        const int box_tex = add_checker(s, 4, {0.95, 0.95, 0.95}, {0.8, 0.1, 0.1});
        const int ball_tex = add_checker(s, 8, {0.95, 0.95, 0.3}, {0.1, 0.3, 0.8});
        const int floor = add_material(s, "floor", {1, 1, 1}, floor_tex);
        const int wall = add_material(s, "wall", {1, 1, 1}, wall_tex);
        const int box = add_material(s, "box", {1, 1, 1}, box_tex);
        const int ball = add_material(s, "ball", {1, 1, 1}, ball_tex);
        const int plain = add_material(s, "green", {0.2, 0.7, 0.3}, -1);
        add_object(s, "floor", make_quad(4 * e, 4 * e, 2), floor,
                   translation({0, -e, 0}) * rotation_xyz_deg({-90, 0, 0}));
        add_object(s, "back wall", make_quad(4 * e, 2 * e, 2), wall, translation({0, 0, -2 * e}));
        const double sz = 0.35 * e;
        add_object(s, "near box", make_box({sz, sz, sz}), box,
                   translation({-0.45 * e, -0.6 * e, 0.45 * e}) * rotation_xyz_deg({0, 30, 0}));
        add_object(s, "mid box", make_box({sz, 1.6 * sz, sz}), box,
                   translation({0.5 * e, -0.5 * e, -0.3 * e}) * rotation_xyz_deg({0, -20, 0}));
        add_object(s, "far ball", make_sphere(0.3 * e, 48, 24, 2), ball, translation({-0.3 * e, 0.1 * e, -1.2 * e}));
        add_object(s, "near ball", make_sphere(0.18 * e, 32, 16, 1), ball, translation({0.15 * e, 0.2 * e, 0.3 * e}),
                   {{0, {0, 0, 0}, {0, 0, 0}}, {4, {0, 0, 0}, {0, 360, 0}}});
        add_object(s, "post", make_box({0.08 * e, 1.2 * e, 0.08 * e}), plain, translation({0.0, -0.4 * e, -0.7 * e}));
    } else if (name == "checker_room") {
        const int wall_tex = add_checker(s, 12, {0.9, 0.9, 0.9}, {0.25, 0.25, 0.3});
        const int room = add_material(s, "room", {1, 1, 1}, wall_tex);
        const int red = add_material(s, "red", {0.8, 0.15, 0.1}, -1);
        const int blue = add_material(s, "blue", {0.15, 0.3, 0.85}, -1);
        add_object(s, "room", make_box({4 * e, 2.4 * e, 4 * e}, true, 1), room, translation({0, 0.2 * e, 0}));
        add_object(s, "red box", make_box({0.4 * e, 0.4 * e, 0.4 * e}), red,
                   translation({-0.4 * e, -0.8 * e, -0.5 * e}) * rotation_xyz_deg({0, 25, 0}));
        add_object(s, "blue ball", make_sphere(0.25 * e, 40, 20), blue, translation({0.5 * e, -0.75 * e, 0.2 * e}));
    } else {
        throw_user_error("", "scene", fmt::format("{}", fmt::join(builtin_scene_names(), ", ")), name,
                         "unknown built-in scene");
    }
    return s;
}

Scene triangle_count_scene(std::size_t triangles, double e) {
    Scene s;
    s.name = fmt::format("{} triangles", triangles);
    const int tex = add_checker(s, 8, {0.9, 0.9, 0.9}, {0.2, 0.3, 0.6});
    const int mat = add_material(s, "spheres", {1, 1, 1}, tex);
    // A g x g x g grid of spheres, each with 2·seg·(seg/2 − 1) triangles.
    const int grid = 4;
    const double per_sphere = double(triangles) / (grid * grid * grid);
    const int seg = std::max(4, int(std::lround(std::sqrt(per_sphere))));
    const int rings = std::max(2, int(std::lround(per_sphere / (2.0 * seg))) + 1);
    const Mesh sphere = make_sphere(0.35 * e / grid * 2, seg, rings);
    for (int z = 0; z < grid; ++z)
        for (int y = 0; y < grid; ++y)
            for (int x = 0; x < grid; ++x) {
                const Vec3 c = Vec3(x + 0.5, y + 0.5, z + 0.5) / grid * 2 * e - Vec3::Constant(e);
                add_object(s, fmt::format("sphere{}{}{}", x, y, z), sphere, mat, translation(c));
            }
    return s;
}

}  // namespace compdisp::render
