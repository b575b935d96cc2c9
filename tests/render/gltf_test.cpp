// glTF scenes through Assimp: a small asset written here (a textured quad and
// a plain one under a transformed parent node; the image as a data URI, as a
// file beside the .gltf, or inside a .glb), checked for geometry, texture
// orientation, material and node transforms, and rendered by the rasterizer
// and the ray caster.
#include <gtest/gtest.h>

#include <cmath>
#include <unistd.h>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <fmt/format.h>

#include "core/color.h"
#include "core/error.h"
#include "core/image_io.h"
#include "perception/metrics.h"
#include "render/framebuffer.h"
#include "render/gltf_loader.h"
#include "render/raycaster.h"
#include "render/scene_renderer.h"
#include "render/shader.h"
#include "tests/render/render_test_util.h"

using namespace compdisp;
using namespace compdisp::render;
namespace fs = std::filesystem;

namespace {

std::string base64(const std::string& bytes) {
    static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    std::string out;
    std::size_t i = 0;
    for (; i + 2 < bytes.size(); i += 3) {
        const unsigned v = unsigned(std::uint8_t(bytes[i])) << 16 | unsigned(std::uint8_t(bytes[i + 1])) << 8 |
                           unsigned(std::uint8_t(bytes[i + 2]));
        for (int k = 3; k >= 0; --k) out += table[(v >> (6 * k)) & 63];
    }
    if (i + 1 == bytes.size()) {
        const unsigned v = unsigned(std::uint8_t(bytes[i])) << 16;
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += "==";
    } else if (i + 2 == bytes.size()) {
        const unsigned v = unsigned(std::uint8_t(bytes[i])) << 16 | unsigned(std::uint8_t(bytes[i + 1])) << 8;
        out += table[(v >> 18) & 63];
        out += table[(v >> 12) & 63];
        out += table[(v >> 6) & 63];
        out += '=';
    }
    return out;
}

// The 4 x 2 base-colour image, top row first: red green blue white / black yellow cyan magenta.
const int kTexel[2][4][3] = {{{255, 0, 0}, {0, 255, 0}, {0, 0, 255}, {255, 255, 255}},
                             {{0, 0, 0}, {255, 255, 0}, {0, 255, 255}, {255, 0, 255}}};

std::string texture_png() {
    CodeImage img(4, 2, 3, 8);
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x)
            for (int c = 0; c < 3; ++c) img.at(x, y, c) = std::uint16_t(kTexel[y][x][c]);
    return encode_png_bytes(img);
}

template <class T>
void append(std::string& buf, const std::vector<T>& v) {
    buf.append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}

// The quad's vertex data: positions, normals, uvs (glTF's top-left origin), indices.
std::string geometry_buffer() {
    std::string b;
    append(b, std::vector<float>{-0.5f, -0.5f, 0, 0.5f, -0.5f, 0, 0.5f, 0.5f, 0, -0.5f, 0.5f, 0});
    append(b, std::vector<float>{0, 0, 1, 0, 0, 1, 0, 0, 1, 0, 0, 1});
    append(b, std::vector<float>{0, 1, 1, 1, 1, 0, 0, 0});
    append(b, std::vector<std::uint16_t>{0, 1, 2, 0, 2, 3});
    return b;  // 140 bytes
}

enum class ImageIn { data_uri, file, glb };

const double kParentT[3] = {0.1, 0.2, -1.0};
const double kChildDeg = 30;  // about +y
const double kChildScale[3] = {2, 1, 1};

