#pragma once
// A trained stage-1 model on disk and its inference (docs/estimator.md, "Model folder"):
//   MODEL_DIR/model.pt    the network's parameters and BN buffers (torch archive)
//   MODEL_DIR/model.json  the sidecar: architecture, front end, rig shape, input size, classes,
//                         class weights, the weights' SHA-256, the training record
// Loading checks the sidecar's fields and the weights' hash before torch reads a byte, so a
// truncated or foreign file is a clear error naming it, never garbage output; an input whose rig
// shape differs from the model's is refused by checkInput.
// Thread safety: a LoadedModel is used by one thread at a time.
#include <prolit/estimator/net/lit_network.h>
#include <prolit/estimator/net/training_data.h>
#include <prolit/estimator/segmentation.h>

#include <nlohmann/json.hpp>

#include <array>
#include <filesystem>
#include <string>

namespace prolit::lit {

namespace fs = std::filesystem;

inline constexpr const char* kModelWeightsFile = "model.pt";
inline constexpr const char* kModelSidecarFile = "model.json";
/// Sidecar format 2 adds "sidecar_sha256" (sidecarDigest), which binds every field of the sidecar,
/// the weights' digest included; version 1 sidecars, which lack it, are refused.
inline constexpr int kModelFormatVersion = 2;

/// SHA-256 (hex) of the sidecar's compact JSON dump without its "sidecar_sha256" key.
std::string sidecarDigest(const nlohmann::json& sidecar);

struct ModelInfo {
  NetworkConfig net;
  /// The class head's classes, logit k naming objectClasses[k] (sidecar "object_classes", absent
  /// for a model without a head); its size is net.objectClasses.
  std::vector<ObjectClass> objectClasses;
  int imageWidth = 224, imageHeight = 224;  ///< S of the offsets: the full image size trained on
  std::array<float, kSegClasses> classWeights{1, 1, 1};
  nlohmann::json training = nlohmann::json::object();  ///< datasets, seed, epochs, ... (free form)
  std::string weightsSha256;                            ///< filled by saveModel / checked by loadModel
  /// Throws prolit::Error naming `where` when a light field of rows x cols views cannot go into
  /// this model.
  void checkInput(int rows, int cols, const std::string& where) const;
};

struct LoadedModel {
  ModelInfo info;
  LitNetwork net{nullptr};
};

/// The parameters and buffers as bytes (a torch archive) and back; `where` names the source in
/// errors (a shape or name mismatch, a truncated archive).
std::string moduleBytes(torch::nn::Module& module);
void loadModuleBytes(torch::nn::Module& module, const std::string& bytes, const std::string& where);

/// Writes model.pt and model.json into `dir` (each atomically, weights first); sets the hash.
void saveModel(const fs::path& dir, ModelInfo& info, LitNetwork& net);
/// Reads and checks a model folder; the network is in eval mode on the CPU.
LoadedModel loadModel(const fs::path& dir);

/// `prolit train --init`: copies `source`'s parameters and buffers into `net` where name and shape
/// agree. Every other tensor must belong to `net`'s class head ("class_head.*": absent from a
/// source without one, or of another shape for another class list): it keeps its fresh
/// initialisation. So a model started from `source` gives source's segmentation, offsets and
/// confidence bit for bit before training.
/// Throws prolit::Error naming `where` for another architecture, front end or rig shape.
void initialiseFrom(LitNetwork& net, LoadedModel& source, const std::string& where);

/// "cpu" or "cuda" (or "cuda:N"); refuses cuda when this libtorch has none.
torch::Device parseDevice(const std::string& name);

/// Test-time augmentation (`--tta`): the network also sees the light field under the
/// light-field-consistent flips of training (training_data.h: a flip mirrors every view and
/// reverses the view grid along that axis, so parallax keeps its sign), and its outputs, mapped
/// back, are averaged. Off: one pass; Flips: the 4 of {x flip} x {y flip}; Dihedral: those 8 with
/// the transpose too (a square view grid and square views only). Costs one forward pass each.
enum class TestTimeAugmentation { Off, Flips, Dihedral };
std::string testTimeAugmentationName(TestTimeAugmentation t);
/// "off", "flips" or "dihedral"; throws prolit::Error naming `where` otherwise.
TestTimeAugmentation parseTestTimeAugmentation(const std::string& name, const std::string& where);
/// What the variants' mean replaces (`--tta-votes`): Mean, every output; Identity, the labels and
/// the class head's probabilities only, while the centre votes and their confidence stay the
/// unaugmented pass's. Averaged votes have a smaller median error but their modes move, and with
/// them how stage 2's detections split and where its filters start (docs/estimator.md, test-time
/// augmentation): Identity gives stage 2 one pass's votes with the averaged labels.
enum class TtaVotes { Mean, Identity };
std::string ttaVotesName(TtaVotes v);
/// "mean" or "identity"; throws prolit::Error naming `where` otherwise.
TtaVotes parseTtaVotes(const std::string& name, const std::string& where);
/// The variants in their fixed order (the identity first); Dihedral on a non-square light field
/// throws prolit::Error.
std::vector<Augmentation> testTimeAugmentations(const LightFieldExample& ex, TestTimeAugmentation t);

/// Runs the network on the whole light field (no crop, no photometric change). With test-time
/// augmentation, labels are the argmax of the mean segmentation probabilities, class
/// probabilities the means of the head's, centres and confidence the means of the variants' (in
/// the source's pixel grid) with TtaVotes::Mean or the identity pass's alone with
/// TtaVotes::Identity (bit-identical to an unaugmented run's). Deterministic: one intra-op thread,
/// a fixed order of the sums.
Segmentation segment(LoadedModel& model, const LightFieldExample& ex, const torch::Device& device = torch::kCPU,
                     TestTimeAugmentation tta = TestTimeAugmentation::Off, TtaVotes votes = TtaVotes::Mean);

/// For its lifetime, libtorch computes on one intra-op thread; the previous count comes back after.
/// Inference (segment, MaskClassifier::classify) runs under it because libtorch's CPU kernels split
/// their sums by thread count: the centre votes of `--threads 1` and `--threads 2` differed in the
/// last bits (measured on Debian's libtorch 1.13), and outputs must be byte-identical for any thread
/// count. Costs about a fifth of the inference time on 2 cores, little next to stage 2. Training
/// keeps its threads (it is reproducible for a fixed thread count only, docs/estimator.md).
/// Assumes libtorch's OpenMP threading (Debian's build): with the native thread pool a later
/// set_num_threads is ignored and byte-identity would not hold. Not thread safe (it changes the
/// calling thread's OpenMP count and libtorch's global one): one inference at a time.
class OneIntraOpThread {
 public:
  OneIntraOpThread();
  ~OneIntraOpThread();
  OneIntraOpThread(const OneIntraOpThread&) = delete;
  OneIntraOpThread& operator=(const OneIntraOpThread&) = delete;

 private:
  int previous_;
};

}  // namespace prolit::lit
