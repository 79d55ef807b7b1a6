#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/estimator/metrics.h>
#include <prolit/estimator/pipeline.h>
#include <prolit/estimator/vsd.h>
#include <prolit/io/bop_depth.h>
#include <prolit/io/image_io.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <limits>
#include <map>
#include <set>
#include <tuple>

namespace prolit::lit {

std::vector<Detection> oracleDetections(const io::FrameRecord& frame, const ModelSet& models, const EstimatorOptions& options) {
  const LightFieldRig& rig = frame.rig;
  const int c = rig.centreView(), w = rig.spec().width, h = rig.spec().height;
  const io::Image<uint16_t> instance = io::readImage<uint16_t>(frame.labelImage(c, "instance"), 1);
  const io::Image<uint8_t> seg = io::readImage<uint8_t>(frame.labelImage(c, "segmentation"), 1);
  const io::Image<float> depth = io::readImage<float>(frame.labelImage(c, "depth"), 1);
  if (instance.width != w || instance.height != h || seg.width != w || seg.height != h || depth.width != w || depth.height != h)
    fail(frame.labelImage(c, "instance").string(), "label images do not have the rig's size {} x {}", w, h);
  std::vector<Detection> out;
  for (const io::FrameObject& o : frame.objects) {
    if (!models.contains(o.className)) fail((frame.dir / "frame.json").string(), "object '{}' has class '{}', which has no model", o.name, o.className);
    Detection d;
    d.className = o.className;
    d.classId = o.classId;
    d.instanceId = o.instanceId;
    d.mask = Mask(w, h);
    d.boundary = Mask(w, h);
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x)
        if (instance.at(x, y) == o.instanceId) {
          d.mask.at(x, y) = 1;
          d.boundary.at(x, y) = seg.at(x, y) == 2;
        }
    if (double(d.mask.count()) < options.minAreaFraction * w * h) continue;
    // Occluders: every instance that borders the object's visible pixels while being clearly in
    // front of it there (a distractor, another glass, a table edge). A floor the object stands on
    // borders it at about the same depth, and walls behind it are farther: neither is an occluder.
    std::set<uint16_t> occluderIds;
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < w; ++x) {
        if (!d.mask.at(x, y) || !std::isfinite(depth.at(x, y))) continue;
        const float here = depth.at(x, y), margin = std::max(0.01f, 0.02f * here);
        const int nx[4] = {x - 1, x + 1, x, x}, ny[4] = {y, y, y - 1, y + 1};
        for (int n = 0; n < 4; ++n) {
          if (nx[n] < 0 || ny[n] < 0 || nx[n] >= w || ny[n] >= h) continue;
          const uint16_t id = instance.at(nx[n], ny[n]);
          if (id != 0 && id != o.instanceId && depth.at(nx[n], ny[n]) < here - margin) occluderIds.insert(id);
        }
      }
    d.occluders = Mask(w, h);
    if (!occluderIds.empty())
      for (int y = 0; y < h; ++y)
        for (int x = 0; x < w; ++x) d.occluders.at(x, y) = occluderIds.count(instance.at(x, y)) != 0;
    d.box = d.mask.bounds();
    const std::optional<Vec2d>& centre = o.centrePerView[size_t(c)];
    d.centre = centre ? *centre : Vec2d(0.5 * (d.box.x0 + d.box.x1), 0.5 * (d.box.y0 + d.box.y1));
    out.push_back(std::move(d));
  }
  return out;
}

uint64_t detectionSeed(uint64_t seed, int64_t frameIndex, size_t detection) {
  return hashCombine(hashCombine(seed, uint64_t(frameIndex)), detection);
}

