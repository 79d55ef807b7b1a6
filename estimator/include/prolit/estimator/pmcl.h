#pragma once
// The PMCL baseline of the paper's Table II (Zhou et al. 2018; estimator-spec section 8), hosted so
// the comparison can be rerun: given the ground-truth label of each object and a 40 x 40 x 40 cm
// search volume centred on its true cuboid centre, particles start uniformly in that volume with
// uniform rotations, and the same particle filter as LIT's (pose_filter.h) scores a pose by the
// depth likelihood volume alone: the mean, over the model's camera-facing surface points, of the
// volume's peak-normalised likelihood at the point's pixel and depth. The volume covers the
// search volume's image region with planes every 5 mm over its depth (81 planes, both ends).
// Spec 8 marks the score and the start as inferred (PMCL's own code was not available).
// Thread safety: pure; the filter's tasks share only read-only data.
#include <prolit/estimator/pipeline.h>

#include <vector>

namespace prolit::lit {

struct PmclOptions {
  double searchSize = 0.4;   ///< edge of the search cube, metres
  double depthStep = 0.005;  ///< spacing of the volume's depth planes, metres
  /// PMCL's own filter defaults, which `prolit eval/estimate --method pmcl` uses unless --particles
  /// or --stop-score are given: the spec's 400 and 0.7 (LIT's stop at 0.9 is for its silhouette
  /// score, pose_filter.h; the PMCL figures in docs/estimator.md were measured with these). The
  /// rest of the filter is LIT's, the flip move (pose_filter.h) included.
  int particles = 400;
  double stopScore = 0.7;
  /// Refuses sizes and steps out of range (metres): search in [0.01, 5], step in [0.001, search / 2].
  void check() const;
  /// The volume's softmin contrast-normalised per pixel (DlvOptions::adaptiveSigma): with the
  /// fixed sigma a 1 mm baseline leaves every depth within a few centimetres near the peak.
  bool adaptiveSigma = true;
};

/// The model's surface as about `targetPoints` points with outward normals and area weights
/// (object frame), from its surface mesh (ObjectModel::surfaceVertices): each triangle split into
/// m x m equal sub-triangles, m from its longest edge, each sub-triangle's centroid weighted by
/// its area, so means over the points are area means. Normals oriented by the closed mesh's signed
/// volume; `twoSided` for open meshes, whose either side may face the camera.
struct SurfacePoints {
  std::vector<Vec3d> point, normal;
  std::vector<double> weight;  ///< square metres
  bool twoSided = false;
};
SurfacePoints surfacePoints(const ObjectModel& model, int targetPoints = 2000);

/// The score of a pose against a volume: the area-weighted mean of vol.at over the points facing
/// the camera (0 when none does).
double pmclScore(const SurfacePoints& surface, const DepthLikelihoodVolume& vol, const Mat3d& K, const Mat4d& cameraFromObject);

/// PMCL for every detection of one frame. Each detection must name its ground-truth instance
/// (oracleDetections), whose true position centres the search cube. Seeds as estimateFrame.
std::vector<ObjectEstimate> estimateFramePmcl(const io::FrameRecord& frame, int64_t frameIndex, const std::vector<Detection>& detections,
                                              const ModelSet& models, const EstimatorOptions& options, const PmclOptions& pmcl = {});

}  // namespace prolit::lit
