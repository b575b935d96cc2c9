// Mesh validation (non-finite positions, indices past the vertices) and fitting
// a user's model into a display's working volume. CPU only.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>

#include "core/error.h"
#include "render/scene.h"
#include "tests/core/test_util.h"

using namespace compdisp;
using namespace compdisp::render;
namespace fs = std::filesystem;

using compdisp::test_util::expect_user_error;

TEST(MeshValidation, RefusesNonFinitePositionsAndBadIndices) {
    Mesh m = make_quad(1, 1);
    EXPECT_NO_THROW(validate_mesh(m, "q.gltf", "meshes/0 (quad)"));
    Mesh nan = m;
    nan.positions[2].y() = std::numeric_limits<double>::quiet_NaN();
    UserError e = expect_user_error([&] { validate_mesh(nan, "q.gltf", "meshes/0 (quad)"); });
    EXPECT_EQ(e.where().file, "q.gltf");
    EXPECT_EQ(e.where().field, "mesh: meshes/0 (quad) vertex 2");
    EXPECT_EQ(e.where().allowed, "finite coordinates");
    EXPECT_NE(e.where().found.find("nan"), std::string::npos) << e.where().found;
    Mesh bad = m;
    bad.indices[4] = 9;
    e = expect_user_error([&] { validate_mesh(bad, "q.gltf", "meshes/0 (quad)"); });
    EXPECT_EQ(e.where().field, "mesh: meshes/0 (quad) index 4 (triangle 1)");
    EXPECT_EQ(e.where().allowed, "vertex indices 0..3");
    EXPECT_EQ(e.where().found, "9");
    bad = m;
    bad.indices.pop_back();
    EXPECT_EQ(expect_user_error([&] { validate_mesh(bad, "q.gltf", "m"); }).where().allowed, "a multiple of 3 (triangles)");
}

TEST(MeshValidation, ObjWithAnInfiniteVertexOrAMissingVertexIsRefused) {
    const fs::path dir = test_util::fresh_temp_dir();
    test_util::write_bytes(dir / "inf.obj", "v 0 0 0\nv 1 0 0\nv 0 1e999 0\nf 1 2 3\n");
    UserError e = expect_user_error([&] { load_scene(dir / "inf.obj"); });
    EXPECT_EQ(e.where().file, (dir / "inf.obj").string());
    EXPECT_NE(e.where().field.find("vertex 3"), std::string::npos) << e.what();
    EXPECT_EQ(e.where().allowed, "finite coordinates");
    EXPECT_EQ(e.where().found, "y = inf");
    test_util::write_bytes(dir / "index.obj", "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n");
    e = expect_user_error([&] { load_scene(dir / "index.obj"); });
    EXPECT_EQ(e.where().allowed, "vertex indices 1..3");
    EXPECT_EQ(e.where().found, "7");
}

TEST(SceneFit, ScalesAndCentresTheModelsBoundsIntoTheVolume) {
    // A 2 m box at (10, 0, 0) with a second object beside it.
    Scene s;
    s.materials.push_back({"m", Vec3(1, 1, 1), -1});
    s.meshes.push_back(make_box(Vec3(2, 2, 2)));
    Object a{"a", 0, 0, Mat4::Identity(), {}};
    a.transform.block<3, 1>(0, 3) = Vec3(10, 0, 0);
    Object b = a;
    b.transform.block<3, 1>(0, 3) = Vec3(14, 0, 0);
    s.objects = {a, b};
    const Vec3 center(0.1, -0.2, 0.5);
    const SceneFitResult r = fit_scene_to_volume(s, center, 0.5);
    // Bounds [9, 15] x [-1, 1] x [-1, 1]: centre (12, 0, 0), half-diagonal sqrt(9 + 1 + 1).
    EXPECT_NEAR(r.model_center.x(), 12, 1e-12);
    EXPECT_NEAR(r.model_radius, std::sqrt(11.0), 1e-12);
    EXPECT_NEAR(r.scale, 0.8 * 0.5 / std::sqrt(11.0), 1e-12);
    const WorldScene w = flatten(s);
    const Vec3 mid = 0.5 * (w.bounds_min + w.bounds_max);
    EXPECT_NEAR((mid - center).norm(), 0, 1e-12);
    EXPECT_NEAR(0.5 * (w.bounds_max - w.bounds_min).norm(), 0.8 * 0.5, 1e-12);
    // A point model is only moved.
    Scene p;
    p.materials = s.materials;
    Mesh dot;
    dot.positions = {Vec3(3, 3, 3), Vec3(3, 3, 3), Vec3(3, 3, 3)};
    dot.normals.assign(3, Vec3(0, 0, 1));
    dot.uvs.assign(3, Vec2(0, 0));
    dot.indices = {0, 1, 2};
    p.meshes = {dot};
    p.objects = {{"dot", 0, 0, Mat4::Identity(), {}}};
    EXPECT_EQ(fit_scene_to_volume(p, center, 0.5).scale, 1.0);
    EXPECT_NEAR((flatten(p).positions[0] - center).norm(), 0, 1e-12);
    EXPECT_TRUE(is_model_file("a/B.OBJ"));
    EXPECT_TRUE(is_model_file("x.glb"));
    EXPECT_FALSE(is_model_file("scene.json"));
}
