#include <prolit/estimator/net/network_stage1.h>

#include <prolit/core/error.h>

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
  std::vector<Detection> out;
  for (MaskComponent& c : findDetections(seg, s.detection)) {
    const MaskClassifier::Result r = s.classifier.classify(c.mask, c.box);
    if (r.classIndex < 0) continue;
    const ClassifierClass& cls = s.classifier.classes[size_t(r.classIndex)];
    if (!models.contains(cls.name)) throw Error(frame.dir.string(), "the classifier names class '" + cls.name + "', which has no object model");
    Detection d;
    d.className = cls.name;
    d.classId = cls.classId;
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
