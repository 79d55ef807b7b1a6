#include <prolit/core/error.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/scenes/import.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace prolit {
namespace {

// Embree's error callback. While a scene is built the first message is kept and the constructor
// throws it (naming the scene); errors later, in the ray queries, would be prolit bugs (rays are
// checked, see setupRay) and are printed.
void embreeError(void* user, RTCError code, const char* str) {
  auto* first = static_cast<std::string*>(user);
  if (first && first->empty()) *first = fmt::format("error {}: {}", int(code), str ? str : "");
  std::fprintf(stderr, "prolit: embree error %d: %s\n", int(code), str ? str : "");
}

RenderMaterial compileMaterial(const MaterialDesc& m) {
  RenderMaterial r;
  r.type = m.type;
  r.baseColor = m.baseColor;
  r.texture = m.baseColorTexture;
  r.ior = m.ior;
  r.reflectionTint = m.specularTint * m.specularFactor;
  // Beer-Lambert: transmittance attenuationColor after attenuationDistance metres.
  if (std::isfinite(m.attenuationDistance))
    r.sigmaA = -m.attenuationColor.max(1e-6f).log() / m.attenuationDistance;
  r.thinWalled = m.thinWalled;
  r.priority = m.mediumPriority;
  r.alpha = m.roughness * m.roughness;
  r.emission = m.emission;
  r.twoSidedEmission = m.twoSidedEmission;
  return r;
}

RenderLight compileLight(const LightDesc& l) {
  RenderLight r{};
  r.type = l.type;
  r.intensity = l.intensity;
  r.position = l.position;
  r.direction = l.direction.normalized();
  r.cosInner = std::cos(l.innerConeRad);
  r.cosOuter = std::cos(l.outerConeRad);
  r.edgeU = l.edgeU;
  r.edgeV = l.edgeV;
  const Vec3f c = l.edgeU.cross(l.edgeV);
  r.area = c.norm();
  r.normal = r.area > 0.0f ? Vec3f(c / r.area) : Vec3f(0, 1, 0);
  return r;
}

}  // namespace

CompiledScene::CompiledScene(const SceneDesc& desc, int threads) {
  // max_isa=avx2: Embree's AVX-512 kernels round some hit distances and barycentrics differently
  // from its AVX2 ones, so without the cap a machine with AVX-512 writes other bytes than one
  // without (measured: 131 of the golden outputs differ). With it every machine with AVX2 renders
  // the same bytes; machines without AVX2 use their best ISA below it.
  const std::string config = threads > 0 ? fmt::format("threads={},max_isa=avx2", threads) : std::string("max_isa=avx2");
  device_ = rtcNewDevice(config.empty() ? nullptr : config.c_str());
  if (!device_) fail(desc.source, "cannot create the Embree device (error {})", int(rtcGetDeviceError(nullptr)));
  rtcSetDeviceErrorFunction(device_, embreeError, &embreeError_);
  try {
    build(desc);
  } catch (...) {
    releaseEmbree();  // the destructor does not run for a constructor that throws
    throw;
  }
  if (!embreeError_.empty()) {
    const std::string what = embreeError_;
    releaseEmbree();
    fail(desc.source, "Embree could not build the scene ({})", what);
  }
  rtcSetDeviceErrorFunction(device_, embreeError, nullptr);  // later errors: printed (see embreeError)
}

