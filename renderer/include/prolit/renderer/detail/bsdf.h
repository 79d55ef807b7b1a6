#pragma once
// Internal to the integrators (renderer/src/integrators.cpp), in a header so tests can reach it:
// the BSDFs of opaque materials (Lambertian diffuse, GGX conductor) in world space.
// Thread safety: plain functions of their arguments; values live on the caller's stack.
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/shading.h>

#include <algorithm>

namespace prolit::detail {

// BSDF of an opaque material for directions in world space, wo towards the viewer, wi towards
// the light, n the shading normal on wo's side. Returns f * |cos(wi)| and the sampling pdf.
struct OpaqueBsdf {
  MaterialType type;
  Rgb color;
  float alpha;
  Vec3f n;

  Rgb evalCos(const Vec3f& wo, const Vec3f& wi, float& pdf) const {
    const float cosI = wi.dot(n);
    pdf = 0.0f;
    if (cosI <= 0.0f) return Rgb::Zero();
    if (type == MaterialType::Diffuse) {
      pdf = cosI * kInvPi;
      return color * (kInvPi * cosI);
    }
    if (alpha <= 1e-4f) return Rgb::Zero();  // mirror: delta, never hit by light sampling
    const Vec3f h = (wo + wi).normalized();
    const ShadingFrame fr(n);
    const Vec3f hl = fr.toLocal(h), ol = fr.toLocal(wo), il = fr.toLocal(wi);
    if (ol.z() <= 0.0f) return Rgb::Zero();
    const float dval = ggxD(hl, alpha);
    pdf = dval * hl.z() / (4.0f * std::max(1e-8f, wo.dot(h)));
    return fresnelSchlick(color, wo.dot(h)) * (dval * ggxG(ol, il, alpha) / (4.0f * ol.z()));
  }
};

// `coneWidth`: the camera ray cone's width at the hit in metres, for texture prefiltering (0 = none).
inline OpaqueBsdf opaqueBsdfAt(const CompiledScene& scene, const SurfaceHit& hit, const Vec3f& wo, float coneWidth) {
  const RenderMaterial& m = scene.materialOf(hit.object);
  // Two-sided opaque surfaces: shade on the side the viewer is on.
  const Vec3f n = wo.dot(hit.ng) >= 0.0f ? hit.ns : Vec3f(-hit.ns);
  return OpaqueBsdf{m.type, scene.baseColorAt(m, hit, wo, coneWidth), m.alpha, n};
}

inline bool emitsTowards(const RenderMaterial& m, const SurfaceHit& hit, const Vec3f& d) { return m.twoSidedEmission || d.dot(hit.ng) < 0.0f; }

}  // namespace prolit::detail
