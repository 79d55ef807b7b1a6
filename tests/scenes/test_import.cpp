// Importers: glTF (tinygltf), assimp mesh files, mesh validation and texture decoding.
// Malformed-input tests use the Debian assimp-testmodels files and skip when they are absent.
#include <prolit/core/error.h>
#include <prolit/scenes/import.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <string>
#include <vector>

namespace prolit {
namespace {

namespace fs = std::filesystem;

const fs::path kModels = "/usr/share/assimp/models";

#define SKIP_WITHOUT_TEST_MODELS() \
  if (!fs::is_directory(kModels)) GTEST_SKIP() << kModels << " is absent (package assimp-testmodels)"

std::string base64(const std::vector<unsigned char>& bytes) {
  static const char* table = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
  std::string out;
  for (size_t i = 0; i < bytes.size(); i += 3) {
    const uint32_t b0 = bytes[i], b1 = i + 1 < bytes.size() ? bytes[i + 1] : 0, b2 = i + 2 < bytes.size() ? bytes[i + 2] : 0;
    const uint32_t v = (b0 << 16) | (b1 << 8) | b2;
    out += table[(v >> 18) & 63];
    out += table[(v >> 12) & 63];
    out += i + 1 < bytes.size() ? table[(v >> 6) & 63] : '=';
    out += i + 2 < bytes.size() ? table[v & 63] : '=';
  }
  return out;
}

/// One triangle (0,0,0), (1,0,0), (0,1,0): 36 bytes of float positions, then ushort indices
/// 0 1 2 padded to 44 bytes.
std::string triangleBufferUri() {
  const float positions[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
  const uint16_t indices[4] = {0, 1, 2, 0};
  std::vector<unsigned char> bytes(44);
  std::memcpy(bytes.data(), positions, 36);
  std::memcpy(bytes.data() + 36, indices, 8);
  return "data:application/octet-stream;base64," + base64(bytes);
}

/// A triangle mesh used by two nodes, a water-like transmissive material, a point light at
/// (1, 2, 3) and two perspective cameras: "front" at (0, 0, 5) with identity rotation and "side"
/// at (5, 0, 0) turned +90 degrees about y (so it looks down world -x).
std::string sceneJson(const std::string& material) {
  return R"({
  "asset": {"version": "2.0"},
  "extensionsUsed": ["KHR_materials_transmission", "KHR_materials_ior", "KHR_materials_volume", "KHR_lights_punctual"],
  "scene": 0,
  "scenes": [{"nodes": [0, 1, 2, 3, 4]}],
  "nodes": [
    {"name": "glass", "mesh": 0, "translation": [1, 0, 0]},
    {"name": "glass_copy", "mesh": 0, "scale": [2, 2, 2]},
    {"name": "lamp", "translation": [1, 2, 3], "extensions": {"KHR_lights_punctual": {"light": 0}}},
    {"name": "front", "camera": 0, "translation": [0, 0, 5]},
    {"name": "side", "camera": 0, "translation": [5, 0, 0], "rotation": [0, 0.7071067811865476, 0, 0.7071067811865476]}
  ],
  "cameras": [{"name": "cam", "type": "perspective", "perspective": {"yfov": 0.6, "znear": 0.01}}],
  "extensions": {"KHR_lights_punctual": {"lights": [
    {"name": "bulb", "type": "point", "color": [1, 0.5, 0.25], "intensity": 10}]}},
  "materials": [{"name": "water", "extensions": {
    "KHR_materials_transmission": {"transmissionFactor": 1},
    "KHR_materials_ior": {"ior": 1.33},
    "KHR_materials_volume": {"thicknessFactor": 0.1, "attenuationColor": [0.9, 0.8, 0.7], "attenuationDistance": 0.5}}}],
  "meshes": [{"name": "tri", "primitives": [{"attributes": {"POSITION": 0}, "indices": 1)" +
         material + R"(}]}],
  "accessors": [
    {"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3", "min": [0, 0, 0], "max": [1, 1, 0]},
    {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
  "bufferViews": [{"buffer": 0, "byteOffset": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
  "buffers": [{"byteLength": 44, "uri": ")" +
         triangleBufferUri() + R"("}]
})";
}

class GltfImport : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("prolit_import_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string write(const std::string& name, const std::string& text) {
    const fs::path p = dir_ / name;
    std::ofstream(p) << text;
    return p.string();
  }
  std::string writeScene(const std::string& material = R"(, "material": 0)") {
    return write("scene.gltf", sceneJson(material));
  }
  SceneDesc import(const std::string& path, const Mat4f& worldFromFile = Mat4f::Identity(),
                   const GltfImportOptions& options = {}) {
    SceneDesc scene;
    importGltf(path, scene, worldFromFile, options);
    return scene;
  }
  const NamedCamera& camera(const SceneDesc& scene, const std::string& name) {
    for (const NamedCamera& c : scene.cameras)
      if (c.name == name) return c;
    ADD_FAILURE() << "no camera " << name;
    return scene.cameras.at(0);
  }

  fs::path dir_;
};

/// Runs `f`, expecting a prolit::Error whose message contains every string in `parts`.
template <typename F>
void expectError(F&& f, const std::vector<std::string>& parts) {
  try {
    f();
    ADD_FAILURE() << "no prolit::Error thrown (expected one mentioning " << parts.front() << ")";
  } catch (const Error& e) {
    for (const std::string& part : parts) EXPECT_NE(std::string(e.what()).find(part), std::string::npos) << e.what();
  }
}

Vec3f translationOf(const ObjectDesc& object) { return object.worldFromObject.topRightCorner<3, 1>(); }

void expectVecNear(const Eigen::Vector3d& actual, const Eigen::Vector3d& expected) {
  EXPECT_LT((actual - expected).norm(), 1e-9) << actual.transpose() << " vs " << expected.transpose();
}

TEST_F(GltfImport, MeshUsedByTwoNodesIsStoredOnceAndInstancedTwice) {
  const std::string path = writeScene();
  const SceneDesc scene = import(path);
  ASSERT_EQ(scene.meshes.size(), 1u);
  EXPECT_EQ(scene.meshes[0].positions.size(), 3u);
  EXPECT_EQ(scene.meshes[0].triangleCount(), 1u);
  EXPECT_TRUE(scene.meshes[0].normals.empty());
  EXPECT_EQ(scene.meshes[0].source, path + " mesh 'tri' primitive 0");
  ASSERT_EQ(scene.objects.size(), 2u);
  EXPECT_EQ(scene.objects[0].name, "glass");
  EXPECT_EQ(scene.objects[1].name, "glass_copy");
  EXPECT_EQ(scene.objects[0].mesh, 0);
  EXPECT_EQ(scene.objects[1].mesh, 0);
  EXPECT_EQ(scene.objects[0].material, scene.objects[1].material);
  EXPECT_TRUE(translationOf(scene.objects[0]).isApprox(Vec3f(1, 0, 0)));
  EXPECT_FLOAT_EQ(scene.objects[1].worldFromObject(0, 0), 2.0f);
}

TEST_F(GltfImport, TransmissionMaterialBecomesDielectricWithIorAndVolume) {
  const SceneDesc scene = import(writeScene());
  ASSERT_EQ(scene.materials.size(), 1u);
  const MaterialDesc& m = scene.materials[0];
  EXPECT_EQ(m.name, "water");
  EXPECT_EQ(m.type, MaterialType::Dielectric);
  EXPECT_FLOAT_EQ(m.ior, 1.33f);
  EXPECT_FALSE(m.thinWalled);
  EXPECT_FLOAT_EQ(m.attenuationDistance, 0.5f);
  EXPECT_TRUE(m.attenuationColor.isApprox(Rgb(0.9f, 0.8f, 0.7f)));
  EXPECT_FLOAT_EQ(m.specularFactor, 1.0f);
}

TEST_F(GltfImport, TransmissionWithoutVolumeIsThinWalled) {
  const std::string json = R"({"asset": {"version": "2.0"}, "scene": 0, "scenes": [{"nodes": [0]}],
    "nodes": [{"mesh": 0}],
    "materials": [{"extensions": {"KHR_materials_transmission": {"transmissionFactor": 0.5}}}],
    "meshes": [{"primitives": [{"attributes": {"POSITION": 0}, "indices": 1, "material": 0}]}],
    "accessors": [{"bufferView": 0, "componentType": 5126, "count": 3, "type": "VEC3"},
                  {"bufferView": 1, "componentType": 5123, "count": 3, "type": "SCALAR"}],
    "bufferViews": [{"buffer": 0, "byteLength": 36}, {"buffer": 0, "byteOffset": 36, "byteLength": 6}],
    "buffers": [{"byteLength": 44, "uri": ")" + triangleBufferUri() + R"("}]})";
  const SceneDesc scene = import(write("thin.gltf", json));
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.materials[0].type, MaterialType::Dielectric);
  EXPECT_FLOAT_EQ(scene.materials[0].ior, 1.5f);
  EXPECT_TRUE(scene.materials[0].thinWalled);
}

TEST_F(GltfImport, PrimitiveWithoutMaterialGetsDefaultDiffuse) {
  const SceneDesc scene = import(writeScene(""));
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.materials[0].type, MaterialType::Diffuse);
  EXPECT_EQ(scene.objects[0].material, 0);
  EXPECT_EQ(scene.objects[1].material, 0);
}

TEST_F(GltfImport, PointLightIntensityIsColourTimesIntensityAtNodePosition) {
  const SceneDesc scene = import(writeScene());
  ASSERT_EQ(scene.lights.size(), 1u);
  const LightDesc& light = scene.lights[0];
  EXPECT_EQ(light.type, LightType::Point);
  EXPECT_EQ(light.name, "lamp");
  EXPECT_TRUE(light.intensity.isApprox(Rgb(10.0f, 5.0f, 2.5f)));
  EXPECT_TRUE(light.position.isApprox(Vec3f(1, 2, 3)));
}

TEST_F(GltfImport, PhotometricLightUnitsAreDividedBy683) {
  GltfImportOptions options;
  options.radiometricLightUnits = false;
  const SceneDesc scene = import(writeScene(), Mat4f::Identity(), options);
  ASSERT_EQ(scene.lights.size(), 1u);
  EXPECT_NEAR(scene.lights[0].intensity.x(), 10.0f / 683.0f, 1e-7f);
}

TEST_F(GltfImport, CameraAtZ5WithIdentityRotationLooksDownMinusZInOpenCvFrame) {
  const SceneDesc scene = import(writeScene());
  ASSERT_EQ(scene.cameras.size(), 2u);
  const NamedCamera& front = camera(scene, "front");
  const Mat4d& m = front.worldFromCamera;
  expectVecNear(m.block<3, 1>(0, 0), Vec3d(1, 0, 0));   // x right
  expectVecNear(m.block<3, 1>(0, 1), Vec3d(0, -1, 0));  // y down
  expectVecNear(m.block<3, 1>(0, 2), Vec3d(0, 0, -1));  // z forward = glTF -z
  expectVecNear(m.block<3, 1>(0, 3), Vec3d(0, 0, 5));
  ASSERT_TRUE(front.yfovRad.has_value());
  EXPECT_DOUBLE_EQ(*front.yfovRad, 0.6);
}

TEST_F(GltfImport, CameraTurnedAboutYLooksDownMinusX) {
  const SceneDesc scene = import(writeScene());
  const Mat4d& m = camera(scene, "side").worldFromCamera;
  expectVecNear(m.block<3, 1>(0, 0), Vec3d(0, 0, -1));
  expectVecNear(m.block<3, 1>(0, 1), Vec3d(0, -1, 0));
  expectVecNear(m.block<3, 1>(0, 2), Vec3d(-1, 0, 0));
  expectVecNear(m.block<3, 1>(0, 3), Vec3d(5, 0, 0));
}

TEST_F(GltfImport, WorldFromFileMovesObjectsLightsAndCameras) {
  Mat4f worldFromFile = Mat4f::Identity();
  worldFromFile.topRightCorner<3, 1>() = Vec3f(0, 0, 10);
  const SceneDesc scene = import(writeScene(), worldFromFile);
  EXPECT_TRUE(translationOf(scene.objects[0]).isApprox(Vec3f(1, 0, 10)));
  EXPECT_TRUE(scene.lights[0].position.isApprox(Vec3f(1, 2, 13)));
  expectVecNear(camera(scene, "front").worldFromCamera.block<3, 1>(0, 3), Vec3d(0, 0, 15));
}

TEST_F(GltfImport, MissingFileErrorNamesThePath) {
  const std::string path = (dir_ / "nope.gltf").string();
  expectError([&] { import(path); }, {path, "not found"});
}

TEST_F(GltfImport, MalformedJsonErrorNamesThePath) {
  const std::string path = write("broken.gltf", "{\"asset\": {\"version\": \"2.0\"}, \"nodes\": [");
  expectError([&] { import(path); }, {path});
}

TEST_F(GltfImport, FailedImportLeavesSceneUnchanged) {
  SKIP_WITHOUT_TEST_MODELS();
  SceneDesc scene;
  importGltf(writeScene(), scene, Mat4f::Identity());
  const size_t meshes = scene.meshes.size(), objects = scene.objects.size(), materials = scene.materials.size();
  EXPECT_THROW(importGltf((kModels / "glTF2/IndexOutOfRange/IndexOutOfRange.gltf").string(), scene, Mat4f::Identity()),
               Error);
  EXPECT_EQ(scene.meshes.size(), meshes);
  EXPECT_EQ(scene.objects.size(), objects);
  EXPECT_EQ(scene.materials.size(), materials);
}

TEST_F(GltfImport, IndexOutOfRangeFileThrowsNamingFileAndIndex) {
  SKIP_WITHOUT_TEST_MODELS();
  const std::string path = (kModels / "glTF2/IndexOutOfRange/IndexOutOfRange.gltf").string();
  expectError([&] { import(path); }, {path, "out of range"});
}

TEST_F(GltfImport, MissingBinBufferThrowsNamingFileAndBuffer) {
  SKIP_WITHOUT_TEST_MODELS();
  const std::string path = (kModels / "glTF2/MissingBin/BoxTextured.gltf").string();
  expectError([&] { import(path); }, {path, "BoxTextured0.bin"});
}

TEST_F(GltfImport, InfiniteVertexThrowsNamingFile) {
  SKIP_WITHOUT_TEST_MODELS();
  const std::string path = (kModels / "glTF2/BoxWithInfinites-glTF-Binary/BoxWithInfinites.glb").string();
  expectError([&] { import(path); }, {path, "NaN/Inf"});
}

TEST_F(GltfImport, RecursiveNodeGraphThrows) {
  SKIP_WITHOUT_TEST_MODELS();
  const std::string path = (kModels / "glTF2/RecursiveNodes/RecursiveNodes.gltf").string();
  expectError([&] { import(path); }, {path, "reached twice"});
}

TEST_F(GltfImport, EmbeddedGlbTextureMatchesTheSamePngDecodedByOiio) {
  SKIP_WITHOUT_TEST_MODELS();
  const SceneDesc scene = import((kModels / "glTF2/BoxTextured-glTF-Binary/BoxTextured.glb").string());
  ASSERT_EQ(scene.textures.size(), 1u);
  ASSERT_EQ(scene.materials.size(), 1u);
  EXPECT_EQ(scene.materials[0].type, MaterialType::Diffuse);
  EXPECT_EQ(scene.materials[0].baseColorTexture, 0);
  const TextureData file = loadTexture((kModels / "glTF2/BoxTextured-glTF/CesiumLogoFlat.png").string(), true);
  const TextureData& embedded = scene.textures[0];
  ASSERT_EQ(embedded.width, file.width);
  ASSERT_EQ(embedded.height, file.height);
  ASSERT_EQ(embedded.rgb.size(), file.rgb.size());
  float maxDiff = 0.0f;
  for (size_t i = 0; i < file.rgb.size(); ++i) maxDiff = std::max(maxDiff, std::abs(file.rgb[i] - embedded.rgb[i]));
  EXPECT_LT(maxDiff, 1e-6f);
}

TEST_F(GltfImport, ExternalPngTextureIsLoadedAndSrgbDecoded) {
  SKIP_WITHOUT_TEST_MODELS();
  const SceneDesc scene = import((kModels / "glTF2/BoxTextured-glTF/BoxTextured.gltf").string());
  ASSERT_EQ(scene.textures.size(), 1u);
  const TextureData& t = scene.textures[0];
  EXPECT_EQ(t.width, 211);
  for (float v : t.rgb) {
    ASSERT_GE(v, 0.0f);
    ASSERT_LE(v, 1.0f);
  }
}

TEST(TextureLoad, MissingImageErrorNamesTheFile) {
  const std::string path = "/nonexistent/dir/albedo.png";
  expectError([&] { loadTexture(path, true); }, {path});
}

TEST(TextureLoad, SrgbDecodingMakesMidGreyDarker) {
  SKIP_WITHOUT_TEST_MODELS();
  const std::string path = (kModels / "glTF2/BoxTextured-glTF/CesiumLogoFlat.png").string();
  const TextureData encoded = loadTexture(path, false), linear = loadTexture(path, true);
  ASSERT_EQ(encoded.rgb.size(), linear.rgb.size());
  for (size_t i = 0; i < encoded.rgb.size(); ++i) {
    const float c = encoded.rgb[i];
    const float expected = c <= 0.04045f ? c / 12.92f : std::pow((c + 0.055f) / 1.055f, 2.4f);
    ASSERT_NEAR(linear.rgb[i], expected, 1e-6f);
  }
}

// ---------------------------------------------------------------------------------------------

TEST(MeshFileLoad, EveryInvalidTestModelThrowsProlitError) {
  SKIP_WITHOUT_TEST_MODELS();
  int checked = 0;
  for (const fs::directory_entry& entry : fs::directory_iterator(kModels / "invalid")) {
    if (entry.path().filename() == "readme.txt") continue;
    const std::string path = entry.path().string();
    SCOPED_TRACE(path);
    expectError([&] { loadMeshFile(path); }, {path});
    ++checked;
  }
  EXPECT_GT(checked, 10);
}

TEST(MeshFileLoad, ObjRepairedByAssimpThrowsOnEveryRead) {
  SKIP_WITHOUT_TEST_MODELS();
  // assimp drops malformed2.obj's empty face line, logs an error and returns a mesh anyway.
  const std::string path = (kModels / "invalid/malformed2.obj").string();
  for (int read = 0; read < 2; ++read) expectError([&] { loadMeshFile(path); }, {path, "empty face"});
}

TEST(MeshFileLoad, MissingFileThrowsFileNotFound) {
  expectError([] { loadMeshFile("/nonexistent/model.obj"); }, {"/nonexistent/model.obj", "file not found"});
}

TEST(MeshFileLoad, ObjCubeIsOneClosedMesh) {
  SKIP_WITHOUT_TEST_MODELS();
  const MeshData mesh = loadMeshFile((kModels / "OBJ/box.obj").string());
  EXPECT_EQ(mesh.positions.size(), 8u);
  EXPECT_EQ(mesh.triangleCount(), 12u);
  const MeshReport report = validateMesh(mesh);
  EXPECT_EQ(report.openEdges, 0u);
  EXPECT_EQ(report.nonManifoldEdges, 0u);
  EXPECT_EQ(report.degenerateTriangles, 0u);
}

TEST(MeshFileLoad, MeshesOfSeveralNodesAreMergedWithNodeTransforms) {
  const fs::path dir = fs::path(::testing::TempDir()) / "prolit_import_merge";
  fs::create_directories(dir);
  const std::string path = (dir / "two.gltf").string();
  std::ofstream(path) << sceneJson("");
  const MeshData mesh = loadMeshFile(path);
  fs::remove_all(dir);
  EXPECT_EQ(mesh.triangleCount(), 2u);
  // "glass" is translated by (1, 0, 0); "glass_copy" is scaled by 2.
  bool translated = false, scaled = false;
  for (const Vec3f& p : mesh.positions) {
    translated |= p.isApprox(Vec3f(2, 0, 0));
    scaled |= p.isApprox(Vec3f(0, 2, 0));
  }
  EXPECT_TRUE(translated);
  EXPECT_TRUE(scaled);
}

// ---------------------------------------------------------------------------------------------

MeshData tetrahedron() {
  MeshData mesh;
  mesh.source = "tetrahedron";
  mesh.positions = {Vec3f(0, 0, 0), Vec3f(1, 0, 0), Vec3f(0, 1, 0), Vec3f(0, 0, 1)};
  mesh.indices = {0, 2, 1, 0, 1, 3, 1, 2, 3, 0, 3, 2};
  return mesh;
}

TEST(MeshValidate, ClosedTetrahedronHasNoOpenEdges) {
  const MeshReport report = validateMesh(tetrahedron());
  EXPECT_EQ(report.openEdges, 0u);
  EXPECT_EQ(report.nonManifoldEdges, 0u);
  EXPECT_EQ(report.degenerateTriangles, 0u);
}

TEST(MeshValidate, TetrahedronWithoutOneFaceHasThreeOpenEdges) {
  MeshData mesh = tetrahedron();
  mesh.indices.resize(9);
  EXPECT_EQ(validateMesh(mesh).openEdges, 3u);
}

TEST(MeshValidate, SplitVerticesAtEqualPositionsDoNotOpenEdges) {
  MeshData mesh = tetrahedron();
  // Give the last face its own copies of the corners, as a flat-shaded export would.
  mesh.positions.push_back(mesh.positions[0]);
  mesh.positions.push_back(mesh.positions[3]);
  mesh.positions.push_back(mesh.positions[2]);
  mesh.indices.resize(9);
  mesh.indices.insert(mesh.indices.end(), {4, 5, 6});
  EXPECT_EQ(validateMesh(mesh).openEdges, 0u);
}

TEST(MeshValidate, ThirdTriangleOnAnEdgeIsNonManifold) {
  MeshData mesh = tetrahedron();
  mesh.positions.push_back(Vec3f(-1, -1, -1));
  mesh.indices.insert(mesh.indices.end(), {0, 1, 4});
  EXPECT_EQ(validateMesh(mesh).nonManifoldEdges, 1u);
}

TEST(MeshValidate, CollinearTriangleIsDegenerate) {
  MeshData mesh = tetrahedron();
  mesh.positions.push_back(Vec3f(2, 0, 0));
  mesh.indices.insert(mesh.indices.end(), {0, 1, 4});
  EXPECT_EQ(validateMesh(mesh).degenerateTriangles, 1u);
}

TEST(MeshValidate, NanVertexThrowsNamingTheSource) {
  MeshData mesh = tetrahedron();
  mesh.positions[2].y() = std::numeric_limits<float>::quiet_NaN();
  expectError([&] { validateMesh(mesh); }, {"tetrahedron", "NaN/Inf"});
}

TEST(MeshValidate, IndexOutOfRangeThrows) {
  MeshData mesh = tetrahedron();
  mesh.indices[4] = 7;
  expectError([&] { validateMesh(mesh); }, {"tetrahedron", "index 7 out of range (4 vertices)"});
}

TEST(MeshValidate, NormalCountMismatchThrows) {
  MeshData mesh = tetrahedron();
  mesh.normals.assign(3, Vec3f(0, 0, 1));
  expectError([&] { validateMesh(mesh); }, {"tetrahedron", "3 normals for 4 vertices"});
}

TEST(MeshValidate, EmptyMeshThrows) {
  MeshData mesh;
  mesh.source = "empty";
  expectError([&] { validateMesh(mesh); }, {"empty", "empty"});
}

}  // namespace
}  // namespace prolit