namespace {

// The particles' starts for one class: the DLV at the detection's centre weighted by the size prior
// of that class's model, and (boxOnlyFraction of the weight) the prior alone.
std::vector<CentreCandidate> priorCandidates(const ObjectModel& model, const Detection& d, const Mat3d& K, int w, int h, bool occluded,
                                             CentreCandidate cand, const EstimatorOptions& options) {
  // The size prior (spec 5.6, generalised): a whole view of the model at depth Z has a box
  // diagonal between f * minProjectedDiagonal / Z and f * maxProjectedDiagonal / Z, so the box
  // bounds Z to [f * min / diag, f * max / diag] (flat inside, Gaussian shoulders of 10 % of the
  // bound outside, for perspective and label rounding). The spec's single Gaussian at f * diameter /
  // diag lies inside this range (a rolled box's diagonal can exceed the diameter, up to sqrt 2
  // times) and put a flute seen along its axis 50 % too far. A box cut by the image border says
  // nothing; an occluded one only bounds Z from above (it is smaller than the whole view, so
  // f * max / diag stays an upper bound and f * min / diag does not). "Flat" is per depth
  // hypothesis: the hypotheses are uniform in disparity, so the box-only start puts more
  // particles per metre at near depths (density ~ 1 / Z^2), as the likelihood's own grid does.
  const bool cut = d.box.x0 <= 0 || d.box.y0 <= 0 || d.box.x1 >= w - 1 || d.box.y1 >= h - 1;
  std::vector<CentreCandidate> candidates;
  if (options.sizePrior && !cut && model.maxProjectedDiagonal > 0) {
    const double diag = std::hypot(d.box.x1 - d.box.x0 + 1.0, d.box.y1 - d.box.y0 + 1.0);
    const double zHi = K(0, 0) * model.maxProjectedDiagonal / diag;
    const double zLo = occluded ? 0.0 : K(0, 0) * model.minProjectedDiagonal / diag;
    auto prior = [&](double z) {
      const double below = (zLo - z) / (0.1 * zLo), above = (z - zHi) / (0.1 * zHi);
      return z < zLo ? std::exp(-0.5 * below * below) : z > zHi ? std::exp(-0.5 * above * above) : 1.0;
    };
    CentreCandidate boxOnly = cand;
    std::vector<double> weighted(cand.depth.prob.size());
    double sum = 0.0, boxSum = 0.0;
    for (size_t k = 0; k < weighted.size(); ++k) {
      const double pz = prior(cand.depth.depth[k]);
      sum += weighted[k] = cand.depth.prob[k] * pz;
      boxSum += boxOnly.depth.prob[k] = pz;
    }
    if (sum > 0) {  // else the prior lies outside the hypotheses: keep the likelihood alone
      for (double& p : weighted) p /= sum;
      cand.depth.prob = std::move(weighted);
    }
    // Half the particles start from the box range alone: at a glass centre the likelihood often
    // peaks on the refracted background, and particles that all start there cannot leave it.
    if (boxSum > 0 && options.boxOnlyFraction > 0) {
      for (double& p : boxOnly.depth.prob) p /= boxSum;
      boxOnly.weight = cand.weight * options.boxOnlyFraction;
      cand.weight *= 1.0 - options.boxOnlyFraction;
      candidates.push_back(boxOnly);
    }
  }
  candidates.insert(candidates.begin(), cand);
  return candidates;
}

}  // namespace

