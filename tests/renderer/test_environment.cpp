// Environment maps: the importance-sampling density is normalised and matches the sampled
// directions (chi-square), and a diffuse surface under a map receives the analytic irradiance.
#include "stats.h"
#include "test_scenes.h"

#include <prolit/core/rng.h>
#include <prolit/renderer/environment.h>
#include <prolit/renderer/render.h>

#include <gtest/gtest.h>

namespace prolit {
namespace {

using namespace prolit::testing;

// A map that is bright in one band of elevation and in one quadrant of azimuth.
TextureData bandedMap(int w, int h) {
  TextureData t;
  t.width = w;
  t.height = h;
  t.rgb.assign(size_t(w) * h * 3, 0.05f);
  for (int y = h / 8; y < h / 3; ++y)
    for (int x = 0; x < w / 4; ++x)
      for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * w + x) * 3 + c] = 4.0f + c;
  return t;
}

TEST(EnvironmentMap, PdfIntegratesToOneOverTheSphere) {
  const TextureData map = bandedMap(64, 32);
  EnvironmentDesc d;
  d.rotationDeg = 30.0f;
  const EnvironmentLight env(d, &map);
  double integral = 0.0;
  const int n = 400;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < 2 * n; ++j) {
      const double z = 1.0 - 2.0 * (i + 0.5) / n, phi = 2.0 * std::numbers::pi * (j + 0.5) / (2 * n);
      const double r = std::sqrt(1 - z * z);
      integral += env.pdf(Vec3f(float(r * std::cos(phi)), float(z), float(r * std::sin(phi))));
    }
  integral *= 4.0 * std::numbers::pi / (2.0 * n * n);
  EXPECT_NEAR(integral, 1.0, 5e-3);
}

TEST(EnvironmentMap, SampledDirectionsFollowThePdf) {
  // Bin sampled directions in (y, azimuth) and compare counts with the pdf integrated per bin.
  const TextureData map = bandedMap(64, 32);
  EnvironmentDesc d;
  d.rotationDeg = 75.0f;
  const EnvironmentLight env(d, &map);
  const int yBins = 16, aBins = 16, n = 200000;
  std::vector<double> observed(yBins * aBins, 0.0), expected(yBins * aBins, 0.0);
  Pcg32 rng(3);
  int mismatches = 0;
  auto binOf = [&](const Vec3f& w) {
    const int yi = std::min(yBins - 1, int((w.y() + 1.0f) * 0.5f * yBins));
    float a = std::atan2(w.z(), w.x());
    if (a < 0) a += 2 * kPi;
    return yi * aBins + std::min(aBins - 1, int(a / (2 * kPi) * aBins));
  };
  for (int i = 0; i < n; ++i) {
    Vec3f w;
    float pdf;
    const Rgb value = env.sample(rng.uniform(), rng.uniform(), w, pdf);
    ASSERT_GT(pdf, 0.0f);
    // sample() and pdf()/eval() agree, except for directions that land on a texel edge after the
    // float round trip and are looked up in the neighbouring texel.
    if (std::abs(pdf - env.pdf(w)) > 1e-3f * pdf || (value - env.eval(w)).abs().maxCoeff() > 1e-4f) ++mismatches;
    observed[binOf(w)] += 1;
  }
  EXPECT_LT(mismatches, n / 500);
  const int sub = 24;
  for (int yi = 0; yi < yBins; ++yi)
    for (int ai = 0; ai < aBins; ++ai) {
      double acc = 0;
      for (int a = 0; a < sub; ++a)
        for (int b = 0; b < sub; ++b) {
          const double y = -1 + 2.0 * (yi + (a + 0.5) / sub) / yBins, phi = 2 * std::numbers::pi * (ai + (b + 0.5) / sub) / aBins;
          const double r = std::sqrt(std::max(0.0, 1 - y * y));
          acc += env.pdf(Vec3f(float(r * std::cos(phi)), float(y), float(r * std::sin(phi))));
        }
      expected[yi * aBins + ai] = n * acc / (sub * sub) * (2.0 / yBins) * (2 * std::numbers::pi / aBins);
    }
  int dof;
  const double chi = chiSquare(observed, expected, dof);
  EXPECT_LT(chi, chiSquareCritical(dof)) << "dof " << dof;
}

