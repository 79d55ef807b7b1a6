#include <prolit/estimator/net/train.h>

#include <prolit/core/error.h>
#include <prolit/core/sha256.h>
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/net/seg_eval.h>
#include <prolit/io/checked_json.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/version.h>

#include <fmt/format.h>
#include <tbb/parallel_for.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numeric>
#include <optional>

namespace prolit::lit {

using json = nlohmann::json;
using Clock = std::chrono::steady_clock;

LossTerms litLoss(const NetworkOutput& out, const Targets& t, const LossWeights& w) {
  LossTerms r;
  const torch::Tensor classWeights = torch::tensor(std::vector<float>(w.classes.begin(), w.classes.end()), out.seg.options());
  r.seg = torch::nn::functional::cross_entropy(out.seg, t.seg, torch::nn::functional::CrossEntropyFuncOptions().weight(classWeights));
  if (t.mask.any().item<bool>()) {
    const torch::Tensor diff = out.offset - t.offset;                        // [B, 2, H, W]
    const torch::Tensor mask2 = t.mask.unsqueeze(1).expand_as(diff);
    r.pos = diff.abs().masked_select(mask2).mean();
    const torch::Tensor target = torch::exp(-w.tau * diff.norm(2, 1)).detach();  // [B, H, W]
    r.conf = (out.conf.squeeze(1) - target).abs().masked_select(t.mask).mean();
  } else {
    r.pos = r.conf = torch::zeros({}, out.seg.options());
  }
  r.total = w.seg * r.seg + w.pos * r.pos + w.conf * r.conf;
  if (out.classLogits.defined() && t.objectClass.defined() && (t.objectClass != kNoClassTarget).any().item<bool>()) {
    r.objectClass = torch::nn::functional::cross_entropy(out.classLogits, t.objectClass,
                                                         torch::nn::functional::CrossEntropyFuncOptions().ignore_index(kNoClassTarget));
    r.total = r.total + w.objectClass * r.objectClass;
  } else {
    r.objectClass = torch::zeros({}, out.seg.options());
  }
  return r;
}

namespace {

uint64_t mix(uint64_t a, uint64_t b, uint64_t c) {  // splitmix64 over a key triple
  uint64_t z = a * 0x9E3779B97F4A7C15ull ^ (b + 0x632BE59BD9B4E019ull) * 0xBF58476D1CE4E5B9ull ^ (c + 0x2545F4914F6CDD1Dull) * 0x94D049BB133111EBull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

struct TrainingFrame {
  fs::path dir;
  std::optional<LightFieldExample> cached;
  LightFieldExample load() const { return cached ? *cached : readExample(io::readFrameRecord(dir)); }
};

struct TrainingSet {
  std::vector<TrainingFrame> frames;
  std::vector<size_t> training, validation;
  int rows = 0, cols = 0, width = 0, height = 0;
  json datasets = json::array();
  std::vector<ObjectClass> classes;  ///< the class head's (empty without one)
};

TrainingSet openTrainingSet(const TrainOptions& o) {
  TrainingSet s;
  // A dataset is known by its identity (the bytes of its dataset.json), a frame by its content (the
  // digest of its checksums file, else its resolved folder): the same data named twice, by
  // another spelling or as a copy, would put validation frames into training.
  std::map<std::string, fs::path> datasetByIdentity, frameByContent;
  for (const fs::path& d : o.datasets) {
    const io::DatasetRecord ds = io::readDatasetRecord(d);
    Sha256 h;
    h.update(io::readFile(d / "dataset.json", 64 << 20));
    const std::string identity = h.hexDigest();
    if (auto [it, fresh] = datasetByIdentity.emplace(identity, d); !fresh)
      throw Error(d.string(), fmt::format("is the same dataset as {} (identical dataset.json): give each dataset once", it->second.string()));
    s.datasets.push_back({{"path", d.string()}, {"dataset_json_sha256", identity}, {"frames", ds.frames.size()}});
    for (int64_t k : ds.frames) {
      if (o.maxFrames > 0 && int64_t(s.frames.size()) >= o.maxFrames) break;
      const fs::path dir = ds.frameDir(k);
      std::string key;
      if (io::isRegularFileNotLink(dir / "checksums.sha256")) {
        Sha256 f;
        f.update(io::readFile(dir / "checksums.sha256", 64 << 20));
        key = "content " + f.hexDigest();
      } else {
        key = "folder " + fs::weakly_canonical(fs::absolute(dir)).string();
      }
      if (auto [it, fresh] = frameByContent.emplace(key, dir); !fresh)
        throw Error(dir.string(), fmt::format("is the same frame as {}: a frame given twice could be both a training and a validation frame",
                                              it->second.string()));
      s.frames.push_back({dir, std::nullopt});
    }
  }
  if (s.frames.empty()) throw Error("", "train: the datasets list no frames");
  // Every frame must have the same rig shape and image size (one network input shape).
  std::vector<io::FrameRecord> records(s.frames.size());
  tbb::parallel_for(size_t(0), s.frames.size(), [&](size_t i) { records[i] = io::readFrameRecord(s.frames[i].dir); });
  const RigSpec& first = records[0].rig.spec();
  s.rows = first.rows;
  s.cols = first.cols;
  s.width = first.width;
  s.height = first.height;
  for (const io::FrameRecord& r : records) {
    const RigSpec& sp = r.rig.spec();
    if (sp.rows != s.rows || sp.cols != s.cols || sp.width != s.width || sp.height != s.height)
      throw Error("", fmt::format("{}: {}x{} views of {}x{} px, but {} has {}x{} of {}x{}: one model needs one input shape", r.dir.string(),
                              sp.rows, sp.cols, sp.width, sp.height, records[0].dir.string(), s.rows, s.cols, s.width, s.height));
    if (!r.hasLabels(r.rig.centreView())) throw Error("", fmt::format("{}: the centre view has no labels to train on", r.dir.string()));
  }
  if (o.classHead) s.classes = labelledClasses(records, "train --class-head");
  // Split: a seeded shuffle, the first part validates.
  std::vector<size_t> order(s.frames.size());
  std::iota(order.begin(), order.end(), 0);
  std::mt19937_64 rng(mix(o.seed, 0x5917, 0));
  for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[rng() % i]);
  size_t nVal = size_t(std::llround(o.valFraction * double(order.size())));
  if (o.valFraction > 0 && nVal == 0 && order.size() > 1) nVal = 1;
  if (nVal >= order.size()) throw Error("", fmt::format("--val-fraction {} leaves no training frames out of {}", o.valFraction, order.size()));
  s.validation.assign(order.begin(), order.begin() + ptrdiff_t(nVal));
  s.training.assign(order.begin() + ptrdiff_t(nVal), order.end());
  std::sort(s.validation.begin(), s.validation.end());
  // Cache decoded light fields up to the budget (frames in index order).
  const int64_t bytesPerFrame = int64_t(s.width) * s.height * (3 * s.rows * s.cols + 1 + 8 + 2);
  const size_t cacheable = size_t(std::min<int64_t>(int64_t(s.frames.size()), o.cacheMegabytes * (1 << 20) / std::max<int64_t>(1, bytesPerFrame)));
  tbb::parallel_for(size_t(0), cacheable, [&](size_t i) { s.frames[i].cached = readExample(records[i]); });
  // Read every frame once, so that a bad label file fails now, not in epoch 7.
  tbb::parallel_for(cacheable, s.frames.size(), [&](size_t i) { (void)readExample(records[i]); });
  return s;
}

json optionsJson(const TrainOptions& o, const TrainingSet& s, const json& init) {
  json j = {{"arch", o.net.arch},         {"front_end", o.net.frontEnd},       {"epochs", o.epochs},
          {"batch", o.batch},           {"crop", o.crop},                    {"val_fraction", o.valFraction},
          {"max_frames", o.maxFrames},  {"seed", o.seed},                    {"augment", o.augment},
          {"class_weights", o.classWeighting},
          {"learning_rate", o.learningRate}, {"final_learning_rate", o.finalLearningRate}, {"weight_decay", o.weightDecay},
          {"datasets", s.datasets},     {"frames", {{"training", s.training.size()}, {"validation", s.validation.size()}}}};
  // Keys added after 2026-12-20 appear only when used, so that --resume accepts older folders.
  if (o.classHead) j["class_head"] = true;
  if (o.sensorAugment) j["sensor_augment"] = cameraSensorRangesRecord(*o.sensorAugment);
  if (!init.is_null()) j["init"] = init;
  return j;
}

constexpr const char* kTrainMarker = "train.json";

std::string csvOf(const std::vector<EpochRecord>& h) {
  std::string s =
      "epoch,learning_rate,loss,seg_loss,pos_loss,conf_loss,samples_per_s,seconds,val_miou,val_gacc,val_mean_bf,val_centre_error_px,"
      "class_loss,val_class_accuracy\n";
  for (const EpochRecord& e : h)
    s += fmt::format("{},{:.6g},{:.6f},{:.6f},{:.6f},{:.6f},{:.3f},{:.1f},{:.6f},{:.6f},{:.6f},{:.4f},{:.6f},{:.6f}\n", e.epoch, e.learningRate,
                     e.loss, e.segLoss, e.posLoss, e.confLoss, e.samplesPerSecond, e.seconds, e.valMiou, e.valGacc, e.valMeanBf,
                     e.valCentreErrorPx, e.classLoss, e.valClassAccuracy);
  return s;
}

json historyJson(const std::vector<EpochRecord>& h) {
  json a = json::array();
  auto num = [](double v) { return std::isfinite(v) ? json(v) : json(nullptr); };
  for (const EpochRecord& e : h)
    a.push_back({{"epoch", e.epoch}, {"learning_rate", e.learningRate}, {"loss", e.loss}, {"seg_loss", e.segLoss}, {"pos_loss", e.posLoss},
                 {"conf_loss", e.confLoss}, {"samples_per_s", e.samplesPerSecond}, {"seconds", e.seconds}, {"val_miou", num(e.valMiou)},
                 {"val_gacc", num(e.valGacc)}, {"val_mean_bf", num(e.valMeanBf)}, {"val_centre_error_px", num(e.valCentreErrorPx)},
                 {"class_loss", e.classLoss}, {"val_class_accuracy", num(e.valClassAccuracy)}});
  return a;
}

std::vector<EpochRecord> historyFrom(const json& a) {
  std::vector<EpochRecord> h;
  auto num = [](const json& v) { return v.is_null() ? std::nan("") : v.get<double>(); };
  for (const json& e : a) {
    h.push_back({e.at("epoch").get<int>(), e.at("learning_rate").get<double>(), e.at("loss").get<double>(), e.at("seg_loss").get<double>(),
                 e.at("pos_loss").get<double>(), e.at("conf_loss").get<double>(), e.at("samples_per_s").get<double>(),
                 e.at("seconds").get<double>(), num(e.at("val_miou")), num(e.at("val_gacc")), num(e.at("val_mean_bf")),
                 num(e.at("val_centre_error_px"))});
    // Absent in a checkpoint written before the class head (2026-12-21).
    h.back().classLoss = e.value("class_loss", 0.0);
    h.back().valClassAccuracy = num(e.value("val_class_accuracy", json()));
  }
  return h;
}

std::string duration(double s) {
  const int64_t t = int64_t(std::max(0.0, s));
  return t >= 3600 ? fmt::format("{}h{:02}m", t / 3600, t / 60 % 60) : fmt::format("{}m{:02}s", t / 60, t % 60);
}

}  // namespace

// Every file `train` writes in the model folder (besides epoch-NNNNN.pt in checkpoint/).
constexpr const char* kTrainOutputs[] = {kTrainMarker, kModelWeightsFile, kModelSidecarFile, "train.csv", "train.png", "checkpoint/state.json"};

// epoch-NNNNN.pt as the checkpoint writer names it ({:05}: five digits, six for epoch 100000).
bool isCheckpointName(const std::string& name) {
  if (name.size() < 14 || name.size() > 15 || name.rfind("epoch-", 0) != 0 || name.substr(name.size() - 3) != ".pt") return false;
  return std::all_of(name.begin() + 6, name.end() - 3, [](char c) { return c >= '0' && c <= '9'; });
}

// Nothing prolit writes or deletes in a model folder may be reached through a link it did not
// make, or replace something that is not a regular file: the folder, checkpoint/ and every output
// are checked before anything is written.
void checkModelFolderForResume(const fs::path& out, const std::string& shown) {
  std::error_code ec;
  if (!fs::is_directory(fs::symlink_status(out, ec))) throw Error(shown, "--resume: is not a folder (or is a link)");
  const fs::file_status ck = fs::symlink_status(out / "checkpoint", ec);
  if (fs::exists(ck) && !fs::is_directory(ck))
    throw Error((out / "checkpoint").string(), "is a link or not a folder: refusing to write or delete through it");
  for (const char* name : kTrainOutputs) {
    const fs::file_status st = fs::symlink_status(out / name, ec);
    if (fs::exists(st) && !fs::is_regular_file(st))
      throw Error((out / name).string(), "is a link or not a regular file: refusing to replace it");
  }
  if (fs::is_directory(ck))
    for (const auto& e : fs::directory_iterator(out / "checkpoint"))
      if (isCheckpointName(e.path().filename().string()) && !fs::is_regular_file(e.symlink_status()))
        throw Error(e.path().string(), "is a link or not a regular file: refusing to replace or delete it");
}

// A number the optimiser reads: finite and in [lo, hi].
void checkFinite(double v, double lo, double hi, const char* name) {
  if (!std::isfinite(v) || v < lo || v > hi) throw Error("", fmt::format("{} {}: expected a finite number in [{}, {}]", name, v, lo, hi));
}

std::vector<EpochRecord> trainModel(const TrainOptions& o) {
  // Every option is checked before anything is created, so a refused run leaves nothing behind.
  checkFinite(o.learningRate, 1e-12, 10.0, "--lr");
  checkFinite(o.finalLearningRate, 0.0, 10.0, "--final-lr");
  checkFinite(o.weightDecay, 0.0, 1.0, "weight decay");
  if (o.crop < 0 || o.crop > 65536) throw Error("", fmt::format("--crop {}: expected 0..65536", o.crop));
  if (o.maxFrames < 0) throw Error("", fmt::format("--max-frames {}: expected >= 0", o.maxFrames));
  if (o.cacheMegabytes < 0) throw Error("", fmt::format("--cache-mb {}: expected >= 0", o.cacheMegabytes));
  if (o.stopAfterEpochs < 0) throw Error("", fmt::format("--stop-after {}: expected >= 0", o.stopAfterEpochs));
  if (o.epochs < 1 || o.epochs > 100000) throw Error("", fmt::format("--epochs {}: expected 1..100000", o.epochs));
  if (o.batch < 1 || o.batch > 4096) throw Error("", fmt::format("--batch {}: expected 1..4096", o.batch));
  if (!(o.valFraction >= 0 && o.valFraction < 1)) throw Error("", fmt::format("--val-fraction {}: expected [0, 1)", o.valFraction));
  if (o.datasets.empty()) throw Error("", "train: no dataset given");
  if (o.out.empty()) throw Error("", "train: --out is required");
  const torch::Device device = parseDevice(o.device);
  // The model folder: a new folder, or the one being resumed; never an input or inside one.
  const fs::path out = fs::absolute(o.out).lexically_normal();
  for (const fs::path& d : o.datasets) {
    const fs::path in = fs::weakly_canonical(fs::absolute(d));
    const fs::path outCanon = fs::weakly_canonical(out);
    auto inside = [](const fs::path& a, const fs::path& b) {  // a == b or a below b
      auto [ia, ib] = std::mismatch(a.begin(), a.end(), b.begin(), b.end());
      return ib == b.end();
    };
    if (inside(outCanon, in) || inside(in, outCanon))
      throw Error("", fmt::format("--out {}: is, contains or lies inside the input dataset {}", o.out.string(), d.string()));
  }
  std::error_code ec;
  if (fs::is_symlink(out, ec)) throw Error("", fmt::format("--out {}: is a symbolic link", o.out.string()));
  if (o.resume) {
    if (!io::isRegularFileNotLink(out / kTrainMarker))
      throw Error("", fmt::format("--resume: {} is not a model folder of `prolit train` (no {})", o.out.string(), kTrainMarker));
    checkModelFolderForResume(out, o.out.string());
  } else if (fs::exists(out, ec)) {
    throw Error("", fmt::format("--out {}: already exists (use --resume to continue its training, or choose a new folder)", o.out.string()));
  }
  NetworkConfig netConfig = o.net;
  TrainingSet set = openTrainingSet(o);
  netConfig.rigRows = set.rows;
  netConfig.rigCols = set.cols;
  netConfig.objectClasses = int(set.classes.size());
  netConfig.check("train");
  std::optional<LoadedModel> initModel;
  json initRecord;
  if (!o.init.empty()) {
    initModel = loadModel(o.init);
    initRecord = {{"path", o.init.string()}, {"weights_sha256", initModel->info.weightsSha256}};
  }
  const json options = optionsJson(o, set, initRecord);
  std::vector<const LightFieldExample*> counted;
  std::vector<LightFieldExample> uncached;
  for (size_t i : set.training) {
    if (set.frames[i].cached)
      counted.push_back(&*set.frames[i].cached);
    else if (uncached.size() < 64)
      uncached.push_back(set.frames[i].load());
  }
  for (const LightFieldExample& e : uncached) counted.push_back(&e);
  const auto counts = classCounts(counted);
  LossWeights weights;
  weights.classes = classWeights(counts, o.classWeighting);

  if (o.threads > 0) torch::set_num_threads(o.threads);
  torch::manual_seed(o.seed);
  ModelInfo info;
  info.net = netConfig;
  info.imageWidth = set.width;
  info.imageHeight = set.height;
  info.classWeights = weights.classes;
  info.objectClasses = set.classes;
  LitNetwork net(netConfig);
  if (initModel) initialiseFrom(net, *initModel, "--init " + o.init.string());
  net->to(device);
  torch::optim::Adam optimizer(net->parameters(), torch::optim::AdamOptions(o.learningRate).weight_decay(o.weightDecay));
  std::vector<EpochRecord> history;

  const fs::path checkpointDir = out / "checkpoint";
  if (o.resume) {
    const json marker = io::readJsonFile(out / kTrainMarker, 16 << 20);
    if (!marker.is_object() || marker.value("format", json()) != "prolit-train" || !marker.contains("options"))
      throw Error((out / kTrainMarker).string(), "is not the record of `prolit train` (format prolit-train with its options)");
    json expected = options;
    if (marker.value("options", json()) != expected) {
      std::string diff;
      for (auto& [k, v] : expected.items())
        if (!marker["options"].contains(k) || marker["options"][k] != v)
          diff += fmt::format(" {} (was {}, now {})", k, marker["options"].value(k, json()).dump(), v.dump());
      throw Error("", fmt::format("--resume: {} was trained with other options or data:{}", o.out.string(), diff));
    }
    const fs::path statePath = checkpointDir / "state.json";
    if (fs::exists(statePath)) {
      const json state = io::readJsonFile(statePath, 64 << 20);
      const io::Reader r{statePath.string()};
      const std::string file = r.string(r.at(state, "file", "file"), "file");
      if (!isCheckpointName(file)) throw Error(r.where("file"), fmt::format("'{}' is not a checkpoint name (epoch-NNNNN.pt)", file));
      const std::string sha = r.string(r.at(state, "sha256", "sha256"), "sha256");
      const fs::path ckpt = checkpointDir / file;
      if (!io::isRegularFileNotLink(ckpt)) throw Error(ckpt.string(), "missing, a link or not a regular file");
      const std::string bytes = io::readFile(ckpt, uint64_t(4) << 30);
      Sha256 h;
      h.update(bytes);
      if (h.hexDigest() != sha)
        throw Error("", fmt::format("{}: does not match {} (interrupted write or tampering)", ckpt.string(), statePath.string()));
      try {
        torch::serialize::InputArchive archive, modelArchive, optimizerArchive;
        archive.load_from(bytes.data(), bytes.size());
        archive.read("model", modelArchive);
        archive.read("optimizer", optimizerArchive);
        net->load(modelArchive);
        optimizer.load(optimizerArchive);
      } catch (const c10::Error& e) {
        throw Error("", fmt::format("{}: cannot be read ({})", ckpt.string(), std::string(e.what_without_backtrace()).substr(0, 200)));
      }
      try {
        history = historyFrom(state.at("history"));
      } catch (const json::exception& e) {
        throw Error(statePath.string(), fmt::format("malformed history ({})", e.what()));
      }
      if (!o.quiet) fmt::print(stderr, "train: resuming {} after epoch {}\n", o.out.string(), history.size());
    }
  } else {
    fs::create_directories(out);
    io::writeFileAtomic(out / kTrainMarker, json{{"format", "prolit-train"}, {"prolit_version", PROLIT_VERSION}, {"options", options}}.dump(2) + "\n");
  }
  info.training = options;
  info.training["class_pixel_counts"] = counts;
  if (!o.quiet)
    fmt::print(stderr, "train: {} ({} front end), {}x{} views of {}x{} px, {} training + {} validation frames, {} parameters, class weights {:.3f}\n",
               netConfig.arch, netConfig.frontEnd, set.rows, set.cols, set.width, set.height, set.training.size(), set.validation.size(),
               net->parameterCount(), fmt::join(weights.classes, " "));

  const size_t n = set.training.size();
  const int64_t stepsPerEpoch = int64_t((n + size_t(o.batch) - 1) / size_t(o.batch));
  const int64_t totalSteps = stepsPerEpoch * o.epochs;
  const bool tty = isatty(2);
  const int startEpoch = int(history.size());
  for (int epoch = int(history.size()); epoch < o.epochs; ++epoch) {
    net->train();
    std::vector<size_t> order = set.training;
    std::mt19937_64 shuffle(mix(o.seed, uint64_t(epoch), 0x0DE5));
    for (size_t i = order.size(); i > 1; --i) std::swap(order[i - 1], order[shuffle() % i]);
    const auto start = Clock::now();
    auto lastPrint = start;
    double sumLoss = 0, sumSeg = 0, sumPos = 0, sumConf = 0, sumClass = 0, lr = o.learningRate;
    int64_t samples = 0;
    for (int64_t step = 0; step < stepsPerEpoch; ++step) {
      const size_t begin = size_t(step) * size_t(o.batch), end = std::min(n, begin + size_t(o.batch));
      const size_t b = end - begin;
      std::vector<torch::Tensor> inputs(b);
      std::vector<Targets> targets(b);
      tbb::parallel_for(size_t(0), b, [&](size_t j) {
        const size_t frame = order[begin + j];
        const LightFieldExample ex = set.frames[frame].load();
        std::mt19937_64 rng(mix(o.seed, uint64_t(epoch) + 1, frame));
        const Augmentation a = Augmentation::draw(ex, o.crop, o.augment, o.augment, rng, o.sensorAugment ? &*o.sensorAugment : nullptr);
        inputs[j] = augmentedInput(ex, a);
        targets[j] = augmentedTargets(ex, a, set.width, set.height, set.classes);
      });
      std::vector<torch::Tensor> segs, offs, masks, objectClasses;
      for (const Targets& t : targets) {
        segs.push_back(t.seg);
        offs.push_back(t.offset);
        masks.push_back(t.mask);
        if (t.objectClass.defined()) objectClasses.push_back(t.objectClass);
      }
      Targets batchTargets{torch::stack(segs).to(device), torch::stack(offs).to(device), torch::stack(masks).to(device), {}};
      if (!objectClasses.empty()) batchTargets.objectClass = torch::stack(objectClasses).to(device);
      const int64_t globalStep = int64_t(epoch) * stepsPerEpoch + step;
      lr = o.finalLearningRate + 0.5 * (o.learningRate - o.finalLearningRate) * (1 + std::cos(M_PI * double(globalStep) / double(totalSteps)));
      for (auto& group : optimizer.param_groups()) static_cast<torch::optim::AdamOptions&>(group.options()).lr(lr);
      const NetworkOutput outNet = net->forward(torch::stack(inputs).to(device));
      const LossTerms loss = litLoss(outNet, batchTargets, weights);
      optimizer.zero_grad();
      loss.total.backward();
      optimizer.step();
      const double l = loss.total.item<double>();
      if (!std::isfinite(l)) throw Error("", fmt::format("train: the loss became {} at epoch {} step {} (try a lower learning rate)", l, epoch + 1, step + 1));
      sumLoss += l * double(b);
      sumSeg += loss.seg.item<double>() * double(b);
      sumPos += loss.pos.item<double>() * double(b);
      sumConf += loss.conf.item<double>() * double(b);
      sumClass += loss.objectClass.item<double>() * double(b);
      samples += int64_t(b);
      const auto now = Clock::now();
      if (!o.quiet && (now - lastPrint > std::chrono::seconds(tty ? 1 : 30) || step + 1 == stepsPerEpoch)) {
        lastPrint = now;
        const double elapsed = std::chrono::duration<double>(now - start).count();
        const double rate = double(samples) / std::max(1e-9, elapsed);
        const double remaining = (double(totalSteps - globalStep - 1) * o.batch) / std::max(1e-9, rate);
        const int filled = int(20 * (step + 1) / stepsPerEpoch);
        fmt::print(stderr, "{}train: epoch {}/{} [{:<20}] {}/{} loss {:.4f} {:.1f} samples/s ETA {}{}", tty ? "\r" : "", epoch + 1, o.epochs,
                   std::string(size_t(filled), '='), step + 1, stepsPerEpoch, sumLoss / double(samples), rate, duration(remaining),
                   tty ? "" : "\n");
      }
    }
    EpochRecord rec;
    rec.epoch = epoch + 1;
    rec.learningRate = lr;
    rec.loss = sumLoss / double(samples);
    rec.segLoss = sumSeg / double(samples);
    rec.posLoss = sumPos / double(samples);
    rec.confLoss = sumConf / double(samples);
    rec.classLoss = sumClass / double(samples);
    rec.seconds = std::chrono::duration<double>(Clock::now() - start).count();
    rec.samplesPerSecond = double(samples) / std::max(1e-9, rec.seconds);
    if (!set.validation.empty()) {
      LoadedModel m{info, net};
      SegmentationScores scores;
      for (size_t i : set.validation) {
        const LightFieldExample ex = set.frames[i].load();
        scores.add(segment(m, ex, device), ex, info.objectClasses);
      }
      rec.valMiou = scores.confusion().meanIou();
      rec.valGacc = scores.confusion().globalAccuracy();
      rec.valClassAccuracy = scores.objectClassAccuracy();
      rec.valMeanBf = scores.meanBf();
      const json r = scores.report();
      rec.valCentreErrorPx = r["centre_error_px"]["mean"].is_null() ? std::nan("") : r["centre_error_px"]["mean"].get<double>();
      net->train();
    }
    history.push_back(rec);
    if (!o.quiet) {
      const bool head = !set.classes.empty();
      std::string val = set.validation.empty() ? std::string()
                                               : fmt::format(" val mIoU {:.4f} gAcc {:.4f} BF {:.4f} centre {:.2f} px,", rec.valMiou,
                                                             rec.valGacc, rec.valMeanBf, rec.valCentreErrorPx);
      if (head && !set.validation.empty()) val += fmt::format(" class {:.4f},", rec.valClassAccuracy);
      fmt::print(stderr, "{}train: epoch {}/{} loss {:.4f} (seg {:.4f} pos {:.4f} conf {:.4f}{}){} {:.1f} samples/s\n", tty ? "\n" : "",
                 rec.epoch, o.epochs, rec.loss, rec.segLoss, rec.posLoss, rec.confLoss,
                 head ? fmt::format(" class {:.4f}", rec.classLoss) : std::string(), val, rec.samplesPerSecond);
    }
    // Checkpoint (weights + optimizer in one archive, then the state that names it), then the
    // usable model of this epoch, the curves and the CSV.
    fs::create_directories(checkpointDir);
    torch::serialize::OutputArchive archive, modelArchive, optimizerArchive;
    net->save(modelArchive);
    optimizer.save(optimizerArchive);
    archive.write("model", modelArchive);
    archive.write("optimizer", optimizerArchive);
    std::ostringstream bytes;
    archive.save_to(bytes);
    const std::string file = fmt::format("epoch-{:05}.pt", rec.epoch);
    io::writeFileAtomic(checkpointDir / file, bytes.str());
    Sha256 h;
    h.update(bytes.str());
    io::writeFileAtomic(checkpointDir / "state.json",
                        json{{"file", file}, {"sha256", h.hexDigest()}, {"history", historyJson(history)}}.dump(2) + "\n");
    // Only this run's own older checkpoints go: regular files named epoch-NNNNN.pt.
    for (const auto& entry : fs::directory_iterator(checkpointDir))
      if (isCheckpointName(entry.path().filename().string()) && entry.path().filename() != file && fs::is_regular_file(entry.symlink_status()))
        fs::remove(entry.path());
    info.training["epochs_done"] = rec.epoch;
    info.training["history"] = historyJson(history);
    net->to(torch::kCPU);
    saveModel(out, info, net);
    net->to(device);
    io::writeFileAtomic(out / "train.csv", csvOf(history));
    writeTrainingPlot(out / "train.png", history);
    if (o.stopAfterEpochs > 0 && rec.epoch - startEpoch >= o.stopAfterEpochs && rec.epoch < o.epochs) {
      if (!o.quiet) fmt::print(stderr, "train: stopped after {} epochs of this run (--stop-after); continue with --resume\n", o.stopAfterEpochs);
      break;
    }
  }
  return history;
}

}  // namespace prolit::lit
