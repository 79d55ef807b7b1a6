// Scattering maths against closed-form physics and statistical tests of the samplers.
#include <prolit/core/rng.h>
#include <prolit/renderer/shading.h>

#include "stats.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace prolit {
namespace {

using prolit::testing::chiSquare;
using prolit::testing::chiSquareCritical;

// Independent truth: Fresnel amplitude transmission coefficients (Hecht, Optics, eq. 4.44-4.45),
// T = (n2 cos t / n1 cos i) * t^2, averaged over the two polarisations.
double transmittanceFromAmplitudes(double cosI, double n1, double n2) {
  const double sinT = n1 / n2 * std::sqrt(1 - cosI * cosI);
  if (sinT >= 1) return 0;
  const double cosT = std::sqrt(1 - sinT * sinT);
  const double ts = 2 * n1 * cosI / (n1 * cosI + n2 * cosT);
  const double tp = 2 * n1 * cosI / (n2 * cosI + n1 * cosT);
  const double factor = n2 * cosT / (n1 * cosI);
  return 0.5 * factor * (ts * ts + tp * tp);
}

TEST(Dielectric, FresnelAtNormalIncidenceIsFourPercent) {
  EXPECT_NEAR(fresnelDielectric(1.0f, 1.5f), 0.04f, 1e-6f);
  EXPECT_NEAR(fresnelDielectric(1.0f, 1.0f / 1.5f), 0.04f, 1e-6f);  // same from inside
}

TEST(Dielectric, ReflectancePlusTransmittanceIsOneAtAllAngles) {
  for (double n2 : {1.33, 1.5, 2.4})
    for (int i = 0; i <= 90; ++i) {
      const double theta = i * std::numbers::pi / 180.0 * 0.999;
      const double cosI = std::cos(theta);
      const double r = fresnelDielectric(float(cosI), float(n2));
      EXPECT_NEAR(r + transmittanceFromAmplitudes(cosI, 1.0, n2), 1.0, 2e-5) << "n2 " << n2 << " angle " << i;
      const double rInside = fresnelDielectric(float(cosI), float(1.0 / n2));
      EXPECT_NEAR(rInside + transmittanceFromAmplitudes(cosI, n2, 1.0), 1.0, 2e-5) << "inside, angle " << i;
    }
}

TEST(Dielectric, TotalInternalReflectionBeyondCriticalAngleFromInsideOnly) {
  const double critical = std::asin(1.0 / 1.5) * 180.0 / std::numbers::pi;
  EXPECT_NEAR(critical, 41.81, 0.01);
  auto rAt = [](double deg, float eta) { return fresnelDielectric(float(std::cos(deg * std::numbers::pi / 180.0)), eta); };
  EXPECT_LT(rAt(critical - 0.2, 1.0f / 1.5f), 1.0f);
  EXPECT_EQ(rAt(critical + 0.2, 1.0f / 1.5f), 1.0f);
  EXPECT_EQ(rAt(60.0, 1.0f / 1.5f), 1.0f);
  for (double deg = 0; deg < 89.9; deg += 0.5) EXPECT_LT(rAt(deg, 1.5f), 1.0f) << deg;  // never from outside
}

TEST(Dielectric, RefractionObeysSnellsLaw) {
  const Vec3f n(0, 0, 1);
  for (double deg : {0.0, 10.0, 30.0, 60.0, 85.0}) {
    const float th = float(deg * std::numbers::pi / 180.0);
    const Vec3f d(std::sin(th), 0, -std::cos(th));
    float cosT;
    fresnelDielectric(-d.dot(n), 1.5f, cosT);
    const Vec3f t = refract(d, n, 1.5f, cosT);
    const float sinT = std::sqrt(t.x() * t.x() + t.y() * t.y());
    EXPECT_NEAR(std::sin(th), 1.5f * sinT, 1e-5f);
    EXPECT_LT(t.z(), 0.0f);
    EXPECT_NEAR(t.norm(), 1.0f, 1e-6f);
  }
}

TEST(DielectricSampling, ChiSquareOfReflectRefractFrequenciesMatchesFresnel) {
  // The path integrator's sampler picks reflection with probability F. Over 12 incidence angles
  // from both sides the counts of (reflected, refracted) must match (F, 1 - F).
  std::vector<double> observed, expected;
  const int n = 20000;
  Pcg32 rng(42);
  for (float eta : {1.5f, 1.0f / 1.5f})
    for (int a = 0; a < 12; ++a) {
      const float th = float(a) / 12.0f * 1.5f;
      const Vec3f d(std::sin(th), 0, -std::cos(th));
      const float f = fresnelDielectric(std::cos(th), eta);
      int refl = 0;
      for (int i = 0; i < n; ++i) {
        Vec3f out;
        refl += sampleSmoothDielectric(d, Vec3f(0, 0, 1), eta, rng.uniform(), out);
        if (f < 1.0f) {
          const bool ok = out.z() > 0 ? std::abs(out.x() - d.x()) < 1e-5f : std::abs(out.x() * eta - d.x()) < 1e-4f;
          ASSERT_TRUE(ok) << "scattered direction is neither the mirror nor the Snell direction";
        }
      }
      observed.push_back(refl);
      expected.push_back(n * f);
      observed.push_back(n - refl);
      expected.push_back(n * (1 - f));
    }
  int dof;
  const double chi = chiSquare(observed, expected, dof);
  EXPECT_LT(chi, chiSquareCritical(dof)) << "dof " << dof;
}

// Bins directions on the hemisphere in (cos theta, phi) and compares with the integral of pdf.
template <typename Sample, typename Pdf>
void hemisphereChiSquare(Sample sample, Pdf pdf, int n) {
  const int thetaBins = 10, phiBins = 20;
  std::vector<double> observed(thetaBins * phiBins, 0), expected(thetaBins * phiBins, 0);
  Pcg32 rng(7);
  for (int i = 0; i < n; ++i) {
    const Vec3f w = sample(rng.uniform(), rng.uniform());
    if (w.z() <= 0) continue;
    const int ti = std::min(thetaBins - 1, int(w.z() * thetaBins));
    float phi = std::atan2(w.y(), w.x());
    if (phi < 0) phi += 2 * kPi;
    const int pi = std::min(phiBins - 1, int(phi / (2 * kPi) * phiBins));
    observed[ti * phiBins + pi] += 1;
  }
  // Integrate the pdf over each bin with a midpoint rule in (cos theta, phi): dw = dcos dphi.
  const int sub = 16;
  for (int ti = 0; ti < thetaBins; ++ti)
    for (int pi = 0; pi < phiBins; ++pi) {
      double acc = 0;
      for (int a = 0; a < sub; ++a)
        for (int b = 0; b < sub; ++b) {
          const double c = (ti + (a + 0.5) / sub) / thetaBins, phi = (pi + (b + 0.5) / sub) / phiBins * 2 * std::numbers::pi;
          const double s = std::sqrt(1 - c * c);
          acc += pdf(Vec3f(float(s * std::cos(phi)), float(s * std::sin(phi)), float(c)));
        }
      expected[ti * phiBins + pi] = n * acc / (sub * sub) * (1.0 / thetaBins) * (2 * std::numbers::pi / phiBins);
    }
  int dof;
  const double chi = chiSquare(observed, expected, dof);
  EXPECT_LT(chi, chiSquareCritical(dof)) << "dof " << dof;
}

TEST(Sampling, CosineHemispherePassesChiSquare) {
  hemisphereChiSquare([](float a, float b) { return sampleCosineHemisphere(a, b); }, [](const Vec3f& w) { return w.z() / kPi; }, 200000);
}

TEST(Sampling, GgxNormalSamplingPassesChiSquare) {
  const float alpha = 0.3f;
  hemisphereChiSquare([&](float a, float b) { return ggxSampleH(a, b, alpha); },
                      [&](const Vec3f& h) { return ggxD(h, alpha) * h.z(); }, 200000);
}

// Independent truth: std::upper_bound, on sorted arrays of every length up to 70 with runs of equal
// values (a CDF's empty cells), queried at each element, just below and above it, and at random.
TEST(Sampling, BranchlessUpperBoundIsStdUpperBound) {
  Pcg32 rng(7);
  for (int n = 1; n <= 70; ++n) {
    for (int trial = 0; trial < 20; ++trial) {
      std::vector<float> a(n);
      float v = 0.0f;
      for (float& e : a) {
        if (rng.uniform() < 0.6f) v += rng.uniform();
        e = v;
      }
      std::vector<float> queries = {-1.0f, 0.0f, v, v + 1.0f};
      for (float e : a) queries.insert(queries.end(), {e, std::nextafter(e, -1e9f), std::nextafter(e, 1e9f)});
      for (int q = 0; q < 20; ++q) queries.push_back(rng.uniform() * (v + 0.5f) - 0.25f);
      for (float x : queries)
        ASSERT_EQ(upperBoundIndex(a.data(), n, x), int(std::upper_bound(a.begin(), a.end(), x) - a.begin())) << "n=" << n << " x=" << x;
    }
  }
}

// The guide table's search against std::upper_bound on CDFs (0 first, 1 last, runs of equal values)
// of every length up to 70, with fewer, as many and more buckets than cells, queried at every
// bucket edge and next to it, at every CDF value and next to it, at random, and outside [0, 1).
TEST(Sampling, GuidedCdfInversionIsStdUpperBound) {
  Pcg32 rng(11);
  for (int n = 2; n <= 70; ++n) {
    for (int buckets : {1, 4, 64, 256}) {
      std::vector<float> cdf(n);
      double acc = 0.0;
      std::vector<double> w(n - 1);
      for (double& e : w) acc += e = rng.uniform() < 0.3f ? 0.0 : rng.uniform();
      if (acc == 0.0) w[0] = acc = 1.0;
      double run = 0.0;
      for (int i = 1; i < n; ++i) cdf[i] = float((run += w[i - 1]) / acc);
      cdf[n - 1] = 1.0f;
      std::vector<int> guide(buckets + 1);
      buildCdfGuide(cdf.data(), n, buckets, guide.data());
      std::vector<float> queries = {-0.5f, 1.0f, 2.0f, std::nextafter(1.0f, 0.0f), 1e-40f};
      for (int j = 0; j <= buckets; ++j) {
        const float e = float(j) / float(buckets);
        queries.insert(queries.end(), {e, std::nextafter(e, -1.0f), std::nextafter(e, 2.0f)});
      }
      for (float e : cdf) queries.insert(queries.end(), {e, std::nextafter(e, -1.0f), std::nextafter(e, 2.0f)});
      for (int q = 0; q < 50; ++q) queries.push_back(rng.uniform());
      for (float u : queries)
        ASSERT_EQ(guidedUpperBound(cdf.data(), n, guide.data(), buckets, u), int(std::upper_bound(cdf.begin(), cdf.end(), u) - cdf.begin()))
            << "n=" << n << " buckets=" << buckets << " u=" << u;
    }
  }
}

TEST(Srgb, EncodingRoundTripsAndMatchesTheStandardKnots) {
  EXPECT_NEAR(srgbFromLinear(0.0031308f), 0.04045f, 1e-4f);
  EXPECT_NEAR(srgbFromLinear(1.0f), 1.0f, 1e-6f);
  EXPECT_NEAR(srgbFromLinear(0.214041f), 0.5f, 1e-4f);
  for (float x = 0.0f; x <= 1.0f; x += 0.01f) EXPECT_NEAR(linearFromSrgb(srgbFromLinear(x)), x, 1e-5f);
}

}  // namespace
}  // namespace prolit