std::vector<ObjectEstimate> estimateFrame(const io::FrameRecord& frame, int64_t frameIndex, const std::vector<Detection>& detections,
                                          const ModelSet& models, const EstimatorOptions& options) {
  std::vector<ObjectEstimate> out;
  if (detections.empty()) return out;
  const LightFieldImages lf = loadLightField(frame);
  const Mat3d K = frame.rig.intrinsics(frame.rig.centreView());
  const int w = lf.width, h = lf.height;
  for (size_t i = 0; i < detections.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const Detection& d = detections[i];
    ObjectEstimate e;
    e.detection = d;
    e.detection.alternatives.clear();
    e.proposedClass = d.className;
    // Region of interest: the box grown by 25 % per side (spec 6.3); the masks are cut to it.
    Observation obs;
    const int gx = (d.box.x1 - d.box.x0 + 1) / 4, gy = (d.box.y1 - d.box.y0 + 1) / 4;
    obs.roi = Box{std::max(0, d.box.x0 - gx), std::max(0, d.box.y0 - gy), std::min(w - 1, d.box.x1 + gx), std::min(h - 1, d.box.y1 + gy)};
    obs.mask = Mask(w, h);
    obs.boundary = Mask(w, h);
    for (int y = obs.roi.y0; y <= obs.roi.y1; ++y)
      for (int x = obs.roi.x0; x <= obs.roi.x1; ++x) {
        obs.mask.at(x, y) = d.mask.at(x, y);
        obs.boundary.at(x, y) = d.boundary.at(x, y);
      }
    // The silhouette's boundary is scored by the labels' own rule and width; a frame without a
    // boundary class (width 0), or one too small to fit (a tiny or truncated object): the mask's
    // own inner band at the renderer's default width instead.
    obs.boundaryWidth = frame.boundaryWidthPx > 0 ? frame.boundaryWidthPx : 2;
    if (obs.boundary.count() < 8) obs.boundary = innerBoundaryBand(obs.mask, d.box, obs.boundaryWidth);
    // Whether something may hide part of the object, for the size prior below (whatever the score
    // does with it): the oracle's occluders, or for a detection without any (a network's) another
    // detection with pixels in the region of interest.
    bool occluded = d.occluders.count() > 0;
    for (size_t j = 0; j < detections.size() && !occluded && d.occluders.pixels.empty(); ++j)
      if (j != i && detections[j].mask.pixels.size() == size_t(w) * h)
        for (int y = obs.roi.y0; y <= obs.roi.y1 && !occluded; ++y)
          for (int x = obs.roi.x0; x <= obs.roi.x1 && !occluded; ++x) occluded = detections[j].mask.at(x, y) != 0;
    // Occlusion-aware score: the detection's own occluders, or, when it knows none (a network's
    // detection, without depth order), every other detection's pixels.
    if (!options.occlusionAware) {
      obs.occluders = Mask();
    } else if (d.occluders.pixels.size() == size_t(w) * h) {
      obs.occluders = d.occluders;
    } else {
      obs.occluders = Mask(w, h);
      for (size_t j = 0; j < detections.size(); ++j)
        if (j != i && detections[j].mask.pixels.size() == obs.occluders.pixels.size())
          for (size_t p = 0; p < obs.occluders.pixels.size(); ++p) obs.occluders.pixels[p] |= detections[j].mask.pixels[p];
    }
    for (size_t p = 0; p < obs.occluders.pixels.size() && p < d.mask.pixels.size(); ++p) obs.occluders.pixels[p] &= uint8_t(d.mask.pixels[p] == 0);
    obs.K = K;
    CentreCandidate cand;
    cand.pixel = d.centre;
    cand.weight = d.confidence;
    const int u = std::clamp(int(std::lround(d.centre.x())), 0, w - 1), v = std::clamp(int(std::lround(d.centre.y())), 0, h - 1);
    const DepthDistribution depth = depthLikelihood(lf, u, v, options.dlv);
    std::vector<ClassCandidate> classes{{d.className, d.classId}};
    classes.insert(classes.end(), d.alternatives.begin(), d.alternatives.end());
    // Every class the detection may be is fitted for raceIterations; the best-scoring one goes on.
    PoseFilterOptions fo = options.filter;
    fo.seed = detectionSeed(options.filter.seed, frameIndex, i);
    std::vector<ModelHypothesis> hypotheses;
    for (const ClassCandidate& c : classes) {
      const ObjectModel& model = models.get(c.className);
      cand.depth = depth;
      hypotheses.push_back({&model, priorCandidates(model, d, K, w, h, occluded, cand, options)});
    }
    const auto [winner, pose] = estimatePoseAmong(hypotheses, obs, fo, options.raceIterations);
    e.pose = pose;
    e.depthFromDlv = hypotheses[winner].candidates.front().depth.mode();
    e.detection.className = classes[winner].className;
    e.detection.classId = classes[winner].classId;
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.push_back(std::move(e));
  }
  return out;
}

namespace {
// The centre view's instance labels, refused naming the file when not the rig's size.
io::Image<uint16_t> centreInstanceLabels(const io::FrameRecord& frame) {
  const int w = frame.rig.spec().width, h = frame.rig.spec().height;
  const std::filesystem::path labels = frame.labelImage(frame.rig.centreView(), "instance");
  io::Image<uint16_t> instance = io::readImage<uint16_t>(labels, 1);
  if (instance.width != w || instance.height != h)
    fail(labels.string(), "is {} x {}, the rig's views are {} x {}", instance.width, instance.height, w, h);
  return instance;
}

// IoU of a full-image mask with the pixels of instance `id` (same size).
double instanceMaskIou(const io::Image<uint16_t>& instance, int id, const Mask& mask) {
  int64_t inter = 0, uni = 0;
  for (size_t i = 0; i < mask.pixels.size(); ++i) {
    const bool a = instance.pixels[i] == id, b = mask.pixels[i] != 0;
    inter += a && b;
    uni += a || b;
  }
  return uni ? double(inter) / double(uni) : 0.0;
}
}  // namespace

