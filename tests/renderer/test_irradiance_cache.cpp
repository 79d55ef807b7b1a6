// The light field's irradiance cache (RenderSettings::indirect = Cache) against a closed form:
// inside a closed diffuse sphere of albedo a with an isotropic point light of intensity I at its
// centre, every point of the wall receives the direct irradiance E_d = I / R^2, and (the form
// factor from any point of a sphere's inside to a patch dA is dA / (4 pi R^2)) the same indirect
// irradiance everywhere, E = E_d + a E, so the wall's radiance is L = a E_d / (pi (1 - a)). Direct
// lighting alone gives (1 - a) of that. The path integrator must agree too, and with a limit of N
// diffuse bounces it must give the partial sum (a E_d / pi)(1 - a^(N+1)) / (1 - a).
#include "test_scenes.h"

#include <prolit/core/error.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/shapes.h>

#include <gtest/gtest.h>

#include <cmath>

namespace prolit {
namespace {

using namespace prolit::testing;

struct SphereCavity {
  static constexpr float kAlbedo = 0.5f, kRadius = 1.0f, kIntensity = 3.0f;
  SceneDesc s;
  SphereCavity() {
    addObject(s, makeSphere(kRadius, 128), addMaterial(s, diffuse(Rgb::Constant(kAlbedo))), Mat4f::Identity());
    LightDesc l;
    l.type = LightType::Point;
    l.position = Vec3f::Zero();
    l.intensity = Rgb::Constant(kIntensity);
    s.lights.push_back(l);
    finalizeScene(s);
  }
  static double expectedRadiance() { return kAlbedo * kIntensity / (kRadius * kRadius) / (kPi * (1.0 - kAlbedo)); }
};

LightFieldRig rigInside() {
  RigSpec spec;
  spec.width = spec.height = 24;
  spec.hfovDeg = 60;
  spec.resolve("test");
  return LightFieldRig(spec, lookAtWorldFromCamera(Vec3d(0, 0, 0.2), Vec3d(0.3, 0.1, -1.0), Vec3d(0, 1, 0)));
}

struct ImageStats {
  double mean = 0, worst = 0;
};

ImageStats relativeError(const LightFieldImage& img, double expected) {
  ImageStats st;
  size_t n = 0;
  for (const auto& view : img.views)
    for (size_t i = 0; i < view.size(); i += 3) {
      st.mean += view[i];
      st.worst = std::max(st.worst, std::abs(view[i] / expected - 1.0));
      ++n;
    }
  st.mean = st.mean / double(n) / expected - 1.0;
  return st;
}

TEST(IrradianceCache, ClosedDiffuseSphereMatchesTheInterreflectionClosedForm) {
  const SphereCavity cavity;
  const CompiledScene scene(cavity.s, 0);
  const LightFieldRig rig = rigInside();
  const double expected = SphereCavity::expectedRadiance();
  RenderSettings st;
  st.spp = 2;
  st.labels = false;
  st.indirect = IndirectLight::Cache;
  st.cacheSamples = 512;
  const LightFieldImage cached = renderLightField(scene, rig, st);
  EXPECT_GT(cached.stats.cacheRecords, 30u);
  const ImageStats c = relativeError(cached, expected);
  EXPECT_LT(std::abs(c.mean), 0.005) << "mean relative error over all 25 views";
  EXPECT_LT(c.worst, 0.02) << "worst pixel";
  // Direct light alone: (1 - a) of the answer, the gap the cache closes.
  st.indirect = IndirectLight::None;
  const ImageStats d = relativeError(renderLightField(scene, rig, st), expected);
  EXPECT_NEAR(d.mean, -SphereCavity::kAlbedo, 0.01);
  // The unbiased path tracer converges to the same closed form.
  RigSpec one = rig.spec();
  one.rows = one.cols = 1;
  st.integrator = IntegratorType::Path;
  st.spp = 256;
  const ImageStats p = relativeError(renderLightField(scene, LightFieldRig(one, rig.worldFromCamera()), st), expected);
  EXPECT_LT(std::abs(p.mean), 0.01);
}

TEST(PathIntegrator, DiffuseBounceLimitKeepsAllDirectLightAndCutsTheSeries) {
  const SphereCavity cavity;
  const CompiledScene scene(cavity.s, 0);
  RigSpec one = rigInside().spec();
  one.rows = one.cols = 1;
  const LightFieldRig rig(one, rigInside().worldFromCamera());
  RenderSettings st;
  st.integrator = IntegratorType::Path;
  st.spp = 256;
  st.labels = false;
  const double a = SphereCavity::kAlbedo, direct = a * SphereCavity::kIntensity / kPi;
  for (int n : {0, 1, 2}) {
    st.maxDiffuseBounces = n;
    const double expected = direct * (1.0 - std::pow(a, n + 1)) / (1.0 - a);
    EXPECT_LT(std::abs(relativeError(renderLightField(scene, rig, st), expected).mean), 0.01) << n << " bounces";
  }
  // A uniform sky reaches a surface only through its BSDF-sampled continuation: with 0 bounces a
  // plane open to a white sky must still show its albedo (as Cycles does), not black.
  SceneDesc open;
  addObject(open, makeQuad(Vec2f(4.0f, 4.0f)), addMaterial(open, diffuse(Rgb::Constant(0.4f))), translation(0, -0.5f, 0));
  open.environment.color = Rgb(1.0f, 0.5f, 0.25f);
  finalizeScene(open);
  const CompiledScene openScene(open, 0);
  RigSpec down = one;
  down.hfovDeg = 30;
  down.resolve("test");
  const LightFieldRig rigDown(down, lookAtWorldFromCamera(Vec3d(0, 0, 0), Vec3d(0, -1, -0.2), Vec3d(0, 0, -1)));
  st.maxDiffuseBounces = 0;
  EXPECT_LT(maxDeviation(renderLightField(openScene, rigDown, st).views[0], Rgb(0.4f, 0.2f, 0.1f)), 1e-3);
}

TEST(IrradianceCache, IsRefusedWithThePathIntegratorAndOutOfRangeSettings) {
  RenderSettings st;
  st.integrator = IntegratorType::Path;
  st.indirect = IndirectLight::Cache;
  EXPECT_THROW(validateRenderSettings(st, "x"), Error);
  st.integrator = IntegratorType::Specular;
  EXPECT_NO_THROW(validateRenderSettings(st, "x"));
  st.cacheSpacing = 0;
  EXPECT_THROW(validateRenderSettings(st, "x"), Error);
  st.cacheSpacing = 4;
  st.cacheSamples = 1 << 20;
  EXPECT_THROW(validateRenderSettings(st, "x"), Error);
}

}  // namespace
}  // namespace prolit
