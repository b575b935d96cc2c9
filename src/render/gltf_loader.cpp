#include "render/gltf_loader.h"

#include <algorithm>
#include <functional>

#include <assimp/Importer.hpp>
#include <assimp/material.h>
#include <assimp/postprocess.h>
#include <assimp/scene.h>
#include <fmt/format.h>

#include "core/error.h"
#include "core/image_io.h"
#include "core/limits.h"

namespace compdisp::render {

namespace {

constexpr const char* kGltfRule = "a glTF 2.0 file (.gltf or .glb) with at least one triangle mesh";

std::string one_line(std::string s) {
    for (auto& c : s)
        if (c == '\n' || c == '\r') c = ' ';
    while (!s.empty() && s.back() == ' ') s.pop_back();
    return s;
}

// 8-bit RGBA rows from the top of the image, into a Texture (row 0 = v = 0 = the bottom row).
Texture texture_from_rgba_top_down(std::string name, int width, int height, const std::vector<std::uint8_t>& rgba) {
    Texture t;
    t.name = std::move(name);
    t.width = width;
    t.height = height;
    t.srgb8.resize(rgba.size());
    const std::size_t row = static_cast<std::size_t>(width) * 4;
    for (int y = 0; y < height; ++y)
        std::copy_n(&rgba[static_cast<std::size_t>(height - 1 - y) * row], row, &t.srgb8[static_cast<std::size_t>(y) * row]);
    return t;
}

// Decodes an image file held in memory to 8-bit RGBA. Returns the reason on failure.
std::string decode_image(const std::string& name, const std::string& bytes, Texture& out) {
    CodeImage codes(1, 1, 1, 8);
    try {
        codes = decode_image_bytes(bytes, name);
    } catch (const UserError& e) {
        return e.what();
    }
    // PNG, JPEG are display-encoded (sRGB); glTF base-colour images are PNG or
    // JPEG by the specification.
    const int w = codes.width(), h = codes.height(), nc = codes.channels();
    std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4, 255);
    for (std::size_t i = 0; i < std::size_t(w) * h; ++i)
        for (int c = 0; c < 3; ++c) rgba[i * 4 + c] = std::uint8_t(codes.data()[i * nc + std::size_t(nc >= 3 ? c : 0)]);
    out = texture_from_rgba_top_down(name, w, h, rgba);
    return {};
}

Texture load_texture(const aiScene& scene, const std::string& uri, const std::filesystem::path& gltf,
                     const std::string& field) {
    Texture t;
    std::string why;
    if (const aiTexture* embedded = scene.GetEmbeddedTexture(uri.c_str())) {
        if (embedded->mHeight == 0) {
            // A compressed image (PNG/JPEG bytes), mWidth bytes long.
            const std::string bytes(reinterpret_cast<const char*>(embedded->pcData), embedded->mWidth);
            const std::string hint = embedded->achFormatHint[0] ? embedded->achFormatHint : "png";
            why = decode_image("embedded." + hint, bytes, t);
            t.name = fmt::format("{} (embedded)", uri);
        } else {
            const int w = int(embedded->mWidth), h = int(embedded->mHeight);
            std::vector<std::uint8_t> rgba(static_cast<std::size_t>(w) * h * 4);
            for (std::size_t i = 0; i < std::size_t(w) * h; ++i) {
                const aiTexel& p = embedded->pcData[i];
                rgba[i * 4 + 0] = p.r;
                rgba[i * 4 + 1] = p.g;
                rgba[i * 4 + 2] = p.b;
                rgba[i * 4 + 3] = p.a;
            }
            t = texture_from_rgba_top_down(uri + " (embedded)", w, h, rgba);
        }
        if (!why.empty())
            throw_user_error(gltf.string(), field, "a PNG or JPEG image", uri, "embedded texture does not decode: " + why);
        return t;
    }
    const std::filesystem::path file = gltf.parent_path() / uri;
    if (!std::filesystem::is_regular_file(file))
        throw_user_error(gltf.string(), field, "an image file beside the glTF file", file.string(),
                         "texture does not load: no such file");
    why = decode_image(file.string(), read_text_file(file), t);
    if (!why.empty())
        throw_user_error(gltf.string(), field, "a readable image (PNG, JPEG)", file.string(), "texture does not load: " + why);
    t.name = file.filename().string();
    return t;
}

Mat4 to_mat4(const aiMatrix4x4& m) {
    Mat4 r;
    r << m.a1, m.a2, m.a3, m.a4, m.b1, m.b2, m.b3, m.b4, m.c1, m.c2, m.c3, m.c4, m.d1, m.d2, m.d3, m.d4;
    return r;
}

}  // namespace

