#include "integrators.h"

#include <prolit/renderer/shading.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace prolit::detail {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();

// The stack of dielectric media a path is inside, for nested and touching media (Schmidt and
// Budge 2002, "Simple nested dielectrics"): where volumes overlap, the one with the highest
// priority is the medium; crossing the surface of a lower-priority object inside it is a "false"
// interface that the ray passes straight through.
struct MediumStack {
  static constexpr int kMax = 8;
  int count = 0;
  int objects[kMax];

  int current(const CompiledScene& s) const {  // object index of the effective medium, -1 = air
    int best = -1, bestPriority = std::numeric_limits<int>::min();
    for (int i = 0; i < count; ++i) {
      const int p = s.materialOf(objects[i]).priority;
      if (p >= bestPriority) {  // later (inner) entries win ties
        best = objects[i];
        bestPriority = p;
      }
    }
    return best;
  }
  bool contains(int object) const {
    for (int i = 0; i < count; ++i)
      if (objects[i] == object) return true;
    return false;
  }
  void push(int object) {
    if (count < kMax) objects[count++] = object;
  }
  void remove(int object) {
    for (int i = count - 1; i >= 0; --i)
      if (objects[i] == object) {
        for (int j = i; j + 1 < count; ++j) objects[j] = objects[j + 1];
        --count;
        return;
      }
  }
  float ior(const CompiledScene& s) const {
    const int m = current(s);
    return m < 0 ? 1.0f : s.materialOf(m).ior;
  }
  Rgb sigma(const CompiledScene& s) const {
    const int m = current(s);
    return m < 0 ? Rgb::Zero() : s.materialOf(m).sigmaA;
  }
  /// Beer-Lambert attenuation of beta over t metres of the current medium.
  void attenuate(const CompiledScene& s, float t, Rgb& beta) const {
    if (count == 0) return;
    const Rgb sg = sigma(s);
    if ((sg > 0.0f).any()) beta *= (-sg * t).exp();
  }
};

// Outcome of meeting a dielectric surface: the interface seen by the ray.
struct Interface {
  bool passThrough;  // false interface (nested media) or thin sheet transmission only
  float fresnel;     // reflectance
  float eta;         // n_t / n_i
  float cosT;
  Vec3f n;           // shading normal facing the incident side
  bool entering;
};

Interface dielectricInterface(const CompiledScene& scene, const MediumStack& media, const SurfaceHit& hit, const Vec3f& d) {
  const RenderMaterial& m = scene.materialOf(hit.object);
  Interface f{};
  f.entering = d.dot(hit.ng) < 0.0f;
  f.n = f.entering ? hit.ns : Vec3f(-hit.ns);
  float cosI = -d.dot(f.n);
  if (cosI <= 0.0f) {  // shading normal on the wrong side of the ray: fall back to the geometric normal
    f.n = f.entering ? hit.ng : Vec3f(-hit.ng);
    cosI = -d.dot(f.n);
  }
  if (m.thinWalled) {
    // Thin sheet: transmission leaves the direction unchanged; the reflectance includes the
    // sheet's infinite internal reflections, R' = 2R / (1 + R) (no absorption).
    const float r = fresnelDielectric(cosI, m.ior);
    f.fresnel = 2.0f * r / (1.0f + r);
    f.eta = 1.0f;
    f.cosT = cosI;
    f.passThrough = false;
    return f;
  }
  const int cur = media.current(scene);
  float n1, n2;
  if (f.entering) {
    if (cur >= 0 && scene.materialOf(cur).priority > m.priority) {
      f.passThrough = true;
      return f;
    }
    n1 = media.ior(scene);
    n2 = m.ior;
  } else {
    if (cur != hit.object && media.contains(hit.object)) {  // leaving a medium that is not in charge
      f.passThrough = true;
      return f;
    }
    MediumStack outside = media;
    outside.remove(hit.object);
    n1 = m.ior;
    n2 = outside.ior(scene);
  }
  f.eta = n2 / n1;
  f.fresnel = fresnelDielectric(cosI, f.eta, f.cosT);
  f.passThrough = false;
  return f;
}

// Moves the ray through a dielectric interface: updates direction, origin, medium stack and the
// radiance scaling (n1/n2)^2 of transmission (solid-angle compression).
void transmit(const CompiledScene& scene, const SurfaceHit& hit, const Interface& f, Vec3f& o, Vec3f& d, MediumStack& media,
              Rgb& beta) {
  if (!f.passThrough && !scene.materialOf(hit.object).thinWalled) {
    d = refract(d, f.n, f.eta, f.cosT);
    beta /= (f.eta * f.eta);
  }
  if (!scene.materialOf(hit.object).thinWalled) {
    if (f.entering)
      media.push(hit.object);
    else
      media.remove(hit.object);
  }
  o = offsetRayOrigin(hit.p, hit.ng, d);
}

void reflectAt(const CompiledScene& scene, const SurfaceHit& hit, const Interface& f, Vec3f& o, Vec3f& d) {
  d = reflect(d, f.n).normalized();
  o = offsetRayOrigin(hit.p, hit.ng, d);
}

