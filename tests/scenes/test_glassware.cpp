// The five ProLIT glass objects: closed, outward, documented sizes, volumes that match the
// profile by Pappus' theorem, and real wall thickness.
#include <prolit/core/error.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/shapes.h>

#include <gtest/gtest.h>

#include <cmath>

namespace prolit {
namespace {

class Glassware : public ::testing::TestWithParam<std::string> {};

TEST_P(Glassware, MeshIsClosedOutwardAndManifold) {
  const MeshData m = makeGlassware(GetParam(), 96);
  const MeshReport r = validateMesh(m);
  EXPECT_EQ(r.openEdges, 0u);
  EXPECT_EQ(r.nonManifoldEdges, 0u);
  EXPECT_EQ(r.degenerateTriangles, 0u);
  EXPECT_GT(signedVolume(m), 0.0);
}

TEST_P(Glassware, BoundingBoxMatchesTheDocumentedSize) {
  const GlasswareInfo& g = glassware(GetParam());
  const MeshData m = makeGlassware(GetParam(), 256);
  Vec3f lo = Vec3f::Constant(1e9f), hi = -lo;
  for (const Vec3f& p : m.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  EXPECT_NEAR(hi.y() - lo.y(), g.height, 0.01 * g.height);
  EXPECT_NEAR(hi.x() - lo.x(), g.width, 0.01 * g.width);
  EXPECT_NEAR(hi.z() - lo.z(), g.width, 0.01 * g.width);
  EXPECT_NEAR(lo.y(), 0.0f, 1e-6f);  // standing on y = 0
}

TEST_P(Glassware, MeshVolumeMatchesPappusVolumeOfTheProfile) {
  // A lathe with N segments inscribes an N-gon: its volume is N/(2 pi) sin(2 pi / N) of the
  // solid of revolution, which Pappus' theorem gives exactly from the profile.
  const int n = 128;
  const GlasswareInfo& g = glassware(GetParam());
  const double expected = profileVolume(g.profile) * n / (2 * std::numbers::pi) * std::sin(2 * std::numbers::pi / n);
  EXPECT_NEAR(signedVolume(makeGlassware(GetParam(), n)), expected, 1e-6 * expected + 1e-12);
}

TEST_P(Glassware, WallHasItsNominalThickness) {
  // Every inner-surface profile point lies one wall thickness (within 15%) from the outer polyline.
  const GlasswareInfo& g = glassware(GetParam());
  const auto& p = g.profile;
  size_t rimIndex = 0;  // the outer curve ends at the highest point before the rim arc
  for (size_t i = 0; i < p.size(); ++i)
    if (p[i].y() > p[rimIndex].y()) rimIndex = i;
  auto distanceToOuter = [&](const Vec2f& q) {
    double best = 1e9;
    for (size_t i = 0; i + 1 < rimIndex; ++i) {
      const Vec2f a = p[i], b = p[i + 1], ab = b - a;
      const float t = std::clamp((q - a).dot(ab) / ab.squaredNorm(), 0.0f, 1.0f);
      best = std::min(best, double((a + t * ab - q).norm()));
    }
    return best;
  };
  int checked = 0;
  for (size_t i = rimIndex + 12; i + 2 < p.size(); ++i) {  // inner points, past the rim arc
    EXPECT_NEAR(distanceToOuter(p[i]), g.wall, 0.15 * g.wall) << GetParam() << " inner point " << i;
    ++checked;
  }
  EXPECT_GT(checked, 5);
}

INSTANTIATE_TEST_SUITE_P(ProLitObjects, Glassware,
                         ::testing::Values("wine_cup", "tall_cup", "glass_jar", "champagne_flute", "bottle"));

TEST(GlasswareCatalogue, UnknownNameListsTheKnownOnes) {
  try {
    glassware("goblet");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("champagne_flute"), std::string::npos);
  }
}

TEST(GlasswareCatalogue, BottleCapIsClosedAndCoversTheNeck) {
  const MeshData cap = makeBottleCap(64);
  EXPECT_EQ(validateMesh(cap).openEdges, 0u);
  EXPECT_GT(signedVolume(cap), 0.0);
}

}  // namespace
}  // namespace prolit
