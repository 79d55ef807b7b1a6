// Texture prefiltering (MipTexture, TextureFilter::Cone): the pyramid keeps a texture's mean, a
// texture much finer than a pixel renders as its mean at one sample per pixel, a texture coarser
// than a pixel is not blurred, and the image mean does not move.
#include "test_scenes.h"

#include <prolit/renderer/mip_texture.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/shapes.h>

#include <gtest/gtest.h>

#include <numeric>
#include <random>

using namespace prolit;
using namespace prolit::testing;

namespace {

TextureData randomTexture(int w, int h, uint32_t seed) {
  TextureData t;
  t.width = w;
  t.height = h;
  t.rgb.resize(size_t(w) * h * 3);
  std::mt19937 rng(seed);
  std::uniform_real_distribution<float> u(0.0f, 1.0f);
  for (float& v : t.rgb) v = u(rng);
  return t;
}

/// Checkerboard of `cells` x `cells` one-texel squares alternating between albedos a and b.
TextureData checker(int cells, float a, float b) {
  TextureData t;
  t.width = t.height = cells;
  t.rgb.resize(size_t(cells) * cells * 3);
  for (int y = 0; y < cells; ++y)
    for (int x = 0; x < cells; ++x)
      for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * cells + x) * 3 + c] = (x + y) % 2 ? a : b;
  return t;
}

Rgb meanOf(const TextureData& t) {
  Rgb m = Rgb::Zero();
  for (size_t i = 0; i < t.rgb.size(); i += 3) m += Rgb(t.rgb[i], t.rgb[i + 1], t.rgb[i + 2]);
  return m / float(t.width * t.height);
}

/// A 1 m quad facing a camera 1 m away, textured with `texture`, under a uniform white sky: the
/// radiance of a Lambertian surface there is exactly its albedo (no occluder, nothing else lit).
LightFieldImage renderTexturedQuad(const TextureData& texture, int spp, TextureFilter filter, IntegratorType integrator) {
  SceneDesc s;
  s.textures.push_back(texture);
  Mat4f facing = translation(0, 0, -1.0f);
  facing.topLeftCorner<3, 3>() = Eigen::AngleAxisf(kPi / 2, Vec3f::UnitX()).toRotationMatrix();
  addObject(s, makeQuad(Vec2f(1.0f, 1.0f)), addMaterial(s, diffuse(Rgb::Ones(), 0)), facing);
  s.environment.color = Rgb::Ones();
  finalizeScene(s);
  const CompiledScene scene(s, 0);
  RigSpec spec;
  spec.rows = spec.cols = 1;
  spec.width = spec.height = 32;
  spec.hfovDeg = 20;  // the quad (53 deg wide from 1 m) fills the view
  spec.resolve("test");
  const LightFieldRig rig(spec, lookAtWorldFromCamera(Vec3d(0, 0, 0), Vec3d(0, 0, -1), Vec3d(0, 1, 0)));
  RenderSettings st;
  st.integrator = integrator;
  st.textureFilter = filter;
  st.spp = spp;
  st.labels = false;
  return renderLightField(scene, rig, st);
}

double imageMean(const std::vector<float>& rgb) { return std::accumulate(rgb.begin(), rgb.end(), 0.0) / double(rgb.size()); }

}  // namespace

TEST(MipTexture, EachLevelHalvesTheSizeAndKeepsTheMean) {
  const TextureData t = randomTexture(64, 16, 3);
  const MipTexture mip(t, true);
  ASSERT_EQ(mip.levelCount(), 7);  // 64x16, 32x8, 16x4, 8x2, 4x1, 2x1, 1x1
  const int widths[] = {64, 32, 16, 8, 4, 2, 1}, heights[] = {16, 8, 4, 2, 1, 1, 1};
  const Rgb mean = meanOf(t);
  for (int k = 0; k < mip.levelCount(); ++k) {
    EXPECT_EQ(mip.level(k).width, widths[k]) << k;
    EXPECT_EQ(mip.level(k).height, heights[k]) << k;
    EXPECT_LT((meanOf(mip.level(k)) - mean).cwiseAbs().maxCoeff(), 1e-5f) << "level " << k;
  }
  EXPECT_FLOAT_EQ(mip.texelsPerUv(), 32.0f);  // sqrt(64 * 16)
  // lod 0 (and anything below, and NaN) is the level-0 bilinear lookup; past the last level, the mean.
  for (const Vec2f& uv : {Vec2f(0.13f, 0.71f), Vec2f(-0.4f, 2.25f), Vec2f(0.999f, 0.0f)}) {
    EXPECT_TRUE((mip.eval(uv, 0.0f) == mip.bilinear(0, uv)).all());
    EXPECT_TRUE((mip.eval(uv, -3.0f) == mip.bilinear(0, uv)).all());
    EXPECT_TRUE((mip.eval(uv, std::nanf("")) == mip.bilinear(0, uv)).all());
    EXPECT_LT((mip.eval(uv, 40.0f) - mean).cwiseAbs().maxCoeff(), 1e-5f);
    // Between levels: the linear blend of the two.
    const Rgb blend = 0.75f * mip.bilinear(2, uv) + 0.25f * mip.bilinear(3, uv);
    EXPECT_LT((mip.eval(uv, 2.25f) - blend).cwiseAbs().maxCoeff(), 1e-6f);
  }
}

