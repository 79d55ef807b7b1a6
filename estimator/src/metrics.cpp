#include <prolit/estimator/metrics.h>

#include <prolit/core/error.h>

#include <nanoflann.hpp>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>

namespace prolit::lit {
namespace {

struct PointCloud {
  std::vector<Vec3d> pts;
  size_t kdtree_get_point_count() const { return pts.size(); }
  double kdtree_get_pt(size_t i, size_t d) const { return pts[i][int(d)]; }
  template <class Box>
  bool kdtree_get_bbox(Box&) const { return false; }
};
using KdTree = nanoflann::KDTreeSingleIndexAdaptor<nanoflann::L2_Simple_Adaptor<double, PointCloud>, PointCloud, 3>;

std::vector<Vec3d> transformed(const std::vector<Vec3d>& points, const Mat4d& m) {
  std::vector<Vec3d> out(points.size());
  const Mat3d r = m.topLeftCorner<3, 3>();
  const Vec3d t = m.topRightCorner<3, 1>();
  for (size_t i = 0; i < points.size(); ++i) out[i] = r * points[i] + t;
  return out;
}

}  // namespace

double addError(const std::vector<Vec3d>& points, const Mat4d& gt, const Mat4d& est) {
  if (points.empty()) return 0.0;
  const std::vector<Vec3d> a = transformed(points, gt), b = transformed(points, est);
  double sum = 0.0;
  for (size_t i = 0; i < a.size(); ++i) sum += (a[i] - b[i]).norm();
  return sum / double(a.size());
}

double addSError(const std::vector<Vec3d>& points, const Mat4d& gt, const Mat4d& est) {
  if (points.empty()) return 0.0;
  PointCloud cloud{transformed(points, est)};
  KdTree tree(3, cloud, nanoflann::KDTreeSingleIndexAdaptorParams(10));
  tree.buildIndex();
  const std::vector<Vec3d> a = transformed(points, gt);
  double sum = 0.0;
  for (const Vec3d& p : a) {
    unsigned index = 0;
    double d2 = 0.0;
    tree.knnSearch(p.data(), 1, &index, &d2);
    sum += std::sqrt(d2);
  }
  return sum / double(a.size());
}

std::vector<Mat4d> bopSymmetries(bool continuousAboutY, double maxSymDiscStep) {
  if (!continuousAboutY) return {Mat4d::Identity()};
  if (!(maxSymDiscStep > 0 && maxSymDiscStep < 10)) fail("BOP symmetries", "max_sym_disc_step {} is not in (0, 10)", maxSymDiscStep);
  const int steps = int(std::ceil(std::numbers::pi / maxSymDiscStep));
  const double step = 2.0 * std::numbers::pi / steps;
  std::vector<Mat4d> out;
  out.reserve(size_t(steps));
  for (int i = 0; i < steps; ++i) {
    Mat4d s = Mat4d::Identity();
    s.topLeftCorner<3, 3>() = Eigen::AngleAxisd(i * step, Vec3d::UnitY()).toRotationMatrix();
    out.push_back(s);  // the axis passes through the origin: no translation
  }
  return out;
}

namespace {

// min over S of max over the points of |e_i - f(T_gt S x_i)|, for `at` the estimate's image of
// point i (camera point or projection) and `map` the same image of a camera point. The inner loop
// stops once a symmetry cannot beat the best so far.
template <typename Image, typename Map>
double minOverSymmetriesOfMax(const std::vector<Vec3d>& points, const std::vector<Image>& e, const Mat4d& gt,
                              const std::vector<Mat4d>& symmetries, Map map) {
  if (points.empty()) return 0.0;
  double best = std::numeric_limits<double>::infinity();
  for (const Mat4d& s : symmetries) {
    const Mat4d g = gt * s;
    const Mat3d r = g.topLeftCorner<3, 3>();
    const Vec3d t = g.topRightCorner<3, 1>();
    double worst = 0.0;
    for (size_t i = 0; i < points.size() && worst < best; ++i) worst = std::max(worst, (e[i] - map(Vec3d(r * points[i] + t))).squaredNorm());
    best = std::min(best, worst);
  }
  return std::sqrt(best);
}

}  // namespace

double mssdError(const std::vector<Vec3d>& points, const Mat4d& gt, const Mat4d& est, const std::vector<Mat4d>& symmetries) {
  return minOverSymmetriesOfMax(points, transformed(points, est), gt, symmetries, [](const Vec3d& p) { return p; });
}

double mspdError(const std::vector<Vec3d>& points, const Mat3d& K, const Mat4d& gt, const Mat4d& est, const std::vector<Mat4d>& symmetries) {
  auto project = [&](const Vec3d& p) {
    const Vec3d q = K * p;
    return Vec2d(q.x() / q.z(), q.y() / q.z());
  };
  std::vector<Vec2d> e;
  e.reserve(points.size());
  for (const Vec3d& p : transformed(points, est)) e.push_back(project(p));
  return minOverSymmetriesOfMax(points, e, gt, symmetries, project);
}

double averageRecall(const std::vector<double>& errors, const std::vector<double>& thresholds) {
  if (errors.empty() || thresholds.empty()) return 0.0;
  double sum = 0.0;
  for (double th : thresholds) sum += accuracyBelow(errors, th);
  return sum / double(thresholds.size());
}

double vocapAuc(const std::vector<double>& errors, double maxThreshold) {
  const size_t n = errors.size();
  if (n == 0) return 0.0;
  std::vector<double> e;
  for (double x : errors)
    if (x <= maxThreshold) e.push_back(x);  // > limit (and infinity, NaN) are failures
  if (e.empty()) return 0.0;
  std::sort(e.begin(), e.end());
  // VOCap: mrec = [0, rec, 0.1], mpre = [0, acc, acc_last]; area = sum (mrec[i] - mrec[i-1]) * mpre[i]
  // over the points where mrec changes. With ties only the first index of a run counts (the
  // toolbox's find(mrec(2:end) ~= mrec(1:end-1))), which the step below reproduces.
  double area = 0.0, prevE = 0.0;
  for (size_t k = 0; k < e.size(); ++k) {
    if (k > 0 && e[k] == e[k - 1]) continue;
    area += (e[k] - prevE) * double(k + 1) / double(n);
    prevE = e[k];
  }
  area += (maxThreshold - prevE) * double(e.size()) / double(n);
  return area / maxThreshold;
}

double accuracyBelow(const std::vector<double>& errors, double threshold) {
  if (errors.empty()) return 0.0;
  size_t c = 0;
  for (double x : errors) c += x < threshold;
  return double(c) / double(errors.size());
}

double Confusion::globalAccuracy() const {
  uint64_t diag = 0, total = 0;
  for (int i = 0; i < k_; ++i)
    for (int j = 0; j < k_; ++j) {
      total += at(i, j);
      if (i == j) diag += at(i, j);
    }
  return total ? double(diag) / double(total) : std::nan("");
}

uint64_t Confusion::truthTotal(int c) const {
  uint64_t t = 0;
  for (int j = 0; j < k_; ++j) t += at(c, j);
  return t;
}

double Confusion::meanAccuracy() const {
  double sum = 0.0;
  int count = 0;
  for (int i = 0; i < k_; ++i) {
    const uint64_t t = truthTotal(i);
    if (t == 0) continue;
    sum += double(at(i, i)) / double(t);
    ++count;
  }
  return count ? sum / count : std::nan("");
}

double Confusion::iou(int c) const {
  uint64_t t = 0, p = 0;
  for (int j = 0; j < k_; ++j) {
    t += at(c, j);
    p += at(j, c);
  }
  const uint64_t uni = t + p - at(c, c);
  return uni ? double(at(c, c)) / double(uni) : std::nan("");
}

double Confusion::meanIou() const {
  double sum = 0.0;
  int count = 0;
  for (int c = 0; c < k_; ++c)
    if (const double v = iou(c); !std::isnan(v)) {
      sum += v;
      ++count;
    }
  return count ? sum / count : std::nan("");
}

double Confusion::weightedIou() const {
  double sum = 0.0;
  uint64_t total = 0;
  for (int c = 0; c < k_; ++c) {
    const uint64_t t = truthTotal(c);
    if (t == 0) continue;
    sum += double(t) * iou(c);
    total += t;
  }
  return total ? sum / double(total) : std::nan("");
}

}  // namespace prolit::lit

