#include <prolit/estimator/net/lit_network.h>

#include <prolit/core/error.h>

#include <fmt/format.h>

namespace prolit::lit {
namespace nn = torch::nn;

namespace {

// Widths of one architecture (estimator-spec 3.1 for "lit", 3.6 for "lit-s"; "lit-xs" halves 3.6).
struct Widths {
  int lfAngular, lfSpatialEpi, lfTemporalEpi;  // filter counts of AF, sEPI, tEPI in the "lf" front end
  int afOnly;                                  // AF filters of the "af" front end
  int fusionKernel;                            // 3 (the replaced VGG conv1_1) or 1 (LIT-S fusion)
  std::vector<int> stageWidths, encoderConvs, decoderConvs;  // encoderConvs excludes the fusion conv
};

Widths widthsOf(const std::string& arch) {
  if (arch == "lit") return {64, 64, 64, 64, 3, {64, 128, 256, 512, 512}, {1, 2, 3, 3, 3}, {2, 2, 3, 3, 3}};
  if (arch == "lit-s") return {16, 8, 8, 32, 1, {32, 64, 128, 128}, {2, 2, 2, 2}, {2, 2, 2, 2}};
  if (arch == "lit-xs") return {8, 4, 4, 16, 1, {16, 32, 64, 64}, {2, 2, 2, 2}, {2, 2, 2, 2}};
  throw Error("", fmt::format("unknown architecture '{}' (expected lit, lit-s or lit-xs)", arch));
}

nn::Sequential& addConvBlock(nn::Sequential& seq, int in, int out, int kernel) {
  seq->push_back(nn::Conv2d(nn::Conv2dOptions(in, out, kernel).padding(kernel / 2).bias(false)));
  seq->push_back(nn::BatchNorm2d(out));
  seq->push_back(nn::ReLU());
  return seq;
}

// He initialisation (no ImageNet weights here, spec 3.6); BN starts as the identity.
void initialise(nn::Module& m) {
  for (auto& sub : m.modules(/*include_self=*/false)) {
    if (auto* c = sub->as<nn::Conv2d>()) {
      nn::init::kaiming_normal_(c->weight, 0.0, torch::kFanOut, torch::kReLU);
      if (c->bias.defined()) nn::init::zeros_(c->bias);
    } else if (auto* c3 = sub->as<nn::Conv3d>()) {
      nn::init::kaiming_normal_(c3->weight, 0.0, torch::kFanOut, torch::kReLU);
      if (c3->bias.defined()) nn::init::zeros_(c3->bias);
    } else if (auto* b = sub->as<nn::BatchNorm2d>()) {
      nn::init::ones_(b->weight);
      nn::init::zeros_(b->bias);
    } else if (auto* b3 = sub->as<nn::BatchNorm3d>()) {
      nn::init::ones_(b3->weight);
      nn::init::zeros_(b3->bias);
    }
  }
}

}  // namespace

void NetworkConfig::check(const std::string& where) const {
  try {
    widthsOf(arch);
  } catch (const Error& e) {
    throw Error("", fmt::format("{}: {}", where, e.what()));
  }
  if (frontEnd != "lf" && frontEnd != "af" && frontEnd != "2d")
    throw Error("", fmt::format("{}: unknown front end '{}' (expected lf, af or 2d)", where, frontEnd));
  if (rigRows < 1 || rigCols < 1 || rigRows > 64 || rigCols > 64)
    throw Error("", fmt::format("{}: rig shape {}x{} is out of range (1..64 per side)", where, rigRows, rigCols));
  if (objectClasses < 0 || objectClasses > 1000)
    throw Error("", fmt::format("{}: {} object classes is out of range (0..1000)", where, objectClasses));
  if (frontEnd != "2d" && rigRows * rigCols < 2)
    throw Error("", fmt::format("{}: the '{}' front end needs more than one view", where, frontEnd));
}

int NetworkConfig::downsampling() const { return 1 << widthsOf(arch).stageWidths.size(); }

LightFieldFrontEndImpl::LightFieldFrontEndImpl(const NetworkConfig& config) : config_(config) {
  config_.check("network");
  const Widths w = widthsOf(config.arch);
  const int rows = config.rigRows, cols = config.rigCols, views = rows * cols;
  if (config.frontEnd == "2d") {
    outChannels_ = 3;
    return;
  }
  const int fa = config.frontEnd == "af" ? w.afOnly : w.lfAngular;
  // AF: a 1x1 spatial filter over all views and colours (kernel = stride = V over the view axis).
  af_ = register_module("af", nn::Conv3d(nn::Conv3dOptions(3, fa, {views, 1, 1}).stride({views, 1, 1}).bias(false)));
  afNorm_ = register_module("af_norm", nn::BatchNorm3d(fa));
  outChannels_ = fa;
  if (config.frontEnd == "lf") {
    // sEPI: kernel cols x 3 x 3 with stride cols over the view axis: output slice r sees angular row r.
    sepi_ = register_module(
        "sepi", nn::Conv3d(nn::Conv3dOptions(3, w.lfSpatialEpi, {cols, 3, 3}).stride({cols, 1, 1}).padding({0, 1, 1}).bias(false)));
    // tEPI: kernel rows x 3 x 3 with dilation cols: output slice c sees angular column c.
    tepi_ = register_module(
        "tepi", nn::Conv3d(nn::Conv3dOptions(3, w.lfTemporalEpi, {rows, 3, 3}).dilation({cols, 1, 1}).padding({0, 1, 1}).bias(false)));
    sepiNorm_ = register_module("sepi_norm", nn::BatchNorm3d(w.lfSpatialEpi));
    tepiNorm_ = register_module("tepi_norm", nn::BatchNorm3d(w.lfTemporalEpi));
    sameWidths_ = fa == w.lfSpatialEpi && fa == w.lfTemporalEpi;
    outChannels_ = fa + w.lfSpatialEpi * rows + w.lfTemporalEpi * cols;
  }
}

FilterBankOutputs LightFieldFrontEndImpl::filterBanks(const torch::Tensor& x) {
  FilterBankOutputs r;
  if (af_) r.af = af_->forward(x);
  if (sepi_) r.sepi = sepi_->forward(x);
  if (tepi_) r.tepi = tepi_->forward(x);
  return r;
}

torch::Tensor LightFieldFrontEndImpl::forward(const torch::Tensor& x) {
  if (config_.frontEnd == "2d") return x.select(2, config_.centreView());
  const int64_t b = x.size(0), h = x.size(3), w = x.size(4);
  torch::Tensor a = afNorm_->forward(af_->forward(x));
  if (config_.frontEnd == "af") return a.relu().reshape({b, -1, h, w});
  torch::Tensor s = sepiNorm_->forward(sepi_->forward(x));
  torch::Tensor t = tepiNorm_->forward(tepi_->forward(x));
  // The authors concatenate over the view axis and flatten channel-major (channel c * D + d), which
  // needs equal bank widths; with unequal widths (LIT-S) each bank is flattened and concatenated
  // over channels. The two differ only by a fixed channel permutation.
  if (sameWidths_) return torch::cat({a, s, t}, 2).relu().reshape({b, -1, h, w});
  return torch::cat({a.reshape({b, -1, h, w}), s.reshape({b, -1, h, w}), t.reshape({b, -1, h, w})}, 1).relu();
}

LitNetworkImpl::LitNetworkImpl(const NetworkConfig& config) : config_(config) {
  config_.check("network");
  const Widths w = widthsOf(config.arch);
  frontEnd_ = register_module("front_end", LightFieldFrontEnd(config));
  const size_t stages = w.stageWidths.size();
  for (size_t s = 0; s < stages; ++s) {
    nn::Sequential seq;
    int in = s == 0 ? w.stageWidths[0] : w.stageWidths[s - 1];
    if (s == 0) addConvBlock(seq, frontEnd_->outChannels(), w.stageWidths[0], w.fusionKernel);
    for (int k = 0; k < w.encoderConvs[s]; ++k) {
      addConvBlock(seq, in, w.stageWidths[s], 3);
      in = w.stageWidths[s];
    }
    encoder_.push_back(register_module(fmt::format("encoder{}", s + 1), seq));
  }
  // Each decoder mirrors the encoder (SegNet): stage s keeps its width and ends at the width of
  // stage s-1; stage 0 ends with the head conv (no BN, no ReLU).
  auto makeDecoder = [&](Decoder& d, const std::string& name, int headChannels) {
    for (size_t i = 0; i < stages; ++i) {
      const size_t s = stages - 1 - i;
      const int width = w.stageWidths[s];
      nn::Sequential seq;
      for (int k = 0; k + 1 < w.decoderConvs[s]; ++k) addConvBlock(seq, width, width, 3);
      if (s > 0)
        addConvBlock(seq, width, w.stageWidths[s - 1], 3);
      else
        seq->push_back(nn::Conv2d(nn::Conv2dOptions(width, headChannels, 3).padding(1)));
      d.stages.push_back(register_module(fmt::format("{}{}", name, s + 1), seq));
    }
  };
  makeDecoder(segDecoder_, "seg_decoder", 3);
  makeDecoder(voteDecoder_, "vote_decoder", 3);
  if (config.objectClasses > 0) {
    // On the bottleneck (1/16 of the input, the widest context): one 3x3 conv block, then one
    // logit per class; upsampled bilinearly to the input size in forward().
    const int deepest = w.stageWidths.back();
    nn::Sequential head;
    addConvBlock(head, deepest, deepest, 3);
    head->push_back(nn::Conv2d(nn::Conv2dOptions(deepest, config.objectClasses, 1)));
    classHead_ = register_module("class_head", head);
  }
  initialise(*this);
}

torch::Tensor LitNetworkImpl::decode(Decoder& d, torch::Tensor x, const std::vector<torch::Tensor>& indices,
                                     const std::vector<std::vector<int64_t>>& sizes) {
  const size_t stages = d.stages.size();
  for (size_t i = 0; i < stages; ++i) {
    const size_t s = stages - 1 - i;
    x = torch::max_unpool2d(x, indices[s], sizes[s]);
    x = d.stages[i]->forward(x);
  }
  return x;
}

NetworkOutput LitNetworkImpl::forward(const torch::Tensor& x) {
  if (x.dim() != 5 || x.size(1) != 3 || x.size(2) != config_.viewCount())
    throw Error("", fmt::format("network input has shape {} but this {} model expects [B, 3, {}, H, W] ({}x{} views)",
                            fmt::format("{}", fmt::join(x.sizes().vec(), "x")), config_.arch, config_.viewCount(), config_.rigRows,
                            config_.rigCols));
  if (x.size(3) < config_.downsampling() || x.size(4) < config_.downsampling())
    throw Error("", fmt::format("network input {}x{} is smaller than the model's downsampling {}", x.size(4), x.size(3),
                            config_.downsampling()));
  torch::Tensor y = frontEnd_->forward(x);
  std::vector<torch::Tensor> indices;
  std::vector<std::vector<int64_t>> sizes;
  for (auto& stage : encoder_) {
    y = stage->forward(y);
    sizes.push_back({y.size(2), y.size(3)});
    auto [pooled, idx] = torch::max_pool2d_with_indices(y, {2, 2}, {2, 2});
    y = pooled;
    indices.push_back(idx);
  }
  NetworkOutput out;
  if (classHead_)
    out.classLogits = torch::nn::functional::interpolate(
        classHead_->forward(y),
        torch::nn::functional::InterpolateFuncOptions().size(std::vector<int64_t>{x.size(3), x.size(4)}).mode(torch::kBilinear).align_corners(false));
  out.seg = decode(segDecoder_, y, indices, sizes);
  torch::Tensor votes = decode(voteDecoder_, y, indices, sizes);
  out.offset = votes.narrow(1, 0, 2);
  out.conf = votes.narrow(1, 2, 1).sigmoid();
  return out;
}

int64_t LitNetworkImpl::parameterCount() const {
  int64_t n = 0;
  for (const auto& p : parameters()) n += p.numel();
  return n;
}

}  // namespace prolit::lit
