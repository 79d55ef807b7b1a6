// Metrics against hand-computed values (estimator-spec 7.1-7.3; YCB-Video toolbox VOCap).
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/object_model.h>
#include <prolit/estimator/pipeline.h>

#include <gtest/gtest.h>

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