void CompiledScene::build(const SceneDesc& desc) {
  // Refraction must see back faces from inside the glass; the Debian build never culls, but a
  // custom Embree with culling would silently break every glass object.
  if (rtcGetDeviceProperty(device_, RTC_DEVICE_PROPERTY_BACKFACE_CULLING_ENABLED))
    fail("embree", "this Embree build culls back faces; prolit needs a build without EMBREE_BACKFACE_CULLING");

  std::vector<bool> materialTexture(desc.textures.size(), false);
  for (const MaterialDesc& m : desc.materials)
    if (m.baseColorTexture >= 0 && size_t(m.baseColorTexture) < desc.textures.size()) materialTexture[size_t(m.baseColorTexture)] = true;
  for (size_t i = 0; i < desc.textures.size(); ++i) textures_.emplace_back(desc.textures[i], materialTexture[i]);
  for (const MaterialDesc& m : desc.materials) materials_.push_back(compileMaterial(m));
  for (const LightDesc& l : desc.lights) lights_.push_back(compileLight(l));
  const TextureData* envMap = desc.environment.texture >= 0 ? &textures_[desc.environment.texture].level(0) : nullptr;
  environment_ = std::make_unique<EnvironmentLight>(desc.environment, envMap);

  for (const MeshData& md : desc.meshes) {
    // Embree trusts its buffers: out-of-range indices or NaN vertices must never reach it, whoever
    // built the SceneDesc (loaders check too; generated scenes may not). Structure only: the
    // edge analysis is the loader's job.
    checkMeshStructure(md);
    Mesh mesh;
    mesh.scene = rtcNewScene(device_);
    rtcSetSceneBuildQuality(mesh.scene, RTC_BUILD_QUALITY_HIGH);
    // Closed glass meshes must not leak rays through shared edges (Mitsuba #1149).
    rtcSetSceneFlags(mesh.scene, RTC_SCENE_FLAG_ROBUST);
    RTCGeometry geom = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_TRIANGLE);
    auto* v = static_cast<float*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_VERTEX, 0, RTC_FORMAT_FLOAT3, 3 * sizeof(float), md.positions.size()));
    for (size_t i = 0; i < md.positions.size(); ++i) {
      v[3 * i] = md.positions[i].x();
      v[3 * i + 1] = md.positions[i].y();
      v[3 * i + 2] = md.positions[i].z();
    }
    auto* idx = static_cast<uint32_t*>(
        rtcSetNewGeometryBuffer(geom, RTC_BUFFER_TYPE_INDEX, 0, RTC_FORMAT_UINT3, 3 * sizeof(uint32_t), md.triangleCount()));
    std::copy(md.indices.begin(), md.indices.end(), idx);
    rtcCommitGeometry(geom);
    rtcAttachGeometry(mesh.scene, geom);
    rtcReleaseGeometry(geom);
    rtcCommitScene(mesh.scene);
    mesh.normals = md.normals;
    mesh.uvs = md.uvs;
    mesh.indices = md.indices;
    if (!md.uvs.empty()) {
      mesh.uvPerMetre.resize(md.triangleCount());
      for (size_t t = 0; t < md.triangleCount(); ++t) {
        const uint32_t* tri = &md.indices[3 * t];
        const Vec3f e1 = md.positions[tri[1]] - md.positions[tri[0]], e2 = md.positions[tri[2]] - md.positions[tri[0]];
        const Vec2f f1 = md.uvs[tri[1]] - md.uvs[tri[0]], f2 = md.uvs[tri[2]] - md.uvs[tri[0]];
        const float area = e1.cross(e2).norm(), uvArea = std::abs(f1.x() * f2.y() - f1.y() * f2.x());
        mesh.uvPerMetre[t] = area > 0.0f && std::isfinite(uvArea / area) ? std::sqrt(uvArea / area) : 0.0f;
      }
    }
    meshes_.push_back(std::move(mesh));
  }

  top_ = rtcNewScene(device_);
  rtcSetSceneBuildQuality(top_, RTC_BUILD_QUALITY_LOW);
  rtcSetSceneFlags(top_, RTC_SCENE_FLAG_DYNAMIC | RTC_SCENE_FLAG_ROBUST);
  for (size_t i = 0; i < desc.objects.size(); ++i) {
    const ObjectDesc& od = desc.objects[i];
    RTCGeometry inst = rtcNewGeometry(device_, RTC_GEOMETRY_TYPE_INSTANCE);
    rtcSetGeometryInstancedScene(inst, meshes_[od.mesh].scene);
    const bool glass = desc.materials[od.material].type == MaterialType::Dielectric;
    rtcSetGeometryMask(inst, glass ? kMaskDielectric : kMaskOpaque);
    const ObjectDesc& labelled = od.labelParent >= 0 ? desc.objects[od.labelParent] : od;  // parts label as their object
    Object o{od.mesh, od.material, labelled.instanceId, labelled.classId, 0u, od.worldFromObject, Mat3f::Identity(), 1.0f};
    o.geomId = rtcAttachGeometry(top_, inst);
    rtcReleaseGeometry(inst);
    if (objectOfGeomId_.size() <= o.geomId) objectOfGeomId_.resize(o.geomId + 1, -1);
    objectOfGeomId_[o.geomId] = int(i);
    objects_.push_back(o);
    setObjectTransform(int(i), od.worldFromObject);
  }
  commit();
}

