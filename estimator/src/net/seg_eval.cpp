#include <prolit/estimator/net/seg_eval.h>

#include <prolit/core/error.h>

#include <fmt/format.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>

namespace prolit::lit {

namespace {
double meanOf(const std::vector<double>& v) {
  if (v.empty()) return std::nan("");
  double s = 0;
  for (double x : v) s += x;
  return s / double(v.size());
}
double medianOf(std::vector<double> v) {
  if (v.empty()) return std::nan("");
  std::sort(v.begin(), v.end());
  const size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}
nlohmann::json number(double v) { return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr); }
const char* kClassNames[kSegClasses] = {"background", "transparent", "boundary"};
}  // namespace

void SegmentationScores::add(const Segmentation& p, const LightFieldExample& t, const std::vector<ObjectClass>& classes,
                             std::optional<int64_t> cluster) {
  if (p.width != t.width || p.height != t.height || t.seg.size() != p.labels.size())
    throw Error("", "segmentation scores: prediction and labels differ in size");
  // An image without a cluster is its own: ids below every evaluationCluster of a frame.
  imageCluster_.push_back(cluster ? *cluster : std::numeric_limits<int64_t>::min() + int64_t(imageCluster_.size()));
  std::array<uint64_t, kSegClasses * kSegClasses>& own = imageConfusion_.emplace_back();
  own.fill(0);
  if (!classes.empty() && p.objectClasses == int(classes.size()) && t.classId.size() == t.seg.size()) {
    const size_t k = classes.size();
    for (size_t i = 0; i < t.classId.size(); ++i) {
      if (t.classId[i] == 0) continue;
      const float* prob = p.classProbability.data() + i * k;
      const size_t best = size_t(std::max_element(prob, prob + k) - prob);
      ++classPixels_;
      classCorrect_ += classes[best].classId == int(t.classId[i]);
    }
  }
  const int w = t.width, h = t.height;
  for (size_t i = 0; i < t.seg.size(); ++i) {
    confusion_.add(t.seg[i], p.labels[i]);
    ++own[size_t(t.seg[i]) * kSegClasses + p.labels[i]];
    twoClass_.add(t.seg[i] != kLabelBackground, p.labels[i] != kLabelBackground);
  }
  double sum = 0;
  int defined = 0;
  const double theta = bfThreshold(w, h);
  for (int c = 0; c < kSegClasses; ++c) {
    std::vector<uint8_t> gt(t.seg.size()), pr(t.seg.size());
    for (size_t i = 0; i < gt.size(); ++i) {
      gt[i] = t.seg[i] == c;
      pr[i] = p.labels[i] == c;
    }
    const double bf = bfScore(gt, pr, w, h, theta);
    if (std::isnan(bf)) continue;
    classBf_[size_t(c)].push_back(bf);
    sum += bf;
    ++defined;
  }
  if (defined) imageBf_.push_back(sum / defined);
  // Objects are the distinct true centres of the labelled transparent pixels.
  std::map<std::pair<float, float>, std::vector<CentreVote>> votesOf;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const size_t i = size_t(y) * w + x;
      const float gx = t.centre[2 * i];
      if (std::isnan(gx)) continue;
      auto& v = votesOf[{gx, t.centre[2 * i + 1]}];
      if (p.labels[i] == kLabelTransparent) v.push_back({Vec2d(p.centres[2 * i], p.centres[2 * i + 1]), double(p.confidence[i])});
    }
  for (const auto& [g, votes] : votesOf) {
    ++objects_;
    const auto mode = meanShiftMode(strongestVotes(votes, 100), voteBandwidth(w));
    if (!mode) {
      ++objectsWithoutVotes_;
      continue;
    }
    centreErrors_.push_back((*mode - Vec2d(g.first, g.second)).norm());
  }
}

BootstrapInterval SegmentationScores::meanIouInterval(const BootstrapOptions& options) const {
  return clusterBootstrapInterval(
      imageCluster_,
      [this](const std::vector<size_t>& images) {
        Confusion sum(kSegClasses);
        for (size_t i : images)
          for (int a = 0; a < kSegClasses; ++a)
            for (int b = 0; b < kSegClasses; ++b) sum.add(a, b, imageConfusion_[i][size_t(a) * kSegClasses + b]);
        return sum.meanIou();
      },
      options);
}

