#pragma once
// Stage 1 by the network for stage 2 (`--stage1 MODEL_DIR`): segment the light field, find the
// detections (detection.h: components split by the centre votes), name each with the network's
// class head (the mean of its per-pixel class probabilities over the mask) or with the mask
// classifier, and hand them to estimateFrame as Detections (instanceId 0: they are matched to the
// ground truth by mask IoU in scoreFrame). Thread safety: one thread per NetworkStage1.
#include <prolit/estimator/detection.h>
#include <prolit/estimator/net/mask_classifier.h>
#include <prolit/estimator/net/seg_eval.h>
#include <prolit/estimator/pipeline.h>

namespace prolit::lit {

/// What names a detection's object: "head" (the network's class head), "classifier" (the mask
/// classifier of classifier.json); "auto" when loading: the head if the model has one.
enum class ClassSource { Head, Classifier };
std::string classSourceName(ClassSource s);
/// "auto", "head" or "classifier" for a model whose sidecar has (or lacks) a class head; throws
/// prolit::Error naming `where` for another name or "head" with a model without one.
ClassSource parseClassSource(const std::string& name, bool modelHasHead, const std::string& where);

struct NetworkStage1 {
  LoadedModel model;
  ClassSource classSource = ClassSource::Classifier;
  MaskClassifier classifier;  ///< loaded only for ClassSource::Classifier
  torch::Device device = torch::kCPU;
  DetectionOptions detection;
  TestTimeAugmentation tta = TestTimeAugmentation::Off;  ///< of the segmentation (model.h)
  TtaVotes ttaVotes = TtaVotes::Mean;                    ///< with tta: what the variants' mean replaces (model.h)
  /// A mask is dropped when the classifier's probability of "reject" exceeds rejectAbove (1: never;
  /// the class head has no reject class).
  /// Otherwise stage 2 fits the models of the fitClasses most probable object classes (those of
  /// probability at least minFitProbability after the first) and keeps the one whose pose scores
  /// best (Detection::alternatives).
  double rejectAbove = 1.0;
  int fitClasses = 2;
  double minFitProbability = 0.05;
};

/// Loads MODEL_DIR's network and (for ClassSource::Classifier) its classifier; errors name the
/// missing or bad file. `classes`: "auto", "head" or "classifier" (parseClassSource).
NetworkStage1 loadNetworkStage1(const fs::path& modelDir, const std::string& classes = "auto", const torch::Device& device = torch::kCPU);

/// The class head's reading of one mask: per class k of the head, the mean over the mask's pixels
/// of the per-pixel probability (so the vector sums to 1). Throws prolit::Error when `seg` has no
/// class head or the mask is empty or of another size.
std::vector<double> maskClassProbabilities(const Segmentation& seg, const Mask& mask);

/// Detections of one frame, className the most probable class and alternatives the runners-up to fit.
/// Rejected masks are dropped; a most probable class without an object model is an error (a
/// runner-up without one is not fitted).
/// With `scores`, the frame's segmentation is also scored against its labels (which it must have),
/// so that `prolit eval` reports the stage-1 metrics of the very segmentation stage 2 used.
std::vector<Detection> networkDetections(NetworkStage1& stage1, const io::FrameRecord& frame, const ModelSet& models,
                                         SegmentationScores* scores = nullptr);

}  // namespace prolit::lit
