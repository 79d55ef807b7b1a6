// Renders of scenes with known answers: Snell offsets, the furnace, Beer-Lambert through a slab,
// light-field disparity of a plane, exact labels, and bit-identical output across thread counts.
#include "test_scenes.h"

#include <prolit/scenes/glassware.h>
#include <prolit/scenes/shapes.h>

#include <prolit/core/error.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/labels.h>
#include <prolit/renderer/render.h>
#include <prolit/renderer/shading.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <map>
#include <tuple>
#include <utility>

namespace prolit {
namespace {

using namespace prolit::testing;

LightFieldRig rigLookingDownZ(int rows, int cols, int w, int h, double hfov, const Vec3d& eye, double focus = 0.0) {
  RigSpec spec;
  spec.rows = rows;
  spec.cols = cols;
  spec.width = w;
  spec.height = h;
  spec.hfovDeg = hfov;
  spec.focusDistance = focus;
  spec.resolve("test");
  return LightFieldRig(spec, lookAtWorldFromCamera(eye, eye + Vec3d(0, 0, -1), Vec3d(0, 1, 0)));
}

TEST(GlassSlab, LateralShiftMatchesSnellOffset) {
  // A 2 cm slab (y in [-0.01, 0.01]); a ray at 40 deg to the normal comes out parallel to itself,
  // displaced by h sin(theta - theta_t) / cos(theta_t).
  SceneDesc s;
  addObject(s, makeBox(Vec3f(2.0f, 0.02f, 2.0f)), addMaterial(s, glass(1.5f)), Mat4f::Identity());
  finalizeScene(s);
  const CompiledScene scene(s, 1);
  const float theta = degToRad(40.0f);
  const Vec3f d0(std::sin(theta), -std::cos(theta), 0.0f);
  const Vec3f o0 = Vec3f(0, 0.1f, 0) - 0.5f * d0;
  SurfaceHit in, out;
  ASSERT_TRUE(scene.intersect(o0, d0, 1e9f, kMaskAll, in));
  EXPECT_NEAR(in.p.y(), 0.01f, 1e-6f);
  float cosT;
  const Vec3f n1 = in.ng;  // outward, facing the ray
  fresnelDielectric(-d0.dot(n1), 1.5f, cosT);
  const Vec3f d1 = refract(d0, n1, 1.5f, cosT);
  ASSERT_TRUE(scene.intersect(offsetRayOrigin(in.p, in.ng, d1), d1, 1e9f, kMaskAll, out));
  EXPECT_NEAR(out.p.y(), -0.01f, 1e-6f);
  const Vec3f n2 = -out.ng;  // inside: the normal facing the ray is the inward one
  fresnelDielectric(-d1.dot(n2), 1.0f / 1.5f, cosT);
  const Vec3f d2 = refract(d1, n2, 1.0f / 1.5f, cosT);
  EXPECT_LT((d2 - d0).norm(), 1e-5f);  // exits parallel
  const float thetaT = std::asin(std::sin(theta) / 1.5f);
  const float expected = 0.02f * std::sin(theta - thetaT) / std::cos(thetaT);
  // Perpendicular distance between the incident line and the exit line.
  const Vec3f w = out.p - o0;
  const float shift = (w - w.dot(d0) * d0).norm();
  // Tolerance: the self-intersection offset (~2 um at this scale) moves the inner segment.
  EXPECT_NEAR(shift, expected, 4e-6f);
}

class Furnace : public ::testing::TestWithParam<IntegratorType> {};

TEST_P(Furnace, GlassSphereInUniformEnvironmentRendersTheEnvironment) {
  SceneDesc s;
  addObject(s, makeSphere(0.1f, 64), addMaterial(s, glass(1.5f)), Mat4f::Identity());
  s.environment.color = Rgb(0.5f, 0.25f, 1.0f);
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = rigLookingDownZ(1, 1, 48, 48, 30, Vec3d(0, 0, 0.5));
  RenderSettings st;
  st.integrator = GetParam();
  st.spp = 4;
  st.labels = true;
  const LightFieldImage img = renderLightField(scene, rig, st);
  int glassPixels = 0;
  for (uint8_t seg : img.labels[0].segmentation) glassPixels += seg != 0;
  EXPECT_GT(glassPixels, 400);  // the sphere covers a good part of the view
  const double worst = maxDeviation(img.views[0], s.environment.color);
  EXPECT_LT(worst, 2e-3) << "a lossless glass sphere must neither create nor destroy radiance";
  EXPECT_EQ(img.stats.invalidSamples, 0u);
}

// A hollow glass shell (outer r 0.1, inner 0.09) filled with water that overlaps the wall by
// 0.5 mm, glass with the higher priority: rays see air->glass, glass->water, water->glass,
// glass->air. The radiance scalings (n_i/n_t)^2 only cancel if every interface uses the right pair
// of indices, so a wrong nested-media decision shows up as a non-furnace image.
TEST_P(Furnace, LiquidInGlassShellConservesRadiance) {
  SceneDesc s;
  const MeshData shell = withCavity(makeSphere(0.1f, 48), makeSphere(0.09f, 48));
  MaterialDesc g = glass(1.5f);
  g.mediumPriority = 2;
  MaterialDesc water = glass(1.33f);
  water.name = "water";
  water.mediumPriority = 1;
  addObject(s, shell, addMaterial(s, g), Mat4f::Identity(), 1);
  addObject(s, makeSphere(0.0905f, 48), addMaterial(s, water), Mat4f::Identity(), 2);
  s.environment.color = Rgb(0.5f, 0.25f, 1.0f);
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = rigLookingDownZ(1, 1, 40, 40, 30, Vec3d(0, 0, 0.5));
  RenderSettings st;
  st.integrator = GetParam();
  st.spp = 4;
  st.maxDepth = 64;
  const LightFieldImage img = renderLightField(scene, rig, st);
  const double worst = maxDeviation(img.views[0], s.environment.color);
  EXPECT_LT(worst, 3e-3);
  EXPECT_EQ(img.labels[0].instanceId[20 * 40 + 20], s.objects[0].instanceId);  // the shell is seen first
}

INSTANTIATE_TEST_SUITE_P(BothIntegrators, Furnace, ::testing::Values(IntegratorType::Specular, IntegratorType::Path));

TEST(Absorption, SlabTransmittanceMatchesBeerLambertWithInterreflections) {
  // A 1 cm slab facing the camera, sigma_a from attenuation colour 0.5 at 1 cm, background
  // radiance 1 behind it and black in front. Near-normal incidence: the light reaching the camera
  // is (1-R)^2 t / (1 - R^2 t^2) with t = exp(-sigma h) (incoherent multiple reflections).
  SceneDesc s;
  MaterialDesc g = glass(1.5f);
  g.attenuationColor = Rgb(0.5f, 0.25f, 0.8f);
  g.attenuationDistance = 0.01f;
  addObject(s, makeBox(Vec3f(4.0f, 4.0f, 0.01f)), addMaterial(s, g), Mat4f::Identity());
  MaterialDesc lamp;
  lamp.type = MaterialType::Emitter;
  lamp.emission = Rgb::Ones();
  Mat4f behind = translation(0, 0, -0.5f);
  behind.topLeftCorner<3, 3>() = Eigen::AngleAxisf(kPi / 2, Vec3f::UnitX()).toRotationMatrix();  // quad normal +y -> +z
  addObject(s, makeQuad(Vec2f(50.0f, 50.0f)), addMaterial(s, lamp), behind);
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = rigLookingDownZ(1, 1, 8, 8, 1.0, Vec3d(0, 0, 1.0));
  for (IntegratorType integrator : {IntegratorType::Specular, IntegratorType::Path}) {
    RenderSettings st;
    st.integrator = integrator;
    // Faint branches (< 2% of the light) are chosen stochastically by the specular integrator
    // too, so both need enough samples for the 1e-3 level.
    st.spp = integrator == IntegratorType::Path ? 4096 : 256;
    st.splitDepth = 8;
    st.labels = false;
    const LightFieldImage img = renderLightField(scene, rig, st);
    const double r = fresnelDielectric(1.0f, 1.5f);
    for (int c = 0; c < 3; ++c) {
      const double t = g.attenuationColor[c];  // h equals the attenuation distance
      const double expected = (1 - r) * (1 - r) * t / (1 - r * r * t * t);
      double mean = 0;
      for (size_t i = 0; i < img.views[0].size(); i += 3) mean += img.views[0][i + c];
      mean /= img.views[0].size() / 3;
      EXPECT_NEAR(mean, expected, integrator == IntegratorType::Path ? 4e-3 : 1e-3) << "channel " << c;
    }
  }
}

// Sub-pixel horizontal shift s such that b(x) ~ a(x + s), by Gauss-Newton on the central region
// with Catmull-Rom interpolation of a (luminance of linear RGB).
double measureShift(const std::vector<float>& a, const std::vector<float>& b, int w, int h, double guess) {
  auto lum = [&](const std::vector<float>& img, int x, int y) {
    const float* p = &img[(size_t(y) * w + x) * 3];
    return 0.2126 * p[0] + 0.7152 * p[1] + 0.0722 * p[2];
  };
  auto sampleA = [&](double x, int y, double& deriv) {
    const int i = int(std::floor(x));
    const double t = x - i;
    const double p0 = lum(a, i - 1, y), p1 = lum(a, i, y), p2 = lum(a, i + 1, y), p3 = lum(a, i + 2, y);
    const double c1 = 0.5 * (p2 - p0), c2 = p0 - 2.5 * p1 + 2 * p2 - 0.5 * p3, c3 = 0.5 * (p3 - p0) + 1.5 * (p1 - p2);
    deriv = c1 + 2 * c2 * t + 3 * c3 * t * t;
    return p1 + c1 * t + c2 * t * t + c3 * t * t * t;
  };
  double s = guess;
  const int margin = 12;
  for (int it = 0; it < 20; ++it) {
    double num = 0, den = 0;
    for (int y = margin; y < h - margin; ++y)
      for (int x = margin; x < w - margin; ++x) {
        double g;
        const double r = lum(b, x, y) - sampleA(x + s, y, g);
        num += r * g;
        den += g * g;
      }
    s += num / den;
  }
  return s;
}

struct DisparityCase {
  double depth, focus;
  IndirectLight indirect = IndirectLight::None;
  bool viewSharing = false;
};

class PlaneDisparity : public ::testing::TestWithParam<DisparityCase> {};

TEST_P(PlaneDisparity, AdjacentViewsShiftByFocalTimesBaselineOverDepth) {
  const DisparityCase c = GetParam();
  SceneDesc s;
  s.textures.push_back(smoothTexture(1024));
  Mat4f facing = translation(0, 0, -float(c.depth));
  facing.topLeftCorner<3, 3>() = Eigen::AngleAxisf(kPi / 2, Vec3f::UnitX()).toRotationMatrix();
  addObject(s, makeQuad(Vec2f(1.0f, 1.0f)), addMaterial(s, diffuse(Rgb::Ones(), 0)), facing);
  s.environment.color = Rgb::Ones();
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = rigLookingDownZ(1, 2, 96, 64, 40, Vec3d(0, 0, 0), c.focus);
  RenderSettings st;
  st.spp = 16;
  st.labels = true;
  st.labelsAllViews = true;
  st.indirect = c.indirect;  // the shared irradiance cache must not smear the parallax
  st.viewSharing = c.viewSharing;  // nor the samples shared between the views
  const LightFieldImage img = renderLightField(scene, rig, st);
  // View 1 is one baseline to the right: a point at depth Z appears d px further left.
  const double expected = rig.spec().fx * rig.spec().baseline * (1 / c.depth - (c.focus > 0 ? 1 / c.focus : 0.0));
  const double measured = measureShift(img.views[0], img.views[1], 96, 64, 0.0);
  EXPECT_NEAR(measured, expected, 0.05) << "depth " << c.depth << " focus " << c.focus << " sharing " << c.viewSharing;
  if (c.viewSharing) {
    EXPECT_EQ(img.stats.sharedPixels, uint64_t(2 * 96 * 64));
  }
  // The depth label is z-depth, the same for every pixel of a fronto-parallel plane.
  for (float z : img.labels[0].depthFirst) ASSERT_NEAR(z, c.depth, 1e-5 * c.depth);
}

INSTANTIATE_TEST_SUITE_P(Depths, PlaneDisparity,
                         ::testing::Values(DisparityCase{0.25, 0.0}, DisparityCase{0.5, 0.0}, DisparityCase{0.3, 0.5},
                                           DisparityCase{0.6, 0.4}, DisparityCase{0.25, 0.0, IndirectLight::Cache},
                                           DisparityCase{0.6, 0.4, IndirectLight::Cache},
                                           DisparityCase{0.25, 0.0, IndirectLight::Cache, true},
                                           DisparityCase{0.6, 0.4, IndirectLight::Cache, true}));

TEST(Segmentation, BoundaryIsTheBandOfWidthWInsideTheSilhouette) {
  // A 20x20 square of glass: the boundary band of width w holds 20^2 - (20 - 2w)^2 pixels.
  const int W = 40, H = 40;
  std::vector<uint16_t> ids(W * H, 0);
  std::vector<uint8_t> glassMask(W * H, 0);
  for (int y = 10; y < 30; ++y)
    for (int x = 10; x < 30; ++x) {
      ids[y * W + x] = 7;
      glassMask[y * W + x] = 1;
    }
  for (int w : {1, 2, 3}) {
    const auto seg = segmentationFromIds(ids, glassMask, W, H, w);
    int boundary = 0, transparent = 0;
    for (uint8_t v : seg) {
      boundary += v == 2;
      transparent += v == 1;
    }
    EXPECT_EQ(boundary, 400 - (20 - 2 * w) * (20 - 2 * w)) << w;
    EXPECT_EQ(transparent + boundary, 400);
  }
}

// A glass object `lift` m above a 1 m textured Lambertian floor (y up), a point light and a sky.
SceneDesc glassOnTexturedFloor(MeshData glassMesh, float lift) {
  SceneDesc s;
  s.textures.push_back(smoothTexture(256));
  addObject(s, std::move(glassMesh), addMaterial(s, glass(1.5f)), translation(0, lift, 0), 1);
  addObject(s, makeQuad(Vec2f(1, 1), 2.0f), addMaterial(s, diffuse(Rgb::Ones(), 0)), Mat4f::Identity());
  LightDesc l;
  l.position = Vec3f(0.3f, 0.5f, 0.3f);
  l.intensity = Rgb::Constant(0.5f);
  s.lights.push_back(l);
  s.environment.color = Rgb(0.3f, 0.35f, 0.4f);
  finalizeScene(s);
  return s;
}

SceneDesc demoLikeScene() { return glassOnTexturedFloor(makeGlassware("wine_cup", 48), 0.0005f); }

TEST(Determinism, OneAndTwoThreadsGiveIdenticalBytes) {
  const SceneDesc s = demoLikeScene();
  const CompiledScene scene(s, 0);
  RigSpec spec;
  spec.width = spec.height = 40;
  spec.resolve("test");
  const LightFieldRig rig(spec, lookAtWorldFromCamera(Vec3d(0, 0.25, 0.4), Vec3d(0, 0.08, 0), Vec3d(0, 1, 0)));
  for (const auto& [integrator, indirect, glassSpp, sharing] : {std::tuple{IntegratorType::Specular, IndirectLight::None, 0, false},
                                                                std::tuple{IntegratorType::Specular, IndirectLight::Cache, 0, false},
                                                                std::tuple{IntegratorType::Specular, IndirectLight::Cache, 7, false},
                                                                std::tuple{IntegratorType::Specular, IndirectLight::Cache, 7, true},
                                                                std::tuple{IntegratorType::Path, IndirectLight::None, 0, false}}) {
    RenderSettings st;
    st.integrator = integrator;
    st.indirect = indirect;
    st.glassSpp = glassSpp;
    st.viewSharing = sharing;
    st.cacheSpacing = 3;
    st.cacheSamples = 16;
    st.spp = 3;  // not a square: exercises the R2 stratification too
    st.threads = 1;
    const LightFieldImage a = renderLightField(scene, rig, st);
    st.threads = 2;
    const LightFieldImage b = renderLightField(scene, rig, st);
    ASSERT_EQ(a.views.size(), 25u);
    for (size_t v = 0; v < a.views.size(); ++v)
      ASSERT_EQ(0, std::memcmp(a.views[v].data(), b.views[v].data(), a.views[v].size() * sizeof(float))) << "view " << v;
    EXPECT_EQ(a.labels[0].instanceId, b.labels[0].instanceId);
    st.seed = 99;  // and the seed really drives the noise
    const LightFieldImage c = renderLightField(scene, rig, st);
    EXPECT_NE(0, std::memcmp(a.views[0].data(), c.views[0].data(), a.views[0].size() * sizeof(float)));
  }
}

// The GlassSamples scene: a solid glass sphere (radius 4 cm) on the textured Lambertian floor,
// seen from 35 cm by a 3 x 3 rig of size x size pixels.
SceneDesc glassSphereOnFloor() { return glassOnTexturedFloor(makeSphere(0.04f, 24), 0.0405f); }
LightFieldRig glassSphereRig(int size) {
  RigSpec spec;
  spec.rows = spec.cols = 3;
  spec.width = spec.height = size;
  spec.resolve("test");
  return LightFieldRig(spec, lookAtWorldFromCamera(Vec3d(0, 0.2, 0.35), Vec3d(0, 0.04, 0), Vec3d(0, 1, 0)));
}

TEST(GlassSamples, PixelsThatSeeGlassAreRenderedAsAtGlassSppAndTheRestAsAtSpp) {
  // A solid glass sphere (radius 4 cm) on a textured Lambertian floor, a point light and a sky. With
  // spp 2 and glassSpp 8, every pixel must be bit-identical either to the spp-8 render (it saw
  // glass) or to the spp-2 render (it did not): the same samples, the same cone footprints. Pixels
  // whose centre ray meets the sphere (label segmentation > 0) must be the spp-8 ones; pixels with
  // no glass within 2 px of their centre must be the spp-2 ones. And the two renders really differ
  // there, so the identity is not a coincidence of noise-free pixels.
  const SceneDesc s = glassSphereOnFloor();
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = glassSphereRig(48);
  const RigSpec& spec = rig.spec();
  RenderSettings st;
  st.spp = 2;
  st.glassSpp = 8;
  st.threads = 2;
  const LightFieldImage adaptive = renderLightField(scene, rig, st);
  st.glassSpp = 0;
  const LightFieldImage low = renderLightField(scene, rig, st);
  st.spp = 8;
  const LightFieldImage high = renderLightField(scene, rig, st);
  const int w = spec.width, h = spec.height;
  const size_t n = size_t(w) * h;
  auto samePixel = [](const std::vector<float>& a, const std::vector<float>& b, size_t i) {
    return std::memcmp(&a[3 * i], &b[3 * i], 3 * sizeof(float)) == 0;
  };
  size_t asHigh = 0, asLow = 0, differing = 0;
  for (int v = 0; v < rig.viewCount(); ++v)
    for (size_t i = 0; i < n; ++i) {
      const bool isHigh = samePixel(adaptive.views[v], high.views[v], i), isLow = samePixel(adaptive.views[v], low.views[v], i);
      ASSERT_TRUE(isHigh || isLow) << "view " << v << " pixel " << i << " is neither the spp-2 nor the spp-8 render's";
      asHigh += isHigh && !isLow;
      asLow += isLow && !isHigh;
    }
  const std::vector<uint8_t>& seg = adaptive.labels[0].segmentation;
  const int centre = rig.centreView();
  size_t glassPixels = 0;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      bool glassNear = false;
      for (int dy = -2; dy <= 2; ++dy)
        for (int dx = -2; dx <= 2; ++dx) {
          const int xx = std::clamp(x + dx, 0, w - 1), yy = std::clamp(y + dy, 0, h - 1);
          glassNear = glassNear || seg[size_t(yy) * w + xx] > 0;
        }
      if (seg[i] > 0) {
        ++glassPixels;
        EXPECT_TRUE(samePixel(adaptive.views[centre], high.views[centre], i)) << "glass pixel (" << x << ", " << y << ") not at 8 spp";
        differing += !samePixel(high.views[centre], low.views[centre], i);
      } else if (!glassNear) {
        EXPECT_TRUE(samePixel(adaptive.views[centre], low.views[centre], i)) << "pixel (" << x << ", " << y << ") far from glass not at 2 spp";
      }
    }
  EXPECT_GT(glassPixels, 100u);
  EXPECT_GT(differing, glassPixels * 9 / 10);
  EXPECT_GT(asHigh, 0u);
  EXPECT_GT(asLow, asHigh);
  // The record: each pixel counted at the samples it got (a pixel equal in both renders is either).
  const uint64_t all = uint64_t(rig.viewCount()) * n;
  EXPECT_GE(adaptive.stats.cameraSamples, 2 * all + 6 * asHigh);
  EXPECT_LE(adaptive.stats.cameraSamples, 2 * all + 6 * (all - asLow));
  // Below spp it changes nothing.
  st.spp = 2;
  st.glassSpp = 1;
  const LightFieldImage below = renderLightField(scene, rig, st);
  for (int v = 0; v < rig.viewCount(); ++v)
    ASSERT_EQ(0, std::memcmp(below.views[v].data(), low.views[v].data(), low.views[v].size() * sizeof(float))) << "view " << v;
  st.glassSpp = -1;
  EXPECT_THROW(validateRenderSettings(st, "test"), Error);
  st.glassSpp = 65537;
  EXPECT_THROW(validateRenderSettings(st, "test"), Error);
}

TEST(GlassSamples, AdaptivePixelsAreRendersAtTheirOwnSampleCountAndStopAtTheNoiseTarget) {
  // The sphere scene above, point texture lookups (so that a pixel's value depends on its samples
  // only, not on the cone width of its sample count). Adaptive glass sampling from 4 up to 32 samples:
  // every glass pixel must be bit-identical to the same pixel of a non-adaptive render at glassSpp
  // 4, 8, 16 or 32 (its own sample sequence, continued), the others to the spp-2 render; a huge
  // target stops every glass pixel at 4, a target of 1e-7 takes every one to 32, a middling one
  // spreads them over the counts, and it is deterministic for 1 and 2 threads.
  const SceneDesc s = glassSphereOnFloor();
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = glassSphereRig(40);
  const RigSpec& spec = rig.spec();
  RenderSettings st;
  st.textureFilter = TextureFilter::Point;
  st.spp = 2;
  st.threads = 2;
  std::map<int, LightFieldImage> fixed;
  for (int n : {4, 8, 16, 32}) {
    st.glassSpp = n;
    fixed[n] = renderLightField(scene, rig, st);
  }
  st.glassSpp = 0;
  const LightFieldImage low = renderLightField(scene, rig, st);
  st.glassSpp = 4;
  st.glassMaxSpp = 32;
  st.glassNoise = 0.02f;
  const LightFieldImage adaptive = renderLightField(scene, rig, st);
  const size_t n = size_t(spec.width) * spec.height;
  auto same = [](const LightFieldImage& a, const LightFieldImage& b, int v, size_t i) {
    return std::memcmp(&a.views[v][3 * i], &b.views[v][3 * i], 3 * sizeof(float)) == 0;
  };
  std::map<int, size_t> atCount;  // glass pixels by the sample count they match (and not 4's)
  size_t glass = 0;
  for (int v = 0; v < rig.viewCount(); ++v)
    for (size_t i = 0; i < n; ++i) {
      if (same(adaptive, low, v, i) && same(fixed[4], low, v, i)) continue;  // not a glass pixel (or one that cannot tell)
      ++glass;
      int match = 0;
      for (int c : {4, 8, 16, 32})
        if (!match && same(adaptive, fixed[c], v, i)) match = c;
      ASSERT_NE(match, 0) << "view " << v << " pixel " << i << " is no render's at 4, 8, 16 or 32 glass samples";
      ++atCount[match];
    }
  ASSERT_GT(glass, 300u);
  EXPECT_GT(atCount[4], 0u);
  EXPECT_GT(atCount[32], 0u);
  EXPECT_GT(atCount[8] + atCount[16], 0u);
  EXPECT_EQ(adaptive.stats.glassPixels, fixed[4].stats.glassPixels);
  EXPECT_GT(adaptive.stats.glassSamples, 4 * adaptive.stats.glassPixels);
  EXPECT_LT(adaptive.stats.glassSamples, 32 * adaptive.stats.glassPixels);
  st.threads = 1;
  const LightFieldImage one = renderLightField(scene, rig, st);
  for (int v = 0; v < rig.viewCount(); ++v)
    ASSERT_EQ(0, std::memcmp(one.views[v].data(), adaptive.views[v].data(), n * 3 * sizeof(float))) << "view " << v;
  st.threads = 2;
  auto identical = [&](const LightFieldImage& a, const LightFieldImage& b) {
    for (int v = 0; v < rig.viewCount(); ++v)
      if (std::memcmp(a.views[v].data(), b.views[v].data(), n * 3 * sizeof(float)) != 0) return false;
    return true;
  };
  st.glassNoise = 1.0f;
  const LightFieldImage loose = renderLightField(scene, rig, st);
  EXPECT_TRUE(identical(loose, fixed[4]));
  EXPECT_EQ(loose.stats.glassSamples, 4 * loose.stats.glassPixels);
  st.glassNoise = 1e-7f;
  const LightFieldImage tight = renderLightField(scene, rig, st);
  EXPECT_TRUE(identical(tight, fixed[32]));
  EXPECT_EQ(tight.stats.glassSamples, 32 * tight.stats.glassPixels);
  // A cap that is not a doubling of the base is reached exactly (4, 8, then 12).
  st.glassMaxSpp = 12;
  EXPECT_EQ(renderLightField(scene, rig, st).stats.glassSamples, 12 * tight.stats.glassPixels);
  for (float bad : {0.0f, -0.01f, 1.5f, std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
    st.glassNoise = bad;
    EXPECT_THROW(validateRenderSettings(st, "test"), Error) << bad;
  }
  st.glassNoise = 0.01f;
  st.glassMaxSpp = 65537;
  EXPECT_THROW(validateRenderSettings(st, "test"), Error);
}

TEST(Labels, OpaqueDepthSeesThroughGlassAndIdsMatchObjects) {
  // A glass box in front of a plane: first-surface depth is the box front, opaque depth the plane.
  SceneDesc s;
  const int box = addObject(s, makeBox(Vec3f(0.1f, 0.1f, 0.1f)), addMaterial(s, glass()), translation(0, 0, -0.5f), 3);
  Mat4f facing = translation(0, 0, -1.0f);
  facing.topLeftCorner<3, 3>() = Eigen::AngleAxisf(kPi / 2, Vec3f::UnitX()).toRotationMatrix();
  addObject(s, makeQuad(Vec2f(5, 5)), addMaterial(s, diffuse(Rgb::Constant(0.5f))), facing);
  s.environment.color = Rgb::Ones();
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  const LightFieldRig rig = rigLookingDownZ(1, 1, 33, 33, 30, Vec3d(0, 0, 0));
  RenderSettings st;
  st.spp = 1;
  const LightFieldImage img = renderLightField(scene, rig, st);
  const ViewLabels& l = img.labels[0];
  const size_t centre = 16 * 33 + 16;
  EXPECT_NEAR(l.depthFirst[centre], 0.45f, 1e-5f);
  EXPECT_NEAR(l.depthOpaque[centre], 1.0f, 1e-5f);
  EXPECT_EQ(l.instanceId[centre], s.objects[box].instanceId);
  EXPECT_EQ(l.classId[centre], 3);
  EXPECT_EQ(l.segmentation[centre], 1);
  EXPECT_NEAR(l.normal[3 * centre + 2], -1.0f, 1e-5f);  // facing the camera: -z in OpenCV
  EXPECT_EQ(l.instanceId[0], s.objects[1].instanceId);   // corner sees the plane
  EXPECT_EQ(l.segmentation[0], 0);
}

TEST(Labels, NormalsStayOnTheSurfaceUpToTheSilhouette) {
  // A coarse smooth-shaded sphere (radius 0.1 m, 1 m ahead, 12 x 8 facets): every labelled normal
  // must stay near the analytic normal (p - c) / r at the hit point, silhouette pixels included,
  // where the interpolated normal leans away from the camera (flipping it there by its own sign
  // turns it by up to 180 degrees).
  SceneDesc s;
  std::vector<Vec2f> profile;
  for (int k = 0; k <= 8; ++k) {
    const float a = kPi * k / 8.0f;
    profile.emplace_back(k == 0 || k == 8 ? 0.0f : 0.1f * std::sin(a), -0.1f * std::cos(a));
  }
  addObject(s, makeLathe(profile, 12), addMaterial(s, diffuse(Rgb::Constant(0.5f))), translation(0, 0, -1.0f));
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  const int n = 129;
  const LightFieldRig rig = rigLookingDownZ(1, 1, n, n, 15, Vec3d(0, 0, 0));
  RenderSettings st;
  st.spp = 1;
  const LightFieldImage img = renderLightField(scene, rig, st);
  const ViewLabels& l = img.labels[0];
  const Mat3d Kinv = rig.intrinsics(0).inverse();
  const Vec3d centreCam = (rig.worldFromView(0).inverse() * Vec4d(0, 0, -1, 1)).head<3>();
  double worst = 0.0;
  int hits = 0;
  for (int y = 0; y < n; ++y)
    for (int x = 0; x < n; ++x) {
      const size_t i = size_t(y) * n + x;
      if (!std::isfinite(l.depthFirst[i])) continue;
      ++hits;
      const Vec3d p = double(l.depthFirst[i]) * (Kinv * Vec3d(x, y, 1.0));
      const Vec3d analytic = (p - centreCam).normalized();
      const Vec3d label(l.normal[3 * i], l.normal[3 * i + 1], l.normal[3 * i + 2]);
      worst = std::max(worst, std::acos(std::clamp(label.normalized().dot(analytic), -1.0, 1.0)) * 180.0 / kPi);
    }
  EXPECT_GT(hits, 100);
  EXPECT_LT(worst, 45.0) << "degrees between a labelled normal and the sphere's";
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

// A scene Embree must not see (an index out of range) is refused with the scene named, and the
// device made before the check is released (the sanitizer build's leak checker watches this).
TEST(CompiledSceneErrors, BadMeshIsRefusedWithoutLeakingTheDevice) {
  SceneDesc s;
  s.source = "crafted.json";
  MeshData bad = makeBox(Vec3f(0.1f, 0.1f, 0.1f));
  bad.indices[4] = 100000;
  addObject(s, bad, addMaterial(s, diffuse(Rgb(0.5f, 0.5f, 0.5f))), translation(0, 0, 0));
  try {
    const CompiledScene scene(s, 1);
    FAIL() << "expected prolit::Error";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("index"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace prolit