std::string gltf_json(ImageIn mode, const std::string& buffer_uri, std::size_t image_offset, std::size_t image_size) {
    const double half = kChildDeg * std::numbers::pi / 360;
    std::string image = mode == ImageIn::data_uri ? fmt::format(R"({{"uri": "data:image/png;base64,{}"}})", base64(texture_png()))
                        : mode == ImageIn::file   ? std::string(R"({"uri": "checker 4x2.png"})")
                                                  : std::string(R"({"bufferView": 4, "mimeType": "image/png"})");
    std::string image_view = mode == ImageIn::glb ? fmt::format(R"(, {{"buffer": 0, "byteOffset": {}, "byteLength": {}}})",
                                                                image_offset, image_size)
                                                  : "";
    std::string buffer = buffer_uri.empty() ? fmt::format(R"({{"byteLength": {}}})", image_offset + image_size)
                                            : fmt::format(R"({{"byteLength": 140, "uri": "{}"}})", buffer_uri);
    return fmt::format(R"({{
  "asset": {{"version": "2.0", "generator": "compdisp gltf_test"}},
  "scene": 0,
  "scenes": [{{"nodes": [0]}}],
  "nodes": [
    {{"name": "parent", "translation": [{}, {}, {}], "children": [1, 2]}},
    {{"name": "textured", "rotation": [0, {}, 0, {}], "scale": [{}, {}, {}], "mesh": 0}},
    {{"name": "plain", "translation": [0, -0.8, 0], "mesh": 1}}
  ],
  "meshes": [
    {{"name": "quad", "primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1, "TEXCOORD_0": 2}}, "indices": 3, "material": 0}}]}},
    {{"name": "plain quad", "primitives": [{{"attributes": {{"POSITION": 0, "NORMAL": 1}}, "indices": 3, "material": 1}}]}}
  ],
  "materials": [
    {{"name": "checker", "pbrMetallicRoughness": {{"baseColorFactor": [0.5, 1, 1, 1], "baseColorTexture": {{"index": 0}}}}}},
    {{"name": "blue", "pbrMetallicRoughness": {{"baseColorFactor": [0.2, 0.6, 0.9, 1]}}}}
  ],
  "textures": [{{"source": 0, "sampler": 0}}],
  "samplers": [{{"magFilter": 9729, "minFilter": 9729}}],
  "images": [{}],
  "accessors": [
    {{"bufferView": 0, "componentType": 5126, "count": 4, "type": "VEC3", "min": [-0.5, -0.5, 0], "max": [0.5, 0.5, 0]}},
    {{"bufferView": 1, "componentType": 5126, "count": 4, "type": "VEC3"}},
    {{"bufferView": 2, "componentType": 5126, "count": 4, "type": "VEC2"}},
    {{"bufferView": 3, "componentType": 5123, "count": 6, "type": "SCALAR"}}
  ],
  "bufferViews": [
    {{"buffer": 0, "byteOffset": 0, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 48, "byteLength": 48}},
    {{"buffer": 0, "byteOffset": 96, "byteLength": 32}},
    {{"buffer": 0, "byteOffset": 128, "byteLength": 12, "target": 34963}}{}
  ],
  "buffers": [{}]
}})",
                       kParentT[0], kParentT[1], kParentT[2], std::sin(half), std::cos(half), kChildScale[0],
                       kChildScale[1], kChildScale[2], image, image_view, buffer);
}

fs::path scratch(const std::string& name) {
    const fs::path dir = fs::temp_directory_path() / ("compdisp_gltf_test_" + std::to_string(::getpid())) / name;
    fs::create_directories(dir);
    return dir;
}

void write_bytes(const fs::path& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary).write(bytes.data(), std::streamsize(bytes.size()));
}

fs::path write_asset(ImageIn mode) {
    const fs::path dir = scratch(mode == ImageIn::data_uri ? "embedded" : mode == ImageIn::file ? "external" : "glb");
    const std::string geometry = geometry_buffer();
    if (mode == ImageIn::glb) {
        std::string bin = geometry;
        const std::size_t image_offset = bin.size();
        const std::string png = texture_png();
        bin += png;
        while (bin.size() % 4) bin += '\0';
        std::string json = gltf_json(mode, "", image_offset, png.size());
        while (json.size() % 4) json += ' ';
        std::string glb;
        auto u32 = [&](std::uint32_t v) { glb.append(reinterpret_cast<const char*>(&v), 4); };
        u32(0x46546C67);  // "glTF"
        u32(2);
        u32(std::uint32_t(12 + 8 + json.size() + 8 + bin.size()));
        u32(std::uint32_t(json.size()));
        u32(0x4E4F534A);  // "JSON"
        glb += json;
        u32(std::uint32_t(bin.size()));
        u32(0x004E4942);  // "BIN\0"
        glb += bin;
        write_bytes(dir / "quads.glb", glb);
        return dir / "quads.glb";
    }
    std::string buffer_uri = "data:application/octet-stream;base64," + base64(geometry);
    if (mode == ImageIn::file) {
        write_bytes(dir / "quads.bin", geometry);  // external buffer and external image
        write_bytes(dir / "checker 4x2.png", texture_png());
        buffer_uri = "quads.bin";
    }
    write_bytes(dir / "quads.gltf", gltf_json(mode, buffer_uri, 0, 0));
    return dir / "quads.gltf";
}

