#include <prolit/estimator/bootstrap.h>

#include <prolit/core/error.h>
#include <prolit/estimator/metrics.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <random>

namespace prolit::lit {
namespace {

// Type-7 quantile of sorted values (numpy.percentile's default): linear between order statistics.
double quantileSorted(const std::vector<double>& sorted, double p) {
  const double h = (double(sorted.size()) - 1.0) * p;
  const size_t lo = size_t(std::floor(h));
  const size_t hi = std::min(lo + 1, sorted.size() - 1);
  return sorted[lo] + (h - double(lo)) * (sorted[hi] - sorted[lo]);
}

}  // namespace

size_t clusterCount(const std::vector<int64_t>& clusterOfItem) {
  std::vector<int64_t> ids = clusterOfItem;
  std::sort(ids.begin(), ids.end());
  return size_t(std::unique(ids.begin(), ids.end()) - ids.begin());
}

BootstrapInterval clusterBootstrapInterval(const std::vector<int64_t>& clusterOfItem, const BootstrapStatistic& statistic,
                                           const BootstrapOptions& options) {
  if (options.resamples < 1 || options.resamples > 1000000) fail("bootstrap", "resamples {} is not in [1, 1000000]", options.resamples);
  if (!(options.level > 0.0 && options.level < 1.0)) fail("bootstrap", "level {} is not in (0, 1)", options.level);
  std::map<int64_t, std::vector<size_t>> members;  // ascending cluster id: the numbering the draws use
  for (size_t i = 0; i < clusterOfItem.size(); ++i) members[clusterOfItem[i]].push_back(i);
  if (members.size() < 2) return {std::numeric_limits<double>::quiet_NaN(), std::numeric_limits<double>::quiet_NaN()};
  std::vector<const std::vector<size_t>*> clusters;
  for (const auto& [id, items] : members) clusters.push_back(&items);
  std::mt19937_64 engine(options.seed);
  std::vector<double> figures;
  figures.reserve(size_t(options.resamples));
  std::vector<size_t> items;
  items.reserve(clusterOfItem.size() * 2);
  for (int r = 0; r < options.resamples; ++r) {
    items.clear();
    for (size_t k = 0; k < clusters.size(); ++k) {
      const std::vector<size_t>& drawn = *clusters[size_t(engine() % clusters.size())];
      items.insert(items.end(), drawn.begin(), drawn.end());
    }
    figures.push_back(statistic(items));
  }
  std::sort(figures.begin(), figures.end());
  const double tail = (1.0 - options.level) / 2.0;
  return {quantileSorted(figures, tail), quantileSorted(figures, 1.0 - tail)};
}

BootstrapInterval aucInterval(const std::vector<double>& errors, const std::vector<int64_t>& clusterOfItem, const BootstrapOptions& options) {
  if (errors.size() != clusterOfItem.size()) fail("bootstrap", "{} errors but {} cluster ids", errors.size(), clusterOfItem.size());
  std::vector<double> picked;
  return clusterBootstrapInterval(
      clusterOfItem,
      [&](const std::vector<size_t>& items) {
        picked.clear();
        for (size_t i : items) picked.push_back(errors[i]);
        return vocapAuc(picked);
      },
      options);
}

BootstrapInterval pairedAucDifferenceInterval(const std::vector<double>& errorsNow, const std::vector<double>& errorsBefore,
                                              const std::vector<int64_t>& clusterOfItem, const BootstrapOptions& options) {
  if (errorsNow.size() != clusterOfItem.size() || errorsBefore.size() != clusterOfItem.size())
    fail("bootstrap", "{} and {} errors but {} cluster ids", errorsNow.size(), errorsBefore.size(), clusterOfItem.size());
  std::vector<double> now, before;
  return clusterBootstrapInterval(
      clusterOfItem,
      [&](const std::vector<size_t>& items) {
        now.clear();
        before.clear();
        for (size_t i : items) {
          now.push_back(errorsNow[i]);
          before.push_back(errorsBefore[i]);
        }
        return vocapAuc(now) - vocapAuc(before);
      },
      options);
}

}  // namespace prolit::lit
