#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/scenes/scene_desc.h>

#include <cstring>
#include <set>

namespace prolit {
namespace {

bool finite(const Mat4f& m) { return m.allFinite(); }
bool finite(const Rgb& c) { return allFinite(c); }

// Byte-wise hashing of plain values; floats hash by bit pattern so -0 and 0 differ, which is
// fine: the hash names an exact description, not an equivalence class.
class Hasher {
 public:
  template <typename T>
  void pod(const T& v) {
    // Only called with padding-free value types (scalars, enums, fixed-size Eigen objects).
    unsigned char bytes[sizeof(T)];
    std::memcpy(bytes, &v, sizeof(T));
    for (size_t i = 0; i < sizeof(T); i += 8) {
      uint64_t word = 0;
      std::memcpy(&word, bytes + i, std::min<size_t>(8, sizeof(T) - i));
      h_ = hashCombine(h_, word);
    }
  }
  template <typename T>
  void range(const std::vector<T>& v) {
    pod(v.size());
    for (const T& x : v) pod(x);
  }
  void str(const std::string& s) {
    pod(s.size());
    for (char c : s) pod(c);
  }
  uint64_t value() const { return h_; }

 private:
  uint64_t h_ = 0x70726f6c6974ULL;
};

}  // namespace

void finalizeScene(SceneDesc& scene) {
  const std::string& where = scene.source;
  std::set<int> used;
  for (const ObjectDesc& o : scene.objects)
    if (o.instanceId != 0) {
      if (o.instanceId < 0 || o.instanceId > 65535) fail(where, "object '{}': instance_id {} is outside 1..65535", o.name, o.instanceId);
      if (!used.insert(o.instanceId).second) fail(where, "object '{}': instance_id {} is used twice", o.name, o.instanceId);
    }
  int next = 1;
  for (ObjectDesc& o : scene.objects) {
    if (o.mesh < 0 || o.mesh >= static_cast<int>(scene.meshes.size())) fail(where, "object '{}' has no valid mesh", o.name);
    if (o.material < 0 || o.material >= static_cast<int>(scene.materials.size()))
      fail(where, "object '{}' has no valid material", o.name);
    if (!finite(o.worldFromObject)) fail(where, "object '{}': transform contains NaN or Inf", o.name);
    if (std::abs(o.worldFromObject.topLeftCorner<3, 3>().determinant()) < 1e-18f)
      fail(where, "object '{}': transform is singular (zero scale?)", o.name);
    if (o.classId < 0 || o.classId > 65535) fail(where, "object '{}': class_id {} is outside 0..65535", o.name, o.classId);
    if (o.labelParent >= 0 &&
        (o.labelParent >= static_cast<int>(scene.objects.size()) || &scene.objects[o.labelParent] == &o || scene.objects[o.labelParent].labelParent >= 0))
      fail(where, "object '{}': label parent {} is not another top-level object", o.name, o.labelParent);
    if (o.instanceId == 0) {
      while (used.count(next)) ++next;
      if (next > 65535) fail(where, "more than 65535 objects: instance ids are 16-bit");
      o.instanceId = next;
      used.insert(next);
    }
  }
  for (const MaterialDesc& m : scene.materials) {
    if (!finite(m.baseColor) || !finite(m.emission) || !finite(m.attenuationColor) || !finite(m.specularTint))
      fail(where, "material '{}' has a NaN or Inf colour", m.name);
    if (!(m.ior >= 1.0f && m.ior < 10.0f) && m.type == MaterialType::Dielectric)
      fail(where, "material '{}': ior {} must be in [1, 10)", m.name, m.ior);
    if (!(m.attenuationDistance > 0.0f)) fail(where, "material '{}': attenuation_distance must be > 0", m.name);
    if ((m.attenuationColor <= 0.0f).any() || (m.attenuationColor > 1.0f).any())
      fail(where, "material '{}': attenuation_color components must be in (0, 1]", m.name);
    if (!(m.roughness >= 0.0f && m.roughness <= 1.0f)) fail(where, "material '{}': roughness must be in [0, 1]", m.name);
    if (m.baseColorTexture >= static_cast<int>(scene.textures.size())) fail(where, "material '{}': bad texture index", m.name);
  }
  for (const LightDesc& l : scene.lights) {
    if (!finite(l.intensity) || (l.intensity < 0.0f).any()) fail(where, "light '{}': intensity must be finite and >= 0", l.name);
    if (!l.position.allFinite() || !l.direction.allFinite() || !l.edgeU.allFinite() || !l.edgeV.allFinite())
      fail(where, "light '{}': NaN or Inf in its geometry", l.name);
    if ((l.type == LightType::Spot || l.type == LightType::Directional) && l.direction.norm() < 1e-12f)
      fail(where, "light '{}': direction is zero", l.name);
    if (l.type == LightType::Rect && l.edgeU.cross(l.edgeV).norm() < 1e-12f) fail(where, "light '{}': rect has zero area", l.name);
    if (l.type == LightType::Spot && !(l.outerConeRad > 0.0f && l.innerConeRad <= l.outerConeRad && l.outerConeRad <= kPi / 2))
      fail(where, "light '{}': spot cone angles need 0 <= inner <= outer <= pi/2, outer > 0", l.name);
  }
  const EnvironmentDesc& env = scene.environment;
  if (!finite(env.color) || (env.color < 0.0f).any() || !std::isfinite(env.intensity) || env.intensity < 0.0f ||
      !std::isfinite(env.rotationDeg))
    fail(where, "environment: colour, intensity and rotation must be finite and >= 0");
}

uint64_t sceneHash(const SceneDesc& s) {
  Hasher h;
  h.pod(s.meshes.size());
  for (const MeshData& m : s.meshes) {
    h.range(m.positions);
    h.range(m.normals);
    h.range(m.uvs);
    h.range(m.indices);
  }
  for (const TextureData& t : s.textures) {
    h.pod(t.width);
    h.pod(t.height);
    h.range(t.rgb);
  }
  for (const MaterialDesc& m : s.materials) {
    h.pod(m.type);
    h.pod(m.baseColor);
    h.pod(m.baseColorTexture);
    h.pod(m.ior);
    h.pod(m.specularTint);
    h.pod(m.specularFactor);
    h.pod(m.attenuationColor);
    h.pod(m.attenuationDistance);
    h.pod(m.thinWalled);
    h.pod(m.mediumPriority);
    h.pod(m.roughness);
    h.pod(m.emission);
    h.pod(m.twoSidedEmission);
  }
  for (const ObjectDesc& o : s.objects) {
    h.pod(o.mesh);
    h.pod(o.material);
    h.str(o.className);
    h.pod(o.classId);
    h.pod(o.instanceId);
    h.pod(o.worldFromObject);
    h.pod(o.labelParent);
  }
  for (const LightDesc& l : s.lights) {
    h.pod(l.type);
    h.pod(l.intensity);
    h.pod(l.position);
    h.pod(l.direction);
    h.pod(l.innerConeRad);
    h.pod(l.outerConeRad);
    h.pod(l.edgeU);
    h.pod(l.edgeV);
  }
  h.pod(s.environment.color);
  h.pod(s.environment.texture);
  h.pod(s.environment.intensity);
  h.pod(s.environment.rotationDeg);
  const RigSpec& r = s.rig;
  for (double v : {double(r.rows), double(r.cols), r.baseline, double(r.width), double(r.height), r.fx, r.fy, r.cx, r.cy,
                   r.hfovDeg, r.focusDistance})
    h.pod(v);
  if (s.rigWorldFromCamera) h.pod(*s.rigWorldFromCamera);
  h.pod(s.seed);
  return h.value();
}

}  // namespace prolit
