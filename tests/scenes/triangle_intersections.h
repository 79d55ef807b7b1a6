#pragma once
// Brute-force check that no two triangles of a mesh cross each other (an independent test of
// self-intersection, used for the built-in glass models and their liquids): every edge of one
// triangle is tested against the other triangle (Moller-Trumbore, strictly inside both), pairs that
// share a vertex are skipped, and a uniform grid is the broad phase.
#include <prolit/scenes/scene_desc.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <map>
#include <set>
#include <tuple>
#include <vector>

namespace prolit::testing {

// Segment p->q crosses triangle (a, b, c) strictly inside (relative tolerance eps).
inline bool segmentCrossesTriangle(const Vec3d& p, const Vec3d& q, const Vec3d& a, const Vec3d& b, const Vec3d& c, double eps = 1e-6) {
  const Vec3d d = q - p, e1 = b - a, e2 = c - a;
  const Vec3d h = d.cross(e2);
  const double det = e1.dot(h);
  if (std::abs(det) < 1e-18) return false;  // parallel (coplanar neighbours)
  const Vec3d s = p - a;
  const double u = s.dot(h) / det;
  if (u <= eps || u >= 1 - eps) return false;
  const Vec3d qv = s.cross(e1);
  const double v = d.dot(qv) / det;
  if (v <= eps || u + v >= 1 - eps) return false;
  const double t = e2.dot(qv) / det;
  return t > eps && t < 1 - eps;
}

/// Number of crossing triangle pairs.
inline int intersectingTrianglePairs(const MeshData& mesh) {
  const size_t n = mesh.triangleCount();
  std::vector<std::array<Vec3d, 3>> tri(n);
  Vec3d lo = Vec3d::Constant(1e30), hi = -lo;
  for (size_t t = 0; t < n; ++t)
    for (int k = 0; k < 3; ++k) {
      tri[t][k] = mesh.positions[mesh.indices[3 * t + k]].cast<double>();
      lo = lo.cwiseMin(tri[t][k]);
      hi = hi.cwiseMax(tri[t][k]);
    }
  const double cell = std::max(1e-4, (hi - lo).maxCoeff() / 64);
  std::map<std::tuple<int, int, int>, std::vector<size_t>> grid;
  for (size_t t = 0; t < n; ++t) {
    Vec3d a = tri[t][0].cwiseMin(tri[t][1]).cwiseMin(tri[t][2]), b = tri[t][0].cwiseMax(tri[t][1]).cwiseMax(tri[t][2]);
    for (int x = int((a.x() - lo.x()) / cell); x <= int((b.x() - lo.x()) / cell); ++x)
      for (int y = int((a.y() - lo.y()) / cell); y <= int((b.y() - lo.y()) / cell); ++y)
        for (int z = int((a.z() - lo.z()) / cell); z <= int((b.z() - lo.z()) / cell); ++z) grid[{x, y, z}].push_back(t);
  }
  std::set<std::pair<size_t, size_t>> found;
  for (const auto& [key, ts] : grid)
    for (size_t i = 0; i < ts.size(); ++i)
      for (size_t j = i + 1; j < ts.size(); ++j) {
        const size_t a = std::min(ts[i], ts[j]), b = std::max(ts[i], ts[j]);
        if (found.count({a, b})) continue;
        // Neighbours (a shared vertex position) are skipped: nearly coplanar, they make the edge
        // test ill-conditioned, and a fold of the shell always crosses non-neighbouring triangles too.
        bool neighbours = false;
        for (int p = 0; p < 3; ++p)
          for (int q = 0; q < 3; ++q) neighbours |= (tri[a][p] - tri[b][q]).squaredNorm() < 1e-18;
        if (neighbours) continue;
        bool cross = false;
        for (int k = 0; k < 3 && !cross; ++k) {
          cross = segmentCrossesTriangle(tri[a][k], tri[a][(k + 1) % 3], tri[b][0], tri[b][1], tri[b][2]) ||
                  segmentCrossesTriangle(tri[b][k], tri[b][(k + 1) % 3], tri[a][0], tri[a][1], tri[a][2]);
        }
        if (cross) found.insert({a, b});
      }
  return int(found.size());
}

}  // namespace prolit::testing
