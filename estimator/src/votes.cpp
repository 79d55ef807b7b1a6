#include <prolit/estimator/votes.h>

#include <algorithm>
#include <cmath>

namespace prolit::lit {

std::vector<CentreVote> strongestVotes(std::vector<CentreVote> votes, size_t topN) {
  std::stable_sort(votes.begin(), votes.end(), [](const CentreVote& a, const CentreVote& b) { return a.confidence > b.confidence; });
  if (votes.size() > topN) votes.resize(topN);
  return votes;
}

Vec2d meanShiftFrom(const std::vector<CentreVote>& votes, Vec2d x, double bandwidthPx) {
  const double inv2s2 = 1.0 / (2.0 * bandwidthPx * bandwidthPx);
  for (int it = 0; it < 100; ++it) {
    Vec2d sum = Vec2d::Zero();
    double weight = 0.0;
    for (const CentreVote& v : votes) {
      const double w = v.confidence * std::exp(-(v.centre - x).squaredNorm() * inv2s2);
      sum += w * v.centre;
      weight += w;
    }
    if (!(weight > 0)) break;
    const Vec2d next = sum / weight;
    const double step = (next - x).norm();
    x = next;
    if (step < 1e-3) break;
  }
  return x;
}

std::optional<Vec2d> meanShiftMode(const std::vector<CentreVote>& votes, double bandwidthPx) {
  if (votes.empty()) return std::nullopt;
  const auto strongest = std::max_element(votes.begin(), votes.end(),
                                          [](const CentreVote& a, const CentreVote& b) { return a.confidence < b.confidence; });
  if (!(strongest->confidence > 0)) return std::nullopt;
  return meanShiftFrom(votes, strongest->centre, bandwidthPx);
}

}  // namespace prolit::lit
