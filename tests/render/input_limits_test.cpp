// Scene sizes from files (docs/hardening.md): vertex counts of procedural
// shapes and loaded meshes are checked against COMPDISP_MAX_MESH_VERTICES
// before the meshes are built, and head tracks go through the bounded reader.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <string>

#include "core/config.h"
#include "core/error.h"
#include "render/head_track.h"
#include "render/scene.h"

using namespace compdisp;

namespace {

std::string scene_error(const std::string& json) {
    try {
        const Config cfg = Config::parse(json, "scene.json");
        (void)render::parse_scene(cfg.root());
    } catch (const UserError& e) {
        return e.what();
    }
    return "no error";
}

}  // namespace

TEST(SceneLimits, ASphereOverTheVertexLimitIsRefusedBeforeItIsBuilt) {
    // 4097 x 4097 vertices: one over the default 16 Mi, which once took 1 GiB per object.
    const std::string e = scene_error(R"({"objects": [{"shape": "sphere", "segments": 4096, "rings": 4096}]})");
    EXPECT_NE(e.find("scene.json: /objects/0: scene vertices: size over the limit"), std::string::npos) << e;
    EXPECT_NE(e.find("found: 16785409 vertices"), std::string::npos) << e;
}

TEST(SceneLimits, VerticesAreCountedOverTheWholeScene) {
    ::setenv("COMPDISP_MAX_MESH_VERTICES", "2000", 1);
    const std::string sphere = R"({"shape": "sphere", "segments": 31, "rings": 31})";  // 1024 vertices
    const std::string one = scene_error(R"({"objects": [)" + sphere + "]}");
    const std::string two = scene_error(R"({"objects": [)" + sphere + ", " + sphere + "]}");
    ::unsetenv("COMPDISP_MAX_MESH_VERTICES");
    EXPECT_EQ(one, "no error");
    EXPECT_NE(two.find("/objects/1: scene vertices: size over the limit"), std::string::npos) << two;
    EXPECT_NE(two.find("found: 2048 vertices"), std::string::npos) << two;
}

TEST(SceneLimits, ObjMeshesOverTheVertexLimitAreRefused) {
    const auto dir = std::filesystem::temp_directory_path() / ("compdisp_obj_limit_" + std::to_string(::getpid()));
    std::filesystem::create_directories(dir);
    std::ofstream(dir / "two.obj") << "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\nf 1 3 2\n";
    ::setenv("COMPDISP_MAX_MESH_VERTICES", "5", 1);
    std::string e = "no error";
    try {
        (void)render::load_mesh(dir / "two.obj");
    } catch (const UserError& u) {
        e = u.what();
    }
    ::unsetenv("COMPDISP_MAX_MESH_VERTICES");
    std::filesystem::remove_all(dir);
    EXPECT_NE(e.find("two.obj: mesh vertices (face corners): size over the limit"), std::string::npos) << e;
}
