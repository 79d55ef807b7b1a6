#pragma once
// Scores of the stage-1 network against a frame's labels (estimator-spec 7.3): the confusion
// metrics (gAcc, mAcc, IoU, mIoU, wIoU), the BF score per class and its mean over images (as
// MATLAB's evaluateSemanticSegmentation: per image the mean over classes with a defined score,
// then the mean over images), the same confusion metrics with boundary merged into transparent,
// and the centre-point error: per labelled object the distance (px)
// between its true 2D centre and the mean-shift mode of the top-100 votes of the pixels the network
// labels transparent inside the object's true mask. With a class head, also the head's pixel
// accuracy: over the glass pixels of labelled objects, how often its most probable class is the
// object's.
// The mIoU has a 95 % interval (report's "miou_ci95") by the cluster bootstrap over the images'
// clusters (bootstrap.h: frames of one scenario sequence are resampled together).
// Thread safety: an accumulator is used by one thread.
#include <prolit/estimator/bootstrap.h>
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/net/model.h>

#include <nlohmann/json.hpp>

#include <array>
#include <optional>
#include <vector>

namespace prolit::lit {

class SegmentationScores {
 public:
  /// `classes`: the model's class-head list (ModelInfo::objectClasses), empty without a head.
  /// `cluster`: the image's sampling unit for the mIoU's interval (evaluationCluster of its frame's
  /// sequence); none: a cluster of its own.
  void add(const Segmentation& predicted, const LightFieldExample& truth, const std::vector<ObjectClass>& classes = {},
           std::optional<int64_t> cluster = std::nullopt);
  /// The 95 % interval of meanIou() over cluster resamples (both ends NaN without images).
  BootstrapInterval meanIouInterval(const BootstrapOptions& options = {}) const;
  size_t clusters() const { return clusterCount(imageCluster_); }
  const Confusion& confusion() const { return confusion_; }
  /// Background vs glass (transparent and boundary merged), the spec's extra 2-class reading.
  const Confusion& twoClassConfusion() const { return twoClass_; }
  double meanBf() const;                   ///< NaN without images
  double classBf(int c) const;             ///< NaN when no image defines it
  const std::vector<double>& centreErrors() const { return centreErrors_; }
  int64_t objects() const { return objects_; }
  int64_t objectsWithoutVotes() const { return objectsWithoutVotes_; }
  /// The class head's pixel accuracy (NaN without a head or labelled glass pixels).
  double objectClassAccuracy() const;
  int64_t images() const { return int64_t(imageBf_.size()); }
  /// gacc, macc, miou, wiou, iou/bf per class, mean_bf, centre error mean/median, counts.
  nlohmann::json report() const;
  /// A readable table of report().
  std::string table() const;

 private:
  Confusion confusion_{kSegClasses}, twoClass_{2};
  std::vector<double> imageBf_;
  std::vector<std::array<uint64_t, kSegClasses * kSegClasses>> imageConfusion_;  ///< n(truth, predicted) per image
  std::vector<int64_t> imageCluster_;
  std::array<std::vector<double>, kSegClasses> classBf_;
  std::vector<double> centreErrors_;
  int64_t objects_ = 0, objectsWithoutVotes_ = 0;
  int64_t classPixels_ = 0, classCorrect_ = 0;
};

}  // namespace prolit::lit
