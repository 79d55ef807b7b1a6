#include <prolit/estimator/net/model.h>

#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/io/checked_json.h>
#include <prolit/io/files.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <sstream>

namespace prolit::lit {

using json = nlohmann::json;

void ModelInfo::checkInput(int rows, int cols, const std::string& where) const {
  if (rows != net.rigRows || cols != net.rigCols)
    throw Error("", fmt::format("{}: the light field has {}x{} views ({}), the model was trained for {}x{} ({})", where, rows, cols,
                            rows * cols, net.rigRows, net.rigCols, net.viewCount()));
}

std::string moduleBytes(torch::nn::Module& module) {
  torch::serialize::OutputArchive archive;
  module.save(archive);
  std::ostringstream out;
  archive.save_to(out);
  return out.str();
}

void loadModuleBytes(torch::nn::Module& module, const std::string& bytes, const std::string& where) {
  try {
    // Module::load replaces each tensor with the archived one whatever its shape, so the shapes
    // are compared with the module's own: weights of another architecture or rig are refused.
    std::vector<std::pair<std::string, std::vector<int64_t>>> shapes;
    for (const auto& p : module.named_parameters()) shapes.emplace_back(p.key(), p.value().sizes().vec());
    for (const auto& b : module.named_buffers()) shapes.emplace_back(b.key(), b.value().sizes().vec());
    torch::serialize::InputArchive archive;
    archive.load_from(bytes.data(), bytes.size());
    module.load(archive);
    size_t i = 0;
    for (const auto& p : module.named_parameters()) {
      if (p.value().sizes().vec() != shapes[i].second)
        throw Error(where, fmt::format("tensor {} has shape [{}], this network's is [{}] (weights of another architecture or rig)",
                                       p.key(), fmt::join(p.value().sizes().vec(), ", "), fmt::join(shapes[i].second, ", ")));
      ++i;
    }
    for (const auto& b : module.named_buffers()) {
      if (b.value().sizes().vec() != shapes[i].second)
        throw Error(where, fmt::format("buffer {} has shape [{}], this network's is [{}]", b.key(), fmt::join(b.value().sizes().vec(), ", "),
                                       fmt::join(shapes[i].second, ", ")));
      ++i;
    }
  } catch (const c10::Error& e) {
    const std::string msg = e.what_without_backtrace();
    throw Error("", fmt::format("{}: not a weights archive of this network ({})", where, msg.substr(0, msg.find('\n'))));
  }
}

std::string sidecarDigest(const nlohmann::json& sidecar) {
  json rest = sidecar;
  if (rest.is_object()) rest.erase("sidecar_sha256");
  Sha256 h;
  h.update(rest.dump());
  return h.hexDigest();
}

namespace {

json sidecarJson(const ModelInfo& info, int64_t parameters) {
  json j = {{"format", "prolit-lit-model"},
          {"format_version", kModelFormatVersion},
          {"prolit_version", PROLIT_VERSION},
          {"arch", info.net.arch},
          {"front_end", info.net.frontEnd},
          {"rig", {{"rows", info.net.rigRows}, {"cols", info.net.rigCols}}},
          {"input", {{"width", info.imageWidth}, {"height", info.imageHeight}, {"layout", "[B, 3, rows*cols, H, W], uint8 / 255"}}},
          {"classes", {"background", "transparent", "boundary"}},
          {"offsets", "h = (g - c) / (width, height) of input"},
          {"class_weights", info.classWeights},
          {"weights", {{"file", kModelWeightsFile}, {"sha256", info.weightsSha256}, {"parameters", parameters}}},
          {"training", info.training}};
  if (!info.objectClasses.empty()) {
    json classes = json::array();
    for (const ObjectClass& c : info.objectClasses) classes.push_back({{"name", c.name}, {"class_id", c.classId}});
    j["object_classes"] = classes;
  }
  j["sidecar_sha256"] = sidecarDigest(j);
  return j;
}

// Strict reads of the sidecar: the error names the file and the key.
std::string text(const json& j, const json::json_pointer& key, const io::Reader& r) {
  if (!j.contains(key)) fail(r.where(key.to_string()), "missing");
  return r.string(j.at(key), key.to_string());
}
int integer(const json& j, const json::json_pointer& key, const io::Reader& r, int lo, int hi) {
  if (!j.contains(key)) fail(r.where(key.to_string()), "missing");
  return int(r.integer(j.at(key), key.to_string(), lo, hi));
}

}  // namespace

void saveModel(const fs::path& dir, ModelInfo& info, LitNetwork& net) {
  const std::string bytes = moduleBytes(*net);
  Sha256 h;
  h.update(bytes);
  info.weightsSha256 = h.hexDigest();
  io::writeFileAtomic(dir / kModelWeightsFile, bytes);
  io::writeFileAtomic(dir / kModelSidecarFile, sidecarJson(info, net->parameterCount()).dump(2) + "\n");
}

LoadedModel loadModel(const fs::path& dir) {
  const fs::path sidecarPath = dir / kModelSidecarFile, weightsPath = dir / kModelWeightsFile;
  if (!fs::is_directory(dir)) throw Error("", fmt::format("{}: not a model folder (expected {} and {})", dir.string(), kModelSidecarFile, kModelWeightsFile));
  const json j = io::readJsonFile(sidecarPath, 1 << 20);
  const io::Reader r{sidecarPath.string()};
  if (!j.is_object() || j.value("format", "") != "prolit-lit-model")
    throw Error("", fmt::format("{}: not a prolit model sidecar (format is not \"prolit-lit-model\")", sidecarPath.string()));
  const int version = integer(j, "/format_version"_json_pointer, r, 0, 1 << 20);
  if (version != kModelFormatVersion)
    fail(sidecarPath.string(), "format_version {} is not supported (this prolit reads {}{})", version, kModelFormatVersion,
         version == 1 ? ": version 1 has no digest binding it to its weights; train the model again with this prolit" : "");
  // The sidecar's own digest binds every field (rig, input size, classes, the weights' digest): an
  // edited sidecar is caught here instead of going out as wrong class ids or a misread rig.
  if (sidecarDigest(j) != text(j, "/sidecar_sha256"_json_pointer, r))
    fail(sidecarPath.string(), "its sidecar_sha256 does not match its content: the file was edited after `prolit train` wrote it");
  LoadedModel m;
  ModelInfo& info = m.info;
  info.net.arch = text(j, "/arch"_json_pointer, r);
  info.net.frontEnd = text(j, "/front_end"_json_pointer, r);
  info.net.rigRows = integer(j, "/rig/rows"_json_pointer, r, 1, 64);
  info.net.rigCols = integer(j, "/rig/cols"_json_pointer, r, 1, 64);
  info.net.check(sidecarPath.string());
  info.imageWidth = integer(j, "/input/width"_json_pointer, r, 1, 65536);
  info.imageHeight = integer(j, "/input/height"_json_pointer, r, 1, 65536);
  const json& weights = j.contains("class_weights") ? j["class_weights"] : json();
  if (!weights.is_array() || weights.size() != kSegClasses) fail(r.where("class_weights"), "expected {} numbers", kSegClasses);
  for (int k = 0; k < kSegClasses; ++k) {
    const double w = r.number(weights[size_t(k)], fmt::format("class_weights/{}", k));
    if (w < 0.0 || w > 1e6) fail(r.where(fmt::format("class_weights/{}", k)), "{} is not in [0, 1e6]", w);
    info.classWeights[size_t(k)] = float(w);
  }
  info.weightsSha256 = text(j, "/weights/sha256"_json_pointer, r);
  if (j.contains("training")) info.training = j["training"];
  if (j.contains("object_classes")) {
    const json& classes = j["object_classes"];
    if (!classes.is_array() || classes.empty() || classes.size() > 1000)
      throw Error("", fmt::format("{}: object_classes must be a list of 1..1000 classes", sidecarPath.string()));
    for (size_t k = 0; k < classes.size(); ++k) {
      const json::json_pointer at("/object_classes/" + std::to_string(k));
      ObjectClass c{text(j, at / "name", r), integer(j, at / "class_id", r, 1, 65535)};
      if (c.name.empty()) throw Error("", fmt::format("{}: {} needs a name", sidecarPath.string(), at.to_string()));
      for (const ObjectClass& o : info.objectClasses)
        if (o.name == c.name || o.classId == c.classId)
          throw Error("", fmt::format("{}: {} repeats class '{}' (id {})", sidecarPath.string(), at.to_string(), c.name, c.classId));
      info.objectClasses.push_back(std::move(c));
    }
    info.net.objectClasses = int(info.objectClasses.size());
  }
  const std::string bytes = io::readFile(weightsPath, uint64_t(2) << 30);
  Sha256 h;
  h.update(bytes);
  if (h.hexDigest() != info.weightsSha256)
    throw Error("", fmt::format("{}: SHA-256 {} does not match the sidecar's {} (truncated, corrupted or from another model)",
                            weightsPath.string(), h.hexDigest(), info.weightsSha256));
  m.net = LitNetwork(info.net);
  loadModuleBytes(*m.net, bytes, weightsPath.string());
  m.net->eval();
  return m;
}

void initialiseFrom(LitNetwork& net, LoadedModel& source, const std::string& where) {
  const NetworkConfig& a = net->config();
  const NetworkConfig& b = source.net->config();
  if (a.arch != b.arch || a.frontEnd != b.frontEnd || a.rigRows != b.rigRows || a.rigCols != b.rigCols)
    throw Error("", fmt::format("{}: a {} model with the {} front end for {}x{} views cannot start a {} / {} / {}x{} one", where, b.arch,
                                b.frontEnd, b.rigRows, b.rigCols, a.arch, a.frontEnd, a.rigRows, a.rigCols));
  torch::NoGradGuard noGrad;
  auto from = source.net->named_parameters();
  auto fromBuffers = source.net->named_buffers();
  auto copy = [&](const std::string& name, torch::Tensor& to, const torch::Tensor* src) {
    if (src && src->sizes() == to.sizes()) {
      to.copy_(*src);
      return;
    }
    if (name.rfind("class_head.", 0) == 0) return;  // a new or resized class head starts fresh
    if (!src) throw Error("", fmt::format("{}: has no tensor {}", where, name));
    throw Error("", fmt::format("{}: tensor {} has shape [{}], the new network's is [{}]", where, name, fmt::join(src->sizes(), ", "),
                                fmt::join(to.sizes(), ", ")));
  };
  for (auto& p : net->named_parameters()) copy(p.key(), p.value(), from.find(p.key()));
  for (auto& p : net->named_buffers()) copy(p.key(), p.value(), fromBuffers.find(p.key()));
}

torch::Device parseDevice(const std::string& name) {
  torch::Device d = torch::kCPU;
  try {
    d = torch::Device(name);
  } catch (const c10::Error&) {
    throw Error("", fmt::format("--device '{}': expected cpu or cuda[:N]", name));
  }
  if (d.is_cuda() && !torch::cuda::is_available())
    throw Error("", fmt::format("--device {}: this libtorch has no CUDA device (Debian's libtorch is CPU-only)", name));
  if (!d.is_cpu() && !d.is_cuda()) throw Error("", fmt::format("--device '{}': expected cpu or cuda[:N]", name));
  return d;
}

OneIntraOpThread::OneIntraOpThread() : previous_(torch::get_num_threads()) {
  if (previous_ != 1) torch::set_num_threads(1);
}
OneIntraOpThread::~OneIntraOpThread() {
  if (previous_ != 1) torch::set_num_threads(previous_);
}

std::string testTimeAugmentationName(TestTimeAugmentation t) {
  switch (t) {
    case TestTimeAugmentation::Off: return "off";
    case TestTimeAugmentation::Flips: return "flips";
    case TestTimeAugmentation::Dihedral: return "dihedral";
  }
  return "?";
}

TestTimeAugmentation parseTestTimeAugmentation(const std::string& name, const std::string& where) {
  for (const TestTimeAugmentation t : {TestTimeAugmentation::Off, TestTimeAugmentation::Flips, TestTimeAugmentation::Dihedral})
    if (name == testTimeAugmentationName(t)) return t;
  throw Error(where, fmt::format("'{}': expected off, flips or dihedral", name));
}

std::string ttaVotesName(TtaVotes v) { return v == TtaVotes::Mean ? "mean" : "identity"; }

TtaVotes parseTtaVotes(const std::string& name, const std::string& where) {
  for (const TtaVotes v : {TtaVotes::Mean, TtaVotes::Identity})
    if (name == ttaVotesName(v)) return v;
  throw Error(where, fmt::format("'{}': expected mean or identity", name));
}

std::vector<Augmentation> testTimeAugmentations(const LightFieldExample& ex, TestTimeAugmentation t) {
  const int n = t == TestTimeAugmentation::Off ? 1 : t == TestTimeAugmentation::Flips ? 4 : 8;
  if (t == TestTimeAugmentation::Dihedral && !(ex.rows == ex.cols && ex.width == ex.height))
    throw Error("--tta", fmt::format("dihedral transposes the light field: it needs a square view grid and square views ({}x{} views of {}x{} px); "
                                     "use flips", ex.rows, ex.cols, ex.width, ex.height));
  std::vector<Augmentation> out;
  for (int k = 0; k < n; ++k) {
    Augmentation a = Augmentation::identity(ex);
    a.flipX = k & 1;
    a.flipY = k & 2;
    a.transpose = k & 4;
    out.push_back(a);
  }
  return out;
}

namespace {
// One [C, h, w] output of the augmented light field in the source's pixel grid: the inverse of
// augmentedInput's map (training_data.cpp: undo the flips, then the transpose).
torch::Tensor toSourceGrid(torch::Tensor t, const Augmentation& a) {
  std::vector<int64_t> dims;
  if (a.flipY) dims.push_back(1);
  if (a.flipX) dims.push_back(2);
  if (!dims.empty()) t = t.flip(dims);
  return a.transpose ? t.transpose(1, 2) : t;
}
}  // namespace

Segmentation segment(LoadedModel& model, const LightFieldExample& ex, const torch::Device& device, TestTimeAugmentation tta, TtaVotes votes) {
  model.info.checkInput(ex.rows, ex.cols, "segment");
  const std::vector<Augmentation> variants = testTimeAugmentations(ex, tta);
  const OneIntraOpThread oneThread;
  torch::NoGradGuard noGrad;
  model.net->eval();
  model.net->to(device);
  // Means over the variants, in their fixed order (so the sums are deterministic): class
  // probabilities of the segmentation and of the class head, offsets (back in the source's axes:
  // a flip negated one component, a transpose swapped them), confidence; with TtaVotes::Identity
  // those last two from the identity pass (variants[0]) alone.
  torch::Tensor segProbability, offsetSum, confidenceSum, classProbability;
  const bool meanVotes = votes == TtaVotes::Mean;
  for (size_t k = 0; k < variants.size(); ++k) {
    const Augmentation& a = variants[k];
    const NetworkOutput o = model.net->forward(augmentedInput(ex, a).unsqueeze(0).to(device));
    // One pass keeps the logits' own argmax (bit-identical labels to an unaugmented run).
    const torch::Tensor seg = toSourceGrid(variants.size() == 1 ? o.seg[0] : o.seg[0].softmax(0), a);
    segProbability = k == 0 ? seg : segProbability + seg;
    if (k == 0 || meanVotes) {
      torch::Tensor offset = o.offset[0].clone();
      if (a.flipX) offset[0] = -offset[0];
      if (a.flipY) offset[1] = -offset[1];
      offset = toSourceGrid(offset, a);
      if (a.transpose) offset = offset.flip({0});
      const torch::Tensor confidence = toSourceGrid(o.conf[0], a);
      offsetSum = k == 0 ? offset : offsetSum + offset;
      confidenceSum = k == 0 ? confidence : confidenceSum + confidence;
    }
    if (o.classLogits.defined()) {
      const torch::Tensor p = toSourceGrid(o.classLogits[0].softmax(0), a);
      classProbability = k == 0 ? p : classProbability + p;
    }
  }
  const double count = double(variants.size()), voteCount = meanVotes ? count : 1.0;
  Segmentation s;
  s.width = ex.width;
  s.height = ex.height;
  const torch::Tensor labels = segProbability.argmax(0).to(torch::kUInt8).cpu().contiguous();
  const torch::Tensor offset = (offsetSum / voteCount).cpu().contiguous();
  const torch::Tensor conf = (confidenceSum[0] / voteCount).cpu().contiguous();
  const size_t n = size_t(ex.width) * ex.height;
  if (classProbability.defined()) {
    // [K, H, W] -> [H, W, K], the Segmentation's pixel-major layout.
    const torch::Tensor p = (classProbability / count).permute({1, 2, 0}).cpu().contiguous();
    s.objectClasses = int(p.size(2));
    s.classProbability.assign(p.data_ptr<float>(), p.data_ptr<float>() + n * size_t(s.objectClasses));
  }
  s.labels.assign(labels.data_ptr<uint8_t>(), labels.data_ptr<uint8_t>() + n);
  s.confidence.assign(conf.data_ptr<float>(), conf.data_ptr<float>() + n);
  s.centres.resize(2 * n);
  const float* h = offset.data_ptr<float>();
  for (int y = 0; y < ex.height; ++y)
    for (int x = 0; x < ex.width; ++x) {
      const size_t i = size_t(y) * ex.width + x;
      s.centres[2 * i] = float(x) + float(model.info.imageWidth) * h[i];
      s.centres[2 * i + 1] = float(y) + float(model.info.imageHeight) * h[n + i];
    }
  return s;
}

}  // namespace prolit::lit
