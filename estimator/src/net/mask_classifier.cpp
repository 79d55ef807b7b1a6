#include <prolit/estimator/net/mask_classifier.h>

#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/estimator/detection.h>
#include <prolit/io/files.h>
#include <prolit/io/output_folder.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <map>
#include <optional>
#include <random>

namespace prolit::lit {

using json = nlohmann::json;
namespace nn = torch::nn;

int inputChannels(ClassifierInput input) { return input == ClassifierInput::MaskAndColour ? 4 : 1; }

std::string inputName(ClassifierInput input) { return input == ClassifierInput::MaskAndColour ? "mask+colour" : "mask"; }

ClassifierInput parseClassifierInput(const std::string& name, const std::string& where) {
  if (name == "mask") return ClassifierInput::Mask;
  if (name == "mask+colour") return ClassifierInput::MaskAndColour;
  throw Error(where, fmt::format("classifier input '{}': expected 'mask' or 'mask+colour'", name));
}

CentreViewRgb centreViewOf(const LightFieldExample& ex) {
  const size_t view = size_t((ex.rows / 2) * ex.cols + ex.cols / 2), size = size_t(ex.width) * ex.height * 3;
  if (ex.rgb.size() < (view + 1) * size) throw Error("mask classifier", "the light field has no centre view's pixels");
  return {ex.rgb.data() + view * size, ex.width, ex.height};
}

MaskNetImpl::MaskNetImpl(int objectClasses, int inputChannels) {
  nn::Sequential f;
  int in = inputChannels;
  for (int out : {8, 16, 32, 64}) {
    f->push_back(nn::Conv2d(nn::Conv2dOptions(in, out, 3).stride(2).padding(1).bias(false)));
    f->push_back(nn::BatchNorm2d(out));
    f->push_back(nn::ReLU());
    in = out;
  }
  features_ = register_module("features", f);
  head_ = register_module("head", nn::Linear(64 + 2, objectClasses + 1));
}

torch::Tensor MaskNetImpl::forward(const torch::Tensor& masks, const torch::Tensor& scalars) {
  const torch::Tensor f = features_->forward(masks).mean({2, 3});
  return head_->forward(torch::cat({f, scalars}, 1));
}

std::pair<torch::Tensor, torch::Tensor> maskNetInput(const Mask& mask, const Box& box, const CentreViewRgb* colour) {
  if (colour && (colour->rgb == nullptr || colour->width != mask.width || colour->height != mask.height))
    throw Error("mask classifier", fmt::format("the centre view ({} x {}) is not the mask's size ({} x {})", colour ? colour->width : 0,
                                               colour ? colour->height : 0, mask.width, mask.height));
  const int64_t channels = colour ? 4 : 1, plane = int64_t(kMaskInputSize) * kMaskInputSize;
  torch::Tensor m = torch::zeros({channels, kMaskInputSize, kMaskInputSize});
  const double bw = box.x1 - box.x0 + 1, bh = box.y1 - box.y0 + 1;
  const double side = 1.2 * std::max(bw, bh), cx = 0.5 * (box.x0 + box.x1), cy = 0.5 * (box.y0 + box.y1);
  float* p = m.data_ptr<float>();
  int64_t count = 0;
  for (int y = box.y0; y <= box.y1; ++y)
    for (int x = box.x0; x <= box.x1; ++x) count += mask.at(x, y);
  for (int j = 0; j < kMaskInputSize; ++j)
    for (int i = 0; i < kMaskInputSize; ++i) {
      const int x = int(std::floor(cx + 0.5 - side / 2 + (i + 0.5) * side / kMaskInputSize));
      const int y = int(std::floor(cy + 0.5 - side / 2 + (j + 0.5) * side / kMaskInputSize));
      if (x < 0 || y < 0 || x >= mask.width || y >= mask.height) continue;  // outside the image: 0 in every channel
      p[j * kMaskInputSize + i] = mask.at(x, y);
      if (colour)
        for (int ch = 0; ch < 3; ++ch)
          p[(1 + ch) * plane + j * kMaskInputSize + i] = float(colour->rgb[(size_t(y) * colour->width + x) * 3 + ch]) / 255.0f;
    }
  const torch::Tensor scalars = torch::tensor({float(std::log(bw / bh)), float(double(count) / (bw * bh))});
  return {m, scalars};
}

MaskClassifier::Result MaskClassifier::classify(const Mask& mask, const Box& box, double minScore, const CentreViewRgb* colour) {
  if (input == ClassifierInput::MaskAndColour && !colour)
    throw Error("mask classifier", "this classifier (input mask+colour) needs the centre view's colour");
  const OneIntraOpThread oneThread;  // byte-identical for any --threads (model.h)
  torch::NoGradGuard g;
  net->eval();
  auto [m, s] = maskNetInput(mask, box, input == ClassifierInput::MaskAndColour ? colour : nullptr);
  const torch::Tensor prob = net->forward(m.unsqueeze(0), s.unsqueeze(0)).softmax(1)[0];
  const int best = int(prob.argmax().item<int64_t>());
  Result r;
  r.score = prob[best].item<double>();
  r.probability.resize(size_t(prob.size(0)));
  for (int64_t k = 0; k < prob.size(0); ++k) r.probability[size_t(k)] = prob[k].item<double>();
  r.classIndex = (best == int(classes.size()) || r.score < minScore) ? -1 : best;
  return r;
}

namespace {

struct MaskSample {
  torch::Tensor mask, scalars;
  int64_t label;
};

double maskIou(const Mask& a, const Mask& b) {
  int64_t i = 0, u = 0;
  for (size_t k = 0; k < a.pixels.size(); ++k) {
    i += a.pixels[k] && b.pixels[k];
    u += a.pixels[k] || b.pixels[k];
  }
  return u ? double(i) / double(u) : 0.0;
}

}  // namespace

double trainMaskClassifier(const ClassifierTrainOptions& o) {
  if (o.epochs < 1 || o.batch < 1) throw Error("train-classifier", "--epochs and --batch must be >= 1");
  // Before any work: an existing classifier is replaced only when asked, only if it is one (its
  // sidecar says so), and never through a link.
  {
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(o.modelDir, ec)) && !fs::is_directory(o.modelDir, ec))
      throw Error(o.modelDir.string(), "is not a folder");
    const fs::path sidecar = o.modelDir / "classifier.json", weights = o.modelDir / "classifier.pt";
    for (const fs::path& p : {sidecar, weights}) {
      const fs::file_status st = fs::symlink_status(p, ec);
      if (!fs::exists(st)) continue;
      if (!o.overwrite) throw Error(p.string(), "exists: the model already has a classifier (use --overwrite to replace it)");
      if (!fs::is_regular_file(st)) throw Error(p.string(), "is a link or not a regular file: refusing to replace it");
    }
    if (fs::exists(fs::symlink_status(sidecar, ec))) io::checkReportFile(sidecar, "prolit-mask-classifier");
  }
  std::optional<LoadedModel> stage1;
  if (o.usePredictions) stage1 = loadModel(o.modelDir);
  else if (!fs::is_directory(o.modelDir)) throw Error(o.modelDir.string(), "is not a folder");
  if (o.threads > 0) torch::set_num_threads(o.threads);
  // Classes: every labelled class of the datasets, by class id.
  std::vector<io::FrameRecord> frames;
  for (const fs::path& d : o.datasets) {
    const io::DatasetRecord ds = io::readDatasetRecord(d);
    for (int64_t k : ds.frames) frames.push_back(io::readFrameRecord(ds.frameDir(k)));
  }
  const std::vector<ClassifierClass> classes = labelledClasses(frames, "train-classifier");
  std::map<std::string, int64_t> indexOf;
  for (size_t k = 0; k < classes.size(); ++k) indexOf[classes[k].name] = int64_t(k);
  const int64_t reject = int64_t(classes.size());
  std::vector<MaskSample> samples;
  int64_t fromTruth = 0, fromPredictions = 0, rejects = 0;
  const bool withColour = o.input == ClassifierInput::MaskAndColour;
  for (const io::FrameRecord& f : frames) {
    const int c = f.rig.centreView(), w = f.rig.spec().width, h = f.rig.spec().height;
    const io::Image<uint16_t> inst = io::readImage<uint16_t>(f.labelImage(c, "instance"), 1);
    std::optional<LightFieldExample> example;
    if (stage1 || withColour) example = readExample(f, false);
    const std::optional<CentreViewRgb> colour = withColour ? std::optional<CentreViewRgb>(centreViewOf(*example)) : std::nullopt;
    const CentreViewRgb* colourOrNull = colour ? &*colour : nullptr;
    std::vector<std::pair<Mask, int64_t>> truth;
    for (const io::FrameObject& ob : f.objects) {
      Mask m(w, h);
      for (size_t i = 0; i < m.pixels.size(); ++i) m.pixels[i] = inst.pixels[i] == ob.instanceId;
      if (double(m.count()) < 0.001 * w * h) continue;
      auto [t, s] = maskNetInput(m, m.bounds(), colourOrNull);
      samples.push_back({t, s, indexOf[ob.className]});
      ++fromTruth;
      truth.emplace_back(std::move(m), indexOf[ob.className]);
    }
    if (!stage1) continue;
    const Segmentation seg = segment(*stage1, *example);
    for (const MaskComponent& d : findDetections(seg)) {
      int64_t label = reject;
      double best = 0.5;
      for (const auto& [m, cls] : truth) {
        const double iou = maskIou(d.mask, m);
        if (iou >= best) {
          best = iou;
          label = cls;
        }
      }
      auto [t, s] = maskNetInput(d.mask, d.box, colourOrNull);
      samples.push_back({t, s, label});
      ++fromPredictions;
      rejects += label == reject;
    }
  }
  if (!o.quiet)
    fmt::print(stderr, "train-classifier: {} classes, {} masks ({} ground truth, {} predicted of which {} reject)\n", classes.size(),
               samples.size(), fromTruth, fromPredictions, rejects);
  torch::manual_seed(o.seed);
  MaskNet net(int(classes.size()), inputChannels(o.input));
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-3));
  std::mt19937_64 rng(o.seed ^ 0x6D61736Bull);
  std::vector<size_t> order(samples.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  double accuracy = 0;
  for (int e = 0; e < o.epochs; ++e) {
    net->train();
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
    int64_t correct = 0;
    double lossSum = 0;
    for (size_t b = 0; b < order.size(); b += size_t(o.batch)) {
      std::vector<torch::Tensor> ms, ss;
      std::vector<int64_t> ls;
      for (size_t k = b; k < std::min(order.size(), b + size_t(o.batch)); ++k) {
        const MaskSample& s = samples[order[k]];
        // Flips keep a mask's class (the glasses are symmetric about their vertical axis). The
        // colour channels get a gain in [0.7, 1.3] and an offset in [-0.1, 0.1], the same for all
        // three (what a glass shows is its background, whose brightness is not its class). It
        // also reaches a crop's padding outside the image (0 in every channel at inference): a
        // small mismatch, left because a black image pixel cannot be told from padding here.
        torch::Tensor m = rng() & 1 ? s.mask.flip({2}) : s.mask;
        if (m.size(0) > 1) {
          const double gain = 0.7 + 0.6 * double(rng() >> 11) * 0x1.0p-53, offset = -0.1 + 0.2 * double(rng() >> 11) * 0x1.0p-53;
          m = torch::cat({m.narrow(0, 0, 1), (m.narrow(0, 1, 3) * gain + offset).clamp(0.0, 1.0)}, 0);
        }
        ms.push_back(m);
        ss.push_back(s.scalars);
        ls.push_back(s.label);
      }
      const torch::Tensor labels = torch::tensor(ls);
      const torch::Tensor logits = net->forward(torch::stack(ms), torch::stack(ss));
      const torch::Tensor loss = torch::nn::functional::cross_entropy(logits, labels);
      opt.zero_grad();
      loss.backward();
      opt.step();
      correct += (logits.argmax(1) == labels).sum().item<int64_t>();
      lossSum += loss.item<double>() * double(ls.size());
    }
    accuracy = double(correct) / double(samples.size());
    if (!o.quiet) fmt::print(stderr, "train-classifier: epoch {}/{} loss {:.4f} accuracy {:.4f}\n", e + 1, o.epochs, lossSum / double(samples.size()), accuracy);
  }
  const std::string bytes = moduleBytes(*net);
  Sha256 hash;
  hash.update(bytes);
  json cls = json::array();
  for (const ClassifierClass& c : classes) cls.push_back({{"name", c.name}, {"class_id", c.classId}});
  json datasets = json::array();
  for (const fs::path& d : o.datasets) datasets.push_back(d.string());
  io::writeFileAtomic(o.modelDir / "classifier.pt", bytes);
  io::writeFileAtomic(o.modelDir / "classifier.json",
                      json{{"format", "prolit-mask-classifier"}, {"format_version", 1}, {"prolit_version", PROLIT_VERSION},
                           {"classes", cls}, {"input", inputName(o.input)}, {"reject", "the last logit"}, {"weights", {{"file", "classifier.pt"}, {"sha256", hash.hexDigest()}}},
                           {"training", {{"datasets", datasets}, {"masks", samples.size()}, {"from_truth", fromTruth},
                                         {"from_predictions", fromPredictions}, {"rejects", rejects}, {"epochs", o.epochs},
                                         {"seed", o.seed}, {"training_accuracy", accuracy}}}}
                              .dump(2) + "\n");
  return accuracy;
}

