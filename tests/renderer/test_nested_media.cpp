// Nested dielectric media through the integrators' own code (renderer/detail/): the medium stack's
// priorities, transparent shadows through a liquid in a glass (Fresnel at the real interfaces only,
// the absorption of the medium in charge on every segment), the bound on false-interface crossings,
// and paths that nest deeper than the stack holds, which end and are counted rather than going on
// in the wrong medium.
#include "test_scenes.h"

#include <prolit/core/error.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/detail/light_sampling.h>
#include <prolit/renderer/detail/medium_stack.h>
#include <prolit/renderer/render.h>
#include <prolit/renderer/shading.h>
#include <prolit/scenes/shapes.h>

#include <gtest/gtest.h>

#include <cmath>

namespace prolit {
namespace {

using namespace prolit::testing;

LightFieldRig narrowRigDownZ(const Vec3d& eye) {
  RigSpec spec;
  spec.rows = spec.cols = 1;
  spec.width = spec.height = 6;
  spec.hfovDeg = 2.0;
  spec.resolve("test");
  return LightFieldRig(spec, lookAtWorldFromCamera(eye, eye + Vec3d(0, 0, -1), Vec3d(0, 1, 0)));
}

double meanOf(const std::vector<float>& rgb, int channel) {
  double m = 0;
  for (size_t i = channel; i < rgb.size(); i += 3) m += rgb[i];
  return m / double(rgb.size() / 3);
}

// Where a liquid (priority 1) sits inside a glass (priority 2), the glass is the medium, and the
// liquid's surface met from inside the glass is a false interface.
TEST(MediumStack, HigherPriorityMediumWinsAndItsInnerSurfacesAreFalseInterfaces) {
  SceneDesc s;
  MaterialDesc g = glass(1.5f), liquid = glass(1.33f);
  g.mediumPriority = 2;
  liquid.mediumPriority = 1;
  const int glassObject = addObject(s, makeSphere(0.1f, 24), addMaterial(s, g), translation(0, 0, 0));
  const int liquidObject = addObject(s, makeSphere(0.05f, 24), addMaterial(s, liquid), translation(0, 0, 0));
  finalizeScene(s);
  const CompiledScene scene(s, 1);
  detail::MediumStack media;
  EXPECT_EQ(media.current(scene), -1);
  EXPECT_FLOAT_EQ(media.ior(scene), 1.0f);
  ASSERT_TRUE(media.push(glassObject));
  ASSERT_TRUE(media.push(liquidObject));
  EXPECT_EQ(media.current(scene), glassObject) << "the higher priority is the medium where volumes overlap";
  EXPECT_FLOAT_EQ(media.ior(scene), 1.5f);
  // A ray inside the glass meeting the liquid sphere's surface from outside it (entering).
  SurfaceHit hit;
  ASSERT_TRUE(scene.intersect(Vec3f(0, 0, 0.08f), Vec3f(0, 0, -1), 1e30f, kMaskAll, hit));
  ASSERT_EQ(hit.object, liquidObject);
  detail::MediumStack inGlass;
  ASSERT_TRUE(inGlass.push(glassObject));
  EXPECT_TRUE(detail::dielectricInterface(scene, inGlass, hit, Vec3f(0, 0, -1)).passThrough);
  // The same surface met from air (no glass around it) refracts.
  EXPECT_FALSE(detail::dielectricInterface(scene, detail::MediumStack{}, hit, Vec3f(0, 0, -1)).passThrough);
  media.remove(glassObject);
  EXPECT_EQ(media.current(scene), liquidObject);
  EXPECT_FLOAT_EQ(media.ior(scene), 1.33f);
}

TEST(MediumStack, PushBeyondCapacityIsRefusedAndChangesNothing) {
  detail::MediumStack media;
  for (int i = 0; i < detail::MediumStack::kMax; ++i) ASSERT_TRUE(media.push(i));
  EXPECT_FALSE(media.push(99));
  EXPECT_EQ(media.count, detail::MediumStack::kMax);
  EXPECT_FALSE(media.contains(99));
}

// A glass slab shell (outer faces z = +-0.2, cavity z = +-0.1, walls 0.1 thick, absorbing) holding
// a liquid slab that overlaps the walls by 2 cm (z = +-0.12), glass with the higher priority, as the
// generator builds filled glassware. A shadow ray straight down the z axis meets air->glass,
// (liquid entered inside glass: false), glass->liquid, liquid->glass, (liquid left inside glass:
// false), glass->air.
struct LiquidInGlassSlab {
  SceneDesc s;
  int glassObject = -1, liquidObject = -1;
  LiquidInGlassSlab() {
    const MeshData shell = withCavity(makeBox(Vec3f(2.0f, 2.0f, 0.4f)), makeBox(Vec3f(1.6f, 1.6f, 0.2f)));
    MaterialDesc g = glass(1.5f);
    g.mediumPriority = 2;
    g.attenuationColor = Rgb(0.5f, 0.6f, 0.7f);
    g.attenuationDistance = 0.1f;
    MaterialDesc water = glass(1.33f);
    water.name = "water";
    water.mediumPriority = 1;
    water.attenuationColor = Rgb(0.9f, 0.8f, 0.3f);
    water.attenuationDistance = 0.2f;
    glassObject = addObject(s, shell, addMaterial(s, g), Mat4f::Identity(), 1);
    liquidObject = addObject(s, makeBox(Vec3f(1.64f, 1.64f, 0.24f)), addMaterial(s, water), Mat4f::Identity(), 2);
    finalizeScene(s);
  }
};

TEST(TransparentShadows, LiquidInGlassKeepsTheGlassAbsorptionAndFresnelOfRealInterfacesOnly) {
  const LiquidInGlassSlab slab;
  const CompiledScene scene(slab.s, 1);
  RenderSettings st;
  st.transparentShadows = true;
  const Rgb sigmaGlass = scene.materialOf(slab.glassObject).sigmaA, sigmaLiquid = scene.materialOf(slab.liquidObject).sigmaA;
  ASSERT_GT(sigmaGlass.minCoeff(), 0.0f);
  const double rAirGlass = fresnelDielectric(1.0f, 1.5f), rGlassLiquid = fresnelDielectric(1.0f, 1.5f / 1.33f);
  {
    // From above the slab to a light below it: glass 0.2 m in all, liquid 0.2 m.
    detail::PathCounters counters;
    Rgb tr;
    ASSERT_GT(detail::shadowVisibility(scene, st, detail::MediumStack{}, Vec3f(0, 0, 1), Vec3f(0, 0, -1), 2.0f, counters, tr), 0.0f);
    for (int c = 0; c < 3; ++c) {
      const double expected = std::pow(1 - rAirGlass, 2) * std::pow(1 - rGlassLiquid, 2) * std::exp(-0.2 * sigmaGlass[c] - 0.2 * sigmaLiquid[c]);
      EXPECT_NEAR(tr[c], expected, 2e-4 * expected) << "channel " << c;
    }
  }
  {
    // From a surface inside the liquid (the path's stack holds glass and liquid, the liquid in
    // charge there): liquid 0.1 m, liquid->glass, glass 0.1 m, glass->air.
    detail::MediumStack inLiquid;
    ASSERT_TRUE(inLiquid.push(slab.liquidObject));
    detail::PathCounters counters;
    Rgb tr;
    ASSERT_GT(detail::shadowVisibility(scene, st, inLiquid, Vec3f(0, 0, 0), Vec3f(0, 0, -1), 1.0f, counters, tr), 0.0f);
    for (int c = 0; c < 3; ++c) {
      const double expected = (1 - rAirGlass) * (1 - rGlassLiquid) * std::exp(-0.1 * sigmaGlass[c] - 0.1 * sigmaLiquid[c]);
      EXPECT_NEAR(tr[c], expected, 2e-4 * expected) << "channel " << c;
    }
  }
  // Without transparent shadows, any glass blocks.
  st.transparentShadows = false;
  detail::PathCounters counters;
  Rgb tr;
  EXPECT_EQ(detail::shadowVisibility(scene, st, detail::MediumStack{}, Vec3f(0, 0, 1), Vec3f(0, 0, -1), 2.0f, counters, tr), 0.0f);
}

TEST(TransparentShadows, AreRefusedWithThePathIntegrator) {
  RenderSettings st;
  st.integrator = IntegratorType::Path;
  st.transparentShadows = true;
  try {
    validateRenderSettings(st, "my.json");
    FAIL() << "expected prolit::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("my.json"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("twice"), std::string::npos) << e.what();
  }
  SceneDesc s;
  s.environment.color = Rgb::Ones();
  finalizeScene(s);
  const CompiledScene scene(s, 1);
  EXPECT_THROW(renderLightField(scene, narrowRigDownZ(Vec3d(0, 0, 1)), st), Error);
  st.integrator = IntegratorType::Specular;
  EXPECT_NO_THROW(validateRenderSettings(st, "my.json"));
}

// A big glass block (priority 5, ior 1.5) holding twelve thin liquid sheets (priority 1) across the
// line of sight: a camera ray refracts into the block, then crosses 24 false interfaces, which are
// not scattering events. Both integrators bound them by max_depth: with max_depth 8 the paths through
// the sheets end and are counted as truncated; with 256 (room for the internal reflections, which
// cross the sheets again) the furnace (uniform sky) comes back exactly.
class FalseInterfaces : public ::testing::TestWithParam<IntegratorType> {};

TEST_P(FalseInterfaces, CrossingsAreBoundedByMaxDepthAndCounted) {
  SceneDesc s;
  MaterialDesc block = glass(1.5f);
  block.mediumPriority = 5;
  MaterialDesc sheet = glass(1.33f);
  sheet.name = "sheet";
  sheet.mediumPriority = 1;
  addObject(s, makeBox(Vec3f(1.0f, 1.0f, 1.0f)), addMaterial(s, block), Mat4f::Identity());
  const int sheetMaterial = addMaterial(s, sheet);
  for (int i = 0; i < 12; ++i) addObject(s, makeBox(Vec3f(0.5f, 0.5f, 0.02f)), sheetMaterial, translation(0, 0, -0.4f + 0.07f * i));
  s.environment.color = Rgb(0.5f, 0.25f, 1.0f);
  finalizeScene(s);
  const CompiledScene scene(s, 1);
  const LightFieldRig rig = narrowRigDownZ(Vec3d(0, 0, 2));
  RenderSettings st;
  st.integrator = GetParam();
  st.spp = 16;
  st.labels = false;
  st.maxDepth = 256;
  const LightFieldImage full = renderLightField(scene, rig, st);
  EXPECT_EQ(full.stats.truncatedPaths, 0u);
  EXPECT_LT(maxDeviation(full.views[0], s.environment.color), 2e-3);
  st.maxDepth = 8;
  const LightFieldImage bounded = renderLightField(scene, rig, st);
  EXPECT_GT(bounded.stats.truncatedPaths, 0u) << "24 false interfaces exceed max_depth 8";
  // What is left is the block's front reflection (about 4%), never the transmitted sky.
  EXPECT_LT(meanOf(bounded.views[0], 2), 0.2 * s.environment.color[2]);
}

// Seventeen nested boxes of index 1 (no refraction, no reflection): sixteen fit in the stack and
// the sky comes through; the seventeenth cannot be entered, so the paths end there and are counted.
TEST_P(FalseInterfaces, NestingDeeperThanTheStackEndsThePathAndIsCounted) {
  for (int boxes : {16, 17}) {
    SceneDesc s;
    const int air = addMaterial(s, glass(1.0f));
    for (int i = 0; i < boxes; ++i) addObject(s, makeBox(Vec3f::Constant(1.0f - 0.05f * i)), air, Mat4f::Identity());
    s.environment.color = Rgb(0.5f, 0.25f, 1.0f);
    finalizeScene(s);
    const CompiledScene scene(s, 1);
    RenderSettings st;
    st.integrator = GetParam();
    st.spp = 2;
    st.labels = false;
    st.maxDepth = 128;
    const LightFieldImage img = renderLightField(scene, narrowRigDownZ(Vec3d(0, 0, 2)), st);
    if (boxes == 16) {
      EXPECT_EQ(img.stats.mediumOverflows, 0u);
      EXPECT_LT(maxDeviation(img.views[0], s.environment.color), 1e-4);
    } else {
      EXPECT_EQ(img.stats.mediumOverflows, img.stats.cameraSamples) << "every camera path meets the 17th box";
      EXPECT_LT(maxDeviation(img.views[0], Rgb::Zero()), 1e-6);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BothIntegrators, FalseInterfaces, ::testing::Values(IntegratorType::Specular, IntegratorType::Path));

}  // namespace
}  // namespace prolit
