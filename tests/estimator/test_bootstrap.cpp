// The evaluation's confidence intervals (bootstrap.h) against independent truths: for the mean of
// independent items the bootstrap interval must approach the normal one, mean +- 1.96 sigma /
// sqrt(n); copies of one value in a cluster must count as one draw, not as many; a paired change
// that is the same on every instance must have an interval of zero width however spread the
// instances are; and the eval report's blocks must carry those intervals.
#include <prolit/core/error.h>
#include <prolit/estimator/bootstrap.h>
#include <prolit/estimator/eval_report.h>
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/pipeline.h>

#include <gtest/gtest.h>

#include <cmath>
#include <numeric>

namespace prolit::lit {
namespace {

// The mean of the picked items.
BootstrapStatistic meanOf(const std::vector<double>& values) {
  return [&values](const std::vector<size_t>& items) {
    double sum = 0.0;
    for (size_t i : items) sum += values[i];
    return items.empty() ? 0.0 : sum / double(items.size());
  };
}

// Values 0..9 repeating: mean 4.5, population variance (10^2 - 1) / 12 = 8.25.
std::vector<double> digits(size_t n) {
  std::vector<double> v(n);
  for (size_t i = 0; i < n; ++i) v[i] = double(i % 10);
  return v;
}

constexpr double kZ975 = 1.959963984540054;  // the normal distribution's 97.5 % quantile

TEST(Bootstrap, IndependentItemsGiveTheNormalIntervalOfTheMean) {
  const std::vector<double> v = digits(400);
  std::vector<int64_t> ownCluster(v.size());
  std::iota(ownCluster.begin(), ownCluster.end(), 0);
  const BootstrapInterval ci = clusterBootstrapInterval(ownCluster, meanOf(v), {4000, 7, 0.95});
  const double halfWidth = kZ975 * std::sqrt(8.25 / 400.0);  // 0.2815
  EXPECT_NEAR((ci.high - ci.low) / 2.0, halfWidth, 0.1 * halfWidth);
  EXPECT_NEAR((ci.high + ci.low) / 2.0, 4.5, 0.05);
}

TEST(Bootstrap, CopiesInOneClusterCountAsOneDraw) {
  // 50 clusters of 8 identical values: 400 items, but only 50 independent draws, so the interval is
  // that of 50 values (half width 1.96 * sqrt(8.25 / 50) = 0.796), sqrt(8) times the 400-item one.
  std::vector<double> v;
  std::vector<int64_t> cluster;
  for (int c = 0; c < 50; ++c)
    for (int k = 0; k < 8; ++k) {
      v.push_back(double(c % 10));
      cluster.push_back(1000 + 3 * c);  // any ids
    }
  EXPECT_EQ(clusterCount(cluster), 50u);
  const BootstrapInterval ci = clusterBootstrapInterval(cluster, meanOf(v), {4000, 7, 0.95});
  const double halfWidth = kZ975 * std::sqrt(8.25 / 50.0);
  EXPECT_NEAR((ci.high - ci.low) / 2.0, halfWidth, 0.12 * halfWidth);

  std::vector<int64_t> ownCluster(v.size());
  std::iota(ownCluster.begin(), ownCluster.end(), 0);
  const BootstrapInterval naive = clusterBootstrapInterval(ownCluster, meanOf(v), {4000, 7, 0.95});
  EXPECT_NEAR((ci.high - ci.low) / (naive.high - naive.low), std::sqrt(8.0), 0.15 * std::sqrt(8.0));
}

TEST(Bootstrap, APairedChangeThatIsTheSameEverywhereHasNoWidth) {
  // Errors spread over the whole 0..10 cm range, each instance improved by exactly 1 cm. Either
  // run's AUC alone is uncertain; their difference, resampled together, is not. (The step curve's
  // area shifts by (n_in_range - 1) / n * 0.01 / 0.1 on every resample, so one value when every
  // resample has the same share in range: here every error stays in range.)
  std::vector<double> before, now;
  std::vector<int64_t> cluster;
  for (int i = 0; i < 60; ++i) {
    before.push_back(0.015 + 0.0014 * i + 1e-6 * (i * 7 % 13));  // distinct, in (0.01, 0.1)
    now.push_back(before.back() - 0.01);
    cluster.push_back(i / 6);
  }
  const BootstrapInterval each = aucInterval(before, cluster);
  EXPECT_GT(each.high - each.low, 0.1);
  const BootstrapInterval same = pairedAucDifferenceInterval(before, before, cluster);
  EXPECT_EQ(same.low, 0.0);
  EXPECT_EQ(same.high, 0.0);
  const BootstrapInterval change = pairedAucDifferenceInterval(now, before, cluster);
  EXPECT_NEAR(change.low, 0.1 * 59.0 / 60.0, 1e-9);
  EXPECT_NEAR(change.high, 0.1 * 59.0 / 60.0, 1e-9);
  EXPECT_NEAR(vocapAuc(now) - vocapAuc(before), 0.1 * 59.0 / 60.0, 1e-12);
}

TEST(Bootstrap, IsDeterministicAndOneClusterHasNoSpread) {
  const std::vector<double> v = digits(40);
  std::vector<int64_t> cluster(v.size());
  for (size_t i = 0; i < v.size(); ++i) cluster[i] = int64_t(i / 4);
  const BootstrapInterval a = clusterBootstrapInterval(cluster, meanOf(v), {500, 3, 0.9});
  const BootstrapInterval b = clusterBootstrapInterval(cluster, meanOf(v), {500, 3, 0.9});
  EXPECT_EQ(a.low, b.low);
  EXPECT_EQ(a.high, b.high);
  EXPECT_LT(a.low, 4.5);
  EXPECT_GT(a.high, 4.5);
  // One cluster has no spread to resample: the interval cannot be computed (NaN, not [4.5, 4.5]).
  const BootstrapInterval one = clusterBootstrapInterval(std::vector<int64_t>(v.size(), 5), meanOf(v));
  EXPECT_TRUE(std::isnan(one.low) && std::isnan(one.high));
  const BootstrapInterval none = clusterBootstrapInterval({}, meanOf(v));
  EXPECT_TRUE(std::isnan(none.low) && std::isnan(none.high));
}

TEST(Bootstrap, RefusesOptionsOutOfRangeAndMismatchedInputs) {
  const std::vector<double> v = digits(4);
  const std::vector<int64_t> cluster{0, 1, 2, 3};
  EXPECT_THROW(clusterBootstrapInterval(cluster, meanOf(v), {0, 1, 0.95}), Error);
  EXPECT_THROW(clusterBootstrapInterval(cluster, meanOf(v), {2000000, 1, 0.95}), Error);
  EXPECT_THROW(clusterBootstrapInterval(cluster, meanOf(v), {100, 1, 1.0}), Error);
  EXPECT_THROW(clusterBootstrapInterval(cluster, meanOf(v), {100, 1, std::nan("")}), Error);
  EXPECT_THROW(aucInterval({0.01, 0.02}, cluster), Error);
  EXPECT_THROW(pairedAucDifferenceInterval({0.01, 0.02, 0.03, 0.04}, {0.01}, cluster), Error);
}

TEST(Bootstrap, AFrameWithoutASequenceIsItsOwnCluster) {
  EXPECT_EQ(evaluationCluster(3, 25), 3);
  EXPECT_EQ(evaluationCluster(-1, 0), -1);
  EXPECT_NE(evaluationCluster(-1, 2), evaluationCluster(-1, 3));
  EXPECT_LT(evaluationCluster(-1, 0), 0);  // never one of the sequences 0, 1, ...
}

InstanceResult instance(int64_t frame, int64_t sequence, int id, const std::string& cls, double adds) {
  InstanceResult r;
  r.frame = frame;
  r.sequence = sequence;
  r.instanceId = id;
  r.className = cls;
  r.addS = adds;
  r.truth(0, 3) = 0.01 * double(frame);
  r.truth(2, 3) = 0.5;
  return r;
}

TEST(Bootstrap, PoseSummaryBracketsEachAucAndCountsSequences) {
  std::vector<InstanceResult> results;
  for (int f = 0; f < 24; ++f) {
    results.push_back(instance(f, f / 8, 1, "bottle", 0.002 * f));
    results.push_back(instance(f, f / 8, 2, "glass_jar", f % 5 == 0 ? kMissing : 0.03));
  }
  const nlohmann::json pose = poseSummary(results);
  EXPECT_EQ(pose["uncertainty"]["clusters"], 3);
  EXPECT_EQ(pose["uncertainty"]["cluster"], "sequence");
  for (const nlohmann::json* s : {&pose["all"], &pose["per_class"]["bottle"], &pose["per_class"]["glass_jar"]}) {
    ASSERT_TRUE((*s)["adds_auc_ci95"].is_array());
    EXPECT_LE((*s)["adds_auc_ci95"][0].get<double>(), (*s)["adds_auc"].get<double>() + 1e-12);
    EXPECT_GE((*s)["adds_auc_ci95"][1].get<double>(), (*s)["adds_auc"].get<double>() - 1e-12);
  }
  EXPECT_TRUE(poseSummary({})["all"]["adds_auc_ci95"].is_null());
}

nlohmann::json reportOf(const std::vector<InstanceResult>& results) {
  nlohmann::json instances = nlohmann::json::array();
  for (const InstanceResult& r : results)
    instances.push_back({{"frame", r.frame}, {"class", r.className}, {"instance_id", r.instanceId},
                         {"adds_m", std::isfinite(r.addS) ? nlohmann::json(r.addS) : nlohmann::json(nullptr)},
                         {"truth_t_m", {r.truth(0, 3), r.truth(1, 3), r.truth(2, 3)}}});
  return {{"instances", instances}};
}

TEST(Bootstrap, ThePairedComparisonNeedsTheSameInstances) {
  std::vector<InstanceResult> before, now;
  for (int f = 0; f < 16; ++f) {
    before.push_back(instance(f, f / 4, 1, "bottle", f == 3 ? kMissing : 0.02 + 0.002 * f));
    now.push_back(before.back());
    now.back().addS = 0.01 + 0.002 * f;  // every instance better, the missing one found
  }
  const nlohmann::json paired = pairedAucComparison(reportOf(before), now);
  ASSERT_TRUE(paired.contains("adds_auc_difference")) << paired.dump();
  std::vector<double> a, b;
  for (size_t i = 0; i < now.size(); ++i) {
    a.push_back(now[i].addS);
    b.push_back(before[i].addS);
  }
  EXPECT_DOUBLE_EQ(paired["adds_auc_difference"].get<double>(), vocapAuc(a) - vocapAuc(b));
  EXPECT_GT(paired["ci95"][0].get<double>(), 0.0);  // better on every instance: the whole interval above 0
  EXPECT_EQ(paired["clusters"], 4);
  EXPECT_EQ(paired["instances"], 16);

  std::vector<InstanceResult> fewer(now.begin(), now.end() - 1);
  EXPECT_TRUE(pairedAucComparison(reportOf(before), fewer).contains("why_not"));
  std::vector<InstanceResult> moved = now;
  moved[5].truth(0, 3) += 0.001;  // another test set with the same frame numbers and ids
  EXPECT_TRUE(pairedAucComparison(reportOf(before), moved).contains("why_not"));
  std::vector<InstanceResult> renamed = now;
  renamed[2].className = "wine_cup";
  EXPECT_TRUE(pairedAucComparison(reportOf(before), renamed).contains("why_not"));
  nlohmann::json old = reportOf(before);
  for (nlohmann::json& i : old["instances"]) i.erase("truth_t_m");  // a report of an older prolit: paired by frame, id and class
  EXPECT_TRUE(pairedAucComparison(old, now).contains("adds_auc_difference"));
  old["instances"][0]["adds_m"] = "0.1";
  EXPECT_TRUE(pairedAucComparison(old, now).contains("why_not"));
  EXPECT_TRUE(pairedAucComparison(nlohmann::json::object(), now).contains("why_not"));
}

}  // namespace
}  // namespace prolit::lit