TEST(MipTexture, OddSizesDropTheLastRowAndColumnAndOneLevelTexturesStayAsTheyAre) {
  const MipTexture odd(randomTexture(5, 3, 4), true);
  ASSERT_EQ(odd.levelCount(), 3);  // 5x3, 2x1, 1x1
  EXPECT_EQ(odd.level(1).width, 2);
  EXPECT_EQ(odd.level(1).height, 1);
  // Level-1 texel (1, 0) is the mean of level-0 texels (2..3, 0..1).
  const TextureData& l0 = odd.level(0);
  auto at = [&](int x, int y) { return l0.rgb[(size_t(y) * 5 + x) * 3]; };
  EXPECT_NEAR(odd.level(1).rgb[3], 0.25f * (at(2, 0) + at(3, 0) + at(2, 1) + at(3, 1)), 1e-6f);
  const MipTexture single(randomTexture(8, 8, 5), false);  // environment maps: no pyramid
  EXPECT_EQ(single.levelCount(), 1);
  EXPECT_TRUE((single.eval(Vec2f(0.3f, 0.6f), 5.0f) == single.bilinear(0, Vec2f(0.3f, 0.6f))).all());
}

TEST(TextureFiltering, ATextureFinerThanAPixelRendersAsItsMeanAtOneSample) {
  // 2048 one-texel checker cells over the quad: about 22 texels per pixel. Every 2x2 block holds two
  // of each albedo, so from level 1 up the pyramid is the checker's mean, 0.5, exactly.
  const TextureData fine = checker(2048, 0.2f, 0.8f);
  for (IntegratorType integrator : {IntegratorType::Specular, IntegratorType::Path}) {
    const LightFieldImage cone = renderTexturedQuad(fine, 1, TextureFilter::Cone, integrator);
    EXPECT_LT(maxDeviation(cone.views[0], Rgb::Constant(0.5f)), 1e-3) << "each sample sees the footprint's mean";
    const LightFieldImage point = renderTexturedQuad(fine, 1, TextureFilter::Point, integrator);
    // Point lookups land on single cells (or their bilinear blends): grain of about +-0.3.
    EXPECT_GT(maxDeviation(point.views[0], Rgb::Constant(0.5f)), 0.15);
    EXPECT_NEAR(imageMean(point.views[0]), 0.5, 0.02);
  }
}

TEST(TextureFiltering, ATextureCoarserThanAPixelIsNotBlurredAndTheMeanDoesNotMove) {
  // 16 cells over the quad: each cell is about 6 pixels wide, so footprints are below one texel
  // and lookups stay at level 0 exactly: the images are identical.
  const TextureData coarse = checker(16, 0.2f, 0.8f);
  const LightFieldImage cone = renderTexturedQuad(coarse, 2, TextureFilter::Cone, IntegratorType::Specular);
  const LightFieldImage point = renderTexturedQuad(coarse, 2, TextureFilter::Point, IntegratorType::Specular);
  EXPECT_EQ(cone.views[0], point.views[0]);
  // A texture of about two texels per pixel is filtered, but its mean is kept (to the noise of 64 spp).
  const TextureData pixelSized = randomTexture(192, 192, 7);
  const double coneMean = imageMean(renderTexturedQuad(pixelSized, 4, TextureFilter::Cone, IntegratorType::Specular).views[0]);
  const double pointMean = imageMean(renderTexturedQuad(pixelSized, 64, TextureFilter::Point, IntegratorType::Specular).views[0]);
  EXPECT_NEAR(coneMean / pointMean, 1.0, 0.005);
}
