// `prolit estimate` and `prolit eval`: LIT stage 2 on frames or datasets, and the closed-loop
// regression check (docs/estimator.md).
#include "commands.h"

#include <prolit/core/error.h>
#include <prolit/estimator/detection_ap.h>
#include <prolit/estimator/eval_report.h>
#include <prolit/estimator/overlay.h>
#include <prolit/estimator/pipeline.h>
#include <prolit/estimator/pmcl.h>
#ifdef PROLIT_WITH_TORCH
#include <prolit/estimator/net/network_stage1.h>
#endif
#include <prolit/generator/dataset.h>
#include <prolit/io/files.h>
#include <prolit/io/frame_record.h>
#include <prolit/io/image_io.h>
#include <prolit/io/output_folder.h>
#include <prolit/version.h>

#include <fmt/format.h>
#include <tbb/global_control.h>

#include <cmath>
#include <filesystem>
#include <map>
#include <algorithm>
#include <chrono>
#include <memory>
#include <optional>

namespace prolit::cli {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::json;

struct EstimatorCliOptions {
  std::string stage1 = "oracle";
  std::string method = "lit";
  int threads = 0;
  /// Network stage 1: classes fitted per detection (NetworkStage1::fitClasses); 0 until resolved: 2
  /// whatever names the objects. minFitProbability (NetworkStage1::minFitProbability): negative until
  /// resolved by what names them: 0.3 with the class head (its runner-up is raced only where it is
  /// likely: on test144 +0.021 pooled AUC, +0.002 to +0.043 paired, against fitting the first class
  /// alone; racing every runner-up cost AUC on test48), 0.05 with the mask classifier.
  int fitClasses = 0;
  bool raceOptionGiven = false;     ///< --race-iterations or --min-fit-probability on the command line
  double rejectAbove = 1.0;  ///< network stage 1: NetworkStage1::rejectAbove
  double minFitProbability = -1.0;
  std::string classes = "auto";     ///< network stage 1: what names the objects (lit::parseClassSource)
  TtaOptionValues tta;              ///< network stage 1: test-time augmentation of the segmentation
  bool rejectAboveGiven = false;    ///< --reject-above was on the command line (refused with the class head)
  lit::EstimatorOptions est;
  lit::PmclOptions pmcl;
};

}  // namespace

void addTtaOptions(CLI::App* sub, TtaOptionValues& values, const std::string& scope) {
  sub->add_option("--tta", values.tta,
                  scope + "test-time augmentation of the segmentation: off, flips (4 passes: the light-field-consistent flips, "
                          "outputs averaged) or dihedral (8: with the transpose; square light fields)")
      ->check(CLI::IsMember({"off", "flips", "dihedral"}))
      ->capture_default_str();
  sub->add_option("--tta-votes", values.votes,
                  scope + "with --tta flips or dihedral: what the passes' mean replaces: mean (every output) or identity (labels and "
                          "class probabilities only; the centre votes and their confidence stay the unaugmented pass's)")
      ->check(CLI::IsMember({"mean", "identity"}))
      ->capture_default_str();
}

void refuseTtaVotesWithoutTta(const CLI::App& app, const TtaOptionValues& values) {
  if (values.tta == "off") refuseGiven(app, {"--tta-votes"}, "applies with --tta flips or dihedral only (one pass has nothing to average)");
}

