#include <prolit/estimator/net/network_stage1.h>

#include <prolit/core/error.h>

#include <algorithm>

namespace prolit::lit {

NetworkStage1 loadNetworkStage1(const fs::path& modelDir, const torch::Device& device) {
  NetworkStage1 s{loadModel(modelDir), loadMaskClassifier(modelDir), device, {}};
  return s;
}

std::vector<Detection> networkDetections(NetworkStage1& s, const io::FrameRecord& frame, const ModelSet& models,
                                         SegmentationScores* scores) {
  s.model.info.checkInput(frame.rig.spec().rows, frame.rig.spec().cols, frame.dir.string());
  const LightFieldExample example = readExample(frame, scores != nullptr);
  const Segmentation seg = segment(s.model, example, s.device);
  if (scores) scores->add(seg, example);
  const CentreViewRgb colour = centreViewOf(example);
  std::vector<Detection> out;
  for (MaskComponent& c : findDetections(seg, s.detection)) {
    const MaskClassifier::Result r = s.classifier.classify(c.mask, c.box, 0.0, &colour);
    if (r.probability.back() > s.rejectAbove) continue;
    std::vector<size_t> order;  // object classes, most probable first (ties by index)
    for (size_t k = 0; k < s.classifier.classes.size(); ++k) order.push_back(k);
    std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return r.probability[a] > r.probability[b]; });
    Detection d;
    for (size_t rank = 0; rank < order.size() && rank < size_t(std::max(1, s.fitClasses)); ++rank) {
      const ClassifierClass& cls = s.classifier.classes[order[rank]];
      if (rank > 0 && r.probability[order[rank]] < s.minFitProbability) break;
      if (rank > 0 && !models.contains(cls.name)) continue;  // a runner-up without a model is not fitted
      if (!models.contains(cls.name)) throw Error(frame.dir.string(), "the classifier names class '" + cls.name + "', which has no object model");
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
