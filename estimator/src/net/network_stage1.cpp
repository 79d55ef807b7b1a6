#include <prolit/estimator/net/network_stage1.h>

#include <prolit/core/error.h>

#include <fmt/format.h>

#include <algorithm>

namespace prolit::lit {

std::string classSourceName(ClassSource s) { return s == ClassSource::Head ? "head" : "classifier"; }

ClassSource parseClassSource(const std::string& name, bool modelHasHead, const std::string& where) {
  if (name == "auto") return modelHasHead ? ClassSource::Head : ClassSource::Classifier;
  if (name == "classifier") return ClassSource::Classifier;
  if (name != "head") throw Error(where, fmt::format("'{}': expected auto, head or classifier", name));
  if (!modelHasHead) throw Error(where, "head: the model has no class head (its model.json lists no object_classes; train it with --class-head)");
  return ClassSource::Head;
}

NetworkStage1 loadNetworkStage1(const fs::path& modelDir, const std::string& classes, const torch::Device& device) {
  NetworkStage1 s;
  s.model = loadModel(modelDir);
  s.classSource = parseClassSource(classes, s.model.info.net.objectClasses > 0, (modelDir / kModelSidecarFile).string());
  if (s.classSource == ClassSource::Classifier) s.classifier = loadMaskClassifier(modelDir);
  s.device = device;
  return s;
}

std::vector<double> maskClassProbabilities(const Segmentation& seg, const Mask& mask) {
  if (seg.objectClasses < 1) throw Error("", "maskClassProbabilities: the segmentation has no class head");
  if (mask.width != seg.width || mask.height != seg.height) throw Error("", "maskClassProbabilities: the mask and the segmentation differ in size");
  const size_t k = size_t(seg.objectClasses);
  std::vector<double> sum(k, 0.0);
  int64_t n = 0;
  for (size_t i = 0; i < mask.pixels.size(); ++i) {
    if (!mask.pixels[i]) continue;
    for (size_t c = 0; c < k; ++c) sum[c] += double(seg.classProbability[i * k + c]);
    ++n;
  }
  if (n == 0) throw Error("", "maskClassProbabilities: the mask is empty");
  for (double& v : sum) v /= double(n);
  return sum;
}

std::vector<Detection> networkDetections(NetworkStage1& s, const io::FrameRecord& frame, const ModelSet& models,
                                         SegmentationScores* scores) {
  s.model.info.checkInput(frame.rig.spec().rows, frame.rig.spec().cols, frame.dir.string());
  const LightFieldExample example = readExample(frame, scores != nullptr);
  const Segmentation seg = segment(s.model, example, s.device, s.tta, s.ttaVotes);
  if (scores) scores->add(seg, example, s.model.info.objectClasses, frame.sequence >= 0 ? std::optional<int64_t>(frame.sequence) : std::nullopt);
  const CentreViewRgb colour = centreViewOf(example);
  const bool head = s.classSource == ClassSource::Head;
  const std::vector<ObjectClass>& classes = head ? s.model.info.objectClasses : s.classifier.classes;
  std::vector<Detection> out;
  for (MaskComponent& c : findDetections(seg, s.detection)) {
    std::vector<double> probability;  // per object class (the classifier's reject is handled here)
    if (head) {
      probability = maskClassProbabilities(seg, c.mask);
    } else {
      const MaskClassifier::Result r = s.classifier.classify(c.mask, c.box, 0.0, &colour);
      if (r.probability.back() > s.rejectAbove) continue;
      probability.assign(r.probability.begin(), r.probability.end() - 1);
    }
    std::vector<size_t> order;  // object classes, most probable first (ties by index)
    for (size_t k = 0; k < classes.size(); ++k) order.push_back(k);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return probability[a] > probability[b]; });
    Detection d;
    for (size_t rank = 0; rank < order.size() && rank < size_t(std::max(1, s.fitClasses)); ++rank) {
      const ObjectClass& cls = classes[order[rank]];
      if (rank > 0 && probability[order[rank]] < s.minFitProbability) break;
      if (rank > 0 && !models.contains(cls.name)) continue;  // a runner-up without a model is not fitted
      if (!models.contains(cls.name))
        throw Error(frame.dir.string(), fmt::format("the {} names class '{}', which has no object model", head ? "class head" : "classifier", cls.name));
      if (rank == 0) {
        d.className = cls.name;
        d.classId = cls.classId;
      } else {
        d.alternatives.push_back({cls.name, cls.classId});
      }
    }
    d.centre = c.centre;
    d.confidence = c.confidence > 0 ? c.confidence : 1e-3;
    d.mask = std::move(c.mask);
    d.boundary = std::move(c.boundary);
    d.box = c.box;
    d.instanceId = 0;
    out.push_back(std::move(d));
  }
  return out;
}

}  // namespace prolit::lit
