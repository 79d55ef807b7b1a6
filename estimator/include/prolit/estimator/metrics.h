#pragma once
// Pose and segmentation metrics of the LIT evaluation (docs/estimator.md; estimator-spec section 7).
//  - ADD and ADD-S (PoseCNN; YCB-Video toolbox): mean distance between the model points in the
//    ground-truth pose and (ADD) the same points / (ADD-S) the nearest points in the estimated pose.
//  - AUC of the accuracy-threshold curve up to 0.1 m exactly as the YCB-Video toolbox's VOCap:
//    errors above the limit count as failures, the integral is exact over the empirical step curve.
//  - Segmentation confusion metrics (Csurka et al. 2013): gAcc, mAcc, IoU per class, mIoU, wIoU,
//    and the BF (boundary F1) score of one class in one image.
// Units: metres. Poses are camera-from-object (4x4 rigid). Thread safety: pure functions.
#include <prolit/core/math.h>

#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace prolit::lit {

/// ADD: (1/m) sum_x |T_gt x - T_est x|.
double addError(const std::vector<Vec3d>& points, const Mat4d& cameraFromObjectGt, const Mat4d& cameraFromObjectEst);
/// ADD-S: (1/m) sum_x1 min_x2 |T_gt x1 - T_est x2| (nearest neighbour by a k-d tree, nanoflann).
double addSError(const std::vector<Vec3d>& points, const Mat4d& cameraFromObjectGt, const Mat4d& cameraFromObjectEst);

/// BOP's symmetry-aware errors (Hodan et al., BOP Challenge 2019; bop_toolkit pose_error.mssd/mspd).
/// The symmetry transformations S (object frame, metres) are bop_toolkit's
/// misc.get_symmetry_transformations with its evaluation step max_sym_disc_step = 0.01: the
/// identity alone, or for a continuous symmetry about +y through the origin the rotations by
/// i * 2 pi / ceil(pi / step), i = 0 .. ceil(pi / step) - 1 (315 in all, the identity among them).
/// Throws prolit::Error for a step that is not positive and finite.
std::vector<Mat4d> bopSymmetries(bool continuousAboutY, double maxSymDiscStep = 0.01);
/// MSSD: min over S of max over the points of |T_est x - T_gt S x| (metres).
double mssdError(const std::vector<Vec3d>& points, const Mat4d& cameraFromObjectGt, const Mat4d& cameraFromObjectEst,
                 const std::vector<Mat4d>& symmetries);
/// MSPD: min over S of max over the points of |pi(T_est x) - pi(T_gt S x)| (pixels), pi the
/// pinhole projection by K (OpenCV).
double mspdError(const std::vector<Vec3d>& points, const Mat3d& K, const Mat4d& cameraFromObjectGt, const Mat4d& cameraFromObjectEst,
                 const std::vector<Mat4d>& symmetries);
/// BOP19's average recall of one error over its thresholds: the mean over `thresholds` of the
/// fraction of instances with error < threshold (missing estimates: infinity, never correct).
/// bop_toolkit's thresholds: MSSD 0.05, 0.10 .. 0.50 times the object diameter; MSPD 5, 10 .. 50 px
/// times image width / 640 (eval_bop19_pose.py, eval_calc_scores.py).
double averageRecall(const std::vector<double>& errors, const std::vector<double>& thresholds);

/// Missing estimate: an infinite error (a failure at every threshold).
inline constexpr double kMissing = std::numeric_limits<double>::infinity();

/// VOCap AUC over `errors` (one per ground-truth instance) with the curve up to `maxThreshold`,
/// normalised to [0, 1]; 0 when there are no instances.
double vocapAuc(const std::vector<double>& errors, double maxThreshold = 0.1);
/// Fraction of instances with error < threshold.
double accuracyBelow(const std::vector<double>& errors, double threshold);

/// Confusion matrix n(i, j): pixels of ground-truth class i predicted as class j.
class Confusion {
 public:
  explicit Confusion(int classes) : k_(classes), n_(size_t(classes) * classes, 0) {}
  void add(int truth, int predicted, uint64_t count = 1) { n_[size_t(truth) * k_ + predicted] += count; }
  uint64_t at(int truth, int predicted) const { return n_[size_t(truth) * k_ + predicted]; }
  int classes() const { return k_; }
  uint64_t truthTotal(int c) const;  ///< pixels of ground-truth class c
  double globalAccuracy() const;
  /// Mean over classes present in the ground truth.
  double meanAccuracy() const;
  double iou(int c) const;  ///< NaN when the class is absent from truth and prediction
  double meanIou() const;   ///< mean over classes with a defined IoU
  double weightedIou() const;

 private:
  int k_;
  std::vector<uint64_t> n_;
};

/// Contour pixels of a binary mask [y][x] (non-zero = inside): mask AND NOT erode3x3(mask), as
/// estimator-spec 7.3 defines them (inside pixels with any of the 8 neighbours outside). Pixels
/// beyond the image border count as inside (binary erosion's padding in MATLAB), so the border
/// itself is not a contour.
std::vector<uint8_t> contourOf(const std::vector<uint8_t>& mask, int width, int height);

/// BF score of one class in one image (Csurka et al. 2013, as MATLAB's bfscore): precision = the
/// fraction of predicted contour pixels within `theta` px (Euclidean, between pixel centres) of a
/// ground-truth contour pixel, recall the converse, BF = 2PR / (P + R). NaN when neither mask has
/// a contour (the class is absent from both); 0 when only one has.
double bfScore(const std::vector<uint8_t>& truthMask, const std::vector<uint8_t>& predictedMask, int width, int height, double theta);

/// The BF distance threshold of spec 7.3: 0.75 % of the image diagonal.
inline double bfThreshold(int width, int height) { return 0.0075 * std::hypot(double(width), double(height)); }

}  // namespace prolit::lit