Mat4 expected_textured_transform() {
    Mat4 t = Mat4::Identity(), r = Mat4::Identity(), s = Mat4::Identity();
    t.block<3, 1>(0, 3) = Vec3(kParentT[0], kParentT[1], kParentT[2]);
    r.block<3, 3>(0, 0) = Eigen::AngleAxisd(kChildDeg * std::numbers::pi / 180, Vec3::UnitY()).toRotationMatrix();
    s.diagonal() << kChildScale[0], kChildScale[1], kChildScale[2], 1;
    return t * r * s;
}

void check_asset(const Scene& s) {
    ASSERT_EQ(s.objects.size(), 2u);
    const Object* textured = nullptr;
    const Object* plain = nullptr;
    for (const auto& o : s.objects) (o.name == "textured" ? textured : plain) = &o;
    ASSERT_TRUE(textured && plain);
    EXPECT_EQ(plain->name, "plain");
    // Node transforms: parent · child, glTF's T · R · S.
    EXPECT_LT((textured->transform - expected_textured_transform()).norm(), 1e-6);
    Mat4 plain_t = Mat4::Identity();
    plain_t.block<3, 1>(0, 3) = Vec3(kParentT[0], kParentT[1] - 0.8, kParentT[2]);
    EXPECT_LT((plain->transform - plain_t).norm(), 1e-6);
    // Geometry.
    const Mesh& m = s.meshes[textured->mesh];
    ASSERT_EQ(m.positions.size(), 4u);
    ASSERT_EQ(m.triangle_count(), 2u);
    EXPECT_LT((m.positions[0] - Vec3(-0.5, -0.5, 0)).norm(), 1e-7);
    EXPECT_LT((m.normals[2] - Vec3(0, 0, 1)).norm(), 1e-7);
    // UVs in OpenGL's bottom-left convention: glTF (0, 1) at the bottom-left corner becomes (0, 0).
    EXPECT_LT((m.uvs[0] - Vec2(0, 0)).norm(), 1e-7);
    EXPECT_LT((m.uvs[2] - Vec2(1, 1)).norm(), 1e-7);
    // Materials.
    const Material& tm = s.materials[textured->material];
    const Material& pm = s.materials[plain->material];
    EXPECT_LT((tm.base_color - Vec3(0.5, 1, 1)).norm(), 1e-6);
    EXPECT_LT((pm.base_color - Vec3(0.2, 0.6, 0.9)).norm(), 1e-6);
    EXPECT_EQ(pm.texture, -1);
    ASSERT_GE(tm.texture, 0);
    const Texture& tex = s.textures[tm.texture];
    ASSERT_EQ(tex.width, 4);
    ASSERT_EQ(tex.height, 2);
    // Texture row 0 is v = 0, the image's bottom row.
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x)
            for (int c = 0; c < 3; ++c)
                EXPECT_EQ(int(tex.srgb8[(std::size_t(1 - y) * 4 + std::size_t(x)) * 4 + std::size_t(c)]), kTexel[y][x][c])
                    << "texel " << x << ", " << y;
}

Image rasterize(const WorldScene& w, const Mat4& view_projection, int width, int height) {
    SceneRenderer renderer(w);
    ShaderProgram program("scene", {{ShaderStage::vertex, scene_vertex_glsl()}, {ShaderStage::fragment, scene_fragment_glsl()}});
    Framebuffer fb(width, height);
    fb.bind();
    fb.clear(float(w.background.x()), float(w.background.y()), float(w.background.z()));
    glEnable(GL_DEPTH_TEST);
    program.use();
    renderer.set_light_uniforms(program);
    const Eigen::Matrix4f vp = view_projection.cast<float>();
    glUniformMatrix4fv(program.uniform("u_view_projection"), 1, GL_FALSE, vp.data());
    renderer.draw(program);
    glDisable(GL_DEPTH_TEST);
    check_gl("gltf rasterize");
    return fb.read();
}

}  // namespace

TEST(Gltf, EmbeddedImageAndBufferAsDataUris) { check_asset(load_gltf(write_asset(ImageIn::data_uri))); }
TEST(Gltf, ExternalImageAndBufferFiles) { check_asset(load_gltf(write_asset(ImageIn::file))); }
TEST(Gltf, BinaryGlbWithTheImageInItsBuffer) { check_asset(load_scene(write_asset(ImageIn::glb))); }