namespace {

void addEstimatorOptions(CLI::App* sub, EstimatorCliOptions& o, const std::string& seedOption) {
  sub->add_option("--stage1", o.stage1,
                  "where segmentation and centres come from: 'oracle' (the frame's ground-truth labels) or a model folder of "
                  "`prolit train` with a class head (--class-head) or with its `prolit train-classifier` classifier")
      ->capture_default_str();
  sub->add_option("--threads", o.threads, "worker threads (0 = all cores); results do not depend on it")->check(CLI::Range(0, 1024));
  sub->add_option("--fit-classes", o.fitClasses,
                  "with a network stage 1: fit the models of the K most probable classes to each detection and keep the "
                  "best-scoring pose (1 = the most probable class only); default 2")
      ->check(CLI::Range(1, 100));
  sub->add_option("--min-fit-probability", o.minFitProbability,
                  "with --fit-classes above 1: a class after the most probable is fitted only if stage 1 gives it at least "
                  "this probability (0 = always); default 0.3 with the class head, 0.05 with the mask classifier")
      ->check(CLI::Range(0.0, 1.0));
  sub->add_option("--race-iterations", o.est.raceIterations,
                  "with --fit-classes above 1: iterations every class is fitted for before only the best-scoring one goes on "
                  "(with more than two classes, successive halving: each earlier round half as long, keeping the better half)")
      ->check(CLI::Range(1, 10000))
      ->capture_default_str();
  sub->add_option("--classes", o.classes,
                  "with a network stage 1: what names each detection: 'head' (the network's class head), 'classifier' (the mask "
                  "classifier of `prolit train-classifier`), or 'auto' (the head if the model has one)")
      ->check(CLI::IsMember({"auto", "head", "classifier"}))
      ->capture_default_str();
  addTtaOptions(sub, o.tta, "with a network stage 1: ");
  sub->add_option("--reject-above", o.rejectAbove,
                  "with a network stage 1: drop a detection when the mask classifier's probability of 'reject' exceeds this "
                  "(1 = keep every detection)")
      ->check(CLI::Range(0.0, 1.0))
      ->capture_default_str();
  sub->add_option(seedOption, o.est.filter.seed, "particle-filter seed")->capture_default_str();
  sub->add_option("--max-detections", o.est.maxDetections,
                  "most detections stage 2 fits per light field: the strongest by mask pixels x vote confidence")
      ->check(CLI::Range(1, 1000))
      ->capture_default_str();
  sub->add_option("--particles", o.est.filter.particles, "particles per object (--method pmcl: 400 unless given)")->check(CLI::Range(1, 100000))->capture_default_str();
  sub->add_option("--iterations", o.est.filter.iterations, "iteration limit")->check(CLI::Range(1, 10000))->capture_default_str();
  sub->add_option("--stop-score", o.est.filter.stopScore, "stop once the best score reaches this (--method pmcl: 0.7 unless given)")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  sub->add_option("--stall-iterations", o.est.filter.stallIterations, "stop when the best score has not improved for this many iterations (0 = never)")
      ->check(CLI::Range(0, 10000))->capture_default_str();
  sub->add_flag("!--no-size-prior", o.est.sizePrior, "use the depth likelihood alone, without the box-size prior");
  sub->add_flag("!--no-occlusion", o.est.occlusionAware,
                "score silhouettes against the whole region, also where something in front may hide the object");
  sub->add_option("--method", o.method,
                  "lit (stage 1 + depth likelihood at the centre + silhouette particle filter) or pmcl (the paper's baseline: "
                  "ground-truth label, a search cube around the true location, the depth likelihood volume alone; needs --stage1 oracle)")
      ->check(CLI::IsMember({"lit", "pmcl"}))
      ->capture_default_str();
  sub->add_option("--pmcl-search-size", o.pmcl.searchSize, "PMCL: edge of the search cube around the true location (m)")
      ->check(CLI::Range(0.01, 5.0))->capture_default_str();
  sub->add_option("--pmcl-depth-step", o.pmcl.depthStep, "PMCL: spacing of the depth likelihood volume's planes (m)")
      ->check(CLI::Range(0.001, 0.1))->capture_default_str();
}

// The options the results depend on, for estimates.json and report.json (network-only ones null
// with the oracle); `classes` is what named the objects ("head" or "classifier"; empty: the oracle)
// and `fitClasses` and `minFitProbability` the race as resolved (Stage1).
json optionsJson(const EstimatorCliOptions& o, const std::string& classes, int fitClasses, double minFitProbability) {
  const bool net = o.stage1 != "oracle";
  return {{"particles", o.est.filter.particles}, {"iterations", o.est.filter.iterations}, {"seed", o.est.filter.seed},
          {"stop_score", o.est.filter.stopScore}, {"stall_iterations", o.est.filter.stallIterations},
          {"size_prior", o.est.sizePrior}, {"occlusion_aware", o.est.occlusionAware}, {"max_detections", o.est.maxDetections},
          {"fit_classes", net ? json(fitClasses) : json(nullptr)},
          {"race_iterations", net ? json(o.est.raceIterations) : json(nullptr)},
          {"reject_above", net ? json(o.rejectAbove) : json(nullptr)},
          {"min_fit_probability", net ? json(minFitProbability) : json(nullptr)},
          {"classes", net ? json(classes) : json(nullptr)},
          {"tta", net ? json(o.tta.tta) : json(nullptr)},
          {"tta_votes", net && o.tta.tta != "off" ? json(o.tta.votes) : json(nullptr)}};
}

// Stage 2 of the chosen method on one frame's detections.
std::vector<lit::ObjectEstimate> runMethod(const EstimatorCliOptions& o, const io::FrameRecord& frame, int64_t k,
                                           const std::vector<lit::Detection>& detections, const lit::ModelSet& models) {
  if (o.method == "pmcl") return lit::estimateFramePmcl(frame, k, detections, models, o.est, o.pmcl);
  return lit::estimateFrame(frame, k, detections, models, o.est);
}

// Options that only one method reads are refused with the other, not ignored.
void checkMethod(EstimatorCliOptions& o, const CLI::App& app) {
  if (o.method == "pmcl") o.pmcl.check();
  if (o.method == "pmcl" && !app.count("--particles")) o.est.filter.particles = o.pmcl.particles;
  if (o.method == "pmcl" && !app.count("--stop-score")) o.est.filter.stopScore = o.pmcl.stopScore;
  // Refused with one class fitted once that number is resolved (Stage1: the default depends on
  // what names the objects), whether --fit-classes 1 was given or is the default.
  for (const char* name : {"--race-iterations", "--min-fit-probability"})
    if (app.count(name)) o.raceOptionGiven = true;
  o.rejectAboveGiven = app.count("--reject-above") > 0;
  for (const char* name : {"--fit-classes", "--reject-above", "--race-iterations", "--min-fit-probability", "--classes", "--tta", "--tta-votes"})
    if (o.stage1 == "oracle" && app.count(name)) fail(name, "applies to a network stage 1 only (the oracle's detections are the labelled objects)");
  refuseTtaVotesWithoutTta(app, o.tta);
  if (o.method == "pmcl" && o.stage1 != "oracle")
    fail("--method pmcl", "PMCL is given the ground-truth labels and locations: use it with --stage1 oracle, not '{}'", o.stage1);
  if (o.method != "pmcl")
    for (const char* name : {"--pmcl-search-size", "--pmcl-depth-step"})
      if (app.count(name)) fail(name, "applies to --method pmcl only");
  for (const char* name : {"--no-size-prior", "--no-occlusion"})
    if (o.method == "pmcl" && app.count(name)) fail(name, "applies to --method lit only (PMCL scores with the depth likelihood volume alone)");
}

// Where detections come from: the oracle (the frame's labels) or a trained stage-1 model folder
// (network + mask classifier; needs a libtorch build).
class Stage1 {
 public:
  explicit Stage1(const EstimatorCliOptions& o) : source_(o.stage1) {
    if (source_ == "oracle") return;
#ifdef PROLIT_WITH_TORCH
    if (!fs::is_directory(source_)) fail("--stage1", "'{}': expected 'oracle' or a model folder of `prolit train`", source_);
    torchThreads(o.threads);
    net_.emplace(lit::loadNetworkStage1(source_, o.classes));
    if (net_->classSource == lit::ClassSource::Head && o.rejectAboveGiven)
      fail("--reject-above", "applies to the mask classifier only (the class head of '{}' has no reject class; add --classes classifier)", source_);
    fitClasses_ = o.fitClasses > 0 ? o.fitClasses : 2;
    if (fitClasses_ == 1 && o.raceOptionGiven)
      fail("--race-iterations / --min-fit-probability", "apply to --fit-classes above 1 only (one class has no race)");
    minFitProbability_ = o.minFitProbability >= 0 ? o.minFitProbability : net_->classSource == lit::ClassSource::Head ? 0.3 : 0.05;
    net_->fitClasses = fitClasses_;
    net_->rejectAbove = o.rejectAbove;
    net_->minFitProbability = minFitProbability_;
    net_->tta = lit::parseTestTimeAugmentation(o.tta.tta, "--tta");
    net_->ttaVotes = lit::parseTtaVotes(o.tta.votes, "--tta-votes");
#else
    fail("--stage1", "'{}': only 'oracle' is available (this prolit was built without libtorch)", source_);
#endif
  }
  // With scoreSegmentation (eval), a network's segmentation of each frame is also scored against
  // the frame's labels; segmentationReport() then holds the stage-1 metrics.
  std::vector<lit::Detection> detections(const io::FrameRecord& frame, const lit::ModelSet& models, const lit::EstimatorOptions& o,
                                         bool scoreSegmentation = false) {
    std::vector<lit::Detection> d;
    bool network = false;
#ifdef PROLIT_WITH_TORCH
    if (net_) {
      network = true;
      d = lit::networkDetections(*net_, frame, models, scoreSegmentation ? &scores_ : nullptr);
      // The same minimum area as the oracle's.
      const double minPixels = o.minAreaFraction * frame.rig.spec().width * frame.rig.spec().height;
      d.erase(std::remove_if(d.begin(), d.end(), [&](const lit::Detection& x) { return double(x.mask.count()) < minPixels; }), d.end());
    }
#endif
    (void)scoreSegmentation;  // the oracle's segmentation is the label itself
    if (!network) d = lit::oracleDetections(frame, models, o);
    lit::keepStrongestDetections(d, o.maxDetections);  // whatever stage 1 found, stage 2 stays bounded
    return d;
  }
  /// The stage-1 metrics (seg_eval.h) of the frames scored so far; null for the oracle, whose
  /// segmentation is the ground truth.
  json segmentationReport() const {
#ifdef PROLIT_WITH_TORCH
    if (net_) return scores_.report();
#endif
    return nullptr;
  }
  std::string segmentationTable() const {
#ifdef PROLIT_WITH_TORCH
    if (net_) return scores_.table();
#endif
    return {};
  }
  std::vector<fs::path> inputs() const { return source_ == "oracle" ? std::vector<fs::path>{} : std::vector<fs::path>{source_}; }
  /// The SHA-256 of the weights stage 1 ran with (checked against their sidecars when loaded), so
  /// that a report names the exact network, not only its folder; null for the oracle.
  json weights() const {
#ifdef PROLIT_WITH_TORCH
    if (net_)
      return {{"model_sha256", net_->model.info.weightsSha256},
              {"classifier_sha256", net_->classSource == lit::ClassSource::Classifier ? json(net_->classifier.weightsSha256) : json(nullptr)}};
#endif
    return nullptr;
  }
  /// Classes fitted per detection as resolved (0 for the oracle).
  int fitClasses() const { return fitClasses_; }
  double minFitProbability() const { return minFitProbability_; }
  /// What names the objects: "head" or "classifier"; empty for the oracle.
  std::string classes() const {
#ifdef PROLIT_WITH_TORCH
    if (net_) return lit::classSourceName(net_->classSource);
#endif
    return {};
  }

