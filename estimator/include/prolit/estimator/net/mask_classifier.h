#pragma once
// "MaskNet" (estimator-spec 4.2, step 3): names the object of a detected mask. Input: the binary
// mask cropped to its box padded to a square with a 10 % margin, resized (nearest) to 64 x 64, plus
// two scalars (box aspect ratio w / h, fill ratio = mask pixels / box pixels). Network: four 3x3
// stride-2 convs (8, 16, 32, 64 channels, BN, ReLU), global average pooling, one linear layer over
// the 64 features and the 2 scalars -> one logit per object class plus "reject".
// Trained (`prolit train-classifier`) on the ground-truth instance masks of the labelled objects
// and, with a stage-1 model, on the masks that model's detections give on the same frames (matched
// to the truth by IoU >= 0.5, otherwise "reject"), so that it learns the noise of real predictions.
// Files: MODEL_DIR/classifier.pt and classifier.json (class names and ids, SHA-256), next to the
// stage-1 model. Thread safety: one thread per classifier.
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/silhouette.h>

#include <filesystem>
#include <string>
#include <vector>

namespace prolit::lit {

namespace fs = std::filesystem;

inline constexpr int kMaskInputSize = 64;

class MaskNetImpl : public torch::nn::Module {
 public:
  explicit MaskNetImpl(int objectClasses);
  /// masks [B, 1, 64, 64], scalars [B, 2] -> logits [B, objectClasses + 1] (the last: reject).
  torch::Tensor forward(const torch::Tensor& masks, const torch::Tensor& scalars);

 private:
  torch::nn::Sequential features_{nullptr};
  torch::nn::Linear head_{nullptr};
};
TORCH_MODULE(MaskNet);

/// The classifier's input for one mask: [1, 64, 64] and [2].
std::pair<torch::Tensor, torch::Tensor> maskNetInput(const Mask& mask, const Box& box);

struct ClassifierClass {
  std::string name;
  int classId = 0;
};

struct MaskClassifier {
  std::vector<ClassifierClass> classes;
  MaskNet net{nullptr};
  struct Result {
    int classIndex = -1;  ///< into classes; -1 = rejected
    double score = 0.0;   ///< softmax probability of the winning class
    std::vector<double> probability;  ///< softmax per class, then "reject" (classes.size() + 1)
  };
  /// Rejects when "reject" wins or the best probability is below minScore.
  Result classify(const Mask& mask, const Box& box, double minScore = 0.5);
};

struct ClassifierTrainOptions {
  std::vector<fs::path> datasets;
  fs::path modelDir;          ///< stage-1 model folder; the classifier is written into it
  bool usePredictions = true;  ///< add the stage-1 model's detections as training masks
  int epochs = 15;
  int batch = 64;
  uint64_t seed = 1;
  int threads = 0;
  bool quiet = false;
};

/// Trains and writes MODEL_DIR/classifier.{pt,json}; returns the training accuracy of the last
/// epoch. Throws prolit::Error for bad data (no labelled objects, one class only is fine).
double trainMaskClassifier(const ClassifierTrainOptions& options);
/// Reads MODEL_DIR/classifier.{pt,json}; a missing or corrupted classifier is an error naming it.
MaskClassifier loadMaskClassifier(const fs::path& modelDir);

}  // namespace prolit::lit