double SegmentationScores::meanBf() const { return meanOf(imageBf_); }
double SegmentationScores::objectClassAccuracy() const {
  return classPixels_ ? double(classCorrect_) / double(classPixels_) : std::nan("");
}
double SegmentationScores::classBf(int c) const { return meanOf(classBf_[size_t(c)]); }

namespace {
nlohmann::json miouInterval(const SegmentationScores& s) {
  if (s.images() == 0) return nullptr;
  const BootstrapInterval ci = s.meanIouInterval();
  if (!std::isfinite(ci.low)) return nullptr;  // one cluster: no interval
  return {number(ci.low), number(ci.high)};
}
}  // namespace

nlohmann::json SegmentationScores::report() const {
  nlohmann::json classes = nlohmann::json::object();
  for (int c = 0; c < kSegClasses; ++c) {
    const uint64_t truth = confusion_.truthTotal(c);
    classes[kClassNames[c]] = {{"iou", number(confusion_.iou(c))},
                               {"accuracy", truth ? number(double(confusion_.at(c, c)) / double(truth)) : nlohmann::json(nullptr)},
                               {"bf", number(classBf(c))},
                               {"pixels", truth}};
  }
  nlohmann::json r = {{"images", images()},
          {"gacc", number(confusion_.globalAccuracy())},
          {"macc", number(confusion_.meanAccuracy())},
          {"miou", number(confusion_.meanIou())},
          {"miou_ci95", miouInterval(*this)},
          {"clusters", clusters()},
          {"wiou", number(confusion_.weightedIou())},
          {"mean_bf", number(meanBf())},
          {"bf_threshold", "0.75% of the image diagonal"},
          {"classes", classes},
          {"two_class", {{"gacc", number(twoClass_.globalAccuracy())}, {"macc", number(twoClass_.meanAccuracy())},
                         {"miou", number(twoClass_.meanIou())}, {"glass_iou", number(twoClass_.iou(1))}}},
          {"centre_error_px", {{"objects", objects_}, {"without_votes", objectsWithoutVotes_}, {"mean", number(meanOf(centreErrors_))},
                               {"median", number(medianOf(centreErrors_))}}}};
  if (classPixels_ > 0) r["object_class"] = {{"pixels", classPixels_}, {"accuracy", number(objectClassAccuracy())}};
  return r;
}

std::string SegmentationScores::table() const {
  std::string s = fmt::format("{:<12} {:>7} {:>7} {:>7}\n", "class", "IoU", "acc", "BF");
  for (int c = 0; c < kSegClasses; ++c) {
    const uint64_t truth = confusion_.truthTotal(c);
    s += fmt::format("{:<12} {:>7.4f} {:>7.4f} {:>7.4f}\n", kClassNames[c], confusion_.iou(c),
                     truth ? double(confusion_.at(c, c)) / double(truth) : std::nan(""), classBf(c));
  }
  s += fmt::format("images {}: gAcc {:.4f}  mAcc {:.4f}  mIoU {:.4f}  wIoU {:.4f}  mean BF {:.4f}\n", images(),
                   confusion_.globalAccuracy(), confusion_.meanAccuracy(), confusion_.meanIou(), confusion_.weightedIou(), meanBf());
  if (images() > 0) {
    const BootstrapInterval ci = meanIouInterval();
    if (std::isfinite(ci.low))
      s += fmt::format("mIoU 95 % interval {:.4f} - {:.4f} (cluster bootstrap over {} clusters: a scenario sequence's frames are one)\n", ci.low,
                       ci.high, clusters());
    else
      s += "mIoU 95 % interval: cannot be computed from one cluster (a scenario sequence's frames are one)\n";
  }
  s += fmt::format("2-class (boundary as glass): mIoU {:.4f}, glass IoU {:.4f}\n", twoClass_.meanIou(), twoClass_.iou(1));
  s += fmt::format("centre error: {} objects, {} without votes, mean {:.2f} px, median {:.2f} px\n", objects_, objectsWithoutVotes_,
                   meanOf(centreErrors_), medianOf(centreErrors_));
  if (classPixels_ > 0)
    s += fmt::format("class head: the most probable class is right at {:.4f} of {} labelled glass pixels\n", objectClassAccuracy(), classPixels_);
  return s;
}

}  // namespace prolit::lit
