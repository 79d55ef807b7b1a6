#pragma once
// SceneDesc: the plain-data scene description (Tungsten's editable Scene, pbrt's BasicScene).
// Parsers (JSON, glTF, assimp) produce it, the generator will sample it, and the renderer compiles
// it into a render-ready CompiledScene. It owns all of its data (no pointers into files) and is
// cheap to hash (sceneHash) so every output can name the exact scene it came from.
//
// Units: metres; radiometric quantities in linear RGB: radiance W/(m^2 sr), point/spot intensity
// W/sr, directional irradiance W/m^2 (perpendicular to the direction). World frame is the input's
// (glTF: +y up); cameras are stored in the OpenCV frame (x right, y down, z forward).
#include <prolit/core/math.h>
#include <prolit/core/rig.h>

#include <cstdint>
#include <limits>
#include <optional>
#include <string>
#include <vector>

namespace prolit {

/// Triangle mesh in its object frame. normals/uvs are empty or one per position.
struct MeshData {
  std::string name;
  std::string source;  ///< file (and mesh name) it came from, for error messages
  std::vector<Vec3f> positions;
  std::vector<Vec3f> normals;
  std::vector<Vec2f> uvs;
  std::vector<uint32_t> indices;  ///< 3 per triangle
  size_t triangleCount() const { return indices.size() / 3; }
};

/// 8-bit or float image data decoded to linear floats (RGB, row 0 = top).
struct TextureData {
  std::string source;
  int width = 0, height = 0;
  std::vector<float> rgb;  ///< width * height * 3, linear
};

enum class MaterialType { Diffuse, Dielectric, Conductor, Emitter };

struct MaterialDesc {
  std::string name;
  MaterialType type = MaterialType::Diffuse;
  Rgb baseColor = Rgb(0.8f, 0.8f, 0.8f);  ///< diffuse albedo / conductor reflectance (linear)
  int baseColorTexture = -1;            ///< index into SceneDesc::textures (sRGB-decoded), multiplies baseColor
  // Dielectric
  float ior = 1.5f;
  Rgb specularTint = Rgb(1.0f, 1.0f, 1.0f);  ///< KHR_materials_specular colour (scales reflection)
  float specularFactor = 1.0f;               ///< KHR_materials_specular factor (scales reflection)
  Rgb attenuationColor = Rgb(1.0f, 1.0f, 1.0f);  ///< Beer-Lambert: transmittance after attenuationDistance
  float attenuationDistance = std::numeric_limits<float>::infinity();  ///< metres
  bool thinWalled = false;  ///< infinitely thin sheet: no refraction, no volume
  int mediumPriority = 0;   ///< nested media: larger wins where volumes overlap (liquid in glass)
  // Conductor
  float roughness = 0.0f;  ///< GGX alpha = roughness^2; 0 = perfect mirror
  // Emitter
  Rgb emission = Rgb(0.0f, 0.0f, 0.0f);  ///< radiance W/(m^2 sr), emitted from the front side
  bool twoSidedEmission = false;
};

struct ObjectDesc {
  std::string name;
  int mesh = -1;      ///< index into SceneDesc::meshes
  int material = -1;  ///< index into SceneDesc::materials
  std::string className;  ///< e.g. "wine_cup"; empty for background geometry
  int classId = 0;        ///< 0 = background/unlabelled
  int instanceId = 0;     ///< 16-bit, unique, > 0; assigned by finalize() when 0
  Mat4f worldFromObject = Mat4f::Identity();
  /// Index (into SceneDesc::objects) of the object this one is a part of for labels - the liquid
  /// in a glass, a bottle's cap: its pixels carry that object's instance and class id. -1 = itself.
  int labelParent = -1;
};

enum class LightType { Point, Spot, Directional, Rect };

struct LightDesc {
  std::string name;
  LightType type = LightType::Point;
  Rgb intensity = Rgb(1.0f, 1.0f, 1.0f);  ///< point/spot: W/sr; directional: W/m^2; rect: radiance
  Vec3f position = Vec3f::Zero();          ///< point/spot; rect: one corner
  Vec3f direction = Vec3f(0.0f, -1.0f, 0.0f);  ///< spot/directional: direction light travels (unit)
  float innerConeRad = 0.0f, outerConeRad = 0.7853982f;  ///< spot (glTF semantics)
  Vec3f edgeU = Vec3f(1.0f, 0.0f, 0.0f), edgeV = Vec3f(0.0f, 0.0f, 1.0f);  ///< rect: emits towards edgeU x edgeV
};

struct EnvironmentDesc {
  Rgb color = Rgb(0.0f, 0.0f, 0.0f);  ///< uniform radiance when no map is given
  int texture = -1;                    ///< equirectangular map (linear), index into textures
  float intensity = 1.0f;
  float rotationDeg = 0.0f;  ///< degrees; turns the map from -z towards +x about the up axis (renderer/environment.h)
};

struct NamedCamera {
  std::string name;
  Mat4d worldFromCamera = Mat4d::Identity();  ///< OpenCV frame
  std::optional<double> yfovRad;              ///< from glTF perspective cameras
};

struct SceneDesc {
  std::string source;  ///< the file the description came from
  std::vector<MeshData> meshes;
  std::vector<TextureData> textures;
  std::vector<MaterialDesc> materials;
  std::vector<ObjectDesc> objects;
  std::vector<LightDesc> lights;
  EnvironmentDesc environment;
  std::vector<NamedCamera> cameras;
  RigSpec rig;
  std::optional<Mat4d> rigWorldFromCamera;  ///< rig pose given in the scene (OpenCV)
  uint64_t seed = 0;
};

/// Assigns missing instance ids (1, 2, ... in object order), checks indices, id uniqueness and
/// 16-bit range, NaN/Inf in transforms and light/material parameters. Throws prolit::Error naming
/// scene.source and the object.
void finalizeScene(SceneDesc& scene);

/// Stable 64-bit hash of everything that affects the rendered output (geometry, textures,
/// materials, objects, lights, environment, rig), independent of file names.
uint64_t sceneHash(const SceneDesc& scene);

}  // namespace prolit
