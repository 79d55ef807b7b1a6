#include <prolit/scenes/mesh_measure.h>

#include <algorithm>
#include <vector>

namespace prolit {

double pointSetDiameter(std::span<const Vec3f> points) {
  if (points.size() < 2) return 0.0;
  Vec3d centroid = Vec3d::Zero();
  for (const Vec3f& p : points) centroid += p.cast<double>();
  centroid /= double(points.size());
  struct Ranked {
    double r;
    Vec3f p;
  };
  std::vector<Ranked> ranked;
  ranked.reserve(points.size());
  for (const Vec3f& p : points) ranked.push_back({(p.cast<double>() - centroid).norm(), p});
  std::sort(ranked.begin(), ranked.end(), [](const Ranked& a, const Ranked& b) { return a.r > b.r; });
  // Float evaluation of a distance can exceed the exact r_i + r_j by a few ulps of the coordinates:
  // prune only pairs that fall short by more than that.
  const double slack = 1e-6 * (ranked.front().r + 1.0);
  double best = 0.0;
  for (size_t i = 0; i < ranked.size(); ++i) {
    if (2.0 * ranked[i].r + slack < best) break;
    for (size_t j = i + 1; j < ranked.size(); ++j) {
      if (ranked[i].r + ranked[j].r + slack < best) break;
      best = std::max(best, double((ranked[i].p - ranked[j].p).norm()));
    }
  }
  return best;
}

}  // namespace prolit
