// The JSON scene format and the procedural shapes: known geometry, and errors that name the file,
// the place and the problem.
#include <prolit/core/error.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/scene_json.h>
#include <prolit/scenes/shapes.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <string>

namespace prolit {
namespace {

namespace fs = std::filesystem;

// This process's own scratch folder (tests run as parallel processes), removed at exit.
const fs::path& tempDir() {
  static const testing::TempDir dir("scene_json_test");
  return dir.path();
}

std::string writeTemp(const std::string& name, const std::string& text) {
  const fs::path p = tempDir() / name;
  std::ofstream(p) << text;
  return p.string();
}

std::string errorOf(const std::string& path) {
  try {
    loadScene(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(Shapes, LatheVolumeMatchesPappusForACylinder) {
  // Closed cylinder r = 0.05, h = 0.1 from a profile (0,0) (r,0) (r,h) (0,h); the inscribed
  // N-gon prism has volume N/2 sin(2pi/N) r^2 h.
  const int n = 64;
  const MeshData cyl = makeLathe({Vec2f(0, 0), Vec2f(0.05f, 0), Vec2f(0.05f, 0.1f), Vec2f(0, 0.1f)}, n);
  EXPECT_EQ(validateMesh(cyl).openEdges, 0u);
  const double expected = n / 2.0 * std::sin(2 * std::numbers::pi / n) * 0.05 * 0.05 * 0.1;
  EXPECT_NEAR(signedVolume(cyl), expected, 1e-9);
  // The reversed profile gives the same outward mesh.
  const MeshData rev = makeLathe({Vec2f(0, 0.1f), Vec2f(0.05f, 0.1f), Vec2f(0.05f, 0), Vec2f(0, 0)}, n);
  EXPECT_NEAR(signedVolume(rev), expected, 1e-9);
}

TEST(Shapes, BoxAndSphereAreClosedWithExactVolumes) {
  const MeshData box = makeBox(Vec3f(0.1f, 0.2f, 0.3f));
  EXPECT_EQ(validateMesh(box).openEdges, 0u);
  EXPECT_NEAR(signedVolume(box), 0.006, 1e-9);
  const MeshData sphere = makeSphere(0.1f, 64);
  EXPECT_EQ(validateMesh(sphere).openEdges, 0u);
  EXPECT_NEAR(signedVolume(sphere), 4.0 / 3.0 * std::numbers::pi * 1e-3, 2e-5);  // polyhedral: within 0.5%
}

TEST(SceneJson, DemoSceneLoadsWithItsCupTableAndLights) {
  const SceneDesc s = loadScene(std::string(PROLIT_SOURCE_DIR) + "/scenes/demo/wine_cup.json");
  ASSERT_GE(s.objects.size(), 3u);
  EXPECT_EQ(s.objects[0].className, "wine_cup");
  EXPECT_EQ(s.objects[0].instanceId, 1);
  EXPECT_EQ(s.materials[s.objects[0].material].type, MaterialType::Dielectric);
  ASSERT_EQ(s.lights.size(), 1u);
  EXPECT_EQ(s.lights[0].type, LightType::Spot);
  EXPECT_GT(s.environment.color.minCoeff(), 0.0f);  // the sky is the second light
  EXPECT_TRUE(s.rigWorldFromCamera.has_value());
  EXPECT_EQ(s.rig.rows * s.rig.cols, 25);
  EXPECT_EQ(sceneHash(s), sceneHash(loadScene(std::string(PROLIT_SOURCE_DIR) + "/scenes/demo/wine_cup.json")));
}

TEST(SceneJson, MalformedJsonErrorGivesFileAndLine) {
  const std::string p = writeTemp("malformed.json", "{\n  \"prolit_scene\": 1,\n  \"objects\": [ oops ]\n}\n");
  const std::string e = errorOf(p);
  EXPECT_NE(e.find(p), std::string::npos) << e;
  EXPECT_NE(e.find("line 3"), std::string::npos) << e;
}

TEST(SceneJson, UnknownKeyErrorNamesKeyAndPointer) {
  const std::string p = writeTemp(
      "unknown.json", R"({"prolit_scene": 1, "materials": {"g": {"type": "diffuse", "colour": 1}}, "objects": []})");
  const std::string e = errorOf(p);
  EXPECT_NE(e.find("/materials/g"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'colour'"), std::string::npos) << e;
}

TEST(SceneJson, SemanticErrorsNameThePlace) {
  const std::string p = writeTemp("badmat.json",
                                  R"({"prolit_scene": 1, "materials": {"g": {"type": "diffuse"}},
                                      "objects": [{"shape": {"type": "box", "size": [1,1,1]}, "material": "nope"}]})");
  EXPECT_NE(errorOf(p).find("/objects/0/material"), std::string::npos) << errorOf(p);
  const std::string q = writeTemp("nan.json", R"({"prolit_scene": 1, "materials": {"g": {"type": "diffuse"}},
      "objects": [{"shape": {"type": "box", "size": [1,1,1]}, "material": "g", "transform": {"scale": 0}}]})");
  EXPECT_NE(errorOf(q).find("scale"), std::string::npos) << errorOf(q);
  const std::string r = writeTemp("version.json", R"({"objects": []})");
  EXPECT_NE(errorOf(r).find("prolit_scene"), std::string::npos) << errorOf(r);
}

TEST(SceneJson, TransformsComposeTranslationRotationScale) {
  const std::string p = writeTemp("xf.json", R"({"prolit_scene": 1, "materials": {"g": {"type": "diffuse"}},
      "objects": [{"shape": {"type": "box", "size": [1,1,1]}, "material": "g",
                   "transform": {"translation": [1, 2, 3], "rotation_axis_angle_deg": [0, 0, 1, 90], "scale": 2}}],
      "rig": {"look_at": {"eye": [0, 0, 5], "target": [0, 0, 0]}}})");
  const SceneDesc s = loadScene(p);
  const Vec3f x = transformPoint(s.objects[0].worldFromObject, Vec3f(1, 0, 0));
  EXPECT_LT((x - Vec3f(1, 4, 3)).norm(), 1e-5f);  // scale 2, rotate x -> y, translate
}

// "part_of" makes an object carry another's labels (the bottle's cap is part of the bottle, as the
// generator builds it); it refuses a name that is missing, ambiguous or later, and a part's own labels.
TEST(SceneJson, PartOfLabelsAnObjectAsAnEarlierOne) {
  const std::string head = R"({"prolit_scene": 1, "materials": {"g": {"type": "dielectric"}, "d": {"type": "diffuse"}},
      "objects": [{"name": "bottle", "shape": {"type": "bottle"}, "material": "g", "class": "bottle", "class_id": 5},
                  )";
  const SceneDesc s = loadScene(writeTemp("part.json", head + R"({"name": "cap", "shape": {"type": "bottle_cap"}, "material": "d", "part_of": "bottle"}]})"));
  ASSERT_EQ(s.objects.size(), 2u);
  EXPECT_EQ(s.objects[1].labelParent, 0);
  EXPECT_EQ(s.objects[0].labelParent, -1);
  EXPECT_NE(errorOf(writeTemp("p1.json", head + R"({"shape": {"type": "bottle_cap"}, "material": "d", "part_of": "jar"}]})")).find("/objects/1/part_of: 'jar' names no earlier object"),
            std::string::npos);
  EXPECT_NE(errorOf(writeTemp("p2.json", head + R"({"shape": {"type": "bottle_cap"}, "material": "d", "part_of": "bottle", "class_id": 2}]})")).find("/objects/1/class_id"),
            std::string::npos);
  EXPECT_NE(errorOf(writeTemp("p3.json", head + R"({"name": "bottle", "shape": {"type": "box", "size": [1,1,1]}, "material": "d"},
      {"shape": {"type": "bottle_cap"}, "material": "d", "part_of": "bottle"}]})")).find("names more than one object"), std::string::npos);
  EXPECT_NE(errorOf(writeTemp("p4.json", head + R"({"name": "cap", "shape": {"type": "bottle_cap"}, "material": "d", "part_of": "bottle"},
      {"shape": {"type": "box", "size": [1,1,1]}, "material": "d", "part_of": "cap"}]})")).find("'cap' is itself a part"), std::string::npos);
}

}  // namespace
}  // namespace prolit
