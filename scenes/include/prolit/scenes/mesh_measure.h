#pragma once
// Measures of a mesh's vertex set, written once for everyone who needs them (frame labels,
// exports, the sampler's framing, the estimator's models). Units are the mesh's (metres inside
// prolit). Thread safety: pure functions.
#include <prolit/core/math.h>

#include <Eigen/Geometry>

#include <span>

namespace prolit {

/// Axis-aligned bounding box of the points (empty box when there are none).
inline Eigen::AlignedBox3f pointBounds(std::span<const Vec3f> points) {
  Eigen::AlignedBox3f box;
  for (const Vec3f& p : points) box.extend(p);
  return box;
}

/// The largest distance between two of the points (0 for fewer than two), exact: the brute-force
/// maximum over all pairs, computed with pairs pruned by the triangle inequality about the
/// centroid (points sorted by their distance r to it; a pair with r_i + r_j below the best found
/// cannot beat it), so large meshes cost far less than n^2 / 2 distances. Each distance is
/// evaluated in float, as (a - b).norm(), so the result equals the brute force's bit for bit.
double pointSetDiameter(std::span<const Vec3f> points);

}  // namespace prolit
