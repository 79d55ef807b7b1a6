#pragma once
// Internal to the integrators (renderer/src/integrators.cpp), in a header so tests can reach it:
// next-event estimation (one sample per light and the environment, with or without MIS),
// shadow rays through glass, and rect-light hits for BSDF-sampled rays.
// Thread safety: plain functions of their arguments; values live on the caller's stack.
#include <prolit/renderer/detail/bsdf.h>
#include <prolit/renderer/detail/medium_stack.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/render.h>
#include <prolit/renderer/sobol_sampler.h>

#include <cmath>
#include <cstdint>
#include <limits>

namespace prolit::detail {

/// Per-task counters, merged into RenderStats by the caller (no atomics in the ray loop).
struct PathCounters {
  uint64_t rays = 0;
  uint64_t truncated = 0;
  uint64_t mediumOverflows = 0;  ///< paths ended because they entered more nested media than MediumStack holds
};

// Shadow-ray transmittance from p towards direction w over distance dist; `media` is the stack of
// dielectric media p lies in (the path's own, so a surface inside a liquid starts inside it).
// Opaque geometry blocks. With transparentShadows (specular integrator only, see
// validateRenderSettings), dielectrics let the ray pass straight through: each real interface
// (medium priorities decide, as for camera paths: a false interface costs nothing) multiplies by
// its Fresnel transmittance, and every segment is absorbed by the medium in charge there, so
// leaving a liquid inside a glass continues with the glass's absorption.
inline float shadowVisibility(const CompiledScene& scene, const RenderSettings& settings, const MediumStack& media, Vec3f p, const Vec3f& w,
                              float dist, PathCounters& counters, Rgb& transmittance) {
  transmittance = Rgb::Ones();
  if (!settings.transparentShadows) {
    ++counters.rays;
    return scene.occluded(p, w, dist, kMaskAll) ? 0.0f : 1.0f;
  }
  constexpr int kMaxCrossings = 64;
  MediumStack stack = media;
  float remaining = dist;
  for (int step = 0; step < kMaxCrossings; ++step) {
    SurfaceHit h;
    ++counters.rays;
    if (!scene.intersect(p, w, remaining, kMaskAll, h)) {
      if (std::isfinite(remaining)) {
        stack.attenuate(scene, remaining, transmittance);
      } else if ((stack.sigma(scene) > 0.0f).any()) {
        return 0.0f;  // escaping to infinity inside an absorbing medium (an open mesh)
      }
      return (transmittance > 0.0f).any() ? 1.0f : 0.0f;
    }
    const RenderMaterial& m = scene.materialOf(h.object);
    if (m.type != MaterialType::Dielectric) return 0.0f;
    stack.attenuate(scene, h.t, transmittance);
    const Interface f = dielectricInterface(scene, stack, h, w);
    if (!f.passThrough) transmittance *= 1.0f - f.fresnel;  // thin sheets: f.fresnel is 2R / (1 + R)
    if (!m.thinWalled) {
      if (f.entering) {
        if (!stack.push(h.object)) return 0.0f;  // deeper nesting than the stack holds: treated as blocked
      } else {
        stack.remove(h.object);
      }
    }
    if ((transmittance <= 1e-6f).all()) return 0.0f;
    remaining -= h.t;
    p = offsetRayOrigin(h.p, h.ng, w);
  }
  return 0.0f;
}

// Next-event estimation at an opaque surface: one sample per light and one for the
// environment. `mis` weights rect and environment samples against BSDF sampling (path
// integrator); without it the estimate is light sampling only (specular integrator).
// `deltaLightsOnly` leaves out rect lights and the environment (the irradiance cache holds them).
inline Rgb directLighting(const CompiledScene& scene, const RenderSettings& settings, const MediumStack& media, const SurfaceHit& hit,
                          const OpaqueBsdf& bsdf, const Vec3f& wo, SobolSampler& rng, bool mis, PathCounters& counters,
                          bool deltaLightsOnly = false) {
  Rgb L = Rgb::Zero();
  for (const RenderLight& light : scene.lights()) {
    if (deltaLightsOnly && light.type == LightType::Rect) continue;
    Vec3f wi = Vec3f::UnitY();
    float dist = kInf;
    Rgb Li = Rgb::Zero();
    float lightPdf = 0.0f;  // solid angle, for MIS; 0 marks a delta light
    switch (light.type) {
      case LightType::Point:
      case LightType::Spot: {
        const Vec3f toL = light.position - hit.p;
        const float d2 = toL.squaredNorm();
        dist = std::sqrt(d2);
        wi = toL / dist;
        Li = light.intensity / d2;
        if (light.type == LightType::Spot) {
          const float c = (-wi).dot(light.direction);
          const float t = light.cosInner > light.cosOuter ? std::clamp((c - light.cosOuter) / (light.cosInner - light.cosOuter), 0.0f, 1.0f)
                                                          : (c >= light.cosOuter ? 1.0f : 0.0f);
          Li *= t * t;
        }
        break;
      }
      case LightType::Directional:
        wi = -light.direction;
        dist = kInf;
        Li = light.intensity;
        break;
      case LightType::Rect: {
        const Vec2f u = rng.next2D();
        const Vec3f q = light.position + u.x() * light.edgeU + u.y() * light.edgeV;
        const Vec3f toL = q - hit.p;
        const float d2 = toL.squaredNorm();
        dist = std::sqrt(d2);
        wi = toL / dist;
        const float cosL = -wi.dot(light.normal);
        if (cosL <= 0.0f) continue;
        lightPdf = d2 / (cosL * light.area);
        Li = light.intensity / lightPdf;
        dist *= 0.9999f;
        break;
      }
    }
    if ((Li <= 0.0f).all()) continue;
    float bsdfPdf;
    const Rgb f = bsdf.evalCos(wo, wi, bsdfPdf);
    if ((f <= 0.0f).all()) continue;
    Rgb tr;
    const Vec3f origin = offsetRayOrigin(hit.p, hit.ng, wi);
    if (shadowVisibility(scene, settings, media, origin, wi, dist, counters, tr) <= 0.0f) continue;
    const float w = (mis && lightPdf > 0.0f) ? powerHeuristic(lightPdf, bsdfPdf) : 1.0f;
    L += f * Li * tr * w;
  }
  const EnvironmentLight& env = scene.environment();
  // A uniform sky is best left to BSDF sampling in the path integrator (cosine sampling is exact
  // for an unoccluded diffuse surface); MIS against a uniform light sample only adds variance.
  if (!deltaLightsOnly && !env.isBlack() && !(mis && env.isUniform())) {
    Vec3f wi;
    float envPdf;
    Rgb Le;
    if (!mis && env.isUniform()) {  // cosine sampling is the better estimator for a uniform sky
      const ShadingFrame fr(bsdf.n);
      {
        const Vec2f u = rng.next2D();
        wi = fr.toWorld(sampleCosineHemisphere(u.x(), u.y()));
      }
      envPdf = std::max(1e-8f, wi.dot(bsdf.n)) * kInvPi;
      Le = env.eval(wi);
    } else {
      const Vec2f u = rng.next2D();
      Le = env.sample(u.x(), u.y(), wi, envPdf);
    }
    float bsdfPdf;
    const Rgb f = envPdf > 0.0f ? bsdf.evalCos(wo, wi, bsdfPdf) : Rgb::Zero();
    if ((f > 0.0f).any()) {
      Rgb tr;
      const Vec3f origin = offsetRayOrigin(hit.p, hit.ng, wi);
      if (shadowVisibility(scene, settings, media, origin, wi, kInf, counters, tr) > 0.0f) {
        const float w = mis ? powerHeuristic(envPdf, bsdfPdf) : 1.0f;
        L += f * Le * tr * (w / envPdf);
      }
    }
  }
  return L;
}

// Closest rect light hit along a ray in (0, tMax); returns its radiance and pdf data.
inline bool hitRectLight(const CompiledScene& scene, const Vec3f& o, const Vec3f& d, float tMax, Rgb& Le, float& t, float& solidAnglePdf) {
  bool found = false;
  for (const RenderLight& l : scene.lights()) {
    if (l.type != LightType::Rect) continue;
    const float denom = d.dot(l.normal);
    if (denom >= 0.0f) continue;  // back side or parallel: emits only towards +normal
    const float tt = (l.position - o).dot(l.normal) / denom;
    if (!(tt > 0.0f && tt < tMax)) continue;
    const Vec3f q = o + tt * d - l.position;
    const float a = q.dot(l.edgeU) / l.edgeU.squaredNorm(), b = q.dot(l.edgeV) / l.edgeV.squaredNorm();
    if (a < 0.0f || a > 1.0f || b < 0.0f || b > 1.0f) continue;
    tMax = tt;
    t = tt;
    Le = l.intensity;
    solidAnglePdf = tt * tt / (-denom * l.area);
    found = true;
  }
  return found;
}

}  // namespace prolit::detail