// Shadow-ray transmittance from p towards direction w over distance dist. Opaque geometry
// blocks; with transparentShadows, dielectrics attenuate by Fresnel transmittance and
// Beer-Lambert absorption along the straight segment.
float shadowVisibility(const CompiledScene& scene, const RenderSettings& settings, Vec3f p, const Vec3f& w, float dist,
                       PathCounters& counters, Rgb& transmittance) {
  transmittance = Rgb::Ones();
  if (!settings.transparentShadows) {
    ++counters.rays;
    return scene.occluded(p, w, dist, kMaskAll) ? 0.0f : 1.0f;
  }
  float remaining = dist;
  int inside = 0;
  Rgb sigma = Rgb::Zero();
  for (int step = 0; step < 32; ++step) {
    SurfaceHit h;
    ++counters.rays;
    if (!scene.intersect(p, w, remaining, kMaskAll, h)) return 1.0f;
    const RenderMaterial& m = scene.materialOf(h.object);
    if (m.type != MaterialType::Dielectric) return 0.0f;
    if (inside > 0) transmittance *= (-sigma * h.t).exp();
    const float cosI = std::abs(w.dot(h.ns));
    const bool entering = w.dot(h.ng) < 0.0f;
    const float eta = m.thinWalled ? m.ior : (entering ? m.ior : 1.0f / m.ior);
    const float r = fresnelDielectric(cosI, eta);
    transmittance *= m.thinWalled ? (1.0f - 2.0f * r / (1.0f + r)) : (1.0f - r);
    if (!m.thinWalled) {
      inside += entering ? 1 : -1;
      sigma = entering ? m.sigmaA : Rgb::Zero();
    }
    if ((transmittance <= 1e-6f).all()) return 0.0f;
    remaining -= h.t;
    p = offsetRayOrigin(h.p, h.ng, w);
  }
  return 0.0f;
}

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
    const Frame fr(n);
    const Vec3f hl = fr.toLocal(h), ol = fr.toLocal(wo), il = fr.toLocal(wi);
    if (ol.z() <= 0.0f) return Rgb::Zero();
    const float dval = ggxD(hl, alpha);
    pdf = dval * hl.z() / (4.0f * std::max(1e-8f, wo.dot(h)));
    return fresnelSchlick(color, wo.dot(h)) * (dval * ggxG(ol, il, alpha) / (4.0f * ol.z()));
  }
};

// Next-event estimation at an opaque surface: one sample per light and one for the
// environment. `mis` weights rect and environment samples against BSDF sampling (path
// integrator); without it the estimate is light sampling only (specular integrator).
Rgb directLighting(const CompiledScene& scene, const RenderSettings& settings, const SurfaceHit& hit, const OpaqueBsdf& bsdf,
                   const Vec3f& wo, Sampler& rng, bool mis, PathCounters& counters) {
  Rgb L = Rgb::Zero();
  for (const RenderLight& light : scene.lights()) {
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
    if (shadowVisibility(scene, settings, origin, wi, dist, counters, tr) <= 0.0f) continue;
    const float w = (mis && lightPdf > 0.0f) ? powerHeuristic(lightPdf, bsdfPdf) : 1.0f;
    L += f * Li * tr * w;
  }
  const EnvironmentLight& env = scene.environment();
  // A uniform sky is best left to BSDF sampling in the path integrator (cosine sampling is exact
  // for an unoccluded diffuse surface); MIS against a uniform light sample only adds variance.
  if (!env.isBlack() && !(mis && env.isUniform())) {
    Vec3f wi;
    float envPdf;
    Rgb Le;
    if (!mis && env.isUniform()) {  // cosine sampling is the better estimator for a uniform sky
      const Frame fr(bsdf.n);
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
      if (shadowVisibility(scene, settings, origin, wi, kInf, counters, tr) > 0.0f) {
        const float w = mis ? powerHeuristic(envPdf, bsdfPdf) : 1.0f;
        L += f * Le * tr * (w / envPdf);
      }
    }
  }
  return L;
}

