#pragma once
// "MaskNet" (estimator-spec 4.2, step 3): names the object of a detected mask. Input: the binary
// mask cropped to its box padded to a square with a 10 % margin, resized (nearest) to 64 x 64,
// optionally with the centre view's colour over the same crop (three more channels, RGB / 255:
// `train-classifier --input mask+colour`; a glass's stem, foot or cap shows in the image where the
// network's mask loses it, but on 320 training frames it learnt their backgrounds: worse on the
// test frames, docs/estimator.md), plus two scalars (log box aspect
// ratio w / h, fill ratio = mask pixels / box pixels). Network: four 3x3 stride-2 convs (8, 16,
// 32, 64 channels, BN, ReLU), global average pooling, one linear layer over the 64 features and
// the 2 scalars -> one logit per object class plus "reject".
// Trained (`prolit train-classifier`) on the ground-truth instance masks of the labelled objects
// and, with a stage-1 model, on the masks that model's detections give on the same frames (matched
// to the truth by IoU >= 0.5, otherwise "reject"), so that it learns the noise of real predictions.
// Files: MODEL_DIR/classifier.pt and classifier.json (class names and ids, input, SHA-256), next
// to the stage-1 model; a classifier.json without "input" (before 2026-12-20) is a mask-only one.
// Thread safety: one thread per classifier.
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/silhouette.h>

#include <filesystem>
#include <string>
#include <vector>

namespace prolit::lit {

namespace fs = std::filesystem;

inline constexpr int kMaskInputSize = 64;

/// What the classifier sees of a detection besides its two scalars.
enum class ClassifierInput {
  Mask,           ///< the binary mask: 1 channel
  MaskAndColour,  ///< the mask and the centre view's RGB / 255 over the same crop: 4 channels
};
int inputChannels(ClassifierInput input);
std::string inputName(ClassifierInput input);  ///< "mask" or "mask+colour" (classifier.json, --input)
/// The inverse of inputName; throws prolit::Error naming `where` for another name.
ClassifierInput parseClassifierInput(const std::string& name, const std::string& where);

/// A light field's centre view: interleaved 8-bit RGB rows ([y][x][3], LightFieldExample's layout).
/// Borrowed: it must outlive the call it is passed to.
struct CentreViewRgb {
  const uint8_t* rgb = nullptr;
  int width = 0, height = 0;
};
/// The centre view of an example (view (rows / 2) * cols + cols / 2).
CentreViewRgb centreViewOf(const LightFieldExample& example);

class MaskNetImpl : public torch::nn::Module {
 public:
  explicit MaskNetImpl(int objectClasses, int inputChannels = 1);
  /// masks [B, C, 64, 64] (C = inputChannels), scalars [B, 2] -> logits [B, objectClasses + 1] (the last: reject).
  torch::Tensor forward(const torch::Tensor& masks, const torch::Tensor& scalars);

 private:
  torch::nn::Sequential features_{nullptr};
  torch::nn::Linear head_{nullptr};
};
TORCH_MODULE(MaskNet);

/// The classifier's input for one mask: [1, 64, 64] (or [4, 64, 64] with the colour of `colour`,
/// which must be the mask's size) and [2].
std::pair<torch::Tensor, torch::Tensor> maskNetInput(const Mask& mask, const Box& box, const CentreViewRgb* colour = nullptr);

using ClassifierClass = ObjectClass;

struct MaskClassifier {
  std::vector<ClassifierClass> classes;
  ClassifierInput input = ClassifierInput::Mask;
  MaskNet net{nullptr};
  std::string weightsSha256;  ///< of classifier.pt, checked against classifier.json by loadMaskClassifier
  struct Result {
    int classIndex = -1;  ///< into classes; -1 = rejected
    double score = 0.0;   ///< softmax probability of the winning class
    std::vector<double> probability;  ///< softmax per class, then "reject" (classes.size() + 1)
  };
  /// Rejects when "reject" wins or the best probability is below minScore. A MaskAndColour
  /// classifier needs the centre view (`colour`); without it, this throws prolit::Error.
  Result classify(const Mask& mask, const Box& box, double minScore = 0.5, const CentreViewRgb* colour = nullptr);
};

struct ClassifierTrainOptions {
  std::vector<fs::path> datasets;
  fs::path modelDir;          ///< stage-1 model folder; the classifier is written into it
  bool overwrite = false;     ///< replace an existing classifier.{pt,json} (refused otherwise)
  bool usePredictions = true;  ///< add the stage-1 model's detections as training masks
  ClassifierInput input = ClassifierInput::Mask;  // mask+colour overfitted the backgrounds of 320 frames (docs/estimator.md)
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
