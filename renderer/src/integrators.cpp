#include "integrators.h"

#include "irradiance_cache.h"

#include <prolit/renderer/detail/bsdf.h>
#include <prolit/renderer/detail/light_sampling.h>
#include <prolit/renderer/detail/medium_stack.h>
#include <prolit/renderer/shading.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace prolit::detail {
namespace {

bool intersectFirst(const CompiledScene& scene, const Vec3f& o, const Vec3f& d, const SurfaceHit* firstHit, SurfaceHit& hit,
                    PathCounters& counters) {
  if (firstHit) {
    hit = *firstHit;
    return hit.object >= 0;
  }
  ++counters.rays;
  return scene.intersect(o, d, kInf, kMaskAll, hit);
}

Rgb tracePath(const CompiledScene& scene, const RenderSettings& settings, Vec3f o, Vec3f d, const SurfaceHit* firstHit,
              float coneSpread, SobolSampler& rng, PathCounters& counters) {
  Rgb L = Rgb::Zero(), beta = Rgb::Ones();
  float travelled = 0.0f;  // path length from the camera, while the path is still a cone (see traceRadiance)
  MediumStack media;
  bool specular = true;
  float prevPdf = 0.0f;
  float etaScale = 1.0f;  // product of (n_t/n_i)^2 over refractions, for Russian roulette
  int nonSpecularBounces = 0;
  bool lightOnly = false;  // past maxDiffuseBounces: the path only collects emission it reaches
  int falseHits = 0;  // false interfaces crossed; they do not count as depth, so they are bounded apart
  for (int depth = 0;; ++depth) {
    SurfaceHit hit;
    const bool found = depth == 0 ? intersectFirst(scene, o, d, firstHit, hit, counters)
                                  : (++counters.rays, scene.intersect(o, d, kInf, kMaskAll, hit));
    Rgb Le;
    float tRect, rectPdf;
    if (hitRectLight(scene, o, d, found ? hit.t : kInf, Le, tRect, rectPdf)) {
      L += beta * Le * (specular ? 1.0f : powerHeuristic(prevPdf, rectPdf));
      break;
    }
    if (!found) {
      const EnvironmentLight& env = scene.environment();
      if (!env.isBlack()) L += beta * env.eval(d) * ((specular || env.isUniform()) ? 1.0f : powerHeuristic(prevPdf, env.pdf(d)));
      break;
    }
    media.attenuate(scene, hit.t, beta);
    travelled += hit.t;
    if (depth >= settings.maxDepth) {
      if ((beta > 0.0f).any()) ++counters.truncated;
      break;
    }
    const RenderMaterial& m = scene.materialOf(hit.object);
    const Vec3f wo = -d;
    switch (m.type) {
      case MaterialType::Emitter:
        if (emitsTowards(m, hit, d)) L += beta * m.emission;
        return L;
      case MaterialType::Dielectric: {
        const Interface f = dielectricInterface(scene, media, hit, d);
        if (f.passThrough) {
          if (!transmit(scene, hit, f, o, d, media, beta)) {
            ++counters.mediumOverflows;
            return L;
          }
          --depth;  // a false interface is not a scattering event
          if (++falseHits > settings.maxDepth) {
            ++counters.truncated;
            return L;
          }
          continue;
        }
        Vec3f scattered;
        const float u = rng.next1D();
        const bool reflected = m.thinWalled ? (u < f.fresnel && (scattered = reflect(d, f.n).normalized(), true))
                                            : sampleSmoothDielectric(d, f.n, f.eta, u, scattered);
        if (reflected) {
          d = scattered;
          o = offsetRayOrigin(hit.p, hit.ng, d);
          beta *= m.reflectionTint;
        } else {
          if (!transmit(scene, hit, f, o, d, media, beta)) {
            ++counters.mediumOverflows;
            return L;
          }
          if (!m.thinWalled) etaScale *= f.eta * f.eta;
        }
        specular = true;
        break;
      }
      case MaterialType::Diffuse:
      case MaterialType::Conductor: {
        const OpaqueBsdf bsdf = opaqueBsdfAt(scene, hit, wo, coneSpread * travelled);
        if (m.type == MaterialType::Conductor && m.alpha <= 1e-4f) {
          d = reflect(d, bsdf.n).normalized();
          beta *= fresnelSchlick(bsdf.color, wo.dot(bsdf.n));
          o = offsetRayOrigin(hit.p, hit.ng, d);
          specular = true;
          break;
        }
        coneSpread = 0.0f;  // past a diffuse or glossy bounce textures are point-sampled
        if (lightOnly) return L;
        L += beta * directLighting(scene, settings, media, hit, bsdf, wo, rng, /*mis=*/true, counters);
        // Past the last allowed bounce the continuation is still traced, but only for the light it
        // hits (sky, rect lights, emitters): that is the BSDF-sampled half of this vertex's direct
        // light under MIS (all of it for a uniform sky), which Cycles' diffuse-bounce limit keeps too.
        if (++nonSpecularBounces > settings.maxDiffuseBounces) lightOnly = true;
        const ShadingFrame fr(bsdf.n);
        Vec3f wi;
        if (m.type == MaterialType::Diffuse) {
          const Vec2f u = rng.next2D();
          wi = fr.toWorld(sampleCosineHemisphere(u.x(), u.y()));
        } else {
          const Vec2f u = rng.next2D();
          const Vec3f h = fr.toWorld(ggxSampleH(u.x(), u.y(), m.alpha));
          wi = reflect(d, h).normalized();
        }
        PROLIT_DEBUG_CHECK(std::abs(wi.squaredNorm() - 1.0f) < 1e-3f, "sampled direction of length {}", wi.norm());
        float pdf;
        const Rgb f = bsdf.evalCos(wo, wi, pdf);
        if (!(pdf > 0.0f) || (f <= 0.0f).all()) return L;
        beta *= f / pdf;
        PROLIT_DEBUG_CHECK(beta.allFinite(), "path throughput ({}, {}, {}) after a pdf of {}", beta.x(), beta.y(), beta.z(), pdf);
        prevPdf = pdf;
        specular = false;
        d = wi;
        o = offsetRayOrigin(hit.p, hit.ng, d);
        break;
      }
    }
    if (depth >= 3) {
      // Russian roulette (pbrt-v4): survive with probability max(beta) once the throughput,
      // with the radiance scaling of refraction undone, drops below 1. Lossless glass keeps
      // beta * etaScale = 1 and is never terminated early.
      const float q = (beta * etaScale).maxCoeff();
      if (q < 1.0f) {
        if (!(q > 0.0f) || rng.next1D() >= q) return L;
        beta /= q;
      }
    }
  }
  return L;
}

constexpr float kSplitThreshold = 0.02f;     // split when the weaker branch carries > 2% of the light
constexpr float kRouletteThreshold = 0.01f;  // roulette branches below 1% throughput

struct SpecularTask {
  Vec3f o, d;
  Rgb beta;
  MediumStack media;
  int depth;
  float travelled, coneSpread;  // path length from the camera; the cone's spread (0 past a glossy bounce)
};

Rgb traceSpecular(const CompiledScene& scene, const RenderSettings& settings, const IrradianceCache* cache, const Vec3f& o0,
                  const Vec3f& d0, const SurfaceHit* firstHit, float coneSpread0, SobolSampler& rng, PathCounters& counters) {
  // Depth-first over the split tree with a fixed-size stack: at most splitDepth pending branches.
  constexpr int kMaxSplits = 8;
  SpecularTask stack[kMaxSplits + 1];
  int top = 0;
  const int splitBudget = std::clamp(settings.splitDepth, 0, kMaxSplits);
  int splitsUsed = 0;
  stack[top++] = SpecularTask{o0, d0, Rgb::Ones(), MediumStack{}, 0, 0.0f, coneSpread0};
  Rgb L = Rgb::Zero();
  bool first = true;
  while (top > 0) {
    SpecularTask task = stack[--top];
    Vec3f o = task.o, d = task.d;
    Rgb beta = task.beta;
    MediumStack media = task.media;
    float travelled = task.travelled, coneSpread = task.coneSpread;
    for (int depth = task.depth, falseHits = 0;; ++depth) {
      SurfaceHit hit;
      bool found;
      if (first) {
        found = intersectFirst(scene, o, d, firstHit, hit, counters);
        first = false;
      } else {
        ++counters.rays;
        found = scene.intersect(o, d, kInf, kMaskAll, hit);
      }
      Rgb Le;
      float tRect, rectPdf;
      if (hitRectLight(scene, o, d, found ? hit.t : kInf, Le, tRect, rectPdf)) {
        L += beta * Le;
        break;
      }
      if (!found) {
        L += beta * scene.environment().eval(d);
        break;
      }
      media.attenuate(scene, hit.t, beta);
      travelled += hit.t;
      if (depth >= settings.maxDepth) {
        if ((beta > 0.0f).any()) ++counters.truncated;
        break;
      }
      // Russian roulette on faint branches (survival proportional to throughput): unbiased, and
      // the noise it adds sits where the branch contributes little.
      if (const float q = beta.maxCoeff() / kRouletteThreshold; q < 1.0f) {
        if (!(q > 0.0f) || rng.next1D() >= q) break;
        beta /= q;
      }
      const RenderMaterial& m = scene.materialOf(hit.object);
      const Vec3f wo = -d;
      if (m.type == MaterialType::Emitter) {
        if (emitsTowards(m, hit, d)) L += beta * m.emission;
        break;
      }
      if (m.type == MaterialType::Dielectric) {
        const Interface f = dielectricInterface(scene, media, hit, d);
        if (f.passThrough) {
          if (!transmit(scene, hit, f, o, d, media, beta)) {
            ++counters.mediumOverflows;
            break;
          }
          --depth;  // a false interface is not a scattering event
          if (++falseHits > settings.maxDepth) {
            ++counters.truncated;
            break;
          }
          continue;
        }
        // Split only where both branches carry visible energy: a 4% reflection of a 4% branch is
        // left to the stochastic choice, which keeps the ray count close to linear in depth.
        const float weaker = std::min(f.fresnel, 1.0f - f.fresnel) * beta.maxCoeff();
        const bool canSplit = splitsUsed < splitBudget && weaker > kSplitThreshold;
        if (canSplit) {
          ++splitsUsed;
          SpecularTask refl{o, d, beta * f.fresnel * m.reflectionTint, media, depth + 1, travelled, coneSpread};
          reflectAt(scene, hit, f, refl.o, refl.d);
          stack[top++] = refl;
          beta *= (1.0f - f.fresnel);
          if (!transmit(scene, hit, f, o, d, media, beta)) {
            ++counters.mediumOverflows;
            break;
          }
        } else if (rng.next1D() < f.fresnel) {
          reflectAt(scene, hit, f, o, d);
          beta *= m.reflectionTint;
        } else if (!transmit(scene, hit, f, o, d, media, beta)) {
          ++counters.mediumOverflows;
          break;
        }
        continue;
      }
      const OpaqueBsdf bsdf = opaqueBsdfAt(scene, hit, wo, coneSpread * travelled);
      if (m.type == MaterialType::Conductor && m.alpha <= 1e-4f) {
        d = reflect(d, bsdf.n).normalized();
        beta *= fresnelSchlick(bsdf.color, wo.dot(bsdf.n));
        o = offsetRayOrigin(hit.p, hit.ng, d);
        continue;
      }
      if (m.type == MaterialType::Conductor) {
        // Glossy metal: delta lights by next-event estimation, everything else (sky, rect lights,
        // the scene it reflects) by one GGX-sampled continuation, so it is counted once.
        L += beta * directLighting(scene, settings, media, hit, bsdf, wo, rng, /*mis=*/false, counters, /*deltaLightsOnly=*/true);
        const Vec2f u = rng.next2D();
        const Vec3f wi = reflect(d, ShadingFrame(bsdf.n).toWorld(ggxSampleH(u.x(), u.y(), m.alpha))).normalized();
        float pdf;
        const Rgb f = bsdf.evalCos(wo, wi, pdf);
        if (!(pdf > 0.0f) || (f <= 0.0f).all()) break;
        beta *= f / pdf;
        d = wi;
        o = offsetRayOrigin(hit.p, hit.ng, d);
        coneSpread = 0.0f;  // past a glossy bounce textures are point-sampled, as in tracePath
        continue;
      }
      Rgb E;
      if (cache && m.type == MaterialType::Diffuse && cache->lookup(hit.p, bsdf.n, E)) {
        // The cache holds everything but delta lights, which keep their sharp shadows per point.
        L += beta * (bsdf.color * kInvPi * E + directLighting(scene, settings, media, hit, bsdf, wo, rng, /*mis=*/false, counters,
                                                               /*deltaLightsOnly=*/true));
      } else {
        L += beta * directLighting(scene, settings, media, hit, bsdf, wo, rng, /*mis=*/false, counters);
      }
      break;
    }
  }
  return L;
}

}  // namespace

Rgb traceRadiance(const CompiledScene& scene, const RenderSettings& settings, const IrradianceCache* cache, const Vec3f& o, const Vec3f& d,
                  const SurfaceHit* firstHit, float coneSpread, SobolSampler& rng, PathCounters& counters) {
  switch (settings.integrator) {
    case IntegratorType::Path:
      return tracePath(scene, settings, o, d, firstHit, coneSpread, rng, counters);
    case IntegratorType::Specular:
      return traceSpecular(scene, settings, cache, o, d, firstHit, coneSpread, rng, counters);
  }
  return Rgb::Zero();
}

}  // namespace prolit::detail
