#pragma once
// Internal to the integrators (renderer/src/integrators.cpp), in a header so tests can reach it:
// the stack of nested dielectric media a path is inside, and what a ray meets at a dielectric
// surface (Fresnel, refraction, false interfaces between overlapping media).
// Thread safety: plain functions of their arguments; values live on the caller's stack.
#include <prolit/core/error.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/shading.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace prolit::detail {

inline constexpr float kInf = std::numeric_limits<float>::infinity();

// The stack of dielectric media a path is inside, for nested and touching media (Schmidt and
// Budge 2002, "Simple nested dielectrics"): where volumes overlap, the one with the highest
// priority is the medium; crossing the surface of a lower-priority object inside it is a "false"
// interface that the ray passes straight through.
struct MediumStack {
  static constexpr int kMax = 16;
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
  /// Enters `object`'s medium. Returns false, and changes nothing, when kMax media are already
  /// entered: the caller must end the path (and count it, RenderStats::mediumOverflows) rather
  /// than go on in the wrong medium.
  [[nodiscard]] bool push(int object) {
    PROLIT_DEBUG_CHECK(count >= 0 && count <= kMax, "medium stack holds {}", count);
    if (count >= kMax) return false;
    objects[count++] = object;
    return true;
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

inline Interface dielectricInterface(const CompiledScene& scene, const MediumStack& media, const SurfaceHit& hit, const Vec3f& d) {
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
// radiance scaling (n1/n2)^2 of transmission (solid-angle compression). Returns false when the
// medium stack is full (see MediumStack::push): the path must end.
[[nodiscard]] inline bool transmit(const CompiledScene& scene, const SurfaceHit& hit, const Interface& f, Vec3f& o, Vec3f& d, MediumStack& media,
              Rgb& beta) {
  if (!f.passThrough && !scene.materialOf(hit.object).thinWalled) {
    d = refract(d, f.n, f.eta, f.cosT);
    PROLIT_DEBUG_CHECK(std::abs(d.squaredNorm() - 1.0f) < 1e-3f, "refracted direction of length {}", d.norm());
    beta /= (f.eta * f.eta);
  }
  if (!scene.materialOf(hit.object).thinWalled) {
    if (f.entering) {
      if (!media.push(hit.object)) return false;
    } else {
      media.remove(hit.object);
    }
  }
  o = offsetRayOrigin(hit.p, hit.ng, d);
  return true;
}

inline void reflectAt(const CompiledScene& scene, const SurfaceHit& hit, const Interface& f, Vec3f& o, Vec3f& d) {
  d = reflect(d, f.n).normalized();
  o = offsetRayOrigin(hit.p, hit.ng, d);
}

}  // namespace prolit::detail
