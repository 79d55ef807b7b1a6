#pragma once
// Detection average precision as PASCAL VOC computes it (the devkit's evaluation since VOC2010;
// py-faster-rcnn's voc_eval with use_07_metric=False), to report the detection stage's quality
// (estimator-spec 4.3: "detection AP (VOC, IoU 0.5)"):
//  - within an image, detections claim ground-truth boxes of their class in descending score (ties
//    in input order, this code's own rule: VOC's unstable sort leaves them unspecified; NaN last):
//    each takes the box it overlaps most; it is a true positive when that overlap
//    exceeds 0.5 and the box is not yet claimed, a false positive otherwise (VOC does not try the
//    next box);
//  - overlap = VOC's IoU of inclusive pixel boxes (widths and heights with the +1 of pixel indices);
//  - AP of a class = the area under its precision-recall curve over all images, with precision made
//    monotone from the right (voc_ap), recall = true positives / ground-truth boxes.
// Claims interact only within an image, so matching each image in score order gives the labels VOC
// gets by going through the whole class in score order. Units: centre-view pixels. Thread safety:
// pure functions; one thread per VocDetectionAp.
#include <prolit/estimator/silhouette.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

namespace prolit::lit {

struct ClassBox {
  std::string className;
  Box box;
  double score = 0.0;  ///< detections only
};

/// VOC's overlap: |a n b| / |a u b| of the two rectangles in pixels; 0 when they do not overlap.
double vocBoxIou(const Box& a, const Box& b);

/// Whether each detection (in input order) is a true positive against one image's ground truth.
std::vector<bool> vocTruePositives(const std::vector<ClassBox>& truth, const std::vector<ClassBox>& detections, double minOverlap = 0.5);

struct RankedDetection {
  double score = 0.0;
  bool truePositive = false;
};

/// voc_ap over one class's detections from every image; 0 without positives or detections.
double vocAveragePrecision(std::vector<RankedDetection> detections, int64_t positives);

/// Collects the images of an evaluation and reports AP per class and their mean (mAP over the
/// classes with ground truth).
class VocDetectionAp {
 public:
  void addImage(const std::vector<ClassBox>& truth, const std::vector<ClassBox>& detections);
  /// {"iou_threshold": 0.5, "map": mAP or null, "per_class": {class: {"ap", "positives", "detections"}}}
  nlohmann::json report() const;

 private:
  std::map<std::string, std::vector<RankedDetection>> detections_;
  std::map<std::string, int64_t> positives_;
};

}  // namespace prolit::lit
