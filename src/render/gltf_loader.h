// glTF 2.0 scenes (.gltf with external or data-URI buffers and images, and
// binary .glb) through Assimp: triangle meshes with normals and the first UV
// set, the base-colour factor and texture of each material (embedded or
// external image), and the node hierarchy's transforms (one Object per mesh
// instance, with its node's world transform).
#pragma once

#include <filesystem>

#include "render/scene.h"

namespace compdisp::render {

// Throws UserError naming the file (field "mesh") when Assimp cannot import it
// or it has no triangles, and naming the material when a texture does not load.
Scene load_gltf(const std::filesystem::path& path);

}  // namespace compdisp::render