CompiledScene::~CompiledScene() { releaseEmbree(); }

void CompiledScene::releaseEmbree() {
  if (top_) rtcReleaseScene(top_);
  top_ = nullptr;
  for (Mesh& m : meshes_)
    if (m.scene) rtcReleaseScene(m.scene);
  meshes_.clear();
  if (device_) rtcReleaseDevice(device_);
  device_ = nullptr;
}

void CompiledScene::setObjectTransform(int object, const Mat4f& worldFromObject) {
  Object& o = objects_[object];
  o.worldFromObject = worldFromObject;
  o.normalFromObject = worldFromObject.topLeftCorner<3, 3>().inverse().transpose();
  o.linearScale = std::cbrt(std::abs(worldFromObject.topLeftCorner<3, 3>().determinant()));
  RTCGeometry inst = rtcGetGeometry(top_, o.geomId);
  rtcSetGeometryTransform(inst, 0, RTC_FORMAT_FLOAT4X4_COLUMN_MAJOR, worldFromObject.data());
  rtcCommitGeometry(inst);
}

void CompiledScene::commit() { rtcCommitScene(top_); }

namespace {
inline void setupRay(RTCRayHit& rh, const Vec3f& o, const Vec3f& d, float tMax, unsigned mask) {
#if !defined(NDEBUG) || defined(PROLIT_DEBUG_CHECKS)
  // Embree aborts on non-finite rays; inputs are validated at the boundary, so one here is a bug.
  PROLIT_CHECK(o.allFinite() && d.allFinite() && std::abs(d.squaredNorm() - 1.0f) < 1e-3f && !(tMax < 0.0f),
               "ray o=({}, {}, {}) d=({}, {}, {}) tMax={}", o.x(), o.y(), o.z(), d.x(), d.y(), d.z(), tMax);
#endif
  rh.ray.org_x = o.x();
  rh.ray.org_y = o.y();
  rh.ray.org_z = o.z();
  rh.ray.tnear = 0.0f;
  rh.ray.dir_x = d.x();
  rh.ray.dir_y = d.y();
  rh.ray.dir_z = d.z();
  rh.ray.time = 0.0f;
  rh.ray.tfar = tMax;
  // The Debian Embree is built with ray masks: a zero mask would miss everything.
  rh.ray.mask = mask;
  rh.ray.id = 0;
  rh.ray.flags = 0;
  rh.hit.geomID = RTC_INVALID_GEOMETRY_ID;
  rh.hit.instID[0] = RTC_INVALID_GEOMETRY_ID;
}
}  // namespace