 private:
  std::string source_;
  int fitClasses_ = 0;
  double minFitProbability_ = 0.0;  ///< as resolved (network stage 1)
#ifdef PROLIT_WITH_TORCH
  std::optional<lit::NetworkStage1> net_;
  lit::SegmentationScores scores_;
#endif
};

// A frame folder (has frame.json), a dataset (has dataset.json), or, with a camera file, a
// capture (a plain folder of sub-aperture images): the frames to run on.
struct Input {
  std::vector<std::pair<int64_t, fs::path>> frames;
  lit::ModelSet models;
  std::optional<io::FrameRecord> capture;  ///< read once, when the input is a capture
  std::map<int64_t, io::FrameRecord> captures;  ///< eval --captures: frame index -> capture with its truth
  io::FrameRecord read(const fs::path& dir) const { return capture ? *capture : io::readFrameRecord(dir); }
  io::FrameRecord read(int64_t k, const fs::path& dir) const {
    const auto it = captures.find(k);
    return it != captures.end() ? it->second : read(dir);
  }
};

// The captures of `eval --captures DIR`: DIR itself when it holds camera.json, else every sub-folder
// (in name order; frame index = position), each holding its views, camera.json and truth.json
// (docs/estimator.md "Captures with ground truth"). A sub-folder that is not a capture, and a truth
// class that no built-in model has, are refused naming them.
Input openCaptures(const fs::path& dir) {
  Input r;
  r.models = lit::ModelSet::builtin();
  std::vector<fs::path> folders;
  if (fs::exists(dir / "camera.json")) {
    folders.push_back(dir);
  } else {
    for (const auto& e : fs::directory_iterator(dir))
      if (fs::is_directory(e.symlink_status())) folders.push_back(e.path());
    std::sort(folders.begin(), folders.end());
    if (folders.empty()) fail(dir.string(), "holds no capture (a folder of views with camera.json and truth.json, or sub-folders of them)");
  }
  for (const fs::path& f : folders) {
    if (!io::isRegularFileNotLink(f / "camera.json") || !io::isRegularFileNotLink(f / "truth.json"))
      fail(f.string(), "is not a capture with ground truth: camera.json and truth.json (regular files) are required");
    io::FrameRecord rec = io::readCaptureFolder(f, f / "camera.json");
    io::readCaptureTruth(rec, f / "truth.json");
    for (const io::FrameObject& o : rec.objects)
      if (!r.models.contains(o.className))
        fail((f / "truth.json").string(), "names class '{}', which has no built-in model to score it with", o.className);
    const int64_t k = int64_t(r.frames.size());
    r.frames.emplace_back(k, f);
    r.captures.emplace(k, std::move(rec));
  }
  return r;
}

Input openInput(const fs::path& in, const fs::path& camera = {}) {
  Input r;
  const bool prolitInput = fs::exists(in / "dataset.json") || fs::exists(in / "frame.json");
  if (!camera.empty()) {
    if (prolitInput) fail("--camera", "{} is a prolit frame or dataset, which carries its own rig: --camera is for captures only", in.string());
    r.capture = io::readCaptureFolder(in, camera);  // a bad camera file or view folder is reported before anything else
    r.frames.emplace_back(0, in);
    r.models = lit::ModelSet::builtin();
    return r;
  }
  if (fs::exists(in / "dataset.json")) {
    const io::DatasetRecord ds = io::readDatasetRecord(in);
    for (int64_t k : ds.frames) r.frames.emplace_back(k, ds.frameDir(k));
    r.models = lit::ModelSet::fromDataset(in);
  } else if (fs::exists(in / "frame.json")) {
    r.frames.emplace_back(0, in);
    r.models = lit::ModelSet::builtin();
  } else {
    fail(in.string(), "is neither a prolit frame folder (frame.json) nor a dataset (dataset.json); for a folder of sub-aperture images give --camera FILE");
  }
  return r;
}

json poseJson(const Mat4d& m) {
  json R = json::array();
  for (int r = 0; r < 3; ++r) R.push_back({m(r, 0), m(r, 1), m(r, 2)});
  return {{"R", R}, {"t_m", {m(0, 3), m(1, 3), m(2, 3)}}};
}

// BOP results CSV (bop_toolkit inout.save_bop_results): scene_id,im_id,obj_id,score,R,t,time with R
// row-major and t in millimetres, space separated; `seconds` is the whole image's time, the same on
// every row of the image, as bop_toolkit's evaluation requires.
std::string bopRow(int64_t frame, const lit::ObjectEstimate& e, double seconds) {
  const Mat4d& m = e.pose.cameraFromObject;
  return fmt::format("0,{},{},{:.6f},{:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g} {:.9g},{:.6f} {:.6f} {:.6f},{:.3f}\n", frame,
                     e.detection.classId, e.pose.score, m(0, 0), m(0, 1), m(0, 2), m(1, 0), m(1, 1), m(1, 2), m(2, 0), m(2, 1), m(2, 2),
                     1000 * m(0, 3), 1000 * m(1, 3), 1000 * m(2, 3), seconds);
}

struct EstimateCommand {
  std::string input, out, camera;
  bool overwrite = false;
  EstimatorCliOptions o;

