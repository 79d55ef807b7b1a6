// BOP's VSD against hand-computed cases: the depth rendering against ray-plane depths and counted
// pixel centres, the error against masks whose overlap and depth differences are known, and the
// bop19 visibility rules (occluded truth ignored, missing depth visible, empty union 1).
#include <prolit/core/error.h>
#include <prolit/estimator/vsd.h>

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

namespace prolit::lit {
namespace {

constexpr int kW = 64, kH = 48;

Mat3d intrinsics() {
  Mat3d K;
  K << 100.0, 0.0, 31.5, 0.0, 100.0, 23.5, 0.0, 0.0, 1.0;
  return K;
}

// A square of side `side` metres in the plane z = 0 of its frame, two triangles, facing -z.
void square(double side, std::vector<Vec3d>& v, std::vector<uint32_t>& idx) {
  const double h = side / 2;
  v = {Vec3d(-h, -h, 0), Vec3d(h, -h, 0), Vec3d(h, h, 0), Vec3d(-h, h, 0)};
  idx = {0, 1, 2, 0, 2, 3};
}

Mat4d translation(double x, double y, double z) {
  Mat4d T = Mat4d::Identity();
  T.topRightCorner<3, 1>() = Vec3d(x, y, z);
  return T;
}

// renderModelDepth of square(side) posed by cameraFromObject, seen through intrinsics().
std::vector<float> squareDepth(double side, const Mat4d& cameraFromObject) {
  std::vector<Vec3d> v;
  std::vector<uint32_t> idx;
  square(side, v, idx);
  return renderModelDepth(v, idx, cameraFromObject, intrinsics(), kW, kH);
}

int countNonZero(const std::vector<float>& d) {
  int n = 0;
  for (float x : d) n += x > 0.0f;
  return n;
}

// A fronto-parallel square at 1 m, 0.2 m wide, centred on the principal point (31.5, 23.5): it
// spans 20 px, from 21.5 to 41.5 and 13.5 to 33.5, so exactly the centres 22..41 x 14..33 (20 x 20)
// are inside, each at depth 1 m.
TEST(Vsd, DepthRenderingCoversThePixelCentresInsideAtTheirDepth) {
  const std::vector<float> d = squareDepth(0.2, translation(0, 0, 1));
  EXPECT_EQ(countNonZero(d), 400);
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const bool inside = x >= 22 && x <= 41 && y >= 14 && y <= 33;
      EXPECT_EQ(d[size_t(y) * kW + x], inside ? 1.0f : 0.0f) << x << "," << y;
    }
}

// Tilted by 30 degrees about y: the depth at each pixel is the ray's intersection with the plane,
// z = n.p0 / n.d (not a screen-space interpolation), and a closed box shows its nearest face.
TEST(Vsd, DepthRenderingIsTheRayPlaneDepthAndTheNearestSurface) {
  std::vector<Vec3d> v;
  std::vector<uint32_t> idx;
  square(0.3, v, idx);
  Mat4d T = translation(0, 0, 1.2);
  const double a = 30.0 * std::acos(-1.0) / 180.0;
  T.topLeftCorner<3, 3>() = Eigen::AngleAxisd(a, Vec3d::UnitY()).toRotationMatrix();
  const Mat3d K = intrinsics();
  const std::vector<float> d = renderModelDepth(v, idx, T, K, kW, kH);
  const Vec3d n = T.topLeftCorner<3, 3>() * Vec3d::UnitZ(), p0 = T.topRightCorner<3, 1>();
  int checked = 0;
  for (int y = 0; y < kH; ++y)
    for (int x = 0; x < kW; ++x) {
      const float z = d[size_t(y) * kW + x];
      if (z == 0.0f) continue;
      const Vec3d ray((x - K(0, 2)) / K(0, 0), (y - K(1, 2)) / K(1, 1), 1.0);
      EXPECT_NEAR(z, n.dot(p0) / n.dot(ray), 1e-6);
      ++checked;
    }
  EXPECT_GT(checked, 300);
  // Two parallel squares 0.1 m apart (the far one first in the list): the near one wins everywhere
  // both cover.
  std::vector<Vec3d> two = {Vec3d(-0.1, -0.1, 0.1), Vec3d(0.1, -0.1, 0.1), Vec3d(0.1, 0.1, 0.1), Vec3d(-0.1, 0.1, 0.1),
                            Vec3d(-0.1, -0.1, 0.0), Vec3d(0.1, -0.1, 0.0), Vec3d(0.1, 0.1, 0.0), Vec3d(-0.1, 0.1, 0.0)};
  std::vector<uint32_t> twoIdx = {0, 1, 2, 0, 2, 3, 4, 6, 5, 4, 7, 6};  // the near one wound the other way
  const std::vector<float> near = renderModelDepth(two, twoIdx, translation(0, 0, 1), K, kW, kH);
  EXPECT_FLOAT_EQ(near[size_t(23) * kW + 31], 1.0f);
  EXPECT_FLOAT_EQ(near[size_t(24) * kW + 32], 1.0f);
  EXPECT_THROW(renderModelDepth(v, {0, 1, 9}, T, K, kW, kH), Error);
}

std::vector<double> taus() { return {0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.35, 0.4, 0.45, 0.5}; }

TEST(Vsd, ErrorOfALateralShiftIsTheMasksComplementOverUnion) {
  const Mat3d K = intrinsics();
  const std::vector<float> gt = squareDepth(0.2, translation(0, 0, 1));
  // 5 px to the right (0.05 m at 1 m): intersection 15 x 20, union 25 x 20, same depths where both are.
  const std::vector<float> est = squareDepth(0.2, translation(0.05, 0, 1));
  const std::vector<float> test = gt;  // the scene is the object in its true pose on nothing
  for (double e : vsdErrors(est, gt, test, kW, kH, K, 0.015, taus(), 0.2)) EXPECT_NEAR(e, 200.0 / 500.0, 1e-12);
  for (double e : vsdErrors(gt, gt, test, kW, kH, K, 0.015, taus(), 0.2)) EXPECT_EQ(e, 0.0);
}

TEST(Vsd, ErrorOfADepthShiftCountsThePixelsWhoseDistancesDifferByTau) {
  // A plane larger than the view in both poses, 1 m and 1.03 m away: every pixel is in both masks
  // (the truth is visible: it is the scene; the estimate behind it is visible where the truth is),
  // and the distances differ by 0.03 * r(x, y), r the ray's length per unit depth.
  const Mat3d K = intrinsics();
  const std::vector<float> gt = squareDepth(10.0, translation(0, 0, 1));
  const std::vector<float> est = squareDepth(10.0, translation(0, 0, 1.03));
  const double diameter = 0.2;
  const std::vector<double> t = {0.1, 0.15, 0.152, 0.2};
  const std::vector<double> e = vsdErrors(est, gt, gt, kW, kH, K, 0.015, t, diameter);
  for (size_t k = 0; k < t.size(); ++k) {
    int costly = 0;
    for (int y = 0; y < kH; ++y)
      for (int x = 0; x < kW; ++x) {
        const double u = (x - K(0, 2)) / K(0, 0), w = (y - K(1, 2)) / K(1, 1);
        costly += 0.03 * std::sqrt(u * u + w * w + 1) / diameter >= t[k];
      }
    EXPECT_NEAR(e[k], double(costly) / (kW * kH), 1e-3) << "tau " << t[k];
  }
  EXPECT_EQ(e[0], 1.0);  // 0.15 >= 0.1 everywhere
  EXPECT_EQ(e[3], 0.0);  // at most 0.03 * 1.2 / 0.2 = 0.18 < 0.2
}

TEST(Vsd, Bop19VisibilityIgnoresOccludedTruthAndCountsMissingDepthVisible) {
  const Mat3d K = intrinsics();
  const std::vector<float> gt = squareDepth(0.2, translation(0, 0, 1));
  const std::vector<float> est = squareDepth(0.2, translation(0.05, 0, 1));
  // An occluder 0.5 m away over columns >= 32: the truth's columns 32..41 are hidden, and so are
  // the estimate's there (32..46); what is left is the truth's 22..31 and the estimate's 27..31.
  std::vector<float> test = gt;
  for (int y = 0; y < kH; ++y)
    for (int x = 32; x < kW; ++x) test[size_t(y) * kW + x] = 0.5f;
  for (double e : vsdErrors(est, gt, test, kW, kH, K, 0.015, taus(), 0.2)) EXPECT_NEAR(e, (10.0 - 5.0) * 20.0 / (10.0 * 20.0), 1e-12);
  // No measurement anywhere (0): both squares count as visible everywhere they are drawn.
  const std::vector<float> none(size_t(kW) * kH, 0.0f);
  for (double e : vsdErrors(est, gt, none, kW, kH, K, 0.015, taus(), 0.2)) EXPECT_NEAR(e, 200.0 / 500.0, 1e-12);
  // Neither pose seen at all: error 1.
  const std::vector<float> empty(size_t(kW) * kH, 0.0f);
  for (double e : vsdErrors(empty, empty, test, kW, kH, K, 0.015, taus(), 0.2)) EXPECT_EQ(e, 1.0);
  EXPECT_THROW(vsdErrors(est, gt, std::vector<float>(3), kW, kH, K, 0.015, taus(), 0.2), Error);
}

}  // namespace
}  // namespace prolit::lit
