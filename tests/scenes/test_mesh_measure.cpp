// The one object raster and the mesh measures of prolit::scenes against geometry with known
// answers: a sphere's silhouette is the disc of its tangent cone, a box's diameter its diagonal,
// and the pruned diameter equals the brute force over every pair, bit for bit.
#include <prolit/core/rng.h>
#include <prolit/scenes/mesh_measure.h>
#include <prolit/scenes/shapes.h>
#include <prolit/scenes/silhouette_raster.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace prolit {
namespace {

Mat4d translationZ(double z) {
  Mat4d m = Mat4d::Identity();
  m(2, 3) = z;
  return m;
}

TEST(SilhouetteRaster, SphereCoversTheDiscOfItsTangentCone) {
  const float radius = 0.05f;
  const MeshData sphere = makeSphere(radius, 96);
  const int w = 200, h = 160;
  Mat3d K;
  K << 150, 0, 99.5, 0, 150, 79.5, 0, 0, 1;
  for (double distance : {0.3, 0.5, 1.0}) {
    std::vector<uint8_t> closed(size_t(w) * h, 0), open(size_t(w) * h, 0);
    const PixelBounds b = rasteriseSilhouette(RasterMesh{sphere.positions, sphere.indices, true}, translationZ(distance), K, w, h, closed.data());
    rasteriseSilhouette(RasterMesh{sphere.positions, sphere.indices, false}, translationZ(distance), K, w, h, open.data(), 7);
    // On the optical axis the silhouette is a circle of radius f R / sqrt(d^2 - R^2) (pixels).
    const double r = 150.0 * radius / std::sqrt(distance * distance - radius * radius);
    int64_t count = 0, mismatches = 0;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        const size_t i = size_t(y) * w + x;
        count += closed[i] == 1;
        mismatches += (closed[i] == 1) != (open[i] == 7);
        const double dist = std::hypot(x - 99.5, y - 79.5);
        // Far from the rim, inside is inside and outside is outside (the mesh's chords sag inward).
        if (dist < 0.97 * r - 1.0) {
          EXPECT_EQ(closed[i], 1) << x << "," << y;
        }
        if (dist > r + 1.0) {
          EXPECT_EQ(closed[i], 0) << x << "," << y;
        }
      }
    EXPECT_NEAR(double(count), 3.14159265 * r * r, 2.0 * 3.14159265 * r + 0.02 * 3.14159265 * r * r) << distance;
    EXPECT_EQ(mismatches, 0) << "one facing of a closed mesh covers what both facings cover";
    EXPECT_FALSE(b.empty());
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (closed[size_t(y) * w + x]) {
          EXPECT_TRUE(x >= b.x0 && x <= b.x1 && y >= b.y0 && y <= b.y1) << "set pixel outside the returned bounds";
        }
  }
}

TEST(SilhouetteRaster, BehindTheCameraDrawsNothingAndGrazingDoesNotOverflow) {
  const MeshData box = makeBox(Vec3f(0.2f, 0.2f, 0.2f));
  Mat3d K;
  K << 100, 0, 31.5, 0, 100, 31.5, 0, 0, 1;
  std::vector<uint8_t> mask(64 * 64, 0);
  rasteriseSilhouette(RasterMesh{box.positions, box.indices, true}, translationZ(-1.0), K, 64, 64, mask.data());
  for (uint8_t v : mask) EXPECT_EQ(v, 0);
  Mat4d grazing = translationZ(0.1005);  // nearest face 0.5 mm in front of the camera: projected coordinates near 1e4
  grazing(0, 3) = 1e-4;
  rasteriseSilhouette(RasterMesh{box.positions, box.indices, false}, grazing, K, 64, 64, mask.data());
  SUCCEED();
}

TEST(MeshMeasure, DiameterOfABoxIsItsDiagonalAndEqualsTheBruteForceBitForBit) {
  const MeshData box = makeBox(Vec3f(0.3f, 0.2f, 0.1f));
  EXPECT_NEAR(pointSetDiameter(box.positions), std::sqrt(0.09 + 0.04 + 0.01), 1e-6);
  Pcg32 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::vector<Vec3f> points(size_t(50 + 40 * trial));
    for (Vec3f& p : points) p = Vec3f(rng.uniform(), rng.uniform() * (1 + trial), rng.uniform() * 0.1f);
    double brute = 0.0;
    for (size_t a = 0; a < points.size(); ++a)
      for (size_t b = a + 1; b < points.size(); ++b) brute = std::max(brute, double((points[a] - points[b]).norm()));
    EXPECT_EQ(pointSetDiameter(points), brute) << trial;
  }
  EXPECT_EQ(pointSetDiameter(std::vector<Vec3f>{Vec3f(1, 2, 3)}), 0.0);
}

TEST(MeshMeasure, BoundsAreTheCoordinateExtremes) {
  const std::vector<Vec3f> points = {{1, -2, 3}, {-4, 5, 0.5f}, {0, 0, -6}};
  const Eigen::AlignedBox3f box = pointBounds(points);
  EXPECT_EQ(box.min(), Vec3f(-4, -2, -6));
  EXPECT_EQ(box.max(), Vec3f(1, 5, 3));
  EXPECT_TRUE(pointBounds(std::vector<Vec3f>{}).isEmpty());
}

}  // namespace
}  // namespace prolit