namespace prolit::lit {

std::vector<uint8_t> contourOf(const std::vector<uint8_t>& mask, int width, int height) {
  std::vector<uint8_t> c(mask.size(), 0);
  auto in = [&](int x, int y) { return x < 0 || y < 0 || x >= width || y >= height || mask[size_t(y) * width + x] != 0; };
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (mask[size_t(y) * width + x]) {
        bool interior = true;  // survives a 3x3 erosion
        for (int dy = -1; dy <= 1 && interior; ++dy)
          for (int dx = -1; dx <= 1 && interior; ++dx) interior = in(x + dx, y + dy);
        if (!interior) c[size_t(y) * width + x] = 1;
      }
  return c;
}

namespace {
// Fraction of contour pixels of `from` with a contour pixel of `to` within theta.
double matchedFraction(const std::vector<uint8_t>& from, const std::vector<uint8_t>& to, int width, int height, double theta) {
  const int r = int(std::floor(theta));
  const double theta2 = theta * theta;
  int64_t total = 0, matched = 0;
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      if (!from[size_t(y) * width + x]) continue;
      ++total;
      bool hit = false;
      for (int dy = -r; dy <= r && !hit; ++dy)
        for (int dx = -r; dx <= r && !hit; ++dx) {
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= width || qy >= height || double(dx * dx + dy * dy) > theta2) continue;
          hit = to[size_t(qy) * width + qx] != 0;
        }
      matched += hit;
    }
  return total == 0 ? std::nan("") : double(matched) / double(total);
}
}  // namespace

double bfScore(const std::vector<uint8_t>& truthMask, const std::vector<uint8_t>& predictedMask, int width, int height, double theta) {
  const std::vector<uint8_t> gt = contourOf(truthMask, width, height), pr = contourOf(predictedMask, width, height);
  const bool hasGt = std::find(gt.begin(), gt.end(), 1) != gt.end(), hasPr = std::find(pr.begin(), pr.end(), 1) != pr.end();
  if (!hasGt && !hasPr) return std::nan("");
  if (!hasGt || !hasPr) return 0.0;
  const double precision = matchedFraction(pr, gt, width, height, theta), recall = matchedFraction(gt, pr, width, height, theta);
  return precision + recall == 0 ? 0.0 : 2 * precision * recall / (precision + recall);
}

}  // namespace prolit::lit
