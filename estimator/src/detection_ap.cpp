#include <prolit/estimator/detection_ap.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>

namespace prolit::lit {

double vocBoxIou(const Box& a, const Box& b) {
  const int64_t iw = int64_t(std::min(a.x1, b.x1)) - std::max(a.x0, b.x0) + 1;
  const int64_t ih = int64_t(std::min(a.y1, b.y1)) - std::max(a.y0, b.y0) + 1;
  if (iw <= 0 || ih <= 0) return 0.0;
  const auto area = [](const Box& r) { return double(std::max<int64_t>(0, int64_t(r.x1) - r.x0 + 1)) * double(std::max<int64_t>(0, int64_t(r.y1) - r.y0 + 1)); };
  const double inter = double(iw) * double(ih);
  return inter / (area(a) + area(b) - inter);
}

namespace {
// Scores in ranking order; NaN ranks last (numpy's argsort(-confidence) does the same), so the
// comparison stays a strict weak ordering.
double rankKey(double score) { return std::isnan(score) ? -std::numeric_limits<double>::infinity() : score; }
}  // namespace

std::vector<bool> vocTruePositives(const std::vector<ClassBox>& truth, const std::vector<ClassBox>& detections, double minOverlap) {
  std::vector<size_t> order(detections.size());
  std::iota(order.begin(), order.end(), size_t(0));
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return rankKey(detections[a].score) > rankKey(detections[b].score); });
  std::vector<bool> claimed(truth.size(), false), positive(detections.size(), false);
  for (size_t d : order) {
    double best = -1.0;
    size_t at = truth.size();
    for (size_t t = 0; t < truth.size(); ++t) {
      if (truth[t].className != detections[d].className) continue;
      const double o = vocBoxIou(truth[t].box, detections[d].box);
      if (o > best) best = o, at = t;
    }
    if (at < truth.size() && best > minOverlap && !claimed[at]) positive[d] = claimed[at] = true;
  }
  return positive;
}

double vocAveragePrecision(std::vector<RankedDetection> detections, int64_t positives) {
  if (positives <= 0 || detections.empty()) return 0.0;
  std::stable_sort(detections.begin(), detections.end(), [](const RankedDetection& a, const RankedDetection& b) { return rankKey(a.score) > rankKey(b.score); });
  // mrec = [0, rec..., 1], mpre = [0, prec..., 0] as voc_ap pads them.
  std::vector<double> mrec{0.0}, mpre{0.0};
  int64_t tp = 0, fp = 0;
  for (const RankedDetection& d : detections) {
    (d.truePositive ? tp : fp) += 1;
    mrec.push_back(double(tp) / double(positives));
    mpre.push_back(double(tp) / double(tp + fp));
  }
  mrec.push_back(1.0);
  mpre.push_back(0.0);
  for (size_t i = mpre.size() - 1; i > 0; --i) mpre[i - 1] = std::max(mpre[i - 1], mpre[i]);
  double ap = 0.0;
  for (size_t i = 0; i + 1 < mrec.size(); ++i)
    if (mrec[i + 1] != mrec[i]) ap += (mrec[i + 1] - mrec[i]) * mpre[i + 1];
  return ap;
}

void VocDetectionAp::addImage(const std::vector<ClassBox>& truth, const std::vector<ClassBox>& detections) {
  for (const ClassBox& t : truth) ++positives_[t.className];
  const std::vector<bool> positive = vocTruePositives(truth, detections);
  for (size_t d = 0; d < detections.size(); ++d) detections_[detections[d].className].push_back({detections[d].score, positive[d]});
}

nlohmann::json VocDetectionAp::report() const {
  nlohmann::json perClass = nlohmann::json::object();
  double sum = 0.0;
  int classes = 0;
  std::map<std::string, bool> names;
  for (const auto& [c, n] : positives_) names[c] = true;
  for (const auto& [c, d] : detections_) names[c] = true;
  for (const auto& [c, unused] : names) {
    const auto p = positives_.find(c);
    const int64_t positives = p == positives_.end() ? 0 : p->second;
    const auto d = detections_.find(c);
    const std::vector<RankedDetection> none;
    const std::vector<RankedDetection>& mine = d == detections_.end() ? none : d->second;
    const double ap = vocAveragePrecision(mine, positives);
    perClass[c] = {{"ap", positives > 0 ? nlohmann::json(ap) : nlohmann::json(nullptr)}, {"positives", positives}, {"detections", mine.size()}};
    if (positives > 0) sum += ap, ++classes;
  }
  return {{"iou_threshold", 0.5}, {"map", classes ? nlohmann::json(sum / classes) : nlohmann::json(nullptr)}, {"per_class", perClass}};
}

}  // namespace prolit::lit