// Detection AP's ground truth: the instances scoreFrame scores (visible in at least minAreaFraction
// of the centre view), each boxed by its pixels in the centre view's instance labels.
std::vector<ClassBox> truthBoxes(const io::FrameRecord& frame, double minAreaFraction) {
  const int c = frame.rig.centreView(), w = frame.rig.spec().width, h = frame.rig.spec().height;
  const std::filesystem::path labels = frame.labelImage(c, "instance");
  const io::Image<uint16_t> instance = centreInstanceLabels(frame);
  std::map<int, Box> boxOf;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const int id = instance.pixels[size_t(y) * w + x];
      if (id == 0) continue;
      auto [it, fresh] = boxOf.emplace(id, Box{x, y, x, y});
      if (!fresh) it->second = Box{std::min(it->second.x0, x), std::min(it->second.y0, y), std::max(it->second.x1, x), std::max(it->second.y1, y)};
    }
  std::vector<ClassBox> out;
  for (const io::FrameObject& ob : frame.objects) {
    if (double(ob.visiblePixelsIn(c)) < minAreaFraction * w * h || ob.visiblePixelsIn(c) == 0) continue;
    if (!boxOf.count(ob.instanceId))
      fail(labels.string(), "has no pixel of instance {} ('{}'), which frame.json says is visible", ob.instanceId, ob.name);
    out.push_back({ob.className, boxOf[ob.instanceId]});
  }
  return out;
}

std::vector<ClassDecision> classDecisions(const io::FrameRecord& frame, const std::vector<ObjectEstimate>& estimates, double minAreaFraction) {
  const int c = frame.rig.centreView(), w = frame.rig.spec().width, h = frame.rig.spec().height;
  const std::filesystem::path labels = frame.labelImage(c, "instance");
  const io::Image<uint16_t> instance = centreInstanceLabels(frame);
  std::vector<ClassDecision> out;
  for (const io::FrameObject& ob : frame.objects) {
    if (double(ob.visiblePixelsIn(c)) < minAreaFraction * w * h || ob.visiblePixelsIn(c) == 0) continue;
    ClassDecision decision;
    decision.truthClass = ob.className;
    int64_t truthPixels = 0;
    for (const uint16_t id : instance.pixels) truthPixels += id == ob.instanceId;
    if (truthPixels == 0) fail(labels.string(), "has no pixel of instance {} ('{}'), which frame.json says is visible", ob.instanceId, ob.name);
    const ObjectEstimate* best = nullptr;
    for (const ObjectEstimate& e : estimates) {
      const Mask& m = e.detection.mask;
      if (m.width != w || m.height != h) continue;
      const double iou = instanceMaskIou(instance, ob.instanceId, m);
      if (iou > decision.maskIou) {  // the first of equal IoUs
        decision.maskIou = iou;
        best = &e;
      }
    }
    if (best && decision.maskIou >= 0.5) {
      decision.proposedClass = best->proposedClass.empty() ? best->detection.className : best->proposedClass;
      decision.finalClass = best->detection.className;
    }
    out.push_back(decision);
  }
  return out;
}

nlohmann::json classDecisionSummary(const std::vector<ClassDecision>& decisions) {
  int64_t segmented = 0, proposedRight = 0, finalRight = 0;
  std::map<std::string, std::map<std::string, int64_t>> confusion;
  for (const ClassDecision& d : decisions) {
    const bool isSegmented = !d.finalClass.empty();
    segmented += isSegmented;
    proposedRight += isSegmented && d.proposedClass == d.truthClass;
    finalRight += isSegmented && d.finalClass == d.truthClass;
    ++confusion[d.truthClass][isSegmented ? d.finalClass : "none"];
  }
  auto fraction = [](int64_t a, int64_t b) { return b ? nlohmann::json(double(a) / double(b)) : nlohmann::json(nullptr); };
  return {{"instances", int64_t(decisions.size())},
          {"segmented", segmented},
          {"segmented_fraction", fraction(segmented, int64_t(decisions.size()))},
          {"proposed_class_right", proposedRight},
          {"final_class_right", finalRight},
          {"proposed_accuracy", fraction(proposedRight, segmented)},
          {"final_accuracy", fraction(finalRight, segmented)},
          {"confusion", confusion}};
}