  void run(const CLI::App& app) {
    checkMethod(o, app);
    Stage1 stage1(o);
    std::unique_ptr<tbb::global_control> threads;
    if (o.threads > 0) threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
    const Input in = openInput(input, camera);
    if (in.capture && o.stage1 == "oracle")
      fail("--stage1", "a capture has no labels for the oracle: give --stage1 MODEL_DIR (a model folder of `prolit train`)");
    std::vector<fs::path> inputs = stage1.inputs();
    inputs.push_back(input);
    if (!camera.empty()) inputs.push_back(camera);
    io::OutputFolder folder(out, overwrite, inputs, "estimate");
    json frames = json::array();
    std::string csv = "scene_id,im_id,obj_id,score,R,t,time\n";
    fs::create_directories(folder.staging() / "overlays");
    for (const auto& [k, dir] : in.frames) {
      const io::FrameRecord frame = in.read(dir);
      const auto detections = stage1.detections(frame, in.models, o.est);
      const auto estimates = runMethod(o, frame, k, detections, in.models);
      std::vector<lit::OverlayOutline> outlines;
      for (const lit::ObjectEstimate& e : estimates)
        outlines.push_back({&in.models.get(e.detection.className), e.pose.cameraFromObject, lit::classColour(size_t(std::max(0, e.detection.classId - 1)))});
      const std::string overlay = "overlays/" + io::frameFolderName(k) + ".png";
      lit::writePoseOverlay(folder.staging() / overlay, frame, outlines);
      json objs = json::array();
      double frameSeconds = 0.0;
      for (const lit::ObjectEstimate& e : estimates) frameSeconds += e.seconds;
      for (const lit::ObjectEstimate& e : estimates) {
        objs.push_back({{"class", e.detection.className}, {"class_id", e.detection.classId},
                        {"proposed_class", e.proposedClass.empty() ? e.detection.className : e.proposedClass}, {"score", e.pose.score},
                        {"centre_px", {e.detection.centre.x(), e.detection.centre.y()}}, {"iterations", e.pose.iterations},
                        {"depth_from_dlv_m", e.depthFromDlv}, {"seconds", e.seconds},
                        {"pose_camera_from_object", poseJson(e.pose.cameraFromObject)}});
        csv += bopRow(k, e, frameSeconds);
      }
      frames.push_back({{"frame", k}, {"dir", dir.string()}, {"overlay", overlay}, {"objects", objs}});
      fmt::print("estimate: frame {}: {} objects\n", k, estimates.size());
    }
    const json doc = {{"format", "prolit-estimates"}, {"prolit_version", PROLIT_VERSION}, {"method", o.method}, {"stage1", o.stage1},
                      {"stage1_weights", stage1.weights()}, {"units", "metres; poses camera-from-object of the centre view (OpenCV)"}, {"options", optionsJson(o, stage1.classes(), stage1.fitClasses(), stage1.minFitProbability())},
                      {"frames", frames}};
    io::writeFileAtomic(folder.staging() / "estimates.json", doc.dump(2) + "\n");
    io::writeFileAtomic(folder.staging() / "bop_results.csv", csv);
    folder.commit();
    fmt::print("estimates (JSON, BOP CSV, overlays/): {}\n", folder.target().string());
  }
};

struct EvalCommand {
  std::string dataset, scenario, captures, out, baseline;
  uint64_t scenarioSeed = 1;
  int64_t frames = 8;
  double tolerance = 0.02;
  bool overwrite = false;
  EstimatorCliOptions o;

