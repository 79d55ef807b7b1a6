// Metrics against hand-computed values (estimator-spec 7.1-7.3; YCB-Video toolbox VOCap).
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/object_model.h>
#include <prolit/estimator/pipeline.h>
#include <prolit/estimator/votes.h>

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

namespace prolit::lit {
namespace {

const ObjectModel& builtinModel(const std::string& name) {
  static const ModelSet models = ModelSet::builtin();
  return models.get(name);
}

Mat4d pose(const Mat3d& r, const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.topRightCorner<3, 1>() = t;
  return m;
}

TEST(AddS, IdentityPoseIsZero) {
  const ObjectModel& m = builtinModel("wine_cup");
  const Mat4d p = pose(Mat3d::Identity(), Vec3d(0.01, -0.02, 0.4));
  EXPECT_DOUBLE_EQ(addSError(m.points, p, p), 0.0);
  EXPECT_DOUBLE_EQ(addError(m.points, p, p), 0.0);
}

TEST(AddS, TranslationOffsetGivesThatOffsetForAdd) {
  const ObjectModel& m = builtinModel("tall_cup");
  const Mat4d gt = pose(Mat3d::Identity(), Vec3d(0, 0, 0.5));
  const Mat4d est = pose(Mat3d::Identity(), Vec3d(0.03, 0, 0.5));
  EXPECT_NEAR(addError(m.points, gt, est), 0.03, 1e-12);
  const double s = addSError(m.points, gt, est);
  EXPECT_LE(s, 0.03 + 1e-12);  // the nearest point is never farther than the same point
  EXPECT_GT(s, 0.0);
}

TEST(AddS, RotationAboutSymmetryAxisIsZeroButAddIsNot) {
  const ObjectModel& m = builtinModel("glass_jar");
  // 128 segments: a rotation by 5 segments about +y maps the vertex set onto itself.
  const double angle = 5 * 2 * std::numbers::pi / 128;
  const Mat3d r = Eigen::AngleAxisd(angle, Vec3d::UnitY()).toRotationMatrix();
  const Mat4d gt = pose(Mat3d::Identity(), Vec3d(0, 0, 0.5)), est = pose(r, Vec3d(0, 0, 0.5));
  EXPECT_LT(addSError(m.points, gt, est), 1e-6);
  EXPECT_GT(addError(m.points, gt, est), 0.005);
}

TEST(BopErrors, SymmetriesAreBopToolkitsDiscretisation) {
  EXPECT_EQ(bopSymmetries(false).size(), 1u);
  const std::vector<Mat4d> s = bopSymmetries(true);
  ASSERT_EQ(s.size(), 315u);  // ceil(pi / 0.01), identity included
  EXPECT_TRUE(s[0].isApprox(Mat4d::Identity(), 1e-15));
  const Vec3d x = s[1].topLeftCorner<3, 3>() * Vec3d::UnitX();
  EXPECT_NEAR(std::atan2(-x.z(), x.x()), 2 * std::numbers::pi / 315, 1e-12);  // +y rotation: x -> (cos, 0, -sin)
  EXPECT_NEAR((s[1].topLeftCorner<3, 3>() * Vec3d::UnitY() - Vec3d::UnitY()).norm(), 0.0, 1e-15);
}

TEST(BopErrors, MssdOfIdentityIsZeroAndOfAnOffsetIsTheOffset) {
  const ObjectModel& m = builtinModel("tall_cup");
  const Mat4d gt = pose(Mat3d::Identity(), Vec3d(0, 0, 0.5)), est = pose(Mat3d::Identity(), Vec3d(0.03, 0.0, 0.5));
  EXPECT_DOUBLE_EQ(mssdError(m.points, gt, gt, bopSymmetries(true)), 0.0);
  EXPECT_NEAR(mssdError(m.points, gt, est, bopSymmetries(false)), 0.03, 1e-12);  // every point moves by the offset
  // With the symmetry: rotating the truth about the axis cannot bring every point nearer than the offset.
  EXPECT_NEAR(mssdError(m.points, gt, est, bopSymmetries(true)), 0.03, 1e-12);
}

TEST(BopErrors, RotationAboutTheSymmetryAxisIsForgivenOnlyWithTheSymmetry) {
  const ObjectModel& m = builtinModel("glass_jar");
  // 63 steps of the 315: one of the symmetry transformations exactly.
  const Mat3d r = Eigen::AngleAxisd(63 * 2 * std::numbers::pi / 315, Vec3d::UnitY()).toRotationMatrix();
  const Mat4d gt = pose(Mat3d::Identity(), Vec3d(0, 0, 0.5)), est = pose(r, Vec3d(0, 0, 0.5));
  EXPECT_LT(mssdError(m.points, gt, est, bopSymmetries(true)), 1e-12);
  // Without it the MSSD is the chord of the farthest point from the axis: 2 r sin(angle / 2).
  double radius = 0.0;
  for (const Vec3d& p : m.points) radius = std::max(radius, std::hypot(p.x(), p.z()));
  EXPECT_NEAR(mssdError(m.points, gt, est, bopSymmetries(false)), 2 * radius * std::sin(63 * std::numbers::pi / 315), 1e-9);
}

TEST(BopErrors, MspdOfAnOffsetInAFrontoParallelPlaneIsFTimesOffsetOverDepth) {
  // Points at one depth Z: a lateral offset d moves every projection by fx d / Z.
  const std::vector<Vec3d> points{{-0.02, -0.01, 0}, {0.03, 0.02, 0}, {0.0, 0.04, 0}};
  Mat3d K;
  K << 300, 0, 112, 0, 310, 112, 0, 0, 1;
  const Mat4d gt = pose(Mat3d::Identity(), Vec3d(0, 0, 0.6)), est = pose(Mat3d::Identity(), Vec3d(0.012, 0, 0.6));
  EXPECT_NEAR(mspdError(points, K, gt, est, bopSymmetries(false)), 300 * 0.012 / 0.6, 1e-9);
  EXPECT_DOUBLE_EQ(mspdError(points, K, gt, gt, bopSymmetries(false)), 0.0);
}

TEST(BopErrors, AverageRecallIsTheMeanOverThresholdsOfStrictRecall) {
  // errors 0.1, 0.25, missing; thresholds 0.1, 0.2, 0.3: recalls 0 (strict <), 1/3, 2/3.
  EXPECT_NEAR(averageRecall({0.1, 0.25, kMissing}, {0.1, 0.2, 0.3}), (0.0 + 1.0 / 3 + 2.0 / 3) / 3, 1e-12);
  EXPECT_DOUBLE_EQ(averageRecall({}, {0.1}), 0.0);
}

TEST(VocapAuc, HandComputedCurve) {
  // finite <= 0.1: 0.01, 0.03 of n = 4: area = 0.01 * 1/4 + 0.02 * 2/4 + 0.07 * 2/4 = 0.0475
  EXPECT_NEAR(vocapAuc({0.01, 0.03, kMissing, 0.2}), 0.475, 1e-12);
  EXPECT_DOUBLE_EQ(vocapAuc({}), 0.0);
  EXPECT_DOUBLE_EQ(vocapAuc({kMissing}), 0.0);
  // ties keep the first index of the run: 0.02 * 1/3 + 0.08 * 3/3 (VOCap's find(mrec changes))
  EXPECT_NEAR(vocapAuc({0.02, 0.02, 0.02}), (0.02 / 3 + 0.08) / 0.1, 1e-12);
  EXPECT_DOUBLE_EQ(accuracyBelow({0.01, 0.03, kMissing, 0.019}, 0.02), 0.5);
}

TEST(VocapAuc, ApproachesOneMinusMeanClippedErrorForManyInstances) {
  std::vector<double> e;
  double mean = 0.0;
  for (int i = 0; i < 10000; ++i) {
    e.push_back(0.15 * (i + 0.5) / 10000);
    mean += std::min(e.back(), 0.1) / 10000;
  }
  EXPECT_NEAR(vocapAuc(e), 1.0 - mean / 0.1, 1e-3);
}

TEST(PoseSummary, AllIsPooledNotTheMeanOfClasses) {
  std::vector<InstanceResult> r(4);
  r[0].className = "a";
  r[0].addS = 0.01;
  for (int i = 1; i < 4; ++i) r[i].className = "b";  // never found
  const nlohmann::json s = poseSummary(r);
  EXPECT_NEAR(s["per_class"]["a"]["adds_auc"].get<double>(), 1.0, 1e-12);
  EXPECT_NEAR(s["per_class"]["b"]["adds_auc"].get<double>(), 0.0, 1e-12);
  EXPECT_NEAR(s["all"]["adds_auc"].get<double>(), 0.25, 1e-12);  // 0.01/4 + 0.09/4, not the class mean 0.5
  EXPECT_EQ(s["all"]["instances"].get<int>(), 4);
}

TEST(PoseSummary, BopRecallsThresholdNormalisedErrors) {
  // MSSD 12 mm of diameters 0.2 and 0.1 m: 0.06 and 0.12 of the diameter, below 9 and 8 of the ten
  // thresholds 0.05 .. 0.5; MSPD 12 px at 320 px wide = 24 px at 640: below 6 of 5 .. 50; 3 px at
  // 640 px: below all ten.
  std::vector<InstanceResult> r(2);
  for (InstanceResult& x : r) {
    x.className = "a";
    x.addS = 0.01;
    x.mssd = 0.012;
  }
  r[0].diameter = 0.2, r[1].diameter = 0.1;
  r[0].mspd = 12, r[0].imageWidth = 320;
  r[1].mspd = 3, r[1].imageWidth = 640;
  const nlohmann::json s = poseSummary(r);
  EXPECT_NEAR(s["all"]["bop"]["ar_mssd"].get<double>(), (9 + 8) / 20.0, 1e-12);
  EXPECT_NEAR(s["all"]["bop"]["ar_mspd"].get<double>(), (6 + 10) / 20.0, 1e-12);
  EXPECT_EQ(s["all"]["bop"]["ar_vsd"].get<double>(), 0.0);  // no VSD errors: never correct
}

TEST(PoseSummary, VsdRecallIsAveragedOverTausAndThresholdsAndArIsTheMeanOfThree) {
  // One instance whose VSD is 0.12 at the five smallest taus and 0.02 at the five largest: below
  // 8 and 10 of the ten thresholds 0.05 .. 0.5, so AR_VSD = (5 * 8 + 5 * 10) / 100 = 0.9; a second,
  // undetected instance halves it.
  std::vector<InstanceResult> r(2);
  for (InstanceResult& x : r) x.className = "a", x.diameter = 0.1, x.imageWidth = 640;
  r[0].addS = 0.01, r[0].mssd = 0.001, r[0].mspd = 1.0;
  r[0].vsd = {0.12, 0.12, 0.12, 0.12, 0.12, 0.02, 0.02, 0.02, 0.02, 0.02};
  const nlohmann::json one = poseSummary({r[0]})["all"]["bop"];
  EXPECT_NEAR(one["ar_vsd"].get<double>(), 0.9, 1e-12);
  EXPECT_NEAR(one["ar"].get<double>(), (0.9 + 1.0 + 1.0) / 3.0, 1e-12);
  EXPECT_NEAR(poseSummary(r)["all"]["bop"]["ar_vsd"].get<double>(), 0.45, 1e-12);
}

TEST(Confusion, MetricsOfAHandComputedMatrix) {
  // truth rows, prediction columns: [[50, 5, 5], [10, 20, 0], [0, 0, 10]]
  Confusion c(3);
  const int n[3][3] = {{50, 5, 5}, {10, 20, 0}, {0, 0, 10}};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) c.add(i, j, n[i][j]);
  EXPECT_NEAR(c.globalAccuracy(), 80.0 / 100.0, 1e-12);
  EXPECT_NEAR(c.meanAccuracy(), (50.0 / 60 + 20.0 / 30 + 10.0 / 10) / 3, 1e-12);
  const double iou0 = 50.0 / (60 + 60 - 50), iou1 = 20.0 / (30 + 25 - 20), iou2 = 10.0 / (10 + 15 - 10);
  EXPECT_NEAR(c.iou(0), iou0, 1e-12);
  EXPECT_NEAR(c.meanIou(), (iou0 + iou1 + iou2) / 3, 1e-12);
  EXPECT_NEAR(c.weightedIou(), (60 * iou0 + 30 * iou1 + 10 * iou2) / 100, 1e-12);
}

}  // namespace
}  // namespace prolit::lit