void CompiledScene::fillHit(const RTCRayHit& rh, SurfaceHit& hit) const {
  const int object = objectOfGeomId_[rh.hit.instID[0]];
  const Object& o = objects_[object];
  const Mesh& m = meshes_[o.mesh];
  hit.object = object;
  hit.prim = rh.hit.primID;
  hit.t = rh.ray.tfar;
  hit.p = Vec3f(rh.ray.org_x, rh.ray.org_y, rh.ray.org_z) + rh.ray.tfar * Vec3f(rh.ray.dir_x, rh.ray.dir_y, rh.ray.dir_z);
  const Vec3f ngObj(rh.hit.Ng_x, rh.hit.Ng_y, rh.hit.Ng_z);
  hit.ng = (o.normalFromObject * ngObj).normalized();
  const uint32_t* tri = &m.indices[3 * size_t(rh.hit.primID)];
  const float u = rh.hit.u, v = rh.hit.v, w = 1.0f - u - v;
  if (!m.normals.empty()) {
    const Vec3f nsObj = w * m.normals[tri[0]] + u * m.normals[tri[1]] + v * m.normals[tri[2]];
    Vec3f ns = (o.normalFromObject * nsObj);
    const float len = ns.norm();
    ns = len > 0.0f ? Vec3f(ns / len) : hit.ng;
    hit.ns = ns.dot(hit.ng) < 0.0f ? Vec3f(-ns) : ns;
  } else {
    hit.ns = hit.ng;
  }
  hit.uv = m.uvs.empty() ? Vec2f(u, v) : Vec2f(w * m.uvs[tri[0]] + u * m.uvs[tri[1]] + v * m.uvs[tri[2]]);
}

bool CompiledScene::intersect(const Vec3f& o, const Vec3f& d, float tMax, unsigned mask, SurfaceHit& hit) const {
  alignas(16) RTCRayHit rh;
  setupRay(rh, o, d, tMax, mask);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcIntersect1(top_, &ctx, &rh);
  if (rh.hit.geomID == RTC_INVALID_GEOMETRY_ID) return false;
  fillHit(rh, hit);
  return true;
}

bool CompiledScene::occluded(const Vec3f& o, const Vec3f& d, float tMax, unsigned mask) const {
  alignas(16) RTCRayHit rh;
  setupRay(rh, o, d, tMax, mask);
  RTCIntersectContext ctx;
  rtcInitIntersectContext(&ctx);
  rtcOccluded1(top_, &ctx, &rh.ray);
  return rh.ray.tfar < 0.0f;
}

void CompiledScene::intersectCoherent(const Vec3f* origins, const Vec3f* dirs, int count, unsigned mask, SurfaceHit* hits) const {
  constexpr int kBatch = 256;
  alignas(16) RTCRayHit rays[kBatch];
  for (int start = 0; start < count; start += kBatch) {
    const int n = std::min(kBatch, count - start);
    for (int i = 0; i < n; ++i) setupRay(rays[i], origins[start + i], dirs[start + i], std::numeric_limits<float>::infinity(), mask);
    RTCIntersectContext ctx;
    rtcInitIntersectContext(&ctx);
    ctx.flags = RTC_INTERSECT_CONTEXT_FLAG_COHERENT;
    rtcIntersect1M(top_, &ctx, rays, unsigned(n), sizeof(RTCRayHit));
    for (int i = 0; i < n; ++i) {
      if (rays[i].hit.geomID == RTC_INVALID_GEOMETRY_ID)
        hits[start + i].object = -1;
      else
        fillHit(rays[i], hits[start + i]);
    }
  }
}

float CompiledScene::textureLod(const MipTexture& t, const SurfaceHit& hit, const Vec3f& wo, float coneWidth) const {
  const Object& o = objects_[size_t(hit.object)];
  const Mesh& m = meshes_[size_t(o.mesh)];
  if (m.uvPerMetre.empty() || !(o.linearScale > 0.0f)) return 0.0f;
  const float cosTheta = std::max(std::abs(wo.dot(hit.ng)), 1e-3f);
  const float texels = coneWidth / std::sqrt(cosTheta) * (m.uvPerMetre[hit.prim] / o.linearScale) * t.texelsPerUv();
  // One level finer than the footprint's width: a bilinear lookup of level k blurs with a standard
  // deviation of about 0.5 * 2^k texels, a box of width W with 0.29 W, so the two match at
  // k = log2(W) - 0.8. Measured on the Cycles comparison scene at 2 spp, -1 gives the best PSNR
  // (0 over-blurs: +0.6 dB over point lookups instead of +1.3 dB).
  constexpr float kLodBias = -1.0f;
  return texels > 0.0f ? std::log2(texels) + kLodBias : 0.0f;
}

}  // namespace prolit
