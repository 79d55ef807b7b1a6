// `prolit train`, `prolit segment` and `prolit eval-seg`: the LIT stage-1 network (docs/estimator.md).
// Built with libtorch (PROLIT_WITH_TORCH); without it the commands exist and say so.
#include "commands.h"

#include <prolit/core/error.h>

#ifdef PROLIT_WITH_TORCH
#include <prolit/estimator/net/mask_classifier.h>
#include <prolit/estimator/net/model.h>
#include <prolit/estimator/net/seg_eval.h>
#include <prolit/estimator/net/train.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/io/output_folder.h>
#include <prolit/version.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <map>
#include <thread>
#endif

#include <memory>

namespace prolit::cli {

#ifdef PROLIT_WITH_TORCH
// torch's intra-op threads: --threads, else the scheduler's share (defaultThreads), else every
// core (torch's own default here is one thread).
int torchThreads(int requested) {
  int n = requested > 0 ? requested : defaultThreads();
  if (n <= 0) n = int(std::max(1u, std::thread::hardware_concurrency()));
  torch::set_num_threads(n);
  return n;
}

namespace {

namespace fs = std::filesystem;

// The LIT-S model that ships with prolit (assets/models/lit-s/README.md says how it was made).
using json = nlohmann::json;


// One light field to segment: a prolit frame, or a folder of sub-aperture images.
struct SegmentInput {
  std::string name;  // output sub-folder ("" for a single input)
  fs::path dir;
  bool isFrame = true;
};

// A plain folder of sub-aperture images (io::findSubApertureViews: view_r{row}_c{col}.png or
// Sub{i}_{j}.png); a full grid is required.
lit::LightFieldExample readSubApertureFolder(const fs::path& dir) {
  const io::SubApertureFolder found = io::findSubApertureViews(dir);
  const int rows = found.rows, cols = found.cols;
  const io::ImageShape shape = io::readImageShape(found.views.front());
  if (int64_t(shape.width) * shape.height * rows * cols > kMaxLightFieldPixels)
    fail(dir.string(), "{} views of {} x {} px are more than the light-field limit of {} pixels", rows * cols, shape.width, shape.height,
         kMaxLightFieldPixels);
  lit::LightFieldExample ex;
  ex.rows = rows;
  ex.cols = cols;
  for (size_t k = 0; k < found.views.size(); ++k) {
    const fs::path& path = found.views[k];
    const io::Image<uint8_t> img = io::readImage<uint8_t>(path, 3);
    if (ex.width == 0) {
      ex.width = img.width;
      ex.height = img.height;
      ex.rgb.resize(size_t(ex.width) * ex.height * 3 * size_t(rows * cols));
    }
    if (img.width != ex.width || img.height != ex.height)
      fail(path.string(), "is {}x{}, the other views {}x{}", img.width, img.height, ex.width, ex.height);
    std::copy(img.pixels.begin(), img.pixels.end(), ex.rgb.begin() + ptrdiff_t(k * img.pixels.size()));
  }
  return ex;
}

std::vector<SegmentInput> segmentInputs(const fs::path& in) {
  if (fs::exists(in / "dataset.json")) {
    const io::DatasetRecord ds = io::readDatasetRecord(in);
    std::vector<SegmentInput> r;
    for (int64_t k : ds.frames) r.push_back({"frames/" + io::frameFolderName(k), ds.frameDir(k), true});
    return r;
  }
  if (fs::exists(in / "frame.json")) return {{"", in, true}};
  return {{"", in, false}};
}

// The centre view with transparent pixels tinted green, boundary red, and the strongest 100 votes
// as yellow dots.
std::vector<uint8_t> overlay(const lit::LightFieldExample& ex, const lit::Segmentation& s) {
  const int centre = (ex.rows / 2) * ex.cols + ex.cols / 2;
  const size_t n = size_t(ex.width) * ex.height;
  std::vector<uint8_t> px(ex.rgb.begin() + ptrdiff_t(3 * n * size_t(centre)), ex.rgb.begin() + ptrdiff_t(3 * n * size_t(centre + 1)));
  for (size_t i = 0; i < n; ++i) {
    if (s.labels[i] == lit::kLabelTransparent) {
      px[3 * i] = uint8_t(px[3 * i] / 2);
      px[3 * i + 1] = uint8_t(px[3 * i + 1] / 2 + 127);
      px[3 * i + 2] = uint8_t(px[3 * i + 2] / 2);
    } else if (s.labels[i] == lit::kLabelBoundary) {
      px[3 * i] = 255;
      px[3 * i + 1] = uint8_t(px[3 * i + 1] / 3);
      px[3 * i + 2] = uint8_t(px[3 * i + 2] / 3);
    }
  }
  for (const lit::CentreVote& v : lit::strongestVotes(s.votes([](int, int) { return true; }), 100)) {
    const int x = int(std::lround(v.centre.x())), y = int(std::lround(v.centre.y()));
    if (x < 0 || y < 0 || x >= ex.width || y >= ex.height) continue;
    const size_t i = size_t(y) * ex.width + x;
    px[3 * i] = 255;
    px[3 * i + 1] = 255;
    px[3 * i + 2] = 0;
  }
  return px;
}

struct SegmentCommand {
  std::string input, model, out, device = "cpu";
  TtaOptionValues tta;
  int threads = 0;
  bool overwrite = false;
  void run() {
    torchThreads(threads);
    const lit::TestTimeAugmentation augmentation = lit::parseTestTimeAugmentation(tta.tta, "--tta");
    const lit::TtaVotes votes = lit::parseTtaVotes(tta.votes, "--tta-votes");
    lit::LoadedModel m = lit::loadModel(model);
    const torch::Device dev = lit::parseDevice(device);
    const auto inputs = segmentInputs(input);
    io::OutputFolder folder(out, overwrite, {fs::path(input), fs::path(model)}, "segment");
    json frames = json::array();
    for (const SegmentInput& in : inputs) {
      lit::LightFieldExample ex;
      if (in.isFrame) {
        const io::FrameRecord rec = io::readFrameRecord(in.dir);
        m.info.checkInput(rec.rig.spec().rows, rec.rig.spec().cols, in.dir.string());
        ex = lit::readExample(rec, false);
      } else {
        ex = readSubApertureFolder(in.dir);
        m.info.checkInput(ex.rows, ex.cols, in.dir.string());
      }
      const lit::Segmentation s = lit::segment(m, ex, dev, augmentation, votes);
      const fs::path dir = folder.staging() / in.name;
      fs::create_directories(dir);
      io::writeImage(dir / "segmentation.png", s.width, s.height, 1, s.labels.data());
      std::vector<float> votes(size_t(s.width) * s.height * 3);
      for (size_t i = 0; i < s.labels.size(); ++i) {
        votes[3 * i] = s.centres[2 * i];
        votes[3 * i + 1] = s.centres[2 * i + 1];
        votes[3 * i + 2] = s.confidence[i];
      }
      io::writeImage(dir / "centre_votes.exr", s.width, s.height, 3, votes.data());
      if (s.objectClasses > 0) {
        // 0 where the segmentation is background, else 1 + the most probable class's index.
        std::vector<uint16_t> cls(s.labels.size(), 0);
        const size_t k = size_t(s.objectClasses);
        for (size_t i = 0; i < cls.size(); ++i) {
          if (s.labels[i] == lit::kLabelBackground) continue;
          const float* p = s.classProbability.data() + i * k;
          cls[i] = uint16_t(1 + (std::max_element(p, p + k) - p));
        }
        io::writeImage(dir / "classes.png", s.width, s.height, 1, cls.data());
      }
      const std::vector<uint8_t> ov = overlay(ex, s);
      io::writeImage(dir / "overlay.png", s.width, s.height, 3, ov.data());
      int64_t transparent = 0;
      for (uint8_t l : s.labels) transparent += l == lit::kLabelTransparent;
      frames.push_back({{"input", in.dir.string()}, {"output", in.name.empty() ? "." : in.name}, {"transparent_pixels", transparent}});
      fmt::print(stderr, "segment: {} ({} transparent pixels)\n", in.dir.string(), transparent);
    }
    json doc = {{"format", "prolit-segmentation"}, {"prolit_version", PROLIT_VERSION}, {"model", model}, {"tta", tta.tta}, {"tta_votes", tta.tta != "off" ? json(tta.votes) : json(nullptr)},
                {"files", {{"segmentation.png", "uint8 per pixel: 0 background, 1 transparent, 2 boundary (centre view)"},
                           {"centre_votes.exr", "float RGB: voted centre x, y (px, OpenCV) and confidence; meaningful where segmentation is 1"},
                           {"overlay.png", "centre view, transparent green, boundary red, strongest 100 votes yellow"}}},
                {"frames", frames}};
    if (!m.info.objectClasses.empty()) {
      doc["files"]["classes.png"] = "uint16 per pixel: 0 where segmentation is 0, else 1 + the index in object_classes of the class head's most probable class";
      json classes = json::array();
      for (const lit::ObjectClass& c : m.info.objectClasses) classes.push_back({{"name", c.name}, {"class_id", c.classId}});
      doc["object_classes"] = classes;
    }
    io::writeFileAtomic(folder.staging() / "segment.json", doc.dump(2) + "\n");
    folder.commit();
    fmt::print("segmentation: {}\n", folder.target().string());
  }
};

struct EvalSegCommand {
  std::string dataset, model, out, device = "cpu";
  TtaOptionValues tta;
  int threads = 0;
  bool overwrite = false;
  void run() {
    torchThreads(threads);
    const lit::TestTimeAugmentation augmentation = lit::parseTestTimeAugmentation(tta.tta, "--tta");
    const lit::TtaVotes votes = lit::parseTtaVotes(tta.votes, "--tta-votes");
    lit::LoadedModel m = lit::loadModel(model);
    const torch::Device dev = lit::parseDevice(device);
    const io::DatasetRecord ds = io::readDatasetRecord(dataset);
    fs::path target;
    if (!out.empty()) {
      target = out;
      // Everything about the report file is checked before the evaluation runs: its folder exists,
      // and an existing file is replaced only with --overwrite and only if it is an eval-seg report.
      std::error_code ec;
      const fs::path parent = fs::absolute(target).parent_path();
      if (!fs::is_directory(parent, ec)) fail(out, "its folder {} does not exist", parent.string());
      if (fs::exists(fs::symlink_status(target, ec))) {
        if (!overwrite) fail(out, "already exists (use --overwrite to replace it)");
        io::checkReportFile(target, "prolit-segmentation-report");
      }
      // Never into the dataset or the model folder: an unlisted file would make the dataset fail
      // `prolit validate`, and a model folder is checked by its sidecar.
      const fs::path canonicalParent = fs::weakly_canonical(parent);
      for (const fs::path& in : {fs::path(dataset), fs::path(model)}) {
        const fs::path c = fs::weakly_canonical(fs::absolute(in));
        auto [a, b] = std::mismatch(c.begin(), c.end(), canonicalParent.begin(), canonicalParent.end());
        if (a == c.end()) fail(out, "lies inside the input {}; write the report elsewhere", in.string());
      }
    }
    lit::SegmentationScores scores;
    for (int64_t k : ds.frames) {
      const io::FrameRecord rec = io::readFrameRecord(ds.frameDir(k));
      m.info.checkInput(rec.rig.spec().rows, rec.rig.spec().cols, rec.dir.string());
      const lit::LightFieldExample ex = lit::readExample(rec, true);
      scores.add(lit::segment(m, ex, dev, augmentation, votes), ex, m.info.objectClasses,
                 rec.sequence >= 0 ? std::optional<int64_t>(rec.sequence) : std::nullopt);
    }
    json report = scores.report();
    report["tta"] = tta.tta;
    report["tta_votes"] = tta.tta != "off" ? json(tta.votes) : json(nullptr);
    report["format"] = "prolit-segmentation-report";
    report["prolit_version"] = PROLIT_VERSION;
    report["dataset"] = dataset;
    report["model"] = model;
    fmt::print("{}", scores.table());
    if (!target.empty()) {
      io::writeFileAtomic(target, report.dump(2) + "\n");
      fmt::print("report: {}\n", target.string());
    }
  }
};

}  // namespace

void benchNetwork(const std::string& arch, const std::string& frontEnd, int width, int height, int frames, int threads) {
  torchThreads(threads);
  lit::NetworkConfig c;
  c.arch = arch;
  c.frontEnd = frontEnd;
  torch::manual_seed(1);
  lit::LitNetwork net(c);
  fmt::print("network {} ({} front end), {} parameters, {} torch threads\n", arch, frontEnd, net->parameterCount(), torch::get_num_threads());
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v[v.size() / 2];
  };
  using Clock = std::chrono::steady_clock;
  {
    torch::NoGradGuard g;
    net->eval();
    const torch::Tensor x = torch::rand({1, 3, 25, height, width});
    net->forward(x);  // warm-up
    std::vector<double> t;
    for (int i = 0; i < frames; ++i) {
      const auto t0 = Clock::now();
      net->forward(x);
      t.push_back(std::chrono::duration<double>(Clock::now() - t0).count());
    }
    fmt::print("inference: {:.1f} ms per {}x{} light field (median of {}, min {:.1f})\n", 1e3 * median(t), width, height, frames,
               1e3 * *std::min_element(t.begin(), t.end()));
  }
  net->train();
  torch::optim::Adam opt(net->parameters(), torch::optim::AdamOptions(1e-3));
  const torch::Tensor x = torch::rand({8, 3, 25, 112, 112});
  lit::Targets t{torch::randint(0, 3, {8, 112, 112}, torch::kInt64), torch::zeros({8, 2, 112, 112}), torch::rand({8, 112, 112}) > 0.7, torch::Tensor()};
  std::vector<double> steps;
  for (int i = 0; i <= frames; ++i) {
    const auto t0 = Clock::now();
    const lit::LossTerms l = lit::litLoss(net->forward(x), t, lit::LossWeights{});
    opt.zero_grad();
    l.total.backward();
    opt.step();
    if (i > 0) steps.push_back(std::chrono::duration<double>(Clock::now() - t0).count());  // the first is a warm-up
  }
  fmt::print("training: {:.1f} samples/s (batch 8, 112x112 crops, median step {:.0f} ms of {})\n", 8 / median(steps), 1e3 * median(steps), frames);
  long hwm = 0;
  std::ifstream status("/proc/self/status");
  for (std::string line; std::getline(status, line);)
    if (line.rfind("VmHWM:", 0) == 0) hwm = std::stol(line.substr(6));
  fmt::print("peak memory: {:.0f} MB\n", hwm / 1024.0);
}