namespace prolit::lit {
namespace {

// BF score, worked by hand. Truth: a 4x4 square at x, y in [2, 5] of a 10x10 image; its contour is
// its outer ring of 12 pixels. Prediction: the same square shifted right by 2 px (x in [4, 7]),
// ring (4, 2..5), (5, 2), (6, 2), (5, 5), (6, 5), (7, 2..5). With theta = 1 px the predicted ring
// pixels near the true ring are the column x = 4 (4 px: on it or 1 px from x = 5) and (5, 2),
// (6, 2), (5, 5), (6, 5) (on it or 1 px from (5, 2), (5, 5)): 8 of 12; x = 7 is 2 px away. By
// symmetry recall is 8/12 too: BF = 2/3. With theta = 2 every pixel matches (BF 1); with
// theta = 0.5 only shared pixels count, (4, 2), (5, 2), (4, 5), (5, 5): 4 of 12, BF 1/3.
TEST(BfScore, ShiftedSquareByHand) {
  const int w = 10, h = 10;
  auto square = [&](int x0) {
    std::vector<uint8_t> m(size_t(w * h), 0);
    for (int y = 2; y <= 5; ++y)
      for (int x = x0; x <= x0 + 3; ++x) m[size_t(y * w + x)] = 1;
    return m;
  };
  const auto truth = square(2), pred = square(4);
  const auto ring = contourOf(truth, w, h);
  EXPECT_EQ(std::count(ring.begin(), ring.end(), 1), 12);
  EXPECT_NEAR(bfScore(truth, pred, w, h, 1.0), 2.0 / 3.0, 1e-12);
  EXPECT_NEAR(bfScore(truth, pred, w, h, 2.0), 1.0, 1e-12);
  EXPECT_NEAR(bfScore(truth, pred, w, h, 0.5), 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(bfScore(truth, truth, w, h, 0.5), 1.0, 1e-12);
}

TEST(BfScore, AbsentClassIsUndefinedAndOneSidedIsZero) {
  const std::vector<uint8_t> empty(100, 0);
  std::vector<uint8_t> dot(100, 0);
  dot[55] = 1;
  EXPECT_TRUE(std::isnan(bfScore(empty, empty, 10, 10, 1.0)));
  EXPECT_EQ(bfScore(dot, empty, 10, 10, 1.0), 0.0);
  EXPECT_EQ(bfScore(empty, dot, 10, 10, 1.0), 0.0);
}

TEST(BfScore, ImageBorderIsNotAContour) {
  // A mask covering the whole left half: its only contour is the column x = 4.
  std::vector<uint8_t> m(100, 0);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 5; ++x) m[size_t(y * 10 + x)] = 1;
  const auto c = contourOf(m, 10, 10);
  for (int y = 0; y < 10; ++y)
    for (int x = 0; x < 10; ++x) EXPECT_EQ(c[size_t(y * 10 + x)], x == 4 ? 1 : 0) << x << "," << y;
  EXPECT_NEAR(bfThreshold(224, 224), 0.0075 * std::sqrt(2.0) * 224, 1e-12);
  // The contour is mask minus its 3x3 erosion: at the inner corner of an L, the pixel whose only
  // outside neighbour is diagonal is on it (a 4-neighbour rule would miss it).
  std::vector<uint8_t> l(100, 0);
  for (int y = 2; y <= 6; ++y)
    for (int x = 2; x <= 6; ++x) l[size_t(y * 10 + x)] = !(x >= 5 && y >= 5);
  const auto lc = contourOf(l, 10, 10);
  EXPECT_EQ(lc[size_t(4 * 10 + 4)], 1);
  EXPECT_EQ(lc[size_t(3 * 10 + 3)], 0);
}

TEST(Votes, MeanShiftFindsTheStrongClusterNotTheMean) {
  std::vector<CentreVote> votes;
  for (int i = 0; i < 20; ++i) votes.push_back({Vec2d(50.0 + 0.1 * (i % 5), 40.0 - 0.1 * (i % 3)), 0.9});
  for (int i = 0; i < 8; ++i) votes.push_back({Vec2d(90.0 + i, 10.0), 0.3});
  const auto mode = meanShiftMode(votes, voteBandwidth(224));
  ASSERT_TRUE(mode.has_value());
  EXPECT_NEAR(mode->x(), 50.2, 0.05);  // mean of 50.0..50.4 in equal shares
  EXPECT_NEAR(mode->y(), 40.0 - 0.1 * (0 * 7 + 1 * 7 + 2 * 6) / 20.0, 0.05);
  EXPECT_FALSE(meanShiftMode({}, 4.0).has_value());
  const auto top = strongestVotes(votes, 3);
  ASSERT_EQ(top.size(), 3u);
  EXPECT_EQ(top[0].confidence, 0.9);
}

}  // namespace
}  // namespace prolit::lit