// Closest rect light hit along a ray in (0, tMax); returns its radiance and pdf data.
bool hitRectLight(const CompiledScene& scene, const Vec3f& o, const Vec3f& d, float tMax, Rgb& Le, float& t, float& solidAnglePdf) {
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

OpaqueBsdf opaqueBsdfAt(const CompiledScene& scene, const SurfaceHit& hit, const Vec3f& wo) {
  const RenderMaterial& m = scene.materialOf(hit.object);
  // Two-sided opaque surfaces: shade on the side the viewer is on.
  const Vec3f n = wo.dot(hit.ng) >= 0.0f ? hit.ns : Vec3f(-hit.ns);
  return OpaqueBsdf{m.type, scene.baseColorAt(m, hit.uv), m.alpha, n};
}

bool emitsTowards(const RenderMaterial& m, const SurfaceHit& hit, const Vec3f& d) { return m.twoSidedEmission || d.dot(hit.ng) < 0.0f; }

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
              Sampler& rng, PathCounters& counters) {
  Rgb L = Rgb::Zero(), beta = Rgb::Ones();
  MediumStack media;
  bool specular = true;
  float prevPdf = 0.0f;
  float etaScale = 1.0f;  // product of (n_t/n_i)^2 over refractions, for Russian roulette
  int nonSpecularBounces = 0;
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
          transmit(scene, hit, f, o, d, media, beta);
          --depth;  // a false interface is not a scattering event
          if (depth < -settings.maxDepth) return L;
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
          transmit(scene, hit, f, o, d, media, beta);
          if (!m.thinWalled) etaScale *= f.eta * f.eta;
        }
        specular = true;
        break;
      }
      case MaterialType::Diffuse:
      case MaterialType::Conductor: {
        const OpaqueBsdf bsdf = opaqueBsdfAt(scene, hit, wo);
        if (m.type == MaterialType::Conductor && m.alpha <= 1e-4f) {
          d = reflect(d, bsdf.n).normalized();
          beta *= fresnelSchlick(bsdf.color, wo.dot(bsdf.n));
          o = offsetRayOrigin(hit.p, hit.ng, d);
          specular = true;
          break;
        }
        L += beta * directLighting(scene, settings, hit, bsdf, wo, rng, /*mis=*/true, counters);
        if (++nonSpecularBounces > settings.maxDiffuseBounces) return L;
        const Frame fr(bsdf.n);
        Vec3f wi;
        if (m.type == MaterialType::Diffuse) {
          const Vec2f u = rng.next2D();
          wi = fr.toWorld(sampleCosineHemisphere(u.x(), u.y()));
        } else {
          const Vec2f u = rng.next2D();
          const Vec3f h = fr.toWorld(ggxSampleH(u.x(), u.y(), m.alpha));
          wi = reflect(d, h).normalized();
        }
        float pdf;
        const Rgb f = bsdf.evalCos(wo, wi, pdf);
        if (!(pdf > 0.0f) || (f <= 0.0f).all()) return L;
        beta *= f / pdf;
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
};

Rgb traceSpecular(const CompiledScene& scene, const RenderSettings& settings, const Vec3f& o0, const Vec3f& d0,
                  const SurfaceHit* firstHit, Sampler& rng, PathCounters& counters) {
  // Depth-first over the split tree with a fixed-size stack: at most splitDepth pending branches.
  constexpr int kMaxSplits = 8;
  SpecularTask stack[kMaxSplits + 1];
  int top = 0;
  const int splitBudget = std::clamp(settings.splitDepth, 0, kMaxSplits);
  int splitsUsed = 0;
  stack[top++] = SpecularTask{o0, d0, Rgb::Ones(), MediumStack{}, 0};
  Rgb L = Rgb::Zero();
  bool first = true;
  while (top > 0) {
    SpecularTask task = stack[--top];
    Vec3f o = task.o, d = task.d;
    Rgb beta = task.beta;
    MediumStack media = task.media;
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
          transmit(scene, hit, f, o, d, media, beta);
          --depth;
          if (++falseHits > settings.maxDepth) break;
          continue;
        }
        // Split only where both branches carry visible energy: a 4% reflection of a 4% branch is
        // left to the stochastic choice, which keeps the ray count close to linear in depth.
        const float weaker = std::min(f.fresnel, 1.0f - f.fresnel) * beta.maxCoeff();
        const bool canSplit = splitsUsed < splitBudget && weaker > kSplitThreshold;
        if (canSplit) {
          ++splitsUsed;
          SpecularTask refl{o, d, beta * f.fresnel * m.reflectionTint, media, depth + 1};
          reflectAt(scene, hit, f, refl.o, refl.d);
          stack[top++] = refl;
          beta *= (1.0f - f.fresnel);
          transmit(scene, hit, f, o, d, media, beta);
        } else if (rng.next1D() < f.fresnel) {
          reflectAt(scene, hit, f, o, d);
          beta *= m.reflectionTint;
        } else {
          transmit(scene, hit, f, o, d, media, beta);
        }
        continue;
      }
      const OpaqueBsdf bsdf = opaqueBsdfAt(scene, hit, wo);
      if (m.type == MaterialType::Conductor && m.alpha <= 1e-4f) {
        d = reflect(d, bsdf.n).normalized();
        beta *= fresnelSchlick(bsdf.color, wo.dot(bsdf.n));
        o = offsetRayOrigin(hit.p, hit.ng, d);
        continue;
      }
      L += beta * directLighting(scene, settings, hit, bsdf, wo, rng, /*mis=*/false, counters);
      break;
    }
  }
  return L;
}

}  // namespace

Rgb traceRadiance(const CompiledScene& scene, const RenderSettings& settings, const Vec3f& o, const Vec3f& d,
                  const SurfaceHit* firstHit, Sampler& rng, PathCounters& counters) {
  switch (settings.integrator) {
    case IntegratorType::Path:
      return tracePath(scene, settings, o, d, firstHit, rng, counters);
    case IntegratorType::Specular:
      return traceSpecular(scene, settings, o, d, firstHit, rng, counters);
  }
  return Rgb::Zero();
}

}  // namespace prolit::detail