// Detection AP's detections: each estimate's box, class and stage-2 score.
std::vector<ClassBox> estimateBoxes(const std::vector<ObjectEstimate>& estimates) {
  std::vector<ClassBox> out;
  for (const ObjectEstimate& e : estimates) out.push_back({e.detection.className, e.detection.box, e.pose.score});
  return out;
}

namespace {
// BOP19's thresholds (eval_bop19_pose.py): MSSD np.arange(0.05, 0.51, 0.05) of the diameter, MSPD
// np.arange(5, 51, 5) px at a 640-px-wide image, VSD's taus and its correctness thresholds both
// np.arange(0.05, 0.51, 0.05), its delta 15 mm (vsd_deltas of the BOP datasets but ITODD);
// computed as numpy's arange does (start + i * step), so that an error on a threshold falls on the
// same side as in bop_toolkit.
std::vector<double> arange(double start, double step, int count) {
  std::vector<double> v;
  for (int i = 0; i < count; ++i) v.push_back(start + i * step);
  return v;
}
const std::vector<double> kBopFractions = arange(0.05, 0.05, 10);  // MSSD's thresholds, VSD's taus and thresholds
const std::vector<double> kBopMspdThresholds = arange(5.0, 5.0, 10);
constexpr double kBopVsdDelta = 0.015;  // metres

// Greedy one-to-one matching of truth instances to estimates: (cost, instance id, estimate) pairs
// taken in ascending cost (then id, then estimate), each instance and each estimate used once.
std::map<int, size_t> matchGreedily(std::vector<std::tuple<double, int, size_t>> pairs, size_t estimates) {
  std::sort(pairs.begin(), pairs.end());
  std::map<int, size_t> matched;
  std::vector<bool> used(estimates, false);
  for (const auto& [cost, id, k] : pairs)
    if (!used[k] && !matched.count(id)) {
      matched[id] = k;
      used[k] = true;
    }
  return matched;
}
}  // namespace

