#pragma once
// LIT stage 2 on a frame, and its evaluation (docs/estimator.md):
//   detections (oracleDetections here: the frame's ground-truth centre-view labels, i.e. instance
//   masks, the boundary class, projected centres; or the network's, prolit::estimator_net's
//   networkDetections) -> depth likelihood at the centre votes (with the size prior of
//   estimator-spec 5.6) -> particle-filter pose per detection -> estimates.
// scoreFrame scores estimates against the frames' ground-truth poses with ADD-S, poseSummary gives
// VOCap AUC per class and pooled over all instances. Everything is deterministic for (inputs, options).
#include <prolit/estimator/bootstrap.h>
#include <prolit/estimator/depth_likelihood.h>
#include <prolit/estimator/detection_ap.h>
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/object_model.h>
#include <prolit/estimator/pose_filter.h>
#include <prolit/estimator/silhouette.h>
#include <prolit/io/frame_record.h>

#include <nlohmann/json.hpp>

#include <string>
#include <vector>

namespace prolit::lit {

/// An object class stage 2 may fit to a detection.
struct ClassCandidate {
  std::string className;
  int classId = 0;
};

struct Detection {
  std::string className;
  int classId = 0;
  /// Further classes to fit (a classifier's runners-up): stage 2 fits the model of className and of
  /// each of these and keeps the class whose pose scores best (analysis by synthesis). Empty: className only.
  std::vector<ClassCandidate> alternatives;
  Vec2d centre = Vec2d::Zero();  ///< centre-view pixel of the object's cuboid centre
  double confidence = 1.0;
  Mask mask, boundary;           ///< transparent + boundary pixels, and boundary pixels
  Box box;
  int instanceId = 0;            ///< ground-truth instance (oracle stage 1), 0 if unknown
  /// Pixels where something nearer may hide the object (empty: none known). The oracle marks every
  /// instance that borders the object's visible pixels at least max(1 cm, 2 %) nearer (depth label);
  /// for a detection without any (a network's: no depth order), estimateFrame takes the other
  /// detections' masks.
  Mask occluders;
};

struct EstimatorOptions {
  PoseFilterOptions filter;
  DlvOptions dlv;
  /// Multiply the DLV by the depth range the box size allows (spec 5.6, generalised: pipeline.cpp)
  /// and start boxOnlyFraction of the particles from that range alone.
  bool sizePrior = true;
  double boxOnlyFraction = 0.5;
  bool occlusionAware = true;    ///< leave the detection's occluders out of the silhouette score (Detection::occluders)
  double minAreaFraction = 0.001;  ///< detections smaller than this fraction of the image are dropped
  /// Most detections stage 2 fits per light field (keepStrongestDetections): a stage 1 that marks a
  /// busy wall as glass finds tens of components, and each costs a full particle filter.
  int maxDetections = 8;
  /// With alternatives, every class is fitted for this many iterations and only the best goes on
  /// (estimatePoseAmong).
  int raceIterations = 20;
};

/// Keeps the `maxDetections` detections with the largest mask pixels x confidence (ties: the
/// earlier), in their original order; throws prolit::Error for maxDetections < 1.
void keepStrongestDetections(std::vector<Detection>& detections, int maxDetections);

/// Detections from the frame's ground-truth centre-view labels (the upper bound of stage 1),
/// with occluders from the instance and depth labels.
std::vector<Detection> oracleDetections(const io::FrameRecord& frame, const ModelSet& models, const EstimatorOptions& options);

struct ObjectEstimate {
  Detection detection;  ///< as given, with className/classId the winning class and no alternatives
  std::string proposedClass;  ///< stage 1's own (most probable) class: the detection's className before the race
  PoseEstimate pose;
  double depthFromDlv = 0.0;  ///< most likely depth of the (prior-weighted) likelihood, metres
  double seconds = 0.0;
};

/// The particle-filter seed of detection i of frame `frameIndex`: independent streams per frame and
/// detection, the same for LIT and PMCL.
uint64_t detectionSeed(uint64_t seed, int64_t frameIndex, size_t detection);

/// Stage 2 for every detection of one frame (views read from the frame folder). The filter seed of
/// detection i is detectionSeed(options.filter.seed, frameIndex, i).
std::vector<ObjectEstimate> estimateFrame(const io::FrameRecord& frame, int64_t frameIndex, const std::vector<Detection>& detections,
                                          const ModelSet& models, const EstimatorOptions& options);

/// One ground-truth instance and what the estimator made of it.
struct InstanceResult {
  int64_t frame = 0;
  int64_t sequence = -1;  ///< the frame's scenario sequence (io::FrameRecord::sequence); -1: none
  std::string className;
  int instanceId = 0;
  double addS = kMissing, add = kMissing;  ///< metres; infinite when not detected
  double mssd = kMissing;                  ///< BOP MSSD (metres; metrics.h); infinite when not detected
  double mspd = kMissing;                  ///< BOP MSPD (centre-view pixels); infinite when not detected
  /// BOP VSD (vsd.h) at bop19's taus 0.05, 0.10 .. 0.50 of the diameter, delta 15 mm, against the
  /// centre view's depth label as the BOP export writes it; empty when not detected.
  std::vector<double> vsd;
  double diameter = 0.0;                   ///< the model's (metres): MSSD's thresholds scale with it
  int imageWidth = 0;                      ///< centre view (px): MSPD's thresholds scale with width / 640
  double seconds = 0.0;
  double score = 0.0;
  Mat4d truth = Mat4d::Identity();     ///< ground-truth camera-from-object (model origin)
  Mat4d estimate = Mat4d::Identity();  ///< the matched estimate's; meaningless when addS is infinite
};

/// Matches estimates to ground-truth instances (by instance id for the oracle; by mask IoU >= 0.1
/// with the same class, greedily, for detections without one) and scores them.
/// The ground truth is every labelled instance with at least `minAreaFraction` of the image visible
/// in the centre view; one without an estimate scores an infinite error.
std::vector<InstanceResult> scoreFrame(int64_t frameIndex, const io::FrameRecord& frame, const std::vector<ObjectEstimate>& estimates,
                                       const ModelSet& models, double minAreaFraction = 0.001);

/// Detection AP's ground truth (detection_ap.h): the instances scoreFrame scores, each boxed by its
/// pixels in the centre view's instance labels; a label image of another size, or one without a
/// pixel of an instance frame.json calls visible, is an error naming it.
std::vector<ClassBox> truthBoxes(const io::FrameRecord& frame, double minAreaFraction = 0.001);
/// Detection AP's detections: each estimate's class, detection box and stage-2 score.
std::vector<ClassBox> estimateBoxes(const std::vector<ObjectEstimate>& estimates);

/// Stage 1's class decision for one ground-truth instance (the instances scoreFrame scores): the
/// estimate whose mask overlaps the instance's centre-view pixels most, any class, if that mask IoU
/// is at least 0.5 (the instance was segmented as one object); empty classes otherwise.
struct ClassDecision {
  std::string truthClass;
  std::string proposedClass;  ///< that estimate's ObjectEstimate::proposedClass (the classifier's first choice)
  std::string finalClass;     ///< its className after the class race
  double maskIou = 0.0;       ///< the best mask IoU of any estimate, whether or not it reached 0.5
};
/// One per instance scoreFrame scores, in frame.json's order; the instance label image is read
/// and checked as in truthBoxes. Not a matching: two instances may name the same estimate (only
/// when its mask has IoU exactly 0.5 with each).
std::vector<ClassDecision> classDecisions(const io::FrameRecord& frame, const std::vector<ObjectEstimate>& estimates, double minAreaFraction = 0.001);
/// report.json's "detection"/"classes" block: how many instances were segmented as one object, how
/// often the proposed and the final class were right, and the confusion matrix of the final class
/// (rows the truth, columns the estimate, "none" for an instance not segmented).
nlohmann::json classDecisionSummary(const std::vector<ClassDecision>& decisions);

/// report.json's "pose" block: per class and "all" (pooled) AUC, ADD-S < 2 cm, mean time, counts,
/// and BOP19's average recalls ("bop": ar_vsd, ar_mssd, ar_mspd and ar, their mean; docs/estimator.md).
/// Each AUC has its 95 % interval ("adds_auc_ci95": [low, high], null without instances) by the
/// cluster bootstrap over sequences (bootstrap.h; evaluationCluster), and "uncertainty" says how it
/// was made (method, clusters, resamples, seed).
nlohmann::json poseSummary(const std::vector<InstanceResult>& results, const BootstrapOptions& bootstrap = {});

}  // namespace prolit::lit
