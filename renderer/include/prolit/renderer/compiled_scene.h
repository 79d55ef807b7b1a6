#pragma once
// CompiledScene: the render-ready form of a SceneDesc (Tungsten's TraceableScene). Each mesh is
// built once into its own Embree scene (BVH quality HIGH); each object is an instance of it in a
// top-level scene (LOW + DYNAMIC), so moving an object (setObjectTransform + commit) refits only
// the top level. Materials, lights and the environment are converted to the flat forms the ray
// loop reads.
//
// Ownership: copies everything it needs from the SceneDesc; the SceneDesc may be destroyed.
// Thread safety: intersect/occluded/material lookups are safe from any number of threads;
// setObjectTransform/commit must not run concurrently with rendering.
#include <prolit/core/math.h>
#include <prolit/renderer/environment.h>
#include <prolit/renderer/mip_texture.h>
#include <prolit/scenes/scene_desc.h>

#include <embree3/rtcore.h>

#include <memory>
#include <vector>

namespace prolit {

/// Ray-mask bits: geometry is tagged by material class so that label rays can ignore glass.
inline constexpr unsigned kMaskOpaque = 0x1u;
inline constexpr unsigned kMaskDielectric = 0x2u;
inline constexpr unsigned kMaskAll = 0xFFFFFFFFu;

struct RenderMaterial {
  MaterialType type = MaterialType::Diffuse;
  Rgb baseColor = Rgb::Constant(0.8f);
  int texture = -1;
  float ior = 1.5f;
  Rgb reflectionTint = Rgb::Ones();  ///< KHR_materials_specular colour * factor
  Rgb sigmaA = Rgb::Zero();          ///< absorption coefficient, 1/m
  bool thinWalled = false;
  int priority = 0;
  float alpha = 0.0f;  ///< GGX alpha (conductor); 0 = mirror
  Rgb emission = Rgb::Zero();
  bool twoSidedEmission = false;
};

struct RenderLight {
  LightType type;
  Rgb intensity;  ///< see LightDesc
  Vec3f position, direction;
  float cosInner, cosOuter;
  Vec3f edgeU, edgeV, normal;  ///< rect: emits towards +normal = normalize(edgeU x edgeV)
  float area;
};

/// Surface interaction at a ray hit, in world space.
struct SurfaceHit {
  float t;
  Vec3f p;
  Vec3f ng;  ///< unit geometric normal, outward for closed outward-oriented meshes
  Vec3f ns;  ///< unit shading normal (interpolated), on the same side as ng
  Vec2f uv;
  int object;     ///< index into the scene's objects
  uint32_t prim;  ///< triangle index in the object's mesh
};

class CompiledScene {
 public:
  /// `threads` caps Embree's build threads (0 = all). Throws prolit::Error if Embree fails.
  CompiledScene(const SceneDesc& desc, int threads = 0);
  ~CompiledScene();
  CompiledScene(const CompiledScene&) = delete;
  CompiledScene& operator=(const CompiledScene&) = delete;

  /// Moves object `object`; takes effect at the next commit().
  void setObjectTransform(int object, const Mat4f& worldFromObject);
  void commit();

  /// Closest hit along o + t d for t in (0, tMax) against geometry whose mask overlaps `mask`.
  bool intersect(const Vec3f& o, const Vec3f& d, float tMax, unsigned mask, SurfaceHit& hit) const;
  /// True if anything with a mask overlapping `mask` lies on o + t d for t in (0, tMax).
  bool occluded(const Vec3f& o, const Vec3f& d, float tMax, unsigned mask) const;
  /// Stream version for coherent primary rays: fills hits[i] (object = -1 on a miss).
  void intersectCoherent(const Vec3f* origins, const Vec3f* dirs, int count, unsigned mask, SurfaceHit* hits) const;

  const RenderMaterial& materialOf(int object) const { return materials_[objects_[object].material]; }
  int instanceIdOf(int object) const { return objects_[object].instanceId; }
  int classIdOf(int object) const { return objects_[object].classId; }
  const std::vector<RenderLight>& lights() const { return lights_; }
  const EnvironmentLight& environment() const { return *environment_; }
  /// Diffuse/conductor colour at a hit seen along -wo: baseColor times the texture, prefiltered over
  /// the footprint of a ray cone `coneWidth` metres wide at the hit (0 = a point lookup), see
  /// textureLod.
  Rgb baseColorAt(const RenderMaterial& m, const SurfaceHit& hit, const Vec3f& wo, float coneWidth) const {
    if (m.texture < 0) return m.baseColor;
    const MipTexture& t = textures_[size_t(m.texture)];
    return m.baseColor * t.eval(hit.uv, coneWidth > 0.0f ? textureLod(t, hit, wo, coneWidth) : 0.0f);
  }
  /// Level of detail of a ray cone's footprint (ray cones, Akenine-Moeller et al. 2019): log2 of the
  /// width in texels of the square with the footprint's area (the cone's width stretched by
  /// 1/sqrt(|cos|) on the tilted surface, times the triangle's texel density), minus one (see the
  /// definition). 0 for meshes without uvs.
  float textureLod(const MipTexture& t, const SurfaceHit& hit, const Vec3f& wo, float coneWidth) const;
  int objectCount() const { return static_cast<int>(objects_.size()); }

 private:
  struct Mesh {
    RTCScene scene = nullptr;
    std::vector<Vec3f> normals;
    std::vector<Vec2f> uvs;
    std::vector<uint32_t> indices;
    std::vector<float> uvPerMetre;  // per triangle: sqrt(uv area / object-space area); empty without uvs
  };
  struct Object {
    int mesh, material, instanceId, classId;
    unsigned geomId;
    Mat4f worldFromObject;
    Mat3f normalFromObject;  // inverse transpose of the linear part
    float linearScale;       // cbrt|det| of the linear part: the world length of an object-space metre
  };
  void fillHit(const RTCRayHit& rh, SurfaceHit& hit) const;
  void build(const SceneDesc& desc);  // the constructor's work; it releases everything if this throws
  void releaseEmbree();

  RTCDevice device_ = nullptr;
  std::string embreeError_;  // the first error Embree reported while building (its error callback)
  RTCScene top_ = nullptr;
  std::vector<Mesh> meshes_;
  std::vector<Object> objects_;
  std::vector<int> objectOfGeomId_;
  std::vector<RenderMaterial> materials_;
  std::vector<MipTexture> textures_;  // mip pyramids for material textures, level 0 only otherwise
  std::vector<RenderLight> lights_;
  std::unique_ptr<EnvironmentLight> environment_;
};

/// Offset for spawning a ray at p that leaves the surface with geometric normal ng towards the
/// side of direction d; large enough to escape float error at prolit's scales (|p| < ~100 m).
inline Vec3f offsetRayOrigin(const Vec3f& p, const Vec3f& ng, const Vec3f& d) {
  const float eps = (1.0f + p.cwiseAbs().maxCoeff()) * 0x1p-19f;  // ~16 ulp at |p| = 1 m
  return d.dot(ng) >= 0.0f ? Vec3f(p + eps * ng) : Vec3f(p - eps * ng);
}

}  // namespace prolit