// The texel the ray caster sees at a known world point, and the rasterizer
// against the ray caster over the whole view.
TEST(Gltf, RendersTheSameInTheRasterizerAndTheRayCaster) {
    Scene s = load_gltf(write_asset(ImageIn::data_uri));
    const WorldScene w = flatten(s);
    const RayCaster rc(w);
    const Mat4 m = expected_textured_transform();
    const Vec3 normal = (m.block<3, 3>(0, 0).inverse().transpose() * Vec3(0, 0, 1)).normalized();
    // The centre of each texel of the textured quad, seen along its normal.
    for (int y = 0; y < 2; ++y)
        for (int x = 0; x < 4; ++x) {
            const Vec3 local(-0.5 + (x + 0.5) / 4, 0.5 - (y + 0.5) / 2, 0);
            const Vec3 p = (m * local.homogeneous()).head<3>();
            const Vec3 seen = rc.trace(p + 2 * normal, -normal);
            Vec3 albedo;
            for (int c = 0; c < 3; ++c) albedo[c] = (c == 0 ? 0.5 : 1.0) * srgb_to_linear(float(kTexel[y][x][c]) / 255.0f);
            EXPECT_LT((seen - shade(albedo, normal, s.light)).norm(), 1e-5) << "texel " << x << ", " << y;
        }
    test_util::gl_context();
    PinholeCamera cam;
    cam.eye = Vec3(kParentT[0], kParentT[1] - 0.3, kParentT[2]) + 2.2 * normal;
    cam.target = Vec3(kParentT[0], kParentT[1] - 0.3, kParentT[2]);
    cam.width = 96;
    cam.height = 96;
    cam.fovy_radians = 0.9;
    const Image gl = rasterize(w, cam.projection() * cam.view(), cam.width, cam.height);
    const Image truth = rc.render_camera(cam);
    EXPECT_GT(psnr(truth, gl, 1.0), 30.0);
    // The plain quad is in view too.
    bool blue = false;
    for (int y = 0; y < truth.height(); ++y)
        for (int x = 0; x < truth.width(); ++x) blue |= truth.at(x, y, 2) > 0.3f && truth.at(x, y, 0) < 0.3f * truth.at(x, y, 2);
    EXPECT_TRUE(blue);
}

TEST(Gltf, AMeshThatDoesNotLoadIsAUserErrorNamingTheFile) {
    const fs::path dir = scratch("bad");
    auto expect_error = [](const fs::path& p, const std::string& part) {
        try {
            load_scene(p);
            ADD_FAILURE() << p << " loaded";
        } catch (const UserError& e) {
            EXPECT_EQ(e.where().file, p.string());
            EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
        }
    };
    expect_error(dir / "missing.gltf", "no such file");
    write_bytes(dir / "broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"meshes\": [");
    expect_error(dir / "broken.gltf", "mesh does not load");
    write_bytes(dir / "empty.gltf", R"({"asset": {"version": "2.0"}, "scenes": [{"nodes": []}], "scene": 0})");
    expect_error(dir / "empty.gltf", "mesh does not load");
    // An external image that is not there names the material's texture.
    const fs::path ext = write_asset(ImageIn::file);
    fs::remove(ext.parent_path() / "checker 4x2.png");
    expect_error(ext, "texture does not load");
    write_bytes(dir / "scene.ply", "ply\n");
    try {
        load_mesh(dir / "scene.ply");
        ADD_FAILURE() << "a .ply loaded as a mesh";
    } catch (const UserError& e) {
        EXPECT_NE(e.where().allowed.find(".gltf"), std::string::npos);
    }
}

// A scene JSON places a glTF file like an OBJ: "mesh" with translate/scale on top of the file's own nodes.
TEST(Gltf, SceneJsonPlacesAGltfMesh) {
    const fs::path asset = write_asset(ImageIn::data_uri);
    const fs::path json = asset.parent_path() / "scene.json";
    write_bytes(json, R"({"objects": [{"mesh": "quads.gltf", "translate": [0, 0, 0.5], "scale": 2}]})");
    const Scene s = load_scene(json);
    ASSERT_EQ(s.objects.size(), 2u);
    Mat4 placed = Mat4::Identity();
    placed.block<3, 1>(0, 3) = Vec3(0, 0, 0.5);
    placed.block<3, 3>(0, 0) *= 2;
    const Object& o = s.objects[0].name.find("textured") != std::string::npos ? s.objects[0] : s.objects[1];
    EXPECT_LT((o.transform - placed * expected_textured_transform()).norm(), 1e-6);
    EXPECT_GE(s.materials[o.material].texture, 0);
}
