#pragma once
// Training of the stage-1 network on prolit datasets (`prolit train`, docs/estimator.md):
// Adam with cosine learning-rate decay, the losses of estimator-spec 3.3, light-field-consistent
// augmentation (training_data.h), a validation pass each epoch, and a model folder that is
// checkpointed atomically at every epoch end so that --resume continues exactly where it stopped.
//
// Reproducibility: the split, the sample order and every augmentation draw come from the seed
// (keyed by epoch and sample), the network starts from torch::manual_seed(seed), and an epoch
// resumed from its checkpoint continues bit for bit like the uninterrupted run. Bit-identical
// weights need the same thread count and the same libtorch build (torch's CPU reductions split
// work by thread).
// Thread safety: one training run per process (torch's global thread settings).
#include <prolit/estimator/net/lit_network.h>
#include <prolit/estimator/net/training_data.h>
#include <prolit/estimator/net/training_plot.h>

#include <filesystem>
#include <functional>
#include <optional>
#include <string>
#include <vector>

namespace prolit::lit {

namespace fs = std::filesystem;

/// Loss weights and confidence sharpness (spec 3.3: alpha 1, beta 8, gamma 2, tau 1).
struct LossWeights {
  double seg = 1.0, pos = 8.0, conf = 2.0, tau = 1.0;
  double objectClass = 1.0;  ///< the class head's cross-entropy (prolit's addition, docs/estimator.md)
  std::array<float, kSegClasses> classes{1, 1, 1};
};

struct LossTerms {
  torch::Tensor total, seg, pos, conf, objectClass;
};

/// L = seg * CE(weights = classes) + pos * mean_M |h - h*| + conf * mean_M |b - exp(-tau |h - h*|)|
///     + objectClass * CE(class logits, class targets)
/// with the confidence target detached; M is targets.mask (both terms are 0 when M is empty). The
/// class term is the unweighted cross-entropy over the pixels with a class target (0 when there are
/// none, or without a class head). Batched: out.* [B, ...], targets stacked along a new first axis.
LossTerms litLoss(const NetworkOutput& out, const Targets& targets, const LossWeights& weights);

struct TrainOptions {
  std::vector<fs::path> datasets;
  fs::path out;                  ///< the model folder (created; must not exist unless resuming)
  NetworkConfig net;             ///< rig shape is taken from the datasets
  int epochs = 20;
  int batch = 8;
  int crop = 112;                ///< square training crop (px); 0 = whole images
  double valFraction = 0.1;
  int64_t maxFrames = 0;         ///< 0 = every frame; else the first N frames of the datasets
  int threads = 0;               ///< torch intra-op threads; 0 = torch's default
  uint64_t seed = 1;
  bool resume = false;
  bool augment = true;
  /// The second camera of Augmentation::sensor (e.g. defaultSensorAugmentation()); unset: none.
  /// Drawn with the other augmentation; recorded in train.json as "sensor_augment".
  std::optional<CameraSensorRanges> sensorAugment;
  bool classHead = false;        ///< add a class head over the datasets' labelled classes
  fs::path init;                 ///< start from this model's weights (initialiseFrom); empty: He init
  std::string classWeighting = "sqrt";  ///< "authors", "sqrt" or "none" (training_data.h); see docs/estimator.md
  double learningRate = 1e-3, finalLearningRate = 1e-5, weightDecay = 1e-4;
  std::string device = "cpu";
  int64_t cacheMegabytes = 8192;  ///< decoded light fields kept in memory; the rest are re-read each epoch
  int stopAfterEpochs = 0;        ///< > 0: end this run after that many epochs (checkpointed; --resume goes on)
  bool quiet = false;             ///< no progress lines (tests)
};

/// Trains into opts.out (see the header comment); returns every epoch's record (also in
/// MODEL_DIR/train.csv). Throws prolit::Error for bad options or data, before writing anything.
std::vector<EpochRecord> trainModel(const TrainOptions& opts);

}  // namespace prolit::lit