  void run(const CLI::App& app) {
    checkMethod(o, app);
    Stage1 stage1(o);
    if (int(!dataset.empty()) + int(!scenario.empty()) + int(!captures.empty()) != 1)
      fail("eval", "give exactly one of --dataset DIR, --scenario FILE or --captures DIR");
    if (scenario.empty())
      for (const char* name : {"--seed", "--frames"})
        if (app.count(name)) fail(name, "applies to --scenario only (the frames of {} are already rendered)", dataset.empty() ? captures : dataset);
    if (!captures.empty() && o.stage1 == "oracle")
      fail("--stage1", "captures have no labels for the oracle: give --stage1 MODEL_DIR (a model folder of `prolit train`)");
    std::unique_ptr<tbb::global_control> threads;
    if (o.threads > 0) threads = std::make_unique<tbb::global_control>(tbb::global_control::max_allowed_parallelism, size_t(o.threads));
    std::vector<fs::path> inputs;
    if (!dataset.empty()) inputs.push_back(dataset);
    if (!scenario.empty()) inputs.push_back(scenario);
    if (!captures.empty()) inputs.push_back(captures);
    // Captures are read (and their truth checked) before anything is written.
    std::optional<Input> captureInput;
    if (!captures.empty()) captureInput = openCaptures(captures);
    for (const fs::path& p : stage1.inputs()) inputs.push_back(p);
    json baselineReport;
    if (!baseline.empty()) {
      baselineReport = lit::readEvalBaseline(baseline);
      inputs.push_back(baseline);
    }
    io::OutputFolder folder(out, overwrite, inputs, "eval");
    fs::path data = dataset;
    if (!scenario.empty()) {  // render the test frames into the report folder first
      GenerateOptions g;
      g.scenarioPath = scenario;
      g.out = (folder.staging() / "dataset").string();
      g.frames = frames;
      g.seed = scenarioSeed;
      g.threads = o.threads;
      generateDataset(g);
      data = g.out;
    }
    const Input in = captureInput ? std::move(*captureInput) : openInput(data);
    int64_t framesWithoutMasks = 0;
    std::vector<lit::InstanceResult> results;
    json perInstance = json::array();
    int64_t estimateCount = 0, matched = 0;
    lit::VocDetectionAp detectionAp;
    std::vector<lit::ClassDecision> classDecisions;
    std::map<int64_t, fs::path> frameDirs;
    double stage1Seconds = 0.0;  // wall time of stage 1 (network inference and detection, or the oracle's label reading)
    double stage2Seconds = 0.0, stage2MaxSeconds = 0.0;  // wall time of stage 2 per light field: measured, never deciding
    for (const auto& [k, dir] : in.frames) {
      frameDirs[k] = dir;
      const io::FrameRecord frame = in.read(k, dir);
      const auto stage1Start = std::chrono::steady_clock::now();
      // A capture has no segmentation labels to score stage 1 against.
      const auto detections = stage1.detections(frame, in.models, o.est, !frame.isCapture());
      stage1Seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - stage1Start).count();
      const auto stage2Start = std::chrono::steady_clock::now();
      const auto estimates = runMethod(o, frame, k, detections, in.models);
      const double stage2 = std::chrono::duration<double>(std::chrono::steady_clock::now() - stage2Start).count();
      stage2Seconds += stage2;
      stage2MaxSeconds = std::max(stage2MaxSeconds, stage2);
      estimateCount += int64_t(estimates.size());
      // Detection AP and the class decisions compare masks: a capture needs its instance mask for them.
      if (!frame.hasInstanceLabels()) {
        ++framesWithoutMasks;
      } else {
        detectionAp.addImage(lit::truthBoxes(frame, o.est.minAreaFraction), lit::estimateBoxes(estimates));
        for (lit::ClassDecision& d : lit::classDecisions(frame, estimates, o.est.minAreaFraction)) classDecisions.push_back(std::move(d));
      }
      for (const lit::InstanceResult& r : lit::scoreFrame(k, frame, estimates, in.models, o.est.minAreaFraction)) {
        results.push_back(r);
        matched += std::isfinite(r.addS);
        perInstance.push_back({{"frame", r.frame}, {"sequence", r.sequence >= 0 ? json(r.sequence) : json(nullptr)}, {"class", r.className},
                               {"instance_id", r.instanceId}, {"truth_t_m", {r.truth(0, 3), r.truth(1, 3), r.truth(2, 3)}},
                               {"adds_m", std::isfinite(r.addS) ? json(r.addS) : json(nullptr)},
                               {"add_m", std::isfinite(r.add) ? json(r.add) : json(nullptr)},
                               {"mssd_m", std::isfinite(r.mssd) ? json(r.mssd) : json(nullptr)},
                               {"mspd_px", std::isfinite(r.mspd) ? json(r.mspd) : json(nullptr)},
                               {"vsd", r.vsd.empty() ? json(nullptr) : json(r.vsd)}, {"score", r.score}, {"seconds", r.seconds}});
      }
      fmt::print(stderr, "eval: frame {} done ({} instances so far)\n", k, results.size());
    }
    if (results.empty()) fail(data.string(), "its frames list no labelled objects: nothing to score");
    const json pose = lit::poseSummary(results);
    const json segmentation = stage1.segmentationReport();
    json report = {{"format", "prolit-eval-report"}, {"prolit_version", PROLIT_VERSION}, {"method", o.method}, {"stage1", o.stage1},
                   {"stage1_weights", stage1.weights()},
                   {"input", !scenario.empty()   ? json{{"scenario", scenario}, {"seed", scenarioSeed}, {"frames", frames}}
                             : !captures.empty() ? json{{"captures", captures}, {"frames", in.frames.size()}}
                                                 : json{{"dataset", dataset}}},
                   {"options", optionsJson(o, stage1.classes(), stage1.fitClasses(), stage1.minFitProbability())},
                   {"pmcl", o.method == "pmcl" ? json{{"search_size_m", o.pmcl.searchSize}, {"depth_step_m", o.pmcl.depthStep}} : json(nullptr)},
                   {"pose", pose},
                   {"segmentation", segmentation},
                   {"stage1_seconds_per_frame", in.frames.empty() ? json(nullptr) : json(stage1Seconds / double(in.frames.size()))},
                   {"stage2_seconds_per_frame", in.frames.empty() ? json(nullptr) : json(stage2Seconds / double(in.frames.size()))},
                   {"stage2_max_seconds_per_frame", in.frames.empty() ? json(nullptr) : json(stage2MaxSeconds)},
                   {"detection", {{"estimates", estimateCount}, {"matched", matched},
                                  {"recall", results.empty() ? json(nullptr) : json(double(matched) / double(results.size()))},
                                  {"precision", estimateCount ? json(double(matched) / double(estimateCount)) : json(nullptr)},
                                  {"voc_ap", detectionAp.report()},
                                  {"frames_without_instance_masks", framesWithoutMasks},
                                  {"classes", lit::classDecisionSummary(classDecisions)}}},
                   {"instances", perInstance}};
    fmt::print("{:<18} {:>9} {:>9} {:>13} {:>11} {:>8} {:>8} {:>8} {:>8} {:>9}\n", "class", "instances", "ADD-S AUC", "95 % interval", "ADD-S<2cm",
               "AR VSD", "AR MSSD", "AR MSPD", "BOP AR", "s/object");
    auto row = [](const std::string& name, const json& s) {
      const json& ci = s["adds_auc_ci95"];
      fmt::print("{:<18} {:>9} {:>9.3f} {:>13} {:>11.3f} {:>8.3f} {:>8.3f} {:>8.3f} {:>8.3f} {:>9.2f}\n", name, s["instances"].get<int>(),
                 s["adds_auc"].get<double>(), ci.is_array() ? fmt::format("{:.3f}-{:.3f}", ci[0].get<double>(), ci[1].get<double>()) : std::string("-"),
                 s["adds_below_2cm"].get<double>(), s["bop"]["ar_vsd"].get<double>(),
                 s["bop"]["ar_mssd"].get<double>(), s["bop"]["ar_mspd"].get<double>(), s["bop"]["ar"].get<double>(),
                 s["seconds_per_object"].get<double>());
    };
    if (pose.contains("per_class"))
      for (const auto& [name, s] : pose["per_class"].items()) row(name, s);
    row("all (pooled)", pose["all"]);
    fmt::print("95 % intervals: {} over {} clusters (a scenario sequence's frames are one), {} resamples\n",
               pose["uncertainty"]["method"].get<std::string>(), pose["uncertainty"]["clusters"].get<int64_t>(),
               pose["uncertainty"]["resamples"].get<int>());
    const json& ap = report["detection"]["voc_ap"]["map"];
    fmt::print("detection: {} estimates, {} matched; VOC mAP@0.5 {}\n", estimateCount, matched, ap.is_null() ? std::string("-") : fmt::format("{:.3f}", ap.get<double>()));
    if (!in.frames.empty())
      fmt::print("stage 1: {:.2f} s per frame; stage 2: {:.2f} s per frame (at most {:.2f} s)\n", stage1Seconds / double(in.frames.size()),
                 stage2Seconds / double(in.frames.size()), stage2MaxSeconds);
    const json& cls = report["detection"]["classes"];
    auto percent = [](const json& v) { return v.is_null() ? std::string("-") : fmt::format("{:.0f} %", 100.0 * v.get<double>()); };
    fmt::print("classes: {} of {} instances segmented as one object (mask IoU >= 0.5); of those, stage 1's class right {}, after the race {}\n",
               cls["segmented"].get<int64_t>(), cls["instances"].get<int64_t>(), percent(cls["proposed_accuracy"]), percent(cls["final_accuracy"]));
    if (!segmentation.is_null()) fmt::print("stage-1 segmentation:\n{}", stage1.segmentationTable());
    // The regression check: pooled ADD-S AUC, and mIoU where both reports have a network's
    // segmentation (an oracle report has none to compare).
    std::vector<std::string> regressions;
    if (!baselineReport.is_null()) {
      const double old = baselineReport["pose"]["all"]["adds_auc"], now = pose["all"]["adds_auc"];
      report["baseline"] = {{"file", baseline}, {"adds_auc", old}, {"tolerance", tolerance}};
      report["baseline"]["paired"] = lit::pairedAucComparison(baselineReport, results);
      const json& paired = report["baseline"]["paired"];
      // A regression check against another test set would compare nothing: refused, nothing written.
      if (paired.contains("why_not"))
        fail(baseline, "cannot be compared with this run: {}; evaluate the same frames (scenario, seed and --frames, or dataset)",
             paired["why_not"].get<std::string>());
      if (paired["ci95"].is_array())
        fmt::print("against the baseline: pooled ADD-S AUC {:+.4f}, 95 % interval {:+.4f} to {:+.4f} (paired bootstrap over the same {} instances)\n",
                   paired["adds_auc_difference"].get<double>(), paired["ci95"][0].get<double>(), paired["ci95"][1].get<double>(),
                   results.size());
      else
        fmt::print("against the baseline: pooled ADD-S AUC {:+.4f} over the same {} instances; no interval ({})\n",
                   paired["adds_auc_difference"].get<double>(), results.size(), paired["ci95_why_not"].get<std::string>());
      if (now < old - tolerance) regressions.push_back(fmt::format("pooled ADD-S AUC fell from {:.4f} to {:.4f}", old, now));
      const json oldSeg = baselineReport.value("segmentation", json(nullptr));
      if (oldSeg.is_object() && oldSeg["miou"].is_number() && segmentation.is_object() && segmentation["miou"].is_number()) {
        const double oldMiou = oldSeg["miou"], nowMiou = segmentation["miou"];
        report["baseline"]["miou"] = oldMiou;
        if (nowMiou < oldMiou - tolerance) regressions.push_back(fmt::format("mIoU fell from {:.4f} to {:.4f}", oldMiou, nowMiou));
      }
    }
    // The readable report: the accuracy-threshold plot, the worst instances as overlays, report.html.
    std::vector<std::string> classes;
    if (pose.contains("per_class"))
      for (const auto& [name, s] : pose["per_class"].items()) classes.push_back(name);
    lit::writeAccuracyThresholdPlot(folder.staging() / "accuracy_threshold.png", results, classes);
    std::vector<lit::WorstCase> worst;
    fs::create_directories(folder.staging() / "worst");
    for (const lit::InstanceResult& r : lit::worstInstances(results, 8)) {
      const io::FrameRecord frame = in.read(r.frame, frameDirs.at(r.frame));
      const lit::ObjectModel& model = in.models.get(r.className);
      std::vector<lit::OverlayOutline> outlines{{&model, r.truth, {0, 200, 0}}};
      if (std::isfinite(r.addS)) outlines.push_back({&model, r.estimate, {230, 20, 20}});
      const std::string image = fmt::format("worst/{}_instance{}.png", io::frameFolderName(r.frame), r.instanceId);
      lit::writePoseOverlay(folder.staging() / image, frame, outlines);
      worst.push_back({r, image});
    }
    io::writeFileAtomic(folder.staging() / "report.html", lit::reportHtml(report, "accuracy_threshold.png", worst));
    io::writeFileAtomic(folder.staging() / "report.json", report.dump(2) + "\n");
    folder.commit();
    fmt::print("report: {} (and report.html)\n", (folder.target() / "report.json").string());
    if (!regressions.empty()) {
      std::string all;
      for (const std::string& r : regressions) all += (all.empty() ? "" : "; ") + r;
      fail(baseline, "regression: {} (tolerance {})", all, tolerance);
    }
  }
};

}  // namespace

