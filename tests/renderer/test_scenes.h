#pragma once
// Small scenes built in code for the renderer tests (no files).
#include <prolit/scenes/scene_desc.h>
#include <prolit/scenes/shapes.h>

#include <cmath>

namespace prolit::testing {

inline int addMaterial(SceneDesc& s, MaterialDesc m) {
  s.materials.push_back(m);
  return int(s.materials.size()) - 1;
}

inline int addObject(SceneDesc& s, MeshData mesh, int material, const Mat4f& worldFromObject, int classId = 0) {
  s.meshes.push_back(std::move(mesh));
  ObjectDesc o;
  o.name = "object" + std::to_string(s.objects.size());
  o.mesh = int(s.meshes.size()) - 1;
  o.material = material;
  o.classId = classId;
  o.worldFromObject = worldFromObject;
  s.objects.push_back(o);
  return int(s.objects.size()) - 1;
}

/// `outer` with `cavity` added facing inwards (reversed winding and normals): a closed shell whose
/// material lies between the two surfaces, e.g. a glass wall around a liquid.
inline MeshData withCavity(MeshData outer, const MeshData& cavity) {
  const uint32_t base = uint32_t(outer.positions.size());
  for (size_t i = 0; i < cavity.positions.size(); ++i) {
    outer.positions.push_back(cavity.positions[i]);
    outer.normals.push_back(-cavity.normals[i]);
    outer.uvs.push_back(cavity.uvs[i]);
  }
  for (size_t t = 0; t < cavity.indices.size(); t += 3)
    outer.indices.insert(outer.indices.end(), {base + cavity.indices[t], base + cavity.indices[t + 2], base + cavity.indices[t + 1]});
  return outer;
}

inline Mat4f translation(float x, float y, float z) {
  Mat4f m = Mat4f::Identity();
  m.topRightCorner<3, 1>() = Vec3f(x, y, z);
  return m;
}

inline MaterialDesc glass(float ior = 1.5f) {
  MaterialDesc m;
  m.name = "glass";
  m.type = MaterialType::Dielectric;
  m.ior = ior;
  return m;
}

inline MaterialDesc diffuse(Rgb albedo, int texture = -1) {
  MaterialDesc m;
  m.name = "diffuse";
  m.type = MaterialType::Diffuse;
  m.baseColor = albedo;
  m.baseColorTexture = texture;
  return m;
}

/// Smooth, aperiodic-looking linear texture (sum of sinusoids with periods of 10-60 texels).
inline TextureData smoothTexture(int size) {
  TextureData t;
  t.source = "procedural";
  t.width = t.height = size;
  t.rgb.resize(size_t(size) * size * 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double u = x, v = y;
      const double a = 0.5 + 0.18 * std::sin(u / 9.1 + 0.7 * std::sin(v / 23.0)) + 0.12 * std::sin((u + 1.7 * v) / 13.7) +
                       0.08 * std::sin(v / 6.3 + u / 31.0);
      for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * size + x) * 3 + c] = float(a * (0.8 + 0.1 * c));
    }
  return t;
}

/// Largest per-channel difference between a linear RGB image and a constant colour.
inline double maxDeviation(const std::vector<float>& rgb, const Rgb& c) {
  double worst = 0;
  for (size_t i = 0; i < rgb.size(); i += 3)
    for (int k = 0; k < 3; ++k) worst = std::max(worst, std::abs(double(rgb[i + k]) - c[k]));
  return worst;
}

}  // namespace prolit::testing