std::vector<InstanceResult> scoreFrame(int64_t frameIndex, const io::FrameRecord& frame, const std::vector<ObjectEstimate>& estimates,
                                       const ModelSet& models, double minAreaFraction) {
  std::vector<InstanceResult> out;
  const int c = frame.rig.centreView(), w = frame.rig.spec().width, h = frame.rig.spec().height;
  const Mat3d K = frame.rig.intrinsics(c);
  const double minPixels = minAreaFraction * w * h;
  // Estimates without a ground-truth instance (a network's detections) are matched to the truth
  // greedily by mask IoU (>= 0.1, same class), the largest IoU first; each is used once.
  std::map<int, size_t> matched;  // instance id -> estimate
  bool unmatched = false;
  for (const ObjectEstimate& e : estimates) unmatched = unmatched || e.detection.instanceId == 0;
  // A capture's truth without an instance mask has no pixels to compare masks with: estimates are
  // matched to the truth of their class by ADD-S instead, the smallest error first, each once.
  const bool poseMatching = !frame.hasInstanceLabels();
  // Centre-view pixels of each truth instance: the labels' counts, or for a capture's truth without
  // a mask its model's projected silhouette (occlusion between objects not counted).
  std::map<int, int64_t> visibleOf;
  for (const io::FrameObject& o : frame.objects) {
    int64_t visible = o.visiblePixelsIn(c);
    if (poseMatching) {
      const ObjectModel& m = models.get(o.className);
      visible = 0;
      for (float z : renderModelDepth(m.points, m.pointTriangles, o.cameraFromObject(), K, w, h)) visible += z > 0.0f;
    }
    visibleOf[o.instanceId] = visible;
  }
  if (unmatched && poseMatching) {
    std::vector<std::tuple<double, int, size_t>> pairs;
    for (const io::FrameObject& o : frame.objects)
      for (size_t k = 0; k < estimates.size() && double(visibleOf[o.instanceId]) >= minPixels; ++k)  // only the instances scored below
        if (estimates[k].detection.instanceId == 0 && estimates[k].detection.className == o.className)
          pairs.emplace_back(addSError(models.get(o.className).points, o.cameraFromObject(), estimates[k].pose.cameraFromObject), o.instanceId, k);
    matched = matchGreedily(pairs, estimates.size());
  } else if (unmatched) {
    const io::Image<uint16_t> instance = io::readImage<uint16_t>(frame.labelImage(c, "instance"), 1);
    std::vector<std::tuple<double, int, size_t>> pairs;
    for (const io::FrameObject& o : frame.objects)
      for (size_t k = 0; k < estimates.size(); ++k) {
        const Detection& d = estimates[k].detection;
        if (d.instanceId != 0 || d.className != o.className || d.mask.width != w || d.mask.height != h) continue;
        const double iou = instanceMaskIou(instance, o.instanceId, d.mask);
        if (iou >= 0.1) pairs.emplace_back(-iou, o.instanceId, k);
      }
    matched = matchGreedily(pairs, estimates.size());
  }
  // VSD's test depth: the centre view's first-surface depth (the glass itself where it is seen) as
  // the BOP export stores it, read once and only when some estimate is scored.
  std::vector<float> testDepth;
  auto sceneDepth = [&]() -> const std::vector<float>& {
    if (testDepth.empty() && frame.isCapture() && frame.truthDepth.empty()) {
      // A capture without a depth image: the truth objects' own surfaces (the nearest of them).
      testDepth.assign(size_t(w) * h, std::numeric_limits<float>::infinity());
      for (const io::FrameObject& o : frame.objects) {
        const ObjectModel& m = models.get(o.className);
        const std::vector<float> d = renderModelDepth(m.points, m.pointTriangles, o.cameraFromObject(), K, w, h);
        for (size_t i = 0; i < d.size(); ++i)
          if (d[i] > 0.0f) testDepth[i] = std::min(testDepth[i], d[i]);  // 0: the model is not seen there
      }
      for (float& z : testDepth) z = float(io::bopDepthMetres(io::bopDepthUnits(z)));
    }
    if (testDepth.empty()) {
      const io::Image<float> d = io::readImage<float>(frame.labelImage(c, "depth"), 1);
      if (d.width != w || d.height != h) fail(frame.labelImage(c, "depth").string(), "is {}x{}, the view {}x{}", d.width, d.height, w, h);
      testDepth.resize(d.pixels.size());
      for (size_t i = 0; i < d.pixels.size(); ++i) testDepth[i] = float(io::bopDepthMetres(io::bopDepthUnits(d.pixels[i])));
    }
    return testDepth;
  };
  for (const io::FrameObject& o : frame.objects) {
    // The ground truth: every labelled instance visible enough in the centre view, whatever stage 1 found.
    if (double(visibleOf[o.instanceId]) < minPixels) continue;
    InstanceResult r;
    r.frame = frameIndex;
    r.sequence = frame.sequence;
    r.className = o.className;
    r.instanceId = o.instanceId;
    r.truth = o.cameraFromObject();
    const ObjectModel& model = models.get(o.className);
    r.diameter = model.diameter;
    r.imageWidth = w;
    for (size_t k = 0; k < estimates.size(); ++k) {
      const ObjectEstimate& e = estimates[k];
      const auto m = matched.find(o.instanceId);
      if (e.detection.instanceId == o.instanceId || (m != matched.end() && m->second == k)) {
        r.addS = addSError(model.points, o.cameraFromObject(), e.pose.cameraFromObject);
        r.add = addError(model.points, o.cameraFromObject(), e.pose.cameraFromObject);
        const std::vector<Mat4d> symmetries = bopSymmetries(model.symmetricAboutY);
        r.mssd = mssdError(model.points, o.cameraFromObject(), e.pose.cameraFromObject, symmetries);
        r.mspd = mspdError(model.points, K, o.cameraFromObject(), e.pose.cameraFromObject, symmetries);
        r.vsd = vsdErrors(renderModelDepth(model.points, model.pointTriangles, e.pose.cameraFromObject, K, w, h),
                          renderModelDepth(model.points, model.pointTriangles, o.cameraFromObject(), K, w, h), sceneDepth(), w, h, K,
                          kBopVsdDelta, kBopFractions, model.diameter);
        r.seconds = e.seconds;
        r.score = e.pose.score;
        r.estimate = e.pose.cameraFromObject;
      }
    }
    out.push_back(r);
  }
  return out;
}