TEST(EnvironmentMap, DiffusePlaneReceivesTheAnalyticIrradiance) {
  // Upper hemisphere of radiance 2 (rows above the horizon), 0 below: a white Lambertian floor
  // facing up has radiance E / pi = 2. Both integrators, the path one using MIS.
  TextureData map;
  map.width = 32;
  map.height = 16;
  map.rgb.assign(size_t(32) * 16 * 3, 0.0f);
  for (int y = 0; y < 8; ++y)
    for (int x = 0; x < 32; ++x)
      for (int c = 0; c < 3; ++c) map.rgb[(size_t(y) * 32 + x) * 3 + c] = 2.0f;
  SceneDesc s;
  s.textures.push_back(map);
  s.environment.texture = 0;
  s.environment.intensity = 1.0f;
  addObject(s, makeQuad(Vec2f(100, 100)), addMaterial(s, diffuse(Rgb::Ones())), Mat4f::Identity());
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  RigSpec spec;
  spec.rows = spec.cols = 1;
  spec.width = spec.height = 16;
  spec.hfovDeg = 20;
  spec.resolve("test");
  const LightFieldRig rig(spec, lookAtWorldFromCamera(Vec3d(0, 1, 0), Vec3d(0, 0, 0), Vec3d(0, 0, -1)));
  for (IntegratorType integrator : {IntegratorType::Specular, IntegratorType::Path}) {
    RenderSettings st;
    st.integrator = integrator;
    st.spp = 256;
    st.labels = false;
    const LightFieldImage img = renderLightField(scene, rig, st);
    double mean = 0;
    for (float v : img.views[0]) mean += v;
    mean /= img.views[0].size();
    EXPECT_NEAR(mean, 2.0, 0.02) << (integrator == IntegratorType::Path ? "path" : "specular");
  }
}

// The rotation convention of environment.h and docs/scene-format.md: a map bright only in the
// column band around u = 1/4 (azimuth 90 degrees: +x) shows it towards +x unrotated, and towards +z
// (azimuth 180 degrees) with rotation_deg = 90, never towards -x; sample() agrees with eval().
TEST(EnvironmentMap, RotationTurnsTheSkyFromMinusZTowardsPlusX) {
  TextureData t;
  t.width = 64;
  t.height = 32;
  t.rgb.assign(size_t(t.width) * t.height * 3, 0.0f);
  for (int y = 0; y < t.height; ++y)
    for (int x = 14; x < 18; ++x)
      for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * t.width + x) * 3 + c] = 1.0f;
  const Vec3f px(1, 0, 0), pz(0, 0, 1), mx(-1, 0, 0), mz(0, 0, -1);
  EnvironmentDesc d;
  const EnvironmentLight still(d, &t);
  EXPECT_GT(still.eval(px).x(), 0.5f);
  EXPECT_EQ(still.eval(pz).x(), 0.0f);
  EXPECT_EQ(still.eval(mz).x(), 0.0f);
  d.rotationDeg = 90.0f;
  const EnvironmentLight turned(d, &t);
  EXPECT_GT(turned.eval(pz).x(), 0.5f) << "+90 degrees moves the +x feature to +z";
  EXPECT_EQ(turned.eval(px).x(), 0.0f);
  EXPECT_EQ(turned.eval(mx).x(), 0.0f);
  // Sampled directions land in the bright band, which now lies around +z.
  for (int i = 0; i < 64; ++i) {
    Vec3f wi;
    float pdf;
    turned.sample((i + 0.5f) / 64.0f, 0.37f, wi, pdf);
    ASSERT_GT(pdf, 0.0f);
    EXPECT_GT(wi.z(), 0.0f) << i;
    EXPECT_LT(std::abs(std::atan2(wi.x(), wi.z())), 0.25f) << i;
  }
}

}  // namespace
}  // namespace prolit
