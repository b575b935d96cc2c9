// Scenes: triangle meshes with per-vertex normals and texture coordinates,
// simple materials (a base colour times an optional sRGB texture, Lambert
// shading under one directional light plus ambient), objects that place a mesh
// with a transform and an optional animation path. The GPU renderer and the CPU
// ray caster both consume the same flattened, world-space form (`WorldScene`)
// and the same shading rule (`shade`), so their images are comparable.
#pragma once

#include <array>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "render/camera.h"

namespace compdisp {
class ConfigNode;
}

namespace compdisp::render {

struct Texture {
    std::string name;
    int width = 0, height = 0;
    std::vector<std::uint8_t> srgb8;  // RGBA, row 0 = v = 0 (OpenGL's first row), sRGB-encoded
};

struct Material {
    std::string name;
    Vec3 base_color{1, 1, 1};  // linear RGB, multiplies the texture
    int texture = -1;          // index into Scene::textures, -1 for none
};

struct Mesh {
    std::string name;
    std::vector<Vec3> positions, normals;
    std::vector<Vec2> uvs;
    std::vector<std::uint32_t> indices;  // triangles
    std::size_t triangle_count() const { return indices.size() / 3; }
};

// A keyframe of an object's animation path: at time t (s) the object's
// transform is base · T(translate) · R(rotate_deg, XYZ order); linear in between.
struct Keyframe {
    double t = 0;
    Vec3 translate{0, 0, 0};
    Vec3 rotate_deg{0, 0, 0};
};

struct Object {
    std::string name;
    int mesh = 0, material = 0;
    Mat4 transform = Mat4::Identity();
    std::vector<Keyframe> animation;  // empty: static
    Mat4 transform_at(double t) const;
};

struct Light {
    Vec3 direction{0.3, 0.8, 0.5};  // towards the light (normalised on use)
    double ambient = 0.35;          // fraction of the base colour lit without the light
    double intensity = 1.0;
};

struct Scene {
    std::string name;
    std::vector<Mesh> meshes;
    std::vector<Material> materials;
    std::vector<Texture> textures;
    std::vector<Object> objects;
    Light light;
    Vec3 background{0, 0, 0};  // linear RGB where no surface is hit
    std::size_t triangle_count() const;
};

// Every triangle in world space at one time, grouped by material.
struct WorldScene {
    std::vector<Vec3> positions, normals;  // per vertex
    std::vector<Vec2> uvs;
    std::vector<std::uint32_t> indices;    // triangles, sorted by material
    struct Group {
        int material = 0;
        std::size_t first_index = 0, index_count = 0;
    };
    std::vector<Group> groups;
    std::vector<Material> materials;
    const std::vector<Texture>* textures = nullptr;
    Light light;
    Vec3 background{0, 0, 0};
    std::size_t triangle_count() const { return indices.size() / 3; }
    Vec3 bounds_min{0, 0, 0}, bounds_max{0, 0, 0};
};
WorldScene flatten(const Scene& scene, double time = 0);

// The shading rule both renderers use (the GLSL twin is in scene_renderer.cpp):
// colour = albedo · (ambient + (1 − ambient) · intensity · max(0, n·l)), in linear RGB.
Vec3 shade(const Vec3& albedo, const Vec3& unit_normal, const Light& light);

// Bilinear texture lookup as OpenGL does it (GL_LINEAR, GL_REPEAT, texel centres
// at (i + ½)/size, sRGB decoded before filtering); linear RGB.
Vec3 sample_texture(const Texture& tex, const Vec2& uv);

// Meshes: an axis-aligned box (outward normals, or inward for a room), a UV
// sphere, a quad in the xy plane facing +z. uv_repeat scales texture coordinates.
Mesh make_box(const Vec3& size, bool inward = false, double uv_repeat = 1);
Mesh make_sphere(double radius, int segments, int rings, double uv_repeat = 1);
Mesh make_quad(double width, double height, double uv_repeat = 1);
// A checkerboard texture of squares x squares cells (sRGB colours), size px.
Texture make_checker_texture(int size, int squares, const Vec3& srgb_a, const Vec3& srgb_b, std::string name);

// An OBJ file (with its MTL materials and map_Kd textures) as a scene of one
// object per shape. Throws UserError naming the file when it does not load.
Scene load_obj(const std::filesystem::path& path);

// Refuses a mesh whose vertex positions are not all finite or whose indices
// point past its vertices: UserError naming `file`, `label` and the vertex /
// index and its value (the loaders call it on every mesh they read).
void validate_mesh(const Mesh& mesh, const std::string& file, const std::string& label);

// Fits a user's model into a display's working volume (a sphere): a uniform
// scale and a shift so that the bounding sphere of the model's world-space
// bounding box at t = 0 (centre: the box's centre, radius: half its diagonal)
// becomes the sphere of radius fill * radius around `center`. It multiplies
// every object's transform from the left, so animations keep their shape
// (translations scale with the model). A model of zero size is only moved.
constexpr double kSceneFill = 0.8;
// Moves every object by `offset` (its transform multiplied from the left, as
// fit_scene_to_volume does): a built-in scene placed at a display's centre.
void translate_scene(Scene& scene, const Vec3& offset);
struct SceneFitResult {
    double scale = 1.0;           // applied uniform scale
    Vec3 model_center{0, 0, 0};   // the bounds' centre before fitting
    double model_radius = 0;      // half the bounds' diagonal before fitting
};
SceneFitResult fit_scene_to_volume(Scene& scene, const Vec3& center, double radius, double fill = kSceneFill);

// A mesh file as a scene: OBJ (tinyobjloader) or glTF 2.0 .gltf/.glb (Assimp,
// render/gltf_loader.h), chosen by the extension; another extension is a UserError.
Scene load_mesh(const std::filesystem::path& path);

// True for a model file (.obj, .gltf, .glb, any case): what load_mesh reads.
bool is_model_file(const std::filesystem::path& path);

// A scene description (JSON, see docs/render.md), an OBJ or a glTF file.
Scene load_scene(const std::filesystem::path& path);
// A scene from a JSON object (the "scene" of a display description, say).
Scene parse_scene(const ConfigNode& node);

// Built-in procedural scenes: "depths" (textured boxes and spheres at several
// depths in front of a checkered back wall and floor) and "checker_room" (a
// checkerboard room around the origin with a few objects). `extent` is the
// half-size of the region they fill (world units).
Scene builtin_scene(const std::string& name, double extent = 0.5);
std::vector<std::string> builtin_scene_names();
// A scene of about `triangles` triangles (spheres on a grid), for benchmarks.
Scene triangle_count_scene(std::size_t triangles, double extent = 0.5);

}  // namespace compdisp::render
