#pragma once
// The three built-in ProLIT environments - room, temple, forest - as real 3D geometry with
// procedural textures and a procedural sky (scenes/src/environments.cpp, docs/environments.md).
// Each is built into a SceneDesc together with the facts the generator needs to place things in
// it: the support surfaces objects fall onto and the region cameras and lights may occupy.
//
// Frame and units: world +y up, metres; every environment has its main support centred on the
// y axis (x = z = 0). Environment objects have class id 0 (background).
#include <prolit/scenes/scene_desc.h>

#include <cstdint>
#include <string>
#include <vector>

namespace prolit {

/// A horizontal rectangle objects can rest on: top at topCentre.y(), spanning
/// topCentre.x() +- halfExtent.x() and topCentre.z() +- halfExtent.y().
struct SupportSurface {
  std::string name;
  Vec3d topCentre = Vec3d::Zero();
  Vec2d halfExtent = Vec2d(0.5, 0.5);
};

struct EnvironmentInfo {
  std::string name;
  std::vector<SupportSurface> supports;  ///< [0] is the main support (the scene's centre of interest)
  Vec3d boundsMin = Vec3d::Constant(-5.0), boundsMax = Vec3d::Constant(5.0);  ///< where cameras and lights may go
};

/// Appearance randomisation of an environment: `seed` picks the texture patterns and the layout
/// of scattered props (trees, rocks, books); every surface colour is scaled per channel by a factor
/// in [1 - colorJitter, 1 + colorJitter].
struct EnvironmentStyle {
  uint64_t seed = 0;
  float colorJitter = 0.0f;
};

/// "room", "temple", "forest".
const std::vector<std::string>& builtinEnvironmentNames();

/// Appends the geometry, materials, textures and sky (scene.environment) of a built-in environment.
/// Throws prolit::Error listing the valid names for an unknown one.
EnvironmentInfo addBuiltinEnvironment(SceneDesc& scene, const std::string& name, const EnvironmentStyle& style);

/// Appends every mesh, texture, material and object of `part` to `scene` (indices remapped),
/// keeping `scene`'s environment, lights and rig. Used for user environments given as glTF.
void appendScene(SceneDesc& scene, const SceneDesc& part);

}  // namespace prolit
