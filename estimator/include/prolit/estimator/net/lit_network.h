#pragma once
// The LIT stage-1 network (estimator-spec sections 2-3): a light-field front end, a SegNet
// encoder with pooling indices and two unpooling decoders, one for 3-class segmentation and one
// for centre votes (2 offsets + a sigmoid confidence).
//
// Input: float [B, 3, V, H, W], V = rows * cols views in row-major order (k = row * cols + col,
// row 0 at the top, as the rig defines it), values uint8 / 255, no normalisation. Output at the
// input's H x W:
//   seg    [B, 3, H, W] logits over prolit's segmentation labels (0 background, 1 transparent,
//          2 boundary; the authors' code numbers boundary 1 and glass 2, see docs/estimator.md)
//   offset [B, 2, H, W] h = (g - c) / S: centre g minus pixel c, divided by the full image size
//          S = (width, height) the model was trained for (the paper's sign g = c + h)
//   conf   [B, 1, H, W] sigmoid confidence b in (0, 1)
//   classLogits [B, K, H, W] logits over the model's K object classes (ModelInfo::objectClasses),
//          meaningful at glass pixels; only when the network has a class head (K > 0; undefined
//          otherwise). The head reads the encoder's bottleneck (1/16 of the input, the widest
//          context: a class is a property of the whole object) through a 3x3 conv block and a 1x1
//          conv to K logits, upsampled bilinearly to H x W. (A first version, K more channels on the
//          vote decoder's last conv, sat at the class prior for hundreds of steps: those features
//          are local and class-agnostic.)
// Thread safety: a module is not safe for concurrent forward calls that train; inference from
// several threads needs one module each (torch's own rule).
#include <torch/torch.h>

#include <string>
#include <vector>

namespace prolit::lit {

/// Architecture choices (the paper's ablation and the CPU variants of spec 3.6).
struct NetworkConfig {
  std::string arch = "lit-s";   ///< "lit" (SegNet-VGG16), "lit-s" (spec 3.6), "lit-xs" (half widths)
  std::string frontEnd = "lf";  ///< "lf" (AF + sEPI + tEPI), "af" (angular filter only), "2d" (centre view)
  int rigRows = 5, rigCols = 5;
  int objectClasses = 0;        ///< K of the class head (0: none; 1..1000)
  /// Throws prolit::Error naming `where` for an unknown arch or front end, a bad rig shape or K.
  void check(const std::string& where) const;
  int viewCount() const { return rigRows * rigCols; }
  int centreView() const { return (rigRows / 2) * rigCols + rigCols / 2; }
  /// 2^(number of pooling stages): H and W need not be multiples of it (unpooling restores odd
  /// sizes), but crops should be.
  int downsampling() const;
};

/// The raw outputs of the three light-field filter banks before BN, concatenation and ReLU
/// (for tests of the view grouping): af [B, Fa, 1, H, W], sepi [B, Fs, rows, H, W],
/// tepi [B, Ft, cols, H, W]; undefined tensors for banks the front end does not have.
struct FilterBankOutputs {
  torch::Tensor af, sepi, tepi;
};

class LightFieldFrontEndImpl : public torch::nn::Module {
 public:
  explicit LightFieldFrontEndImpl(const NetworkConfig& config);
  /// [B, 3, V, H, W] -> [B, outChannels(), H, W] (after BN and ReLU; "2d" passes the centre view).
  torch::Tensor forward(const torch::Tensor& x);
  FilterBankOutputs filterBanks(const torch::Tensor& x);
  int outChannels() const { return outChannels_; }

 private:
  NetworkConfig config_;
  int outChannels_ = 3;
  bool sameWidths_ = false;  // equal bank widths: concatenate over depth as the authors do
  torch::nn::Conv3d af_{nullptr}, sepi_{nullptr}, tepi_{nullptr};
  torch::nn::BatchNorm3d afNorm_{nullptr}, sepiNorm_{nullptr}, tepiNorm_{nullptr};
};
TORCH_MODULE(LightFieldFrontEnd);

struct NetworkOutput {
  torch::Tensor seg, offset, conf;
  torch::Tensor classLogits;  ///< undefined without a class head
};

class LitNetworkImpl : public torch::nn::Module {
 public:
  explicit LitNetworkImpl(const NetworkConfig& config);
  /// Throws prolit::Error when x is not [B, 3, V, H, W] with this network's V.
  NetworkOutput forward(const torch::Tensor& x);
  const NetworkConfig& config() const { return config_; }
  int64_t parameterCount() const;

 private:
  struct Decoder {
    std::vector<torch::nn::Sequential> stages;  // deepest first; the last ends with the head conv
  };
  NetworkConfig config_;
  LightFieldFrontEnd frontEnd_{nullptr};
  std::vector<torch::nn::Sequential> encoder_;  // stage 0 starts with the fusion conv
  Decoder segDecoder_, voteDecoder_;
  torch::nn::Sequential classHead_{nullptr};  // only with config.objectClasses > 0
  torch::Tensor decode(Decoder& d, torch::Tensor x, const std::vector<torch::Tensor>& indices,
                       const std::vector<std::vector<int64_t>>& sizes);
};
TORCH_MODULE(LitNetwork);

}  // namespace prolit::lit