Scene load_gltf(const std::filesystem::path& path) {
    const std::string file = path.string();
    if (!std::filesystem::is_regular_file(path))
        throw_user_error(file, "mesh", kGltfRule, "", "mesh does not load: no such file");
    Assimp::Importer importer;
    // Triangles only (points and lines are dropped), normals where the file has
    // none; no UV flip: Assimp already turns glTF's top-left UV origin into
    // OpenGL's bottom-left one, which is what Texture uses.
    const aiScene* ai = importer.ReadFile(file, aiProcess_Triangulate | aiProcess_GenSmoothNormals |
                                                    aiProcess_SortByPType | aiProcess_ValidateDataStructure);
    if (!ai || (ai->mFlags & AI_SCENE_FLAGS_INCOMPLETE) || !ai->mRootNode)
        throw_user_error(file, "mesh", kGltfRule, "", "mesh does not load: " + one_line(importer.GetErrorString()));

    Scene scene;
    scene.name = path.filename().string();
    for (unsigned i = 0; i < ai->mNumMaterials; ++i) {
        const aiMaterial& am = *ai->mMaterials[i];
        Material m;
        m.name = am.GetName().length ? am.GetName().C_Str() : fmt::format("material{}", i);
        aiColor4D color(1, 1, 1, 1);
        if (am.Get(AI_MATKEY_BASE_COLOR, color) != AI_SUCCESS) {
            aiColor3D diffuse(1, 1, 1);
            if (am.Get(AI_MATKEY_COLOR_DIFFUSE, diffuse) == AI_SUCCESS) color = aiColor4D(diffuse.r, diffuse.g, diffuse.b, 1);
        }
        m.base_color = Vec3(color.r, color.g, color.b);  // glTF factors are linear, as Material is
        aiString uri;
        if (am.GetTexture(aiTextureType_BASE_COLOR, 0, &uri) == AI_SUCCESS ||
            am.GetTexture(aiTextureType_DIFFUSE, 0, &uri) == AI_SUCCESS) {
            scene.textures.push_back(load_texture(*ai, uri.C_Str(), path, fmt::format("materials/{} ({})/baseColorTexture", i, m.name)));
            m.texture = int(scene.textures.size()) - 1;
        }
        scene.materials.push_back(m);
    }
    if (scene.materials.empty()) scene.materials.push_back({"default", Vec3(1, 1, 1), -1});

    // Meshes as Assimp gives them (one material each); -1 where a mesh has no triangles.
    std::vector<int> mesh_index(ai->mNumMeshes, -1);
    std::uint64_t vertices = 0;
    for (unsigned i = 0; i < ai->mNumMeshes; ++i) vertices += ai->mMeshes[i]->mNumVertices;
    require_within_limit(Limit::mesh_vertices, vertices, path.string(), "mesh vertices");
    for (unsigned i = 0; i < ai->mNumMeshes; ++i) {
        const aiMesh& am = *ai->mMeshes[i];
        if (!(am.mPrimitiveTypes & aiPrimitiveType_TRIANGLE)) continue;
        Mesh m;
        m.name = am.mName.length ? am.mName.C_Str() : fmt::format("mesh{}", i);
        m.positions.reserve(am.mNumVertices);
        for (unsigned v = 0; v < am.mNumVertices; ++v) {
            const aiVector3D& p = am.mVertices[v];
            m.positions.emplace_back(p.x, p.y, p.z);
            Vec3 n = am.mNormals ? Vec3(am.mNormals[v].x, am.mNormals[v].y, am.mNormals[v].z).normalized() : Vec3(0, 0, 1);
            m.normals.push_back(n.allFinite() ? n : Vec3(0, 0, 1));
            m.uvs.push_back(am.HasTextureCoords(0) ? Vec2(am.mTextureCoords[0][v].x, am.mTextureCoords[0][v].y) : Vec2(0, 0));
        }
        for (unsigned f = 0; f < am.mNumFaces; ++f) {
            const aiFace& face = am.mFaces[f];
            if (face.mNumIndices != 3) continue;
            m.indices.insert(m.indices.end(), {face.mIndices[0], face.mIndices[1], face.mIndices[2]});
        }
        if (m.indices.empty()) continue;
        validate_mesh(m, file, fmt::format("meshes/{} ({})", i, m.name));
        scene.meshes.push_back(std::move(m));
        mesh_index[i] = int(scene.meshes.size()) - 1;
    }

    // One object per mesh reference in the node tree, at the node's world transform.
    std::function<void(const aiNode&, const Mat4&)> visit = [&](const aiNode& node, const Mat4& parent) {
        const Mat4 world = parent * to_mat4(node.mTransformation);
        for (unsigned k = 0; k < node.mNumMeshes; ++k) {
            const unsigned mi = node.mMeshes[k];
            if (mi >= ai->mNumMeshes || mesh_index[mi] < 0) continue;
            const unsigned mat = ai->mMeshes[mi]->mMaterialIndex;
            const std::string name = node.mName.length ? node.mName.C_Str() : fmt::format("node{}", scene.objects.size());
            scene.objects.push_back({name, mesh_index[mi], mat < scene.materials.size() ? int(mat) : 0, world, {}});
        }
        for (unsigned c = 0; c < node.mNumChildren; ++c) visit(*node.mChildren[c], world);
    };
    visit(*ai->mRootNode, Mat4::Identity());
    if (scene.objects.empty())
        throw_user_error(file, "mesh", kGltfRule, "", "mesh does not load: no triangle mesh in the scene's nodes");
    return scene;
}

}  // namespace compdisp::render