MaskClassifier loadMaskClassifier(const fs::path& modelDir) {
  const fs::path sidecar = modelDir / "classifier.json", weights = modelDir / "classifier.pt";
  if (!fs::exists(sidecar))
    throw Error(sidecar.string(), "missing: the model has no mask classifier (run `prolit train-classifier DATASET --model MODEL_DIR`)");
  json j;
  try {
    j = json::parse(io::readFile(sidecar, 1 << 20));
  } catch (const json::exception& e) {
    throw Error(sidecar.string(), fmt::format("not valid JSON ({})", e.what()));
  }
  MaskClassifier c;
  try {
    if (j.at("format").get<std::string>() != "prolit-mask-classifier" || j.at("format_version").get<int>() != 1)
      throw Error(sidecar.string(), "not a prolit mask classifier of format version 1");
    for (const json& k : j.at("classes")) c.classes.push_back({k.at("name").get<std::string>(), k.at("class_id").get<int>()});
    if (j.contains("input")) c.input = parseClassifierInput(j.at("input").get<std::string>(), sidecar.string());
  } catch (const json::exception& e) {
    throw Error(sidecar.string(), fmt::format("malformed ({})", e.what()));
  }
  if (c.classes.empty() || c.classes.size() > 1000) throw Error(sidecar.string(), "needs 1..1000 classes");
  const std::string bytes = io::readFile(weights, uint64_t(1) << 30);
  Sha256 h;
  h.update(bytes);
  c.weightsSha256 = h.hexDigest();  // once: the digest finalises the hash
  if (c.weightsSha256 != j["weights"].value("sha256", ""))
    throw Error(weights.string(), "SHA-256 does not match classifier.json (truncated, corrupted or from another classifier)");
  c.net = MaskNet(int(c.classes.size()), inputChannels(c.input));
  loadModuleBytes(*c.net, bytes, weights.string());
  c.net->eval();
  return c;
}

}  // namespace prolit::lit