void keepStrongestDetections(std::vector<Detection>& detections, int maxDetections) {
  if (maxDetections < 1) fail("max detections", "{} is not >= 1", maxDetections);
  if (detections.size() <= size_t(maxDetections)) return;
  std::vector<size_t> order(detections.size());
  for (size_t i = 0; i < order.size(); ++i) order[i] = i;
  auto strength = [&](size_t i) { return double(detections[i].mask.count()) * detections[i].confidence; };
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return strength(a) > strength(b); });
  order.resize(size_t(maxDetections));
  std::sort(order.begin(), order.end());
  std::vector<Detection> kept;
  kept.reserve(order.size());
  for (size_t i : order) kept.push_back(std::move(detections[i]));
  detections = std::move(kept);
}

nlohmann::json poseSummary(const std::vector<InstanceResult>& results, const BootstrapOptions& bootstrap) {
  std::map<std::string, std::vector<const InstanceResult*>> byClass;
  for (const InstanceResult& r : results) byClass[r.className].push_back(&r);
  auto summary = [&bootstrap](const std::vector<const InstanceResult*>& rs) {
    std::vector<double> errors, mssd, mspd;
    std::vector<int64_t> clusters;
    std::vector<std::vector<double>> vsdByTau(kBopFractions.size());
    double seconds = 0.0;
    int detected = 0;
    for (const InstanceResult* r : rs) {
      errors.push_back(r->addS);
      clusters.push_back(evaluationCluster(r->sequence, r->frame));
      // bop_toolkit normalises before thresholding: MSSD by the diameter, MSPD by 640 / width.
      mssd.push_back(r->diameter > 0 ? r->mssd / r->diameter : kMissing);
      mspd.push_back(r->imageWidth > 0 ? (640.0 / r->imageWidth) * r->mspd : kMissing);  // bop_toolkit's factor * e
      for (size_t t = 0; t < kBopFractions.size(); ++t) vsdByTau[t].push_back(r->vsd.size() == kBopFractions.size() ? r->vsd[t] : kMissing);
      if (std::isfinite(r->addS)) {
        seconds += r->seconds;
        ++detected;
      }
    }
    // BOP19: VSD's recall is averaged over its taus and its thresholds; AR is the mean of the three.
    double arVsd = 0.0;
    for (const std::vector<double>& e : vsdByTau) arVsd += averageRecall(e, kBopFractions) / double(vsdByTau.size());
    const double arMssd = averageRecall(mssd, kBopFractions), arMspd = averageRecall(mspd, kBopMspdThresholds);
    const BootstrapInterval ci = aucInterval(errors, clusters, bootstrap);
    return nlohmann::json{{"instances", rs.size()},     {"estimated", detected},
                          {"adds_auc", vocapAuc(errors)},
                          {"adds_auc_ci95", !std::isfinite(ci.low) ? nlohmann::json(nullptr) : nlohmann::json::array({ci.low, ci.high})},
                          {"adds_below_2cm", accuracyBelow(errors, 0.02)},
                          {"seconds_per_object", detected ? seconds / detected : 0.0},
                          {"bop", {{"ar_vsd", arVsd}, {"ar_mssd", arMssd}, {"ar_mspd", arMspd}, {"ar", (arVsd + arMssd + arMspd) / 3.0}}}};
  };
  nlohmann::json j;
  std::vector<const InstanceResult*> all;
  for (const auto& [name, rs] : byClass) {
    j["per_class"][name] = summary(rs);
    all.insert(all.end(), rs.begin(), rs.end());
  }
  j["all"] = summary(all);  // pooled over instances, not the mean of the classes (spec 7.2)
  std::vector<int64_t> clusters;
  bool sequences = !results.empty();
  for (const InstanceResult& r : results) {
    clusters.push_back(evaluationCluster(r.sequence, r.frame));
    sequences = sequences && r.sequence >= 0;
  }
  j["uncertainty"] = {{"method", "percentile cluster bootstrap"}, {"cluster", sequences ? "sequence" : "sequence, or frame where none"},
                      {"clusters", clusterCount(clusters)}, {"resamples", bootstrap.resamples}, {"seed", bootstrap.seed},
                      {"level", bootstrap.level}};
  return j;
}

}  // namespace prolit::lit
