#pragma once
// Confidence intervals of the evaluation's figures by the cluster bootstrap (docs/estimator.md,
// "How sure a figure is").
//
// The instances of a test set are not independent draws: the 8 frames of a scenario sequence show
// the same objects under the same lights in the same environment along one camera path, so 48
// frames are only 6 draws of a scene. Resampling instances would give intervals several times too
// narrow. The cluster (block) bootstrap resamples whole clusters with replacement and recomputes
// the figure on each resample (Davison & Hinkley 1997, Bootstrap Methods and their Application,
// section 3.8); the interval is the percentile interval of those figures (Efron & Tibshirani 1993,
// section 13.3), its end points the type-7 quantiles (linear interpolation between order
// statistics, as numpy.percentile and R's quantile default).
//
// Determinism: the resamples come from std::mt19937_64 (whose output the C++ standard fixes) seeded
// with the options' seed, cluster k drawn as engine() % clusters, so the same inputs give the same
// interval on every platform and thread count. Thread safety: pure functions.
#include <cstddef>
#include <cstdint>
#include <functional>
#include <vector>

namespace prolit::lit {

struct BootstrapOptions {
  int resamples = 2000;  ///< in [1, 1,000,000]
  uint64_t seed = 1;
  double level = 0.95;   ///< the interval's coverage, in (0, 1)
};

/// A two-sided interval; both ends NaN when there was nothing to resample.
struct BootstrapInterval {
  double low = 0.0, high = 0.0;
};

/// The figure over a multiset of item indices (an index appears once per time its cluster was drawn).
using BootstrapStatistic = std::function<double(const std::vector<size_t>& items)>;

/// Number of distinct clusters in `clusterOfItem` (item i belongs to cluster clusterOfItem[i]).
size_t clusterCount(const std::vector<int64_t>& clusterOfItem);

/// The percentile interval of `statistic` over `options.resamples` cluster resamples: each resample
/// draws as many clusters as there are, with replacement, and passes the items of the drawn clusters
/// (in draw order; within a cluster in item order). Clusters are numbered in ascending order of
/// their id. With fewer than two clusters there is no spread to resample: the interval cannot be
/// computed and both ends are NaN (never a zero-width "95 % interval"; writers give null). Throws
/// prolit::Error for resamples or a level out of range.
BootstrapInterval clusterBootstrapInterval(const std::vector<int64_t>& clusterOfItem, const BootstrapStatistic& statistic,
                                           const BootstrapOptions& options = {});

/// The cluster of an evaluated instance: its scenario sequence, or, for a frame without one (a
/// scene render, a capture), a cluster of its own frame (negative ids, so the two never collide).
inline int64_t evaluationCluster(int64_t sequence, int64_t frame) { return sequence >= 0 ? sequence : -(frame + 1); }

/// The interval of the VOCap ADD-S AUC (metrics.h) of `errors` (metres; infinite: not detected).
BootstrapInterval aucInterval(const std::vector<double>& errors, const std::vector<int64_t>& clusterOfItem, const BootstrapOptions& options = {});

/// The paired interval of AUC(errorsNow) - AUC(errorsBefore) over the same instances (item i is the
/// same instance in both): each resample draws the same clusters for both, so what the two runs
/// share (which scenes were hard) cancels and the interval is that of the change alone. Throws
/// prolit::Error when the three vectors differ in length.
BootstrapInterval pairedAucDifferenceInterval(const std::vector<double>& errorsNow, const std::vector<double>& errorsBefore,
                                              const std::vector<int64_t>& clusterOfItem, const BootstrapOptions& options = {});

}  // namespace prolit::lit