void registerNetwork(CLI::App& app) {
  auto tr = std::make_shared<lit::TrainOptions>();
  auto datasets = std::make_shared<std::vector<std::string>>();
  auto outDir = std::make_shared<std::string>();
  CLI::App* t = app.add_subcommand("train", "Train the LIT stage-1 network on prolit datasets (docs/estimator.md).");
  t->add_option("datasets", *datasets, "one or more prolit datasets")->required()->check(CLI::ExistingDirectory);
  t->add_option("--out", *outDir, "model folder to create (model.pt, model.json, train.csv, train.png, checkpoint/)")->required();
  t->add_option("--arch", tr->net.arch, "lit-s (CPU variant), lit (SegNet-VGG16 as the paper), lit-xs (half of lit-s)")
      ->check(CLI::IsMember({"lit-s", "lit", "lit-xs"}))->capture_default_str();
  t->add_option("--frontend", tr->net.frontEnd, "lf (AF + sEPI + tEPI), af (angular filter only), 2d (centre view only)")
      ->check(CLI::IsMember({"lf", "af", "2d"}))->capture_default_str();
  t->add_option("--epochs", tr->epochs, "epochs")->check(CLI::Range(1, 100000))->capture_default_str();
  t->add_option("--batch", tr->batch, "light fields per step")->check(CLI::Range(1, 4096))->capture_default_str();
  t->add_option("--crop", tr->crop, "square training crop in px, the same for all views (0 = whole images)")->check(CLI::Range(0, 65536))->capture_default_str();
  t->add_option("--val-fraction", tr->valFraction, "fraction of frames held out for the per-epoch validation")->check(CLI::Range(0.0, 0.99))->capture_default_str();
  t->add_option("--max-frames", tr->maxFrames, "use only the first N frames of the datasets (0 = all; learning curves)")->check(CLI::Range(int64_t(0), int64_t(1) << 40))->capture_default_str();
  t->add_option("--threads", tr->threads, "torch threads (0 = every core, or SLURM_CPUS_PER_TASK / the cgroup quota); bit-identical weights need the same count")->check(CLI::Range(0, 1024))->capture_default_str();
  t->add_option("--seed", tr->seed, "seed of the initial weights, split, order and augmentation")->capture_default_str();
  t->add_option("--lr", tr->learningRate, "initial Adam learning rate (cosine decay to --final-lr)")->check(CLI::PositiveNumber)->capture_default_str();
  t->add_option("--final-lr", tr->finalLearningRate, "learning rate at the last step")->check(CLI::NonNegativeNumber)->capture_default_str();
  t->add_option("--class-weights", tr->classWeighting, "cross-entropy class weights: authors (1/frequency, boundary 50x background), sqrt (their square roots), none")
      ->check(CLI::IsMember({"authors", "sqrt", "none"}))->capture_default_str();
  t->add_flag("!--no-augment", tr->augment, "no flips, transpose or photometric jitter (crops stay)");
  auto sensorAugment = std::make_shared<std::string>("on");
  t->add_option("--sensor-augment", *sensorAugment,
                "on: a second camera over most training light fields (exposure, vignetting, blur, shot and read noise, white balance, "
                "tone curve, JPEG; the same optics for every view, noise per view: docs/estimator.md), so the network does not learn "
                "one renderer's grain; off: the frames as they are")
      ->check(CLI::IsMember({"on", "off"}))->capture_default_str();
  t->add_option("--cache-mb", tr->cacheMegabytes, "decoded light fields kept in memory (MB); the rest are re-read")->check(CLI::Range(int64_t(0), int64_t(1) << 30))->capture_default_str();
  t->add_option("--device", tr->device, "cpu, or cuda[:N] with a CUDA build of libtorch")->capture_default_str();
  t->add_option("--stop-after", tr->stopAfterEpochs, "end this run after N epochs (checkpointed; continue with --resume), to fit time slots")
      ->check(CLI::Range(0, 100000));
  t->add_flag("--class-head", tr->classHead,
              "add a class head: per-pixel logits over the datasets' labelled classes from the encoder's bottleneck, trained with "
              "cross-entropy at the glass pixels; `prolit estimate` then names detections with it (no classifier needed)");
  t->add_option("--init", tr->init, "start from this model folder's weights (same arch, front end and rig; a class head may be added)")
      ->check(CLI::ExistingDirectory);
  t->add_flag("--resume", tr->resume, "continue the training in --out from its last checkpoint (same options and data)");
  t->callback([tr, datasets, outDir, sensorAugment] {
    tr->datasets.assign(datasets->begin(), datasets->end());
    if (*sensorAugment == "on") tr->sensorAugment = lit::defaultSensorAugmentation();
    tr->out = *outDir;
    tr->threads = torchThreads(tr->threads);
    const auto history = lit::trainModel(*tr);
    fmt::print("model: {} ({} epochs)\n", tr->out.string(), history.empty() ? 0 : history.back().epoch);
  });

  auto cl = std::make_shared<lit::ClassifierTrainOptions>();
  auto clData = std::make_shared<std::vector<std::string>>();
  auto clModel = std::make_shared<std::string>();
  CLI::App* c = app.add_subcommand("train-classifier",
                                   "Train the mask classifier that names detected objects (spec 4.2) into a stage-1 model folder.");
  c->add_option("datasets", *clData, "prolit datasets with labels")->required()->check(CLI::ExistingDirectory);
  c->add_option("--model", *clModel, "model folder of `prolit train` (classifier.pt and classifier.json are written into it)")
      ->required()->check(CLI::ExistingDirectory);
  c->add_flag("--overwrite", cl->overwrite, "replace the model's existing classifier (only one train-classifier wrote)");
  c->add_option("--epochs", cl->epochs, "epochs")->check(CLI::Range(1, 10000))->capture_default_str();
  c->add_option("--batch", cl->batch, "masks per step")->check(CLI::Range(1, 65536))->capture_default_str();
  c->add_option("--seed", cl->seed, "seed")->capture_default_str();
  c->add_option("--threads", cl->threads, "torch threads (0 = default)")->check(CLI::Range(0, 1024));
  c->add_flag("!--no-predictions", cl->usePredictions, "train on ground-truth masks only, not on the model's own detections");
  auto clInput = std::make_shared<std::string>(lit::inputName(cl->input));
  c->add_option("--input", *clInput, "what the classifier sees: 'mask' (the binary mask) or 'mask+colour' (the mask and the centre view's colour over it)")
      ->check(CLI::IsMember({"mask", "mask+colour"}))
      ->capture_default_str();
  c->callback([cl, clData, clModel, clInput] {
    cl->input = lit::parseClassifierInput(*clInput, "--input");
    cl->datasets.assign(clData->begin(), clData->end());
    cl->threads = torchThreads(cl->threads);
    cl->modelDir = *clModel;
    refuseBundledData(cl->modelDir, "--model");
    const double acc = lit::trainMaskClassifier(*cl);
    fmt::print("classifier: {} (training accuracy {:.4f})\n", (cl->modelDir / "classifier.json").string(), acc);
  });

  auto sg = std::make_shared<SegmentCommand>();
  CLI::App* s = app.add_subcommand("segment", "Run a trained stage-1 model: segmentation, centre votes, overlay.");
  s->add_option("input", sg->input, "a prolit frame folder, a dataset, or a folder of sub-aperture images")->required()->check(CLI::ExistingDirectory);
  s->add_option("--model", sg->model, "model folder of `prolit train` (default: the bundled LIT-S, assets/models/lit-s)")
      ->check(CLI::ExistingDirectory);
  s->add_option("--out", sg->out, "output folder")->required();
  s->add_flag("--overwrite", sg->overwrite, "replace an existing segmentation folder, only one `prolit segment` wrote (its prolit-output.json lists every file in it)");
  s->add_option("--device", sg->device, "cpu or cuda[:N]")->capture_default_str();
  addTtaOptions(s, sg->tta);
  s->add_option("--threads", sg->threads, "torch threads (0 = default)")->check(CLI::Range(0, 1024));
  s->callback([sg, s] {
    refuseTtaVotesWithoutTta(*s, sg->tta);
    if (sg->model.empty()) sg->model = bundledModelPath();
    sg->run();
  });

  auto es = std::make_shared<EvalSegCommand>();
  CLI::App* e = app.add_subcommand("eval-seg", "Segmentation metrics of a stage-1 model on a dataset (gAcc, mAcc, mIoU, wIoU, BF, centre error).");
  e->add_option("dataset", es->dataset, "prolit dataset with labels")->required()->check(CLI::ExistingDirectory);
  e->add_option("--model", es->model, "model folder of `prolit train` (default: the bundled LIT-S, assets/models/lit-s)")
      ->check(CLI::ExistingDirectory);
  e->add_option("--out", es->out, "write the report JSON here");
  e->add_flag("--overwrite", es->overwrite, "replace an existing report file, only a report of `prolit eval-seg` (format prolit-segmentation-report)");
  e->add_option("--device", es->device, "cpu or cuda[:N]")->capture_default_str();
  addTtaOptions(e, es->tta);
  e->add_option("--threads", es->threads, "torch threads (0 = default)")->check(CLI::Range(0, 1024));
  e->callback([es, e] {
    refuseTtaVotesWithoutTta(*e, es->tta);
    if (es->model.empty()) es->model = bundledModelPath();
    es->run();
  });
}

#else

int torchThreads(int requested) { return requested; }

void benchNetwork(const std::string&, const std::string&, int, int, int, int) {
  fail("--network", "this prolit was built without libtorch (PROLIT_WITH_TORCH=OFF)");
}

void registerNetwork(CLI::App& app) {
  for (const char* name : {"train", "train-classifier", "segment", "eval-seg"}) {
    CLI::App* c = app.add_subcommand(name, "LIT stage-1 network (not in this build: configure with -DPROLIT_WITH_TORCH=ON and libtorch)");
    c->allow_extras();
    c->callback([name] {
      fail(name, "this prolit was built without libtorch (PROLIT_WITH_TORCH=OFF): the stage-1 network is not available");
    });
  }
}

#endif

}  // namespace prolit::cli
