// Sharing samples across the views of a light field (RenderSettings::viewSharing): on a textured
// Lambertian plane every view's pixels converge to their analytic pixel integrals as if rendered
// with views x spp samples, the image mean does not move, pixels that straddle another object's
// silhouette keep their own samples (no leaking across an edge), and light fields too large to keep
// their samples are refused before anything is allocated. The disparity law and thread-count
// determinism with sharing on are in test_render_physics.cpp.
#include "test_scenes.h"

#include <prolit/core/error.h>
#include <prolit/renderer/render.h>
#include <prolit/renderer/sobol_sampler.h>
#include <prolit/scenes/shapes.h>

#include <gtest/gtest.h>

#include <cmath>
#include <string>

using namespace prolit;
using namespace prolit::testing;

namespace {

// Vertical stripes: texel columns [32 k, 32 k + 16) are white (1), the others dark (0.1).
constexpr int kTexels = 1024, kStripe = 16;
constexpr float kWhite = 1.0f, kDark = 0.1f;
constexpr double kPlaneDepth = 1.0;  // m, the plane's distance from the rig
constexpr int kSize = 32;            // px per view side

TextureData stripes() {
  TextureData t;
  t.source = "procedural";
  t.width = t.height = kTexels;
  t.rgb.resize(size_t(kTexels) * kTexels * 3);
  for (int y = 0; y < kTexels; ++y)
    for (int x = 0; x < kTexels; ++x)
      for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * kTexels + x) * 3 + c] = (x / kStripe) % 2 ? kDark : kWhite;
  return t;
}

// The stripes' exact mean over world X in [x0, x1] on the 1 m plane (u = X + 0.5; the texel edges are
// at multiples of 1/1024, where bilinear lookups pass the midpoint between texel centres).
double stripeIntegral(double x0, double x1) {
  auto whiteUpTo = [](double x) {  // length of white in [-0.5, x]
    const double u = (x + 0.5) * kTexels / (2 * kStripe);  // in stripe periods
    const double periods = std::floor(u), frac = u - periods;
    return (periods * 0.5 + std::min(frac, 0.5)) * (2.0 * kStripe) / kTexels;
  };
  const double white = whiteUpTo(x1) - whiteUpTo(x0);
  return (white * kWhite + ((x1 - x0) - white) * kDark) / (x1 - x0);
}

struct PlaneScene {
  SceneDesc desc;
  // With `occluderLeftPx`, a constant grey quad 0.5 m from the rig whose left edge falls on centre-view
  // pixel column coordinate occluderLeftPx (half of that column's pixels covered).
  explicit PlaneScene(double occluderLeftPx = -1.0) {
    desc.textures.push_back(stripes());
    Mat4f facing = translation(0, 0, -float(kPlaneDepth));
    facing.topLeftCorner<3, 3>() = Eigen::AngleAxisf(kPi / 2, Vec3f::UnitX()).toRotationMatrix();
    addObject(desc, makeQuad(Vec2f(1.0f, 1.0f)), addMaterial(desc, diffuse(Rgb::Ones(), 0)), facing);
    if (occluderLeftPx >= 0.0) {
      const LightFieldRig r = rig();
      const double z = 0.5, left = (occluderLeftPx - r.spec().cx) / r.spec().fx * z;
      Mat4f near = translation(float(left + 0.05), 0, -float(z));
      near.topLeftCorner<3, 3>() = facing.topLeftCorner<3, 3>();
      addObject(desc, makeQuad(Vec2f(0.1f, 0.1f)), addMaterial(desc, diffuse(Rgb::Constant(0.4f))), near);
    }
    desc.environment.color = Rgb::Ones();  // uniform white sky: a Lambertian point's radiance is its albedo, exactly
    finalizeScene(desc);
  }
  static LightFieldRig rig() {
    RigSpec spec;
    spec.width = spec.height = kSize;
    spec.hfovDeg = 20;  // the plane fills every view; a pixel is about 0.7 stripes wide on it
    spec.resolve("test");
    return LightFieldRig(spec, lookAtWorldFromCamera(Vec3d(0, 0, 0), Vec3d(0, 0, -1), Vec3d(0, 1, 0)));
  }
};

RenderSettings settings(bool sharing) {
  RenderSettings st;
  st.spp = 2;
  st.textureFilter = TextureFilter::Point;  // the pixel integral of the texture itself is the truth
  st.viewSharing = sharing;
  st.labels = false;
  return st;
}

// RMS over all views' pixels of the difference from the analytic pixel integrals, and the mean of
// (image - truth), for the plane alone.
// `independentRms`: the RMS error that N independent uniform samples per pixel would have, times
// sqrt(N): a pixel whose footprint is a fraction f white has one sample's variance f (1 - f) (W - D)^2.
struct PlaneErrors {
  double rms = 0.0, bias = 0.0, independentRms = 0.0;
};
PlaneErrors planeErrors(const LightFieldImage& img, const LightFieldRig& rig) {
  double sq = 0.0, sum = 0.0, variance = 0.0;
  size_t n = 0;
  for (int v = 0; v < rig.viewCount(); ++v) {
    const double fx = rig.intrinsics(v)(0, 0), cx = rig.intrinsics(v)(0, 2), ox = rig.viewOffset(v).x();
    for (int y = 0; y < kSize; ++y)
      for (int x = 0; x < kSize; ++x) {
        // Pixel column x spans [x - 0.5, x + 0.5]; its footprint on the plane, in world X.
        const double truth = stripeIntegral(ox + (x - 0.5 - cx) / fx * kPlaneDepth, ox + (x + 0.5 - cx) / fx * kPlaneDepth);
        const double got = img.views[size_t(v)][(size_t(y) * kSize + x) * 3 + 1];
        sq += (got - truth) * (got - truth);
        sum += got - truth;
        const double f = (truth - kDark) / (kWhite - kDark);
        variance += f * (1 - f) * (kWhite - kDark) * (kWhite - kDark);
        ++n;
      }
  }
  return {std::sqrt(sq / double(n)), sum / double(n), std::sqrt(variance / double(n))};
}

}  // namespace