void registerEstimator(CLI::App& app) {
  auto est = std::make_shared<EstimateCommand>();
  CLI::App* e = app.add_subcommand("estimate", "LIT stage 2: 6D poses of the glass objects in a frame folder or dataset (docs/estimator.md).");
  e->add_option("input", est->input, "prolit frame folder, dataset folder, or (with --camera) a folder of sub-aperture images")
      ->required()->check(CLI::ExistingDirectory);
  e->add_option("--camera", est->camera,
                "camera file of a capture (JSON: prolit_camera 1, baseline_m, fx and fy or hfov_deg, optional cx, cy, focus_distance_m, "
                "rows, cols; docs/estimator.md)")
      ->check(CLI::ExistingFile);
  e->add_option("--out", est->out, "output folder: estimates.json and bop_results.csv")->required();
  e->add_flag("--overwrite", est->overwrite, "replace an existing estimates folder, only one `prolit estimate` wrote (its prolit-output.json lists every file in it)");
  addEstimatorOptions(e, est->o, "--seed");
  e->callback([est, e] { est->run(*e); });

  auto ev = std::make_shared<EvalCommand>();
  CLI::App* v = app.add_subcommand("eval", "Closed loop: render or read test frames, run the estimator, score ADD-S AUC; --baseline makes it a regression check.");
  v->add_option("--dataset", ev->dataset, "evaluate the frames of this dataset")->check(CLI::ExistingDirectory);
  v->add_option("--scenario", ev->scenario, "render test frames of this scenario first (into REPORT_DIR/dataset)")->check(CLI::ExistingFile);
  v->add_option("--captures", ev->captures,
                "evaluate captures with ground truth: a folder of sub-aperture views with camera.json and truth.json, or a folder of such "
                "folders (docs/estimator.md); needs a network --stage1")
      ->check(CLI::ExistingDirectory);
  v->add_option("--seed", ev->scenarioSeed, "scenario seed of the test frames (use one no training set used)")->capture_default_str();
  v->add_option("--frames", ev->frames, "test frames to render with --scenario")->check(CLI::Range(int64_t(1), int64_t(1) << 20))->capture_default_str();
  v->add_option("--out", ev->out, "report folder (report.json)")->required();
  v->add_flag("--overwrite", ev->overwrite, "replace an existing report folder, only one `prolit eval` wrote (its prolit-output.json lists every file in it)");
  v->add_option("--baseline", ev->baseline, "an earlier report.json: exit 1 when pooled ADD-S AUC (or, with a network stage 1 in both, mIoU) fell by more than --tolerance")->check(CLI::ExistingFile);
  v->add_option("--tolerance", ev->tolerance, "allowed drop of pooled AUC and of mIoU against --baseline")->check(CLI::Range(0.0, 1.0))->capture_default_str();
  addEstimatorOptions(v, ev->o, "--filter-seed");
  v->callback([ev, v] { ev->run(*v); });
}

}  // namespace prolit::cli
