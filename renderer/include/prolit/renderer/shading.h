#pragma once
// Scattering maths used in the ray loop: Fresnel, refraction, sampling warps, GGX. All functions
// are pure, inline and allocation-free. Directions are unit vectors; `n` is the unit normal on the
// side the light arrives from unless stated otherwise.
#include <prolit/core/color.h>
#include <prolit/core/math.h>

#include <algorithm>
#include <cmath>

namespace prolit {

/// Unpolarised Fresnel reflectance of a smooth dielectric interface. cosThetaI = cos of the
/// incident angle (> 0), eta = n_transmitted / n_incident. Returns 1 under total internal
/// reflection; cosThetaT receives the cosine of the refracted angle (0 under TIR).
inline float fresnelDielectric(float cosThetaI, float eta, float& cosThetaT) {
  cosThetaI = std::clamp(cosThetaI, 0.0f, 1.0f);
  const float sin2T = (1.0f - cosThetaI * cosThetaI) / (eta * eta);
  if (sin2T >= 1.0f) {
    cosThetaT = 0.0f;
    return 1.0f;
  }
  cosThetaT = std::sqrt(std::max(0.0f, 1.0f - sin2T));
  const float rs = (cosThetaI - eta * cosThetaT) / (cosThetaI + eta * cosThetaT);
  const float rp = (eta * cosThetaI - cosThetaT) / (eta * cosThetaI + cosThetaT);
  return 0.5f * (rs * rs + rp * rp);
}

inline float fresnelDielectric(float cosThetaI, float eta) {
  float unused;
  return fresnelDielectric(cosThetaI, eta, unused);
}

/// Mirror reflection of incident direction d (pointing towards the surface) about n.
inline Vec3f reflect(const Vec3f& d, const Vec3f& n) { return d - 2.0f * d.dot(n) * n; }

/// Snell refraction of incident direction d (towards the surface) through a surface with normal
/// n facing the incident side (d.n < 0), eta = n_t / n_i, cosThetaT from fresnelDielectric.
inline Vec3f refract(const Vec3f& d, const Vec3f& n, float eta, float cosThetaT) {
  const float cosThetaI = -d.dot(n);
  return (d / eta + (cosThetaI / eta - cosThetaT) * n).normalized();
}

/// Stochastic smooth-dielectric scattering as the path integrator samples it: reflection with
/// probability F (Fresnel), refraction otherwise; TIR (F = 1) always reflects. d points towards
/// the surface, n faces the incident side, eta = n_t / n_i. Returns true for reflection and sets
/// `out` to the scattered unit direction. The estimator weight is 1 for either branch (the
/// probability cancels F or 1 - F), apart from the (1/eta)^2 radiance scaling of refraction.
inline bool sampleSmoothDielectric(const Vec3f& d, const Vec3f& n, float eta, float u, Vec3f& out) {
  float cosT;
  const float f = fresnelDielectric(-d.dot(n), eta, cosT);
  if (u < f) {
    out = reflect(d, n).normalized();
    return true;
  }
  out = refract(d, n, eta, cosT);
  return false;
}

/// Cosine-weighted hemisphere around +z (Malley, concentric disk map). pdf = cos / pi.
inline Vec3f sampleCosineHemisphere(float u1, float u2) {
  const float a = 2.0f * u1 - 1.0f, b = 2.0f * u2 - 1.0f;
  float r = 0.0f, phi = 0.0f;
  if (a != 0.0f || b != 0.0f) {
    if (std::abs(a) > std::abs(b)) {
      r = a;
      phi = (kPi / 4.0f) * (b / a);
    } else {
      r = b;
      phi = (kPi / 2.0f) - (kPi / 4.0f) * (a / b);
    }
  }
  const float x = r * std::cos(phi), y = r * std::sin(phi);
  return Vec3f(x, y, std::sqrt(std::max(0.0f, 1.0f - x * x - y * y)));
}

inline Vec3f sampleUniformSphere(float u1, float u2) {
  const float z = 1.0f - 2.0f * u1;
  const float r = std::sqrt(std::max(0.0f, 1.0f - z * z));
  const float phi = 2.0f * kPi * u2;
  return Vec3f(r * std::cos(phi), r * std::sin(phi), z);
}

/// Index of the first element of the sorted (non-decreasing) `a[0..n)` that is greater than `x`, or
/// n: std::upper_bound's answer for any x that is not NaN, without data-dependent branches (the
/// halving step is a select). n >= 1.
inline int upperBoundIndex(const float* a, int n, float x) {
  const float* base = a;
  while (n > 1) {
    const int half = n / 2;
    base = (base[half - 1] <= x) ? base + half : base;
    n -= half;
  }
  return int(base - a) + (*base <= x);
}

/// Guide table of a CDF (Chen and Asau 1974; Devroye 1986, III.2.4), so that inverting it costs a
/// couple of memory reads instead of a binary search's log2(n) dependent ones (the environment
/// map's two searches per light sample were 14 % of a direct-light render, most of it waiting on
/// loads). `guide` gets buckets + 1 entries, guide[j] = upperBoundIndex(cdf, n, j / buckets);
/// `buckets` is a power of two, so that j / buckets and u * buckets are exact in float.
inline void buildCdfGuide(const float* cdf, int n, int buckets, int* guide) {
  for (int j = 0; j <= buckets; ++j) guide[j] = upperBoundIndex(cdf, n, float(j) / float(buckets));
}

/// upperBoundIndex(cdf, n, u) to the bit, through buildCdfGuide's table: a u in [j/G, (j+1)/G)
/// has its answer in [guide[j], guide[j+1]] (the answer is monotone in u), so only those entries
/// are searched; u outside [0, 1) falls back to the whole search.
inline int guidedUpperBound(const float* cdf, int n, const int* guide, int buckets, float u) {
  if (!(u >= 0.0f && u < 1.0f)) return upperBoundIndex(cdf, n, u);
  const int j = int(u * float(buckets));
  const int lo = guide[j], hi = guide[j + 1];
  return hi > lo ? lo + upperBoundIndex(cdf + lo, hi - lo, u) : lo;
}

/// Local shading frame: z = n.
struct ShadingFrame {
  Vec3f t, b, n;
  explicit ShadingFrame(const Vec3f& normal) : n(normal) { orthonormalBasis(n, t, b); }
  Vec3f toLocal(const Vec3f& v) const { return Vec3f(v.dot(t), v.dot(b), v.dot(n)); }
  Vec3f toWorld(const Vec3f& v) const { return v.x() * t + v.y() * b + v.z() * n; }
};

// GGX (Trowbridge-Reitz) isotropic microfacet distribution, alpha = roughness^2, local frame z = n.
inline float ggxD(const Vec3f& h, float alpha) {
  if (h.z() <= 0.0f) return 0.0f;
  const float a2 = alpha * alpha;
  const float c2 = h.z() * h.z();
  const float d = c2 * (a2 - 1.0f) + 1.0f;
  return a2 / (kPi * d * d);
}
inline float ggxLambda(const Vec3f& w, float alpha) {
  const float c2 = w.z() * w.z();
  if (c2 >= 1.0f) return 0.0f;
  const float t2 = (1.0f - c2) / std::max(c2, 1e-12f);
  return 0.5f * (std::sqrt(1.0f + alpha * alpha * t2) - 1.0f);
}
inline float ggxG(const Vec3f& wo, const Vec3f& wi, float alpha) { return 1.0f / (1.0f + ggxLambda(wo, alpha) + ggxLambda(wi, alpha)); }
/// Samples a microfacet normal with pdf D(h) * cos(theta_h).
inline Vec3f ggxSampleH(float u1, float u2, float alpha) {
  const float phi = 2.0f * kPi * u2;
  const float t2 = alpha * alpha * u1 / std::max(1e-12f, 1.0f - u1);
  const float c = 1.0f / std::sqrt(1.0f + t2);
  const float s = std::sqrt(std::max(0.0f, 1.0f - c * c));
  return Vec3f(s * std::cos(phi), s * std::sin(phi), c);
}
/// Schlick's approximation for a conductor with reflectance f0 at normal incidence.
inline Rgb fresnelSchlick(const Rgb& f0, float cosTheta) {
  const float m = std::pow(1.0f - std::clamp(cosTheta, 0.0f, 1.0f), 5.0f);
  return f0 + (Rgb::Ones() - f0) * m;
}

/// Power heuristic (beta = 2) for multiple importance sampling.
inline float powerHeuristic(float pdfA, float pdfB) {
  const float a = pdfA * pdfA, b = pdfB * pdfB;
  return a + b > 0.0f ? a / (a + b) : 0.0f;
}

}  // namespace prolit