TEST(ViewSharing, TexturedPlanePixelsConvergeToTheirIntegralsAsWithViewsTimesSppSamples) {
  const PlaneScene s;
  const CompiledScene scene(s.desc, 0);
  const LightFieldRig rig = PlaneScene::rig();
  const PlaneErrors own = planeErrors(renderLightField(scene, rig, settings(false)), rig);
  const LightFieldImage sharedImage = renderLightField(scene, rig, settings(true));
  const PlaneErrors shared = planeErrors(sharedImage, rig);
  // 2 samples over a pixel that straddles a stripe edge: an error of about a quarter of the contrast.
  EXPECT_GT(own.rms, 0.05);
  // Sharing gives a pixel 25 x 2 samples, placed by 25 independent samplers, so not stratified as one
  // pixel's 50 would be: at most the error of 50 independent uniform samples (1/sqrt(50) of one's).
  const double independent50 = shared.independentRms / std::sqrt(50.0);
  EXPECT_LT(shared.rms, 1.1 * independent50) << "own " << own.rms << " shared " << shared.rms << " 50 independent " << independent50;
  EXPECT_LT(shared.rms, 0.35 * own.rms);
  // Unbiased: the mean error is noise-level (the mean radiance is 0.55).
  EXPECT_LT(std::abs(shared.bias), 2e-3);
  EXPECT_EQ(sharedImage.stats.sharedPixels, uint64_t(rig.viewCount()) * kSize * kSize);  // every pixel of the plane
}

TEST(ViewSharing, PixelsStraddlingAnotherObjectsSilhouetteKeepTheirOwnSamples) {
  // The occluder's left edge crosses the centre view's pixel column 10 a quarter from its right side
  // (u = 10.25), over its rows. Where one of a pixel's two own samples hit the occluder, the pixel keeps
  // its own samples by its own rule; where both hit the plane (about half the rows: the sample in the
  // right half of the pixel misses the occluder's quarter), only the other views' samples of the
  // occluder that land there can tell that it straddles the edge. Either way its samples of the plane
  // may be hidden by the occluder in this view, so the whole column must be exactly what it is without
  // sharing, while pixels of the open plane take other views' samples.
  const PlaneScene s(10.25);
  const CompiledScene scene(s.desc, 0);
  const LightFieldRig rig = PlaneScene::rig();
  const LightFieldImage own = renderLightField(scene, rig, settings(false));
  const LightFieldImage shared = renderLightField(scene, rig, settings(true));
  const std::vector<float>& a = own.views[size_t(rig.centreView())];
  const std::vector<float>& b = shared.views[size_t(rig.centreView())];
  auto at = [](const std::vector<float>& img, int x, int y) { return img[(size_t(y) * kSize + x) * 3 + 1]; };
  // The occluder is 0.1 m tall at 0.5 m: rows 16 +- 9 px around the centre; use the inner rows.
  int planeOnly = 0, changed = 0;
  for (int y = 10; y < 22; ++y) {
    EXPECT_EQ(at(a, 10, y), at(b, 10, y)) << "row " << y;
    // Rows whose own samples both saw the plane: both sub-pixel positions left of the edge (the
    // render's sampler, dimension 0, is the sub-pixel position: render.h).
    bool bothOnPlane = true;
    for (uint32_t i = 0; i < 2; ++i) bothOnPlane &= 10 - 0.5 + SobolSampler(0, rig.centreView(), 10, y, i).next2D().x() < 10.25;
    planeOnly += bothOnPlane;
    for (int x = 0; x < 7; ++x) changed += at(a, x, y) != at(b, x, y);  // the plane alone, far from the edge
  }
  EXPECT_GT(planeOnly, 0) << "no row exercises the rule that another view's sample closes a pixel";
  EXPECT_GT(changed, 12 * 7 / 3);  // every pixel there is shared; those inside one stripe keep their value
  // The occluder's silhouette and its surroundings are a small part of the light field.
  EXPECT_GT(shared.stats.sharedPixels, uint64_t(0.9 * rig.viewCount() * kSize * kSize));
  EXPECT_LT(shared.stats.sharedPixels, uint64_t(rig.viewCount()) * kSize * kSize);
}

TEST(ViewSharing, LightFieldsTooLargeToKeepTheirSamplesAreRefusedUpFront) {
  const PlaneScene s;
  const CompiledScene scene(s.desc, 0);
  RigSpec spec;
  spec.width = spec.height = 2048;  // 25 views x 2048^2 x 2 spp x 28 bytes: 5.9 GB
  spec.hfovDeg = 20;
  spec.resolve("test");
  const LightFieldRig rig(spec, lookAtWorldFromCamera(Vec3d(0, 0, 0), Vec3d(0, 0, -1), Vec3d(0, 1, 0)));
  try {
    renderLightField(scene, rig, settings(true));
    FAIL() << "rendered";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("view sharing keeps every camera sample"), std::string::npos) << e.what();
  }
}
