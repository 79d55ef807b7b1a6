// Detection AP against PASCAL VOC's own definition (voc_eval / voc_ap with use_07_metric=False),
// on hand-computed cases: the inclusive-pixel box overlap, the claim rule (score order, the best
// box only, a second claim is a false positive), and the area under the monotone PR envelope.
#include <prolit/estimator/detection_ap.h>

#include <gtest/gtest.h>

#include <cmath>

namespace prolit::lit {
namespace {

TEST(DetectionAp, BoxOverlapCountsInclusivePixels) {
  EXPECT_DOUBLE_EQ(vocBoxIou({0, 0, 9, 9}, {0, 0, 9, 9}), 1.0);
  // 10 x 10 and 10 x 10 shifted by 5 in x: 50 shared pixels of 150.
  EXPECT_DOUBLE_EQ(vocBoxIou({0, 0, 9, 9}, {5, 0, 14, 9}), 50.0 / 150.0);
  // Touching at one column: that column (1 x 10 pixels) is shared, as VOC's +1 counts it.
  EXPECT_DOUBLE_EQ(vocBoxIou({0, 0, 9, 9}, {9, 0, 18, 9}), 10.0 / 190.0);
  EXPECT_EQ(vocBoxIou({0, 0, 9, 9}, {10, 0, 19, 9}), 0.0);
}

TEST(DetectionAp, ClaimsGoInScoreOrderToTheBestBoxOnly) {
  const std::vector<ClassBox> truth{{"cup", {0, 0, 9, 9}}, {"cup", {20, 0, 29, 9}}, {"jar", {40, 0, 49, 9}}};
  const std::vector<ClassBox> det{
      {"cup", {0, 0, 9, 9}, 0.5},    // the first box exactly, but ranked below the next one
      {"cup", {1, 0, 9, 9}, 0.9},    // claims the first box (IoU 0.9)
      {"cup", {5, 0, 14, 9}, 0.7},   // IoU 1/3 with the first box: below 0.5
      {"jar", {20, 0, 29, 9}, 0.8},  // right place, wrong class
      {"jar", {40, 0, 48, 9}, 0.6},  // IoU 0.9 with the jar
  };
  const std::vector<bool> tp = vocTruePositives(truth, det);
  EXPECT_EQ(tp, (std::vector<bool>{false, true, false, false, true}));
  // Two overlapping cups: the second detection's best box (IoU 1) is claimed, so it is a false
  // positive although the other box overlaps it by 90 / 110 > 0.5 (VOC does not try the next box).
  const std::vector<ClassBox> pair{{"cup", {0, 0, 9, 9}}, {"cup", {1, 0, 10, 9}}};
  EXPECT_EQ(vocTruePositives(pair, {{"cup", {0, 0, 9, 9}, 0.9}, {"cup", {0, 0, 9, 9}, 0.8}}), (std::vector<bool>{true, false}));
  // A NaN score ranks last.
  EXPECT_EQ(vocTruePositives({truth[0]}, {{"cup", {0, 0, 9, 9}, std::nan("")}, {"cup", {0, 0, 9, 9}, 0.1}}), (std::vector<bool>{false, true}));
}

TEST(DetectionAp, AreaUnderTheMonotonePrecisionEnvelope) {
  // Ranked TP, FP, TP of 3 positives: recall 1/3, 1/3, 2/3, precision 1, 1/2, 2/3. The envelope is
  // 1 up to recall 1/3 and 2/3 up to 2/3: AP = 1/3 + (1/3)(2/3) = 5/9.
  EXPECT_NEAR(vocAveragePrecision({{0.9, true}, {0.8, false}, {0.7, true}}, 3), 5.0 / 9.0, 1e-12);
  // Ranked FP, TP of 1 positive: precision 1/2 at recall 1.
  EXPECT_NEAR(vocAveragePrecision({{0.3, true}, {0.9, false}}, 1), 0.5, 1e-12);
  EXPECT_DOUBLE_EQ(vocAveragePrecision({{0.9, true}, {0.8, true}}, 2), 1.0);
  EXPECT_EQ(vocAveragePrecision({}, 2), 0.0);
  EXPECT_EQ(vocAveragePrecision({{0.9, true}}, 0), 0.0);
}

TEST(DetectionAp, ReportAveragesTheClassesWithGroundTruth) {
  VocDetectionAp ap;
  ap.addImage({{"cup", {0, 0, 9, 9}}}, {{"cup", {0, 0, 9, 9}, 0.9}, {"bottle", {30, 0, 39, 9}, 0.4}});
  ap.addImage({{"cup", {0, 0, 9, 9}}, {"jar", {20, 0, 29, 9}}}, {{"cup", {50, 0, 59, 9}, 0.8}});
  const nlohmann::json r = ap.report();
  // cup: ranked TP (0.9), FP (0.8) of 2 positives -> 1/2. jar: no detection -> 0. bottle: no positives -> null.
  EXPECT_NEAR(r["per_class"]["cup"]["ap"].get<double>(), 0.5, 1e-12);
  EXPECT_EQ(r["per_class"]["jar"]["ap"].get<double>(), 0.0);
  EXPECT_TRUE(r["per_class"]["bottle"]["ap"].is_null());
  EXPECT_EQ(r["per_class"]["cup"]["positives"].get<int>(), 2);
  EXPECT_NEAR(r["map"].get<double>(), 0.25, 1e-12);
}

}  // namespace
}  // namespace prolit::lit
