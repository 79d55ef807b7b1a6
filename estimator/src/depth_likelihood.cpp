#include <prolit/core/error.h>
#include <prolit/estimator/depth_likelihood.h>
#include <prolit/io/image_io.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>

namespace prolit::lit {
namespace {

// Sobel (MATLAB imgradientxy's default) per colour channel, replicated borders.
void sobel(const std::vector<float>& img, int w, int h, std::vector<float>& gx, std::vector<float>& gy) {
  gx.assign(img.size(), 0.0f);
  gy.assign(img.size(), 0.0f);
  auto at = [&](int x, int y, int c) {
    x = std::clamp(x, 0, w - 1);
    y = std::clamp(y, 0, h - 1);
    return img[(size_t(y) * w + x) * 3 + c];
  };
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const float dx = (at(x + 1, y - 1, c) + 2 * at(x + 1, y, c) + at(x + 1, y + 1, c)) - (at(x - 1, y - 1, c) + 2 * at(x - 1, y, c) + at(x - 1, y + 1, c));
        const float dy = (at(x - 1, y + 1, c) + 2 * at(x, y + 1, c) + at(x + 1, y + 1, c)) - (at(x - 1, y - 1, c) + 2 * at(x, y - 1, c) + at(x + 1, y - 1, c));
        gx[(size_t(y) * w + x) * 3 + c] = dx;
        gy[(size_t(y) * w + x) * 3 + c] = dy;
      }
}

// Catmull-Rom (bicubic, a = -0.5) sample of a 3-channel image at (x, y), replicated borders.
// Bilinear interpolation blurs by a shift-dependent amount, which biases the cost minimum towards
// whole-pixel shifts by a few hypothesis steps at the 0.1-1 px disparities of a 1 mm rig; the cubic
// kernel keeps the peak within one step (tests/estimator).
inline void catmullRom(const std::vector<float>& img, int w, int h, double x, double y, float out[3]) {
  x = std::clamp(x, 0.0, double(w - 1));
  y = std::clamp(y, 0.0, double(h - 1));
  const int ix = int(std::floor(x)), iy = int(std::floor(y));
  const double fx = x - ix, fy = y - iy;
  auto weights = [](double t, double wt[4]) {
    const double t2 = t * t, t3 = t2 * t;
    wt[0] = -0.5 * t3 + t2 - 0.5 * t;
    wt[1] = 1.5 * t3 - 2.5 * t2 + 1.0;
    wt[2] = -1.5 * t3 + 2.0 * t2 + 0.5 * t;
    wt[3] = 0.5 * t3 - 0.5 * t2;
  };
  double wx[4], wy[4];
  weights(fx, wx);
  weights(fy, wy);
  double acc[3] = {0, 0, 0};
  for (int j = 0; j < 4; ++j) {
    const int yy = std::clamp(iy - 1 + j, 0, h - 1);
    for (int i = 0; i < 4; ++i) {
      const int xx = std::clamp(ix - 1 + i, 0, w - 1);
      const double wgt = wx[i] * wy[j];
      const float* p = &img[(size_t(yy) * w + xx) * 3];
      acc[0] += wgt * p[0];
      acc[1] += wgt * p[1];
      acc[2] += wgt * p[2];
    }
  }
  out[0] = float(acc[0]);
  out[1] = float(acc[1]);
  out[2] = float(acc[2]);
}

inline float dist3(const float a[3], const float* b) {
  const float d0 = a[0] - b[0], d1 = a[1] - b[1], d2 = a[2] - b[2];
  return std::sqrt(d0 * d0 + d1 * d1 + d2 * d2);
}

// Jeon et al.'s cost T between the centre view c at pixel (x, y) and view a sampled at (sx, sy),
// psi = |dcol| / (|drow| + |dcol|) weighting the x-gradient term.
inline double jeonCost(const LightFieldImages& lf, int c, int a, double psi, int x, int y, double sx, double sy, const DlvOptions& o) {
  const int w = lf.width, h = lf.height;
  const size_t ci = (size_t(y) * w + x) * 3;
  float I[3], Gx[3], Gy[3];
  catmullRom(lf.rgb[a], w, h, sx, sy, I);
  catmullRom(lf.gradX[a], w, h, sx, sy, Gx);
  catmullRom(lf.gradY[a], w, h, sx, sy, Gy);
  const double cI = std::min<double>(dist3(I, &lf.rgb[c][ci]), o.tau1);
  const double cG = psi * std::min<double>(dist3(Gx, &lf.gradX[c][ci]), o.tau2) + (1 - psi) * std::min<double>(dist3(Gy, &lf.gradY[c][ci]), o.tau2);
  return (1 - o.alpha) * cI + o.alpha * cG;
}

}  // namespace

LightFieldImages makeLightField(const LightFieldRig& rig, std::vector<std::vector<float>> rgb) {
  LightFieldImages lf;
  lf.rig = rig;
  lf.width = rig.spec().width;
  lf.height = rig.spec().height;
  if (int(rgb.size()) != rig.viewCount()) fail("light field", "{} views given, the rig has {}", rgb.size(), rig.viewCount());
  lf.rgb = std::move(rgb);
  lf.gradX.resize(lf.rgb.size());
  lf.gradY.resize(lf.rgb.size());
  for (size_t v = 0; v < lf.rgb.size(); ++v) {
    if (lf.rgb[v].size() != size_t(lf.width) * lf.height * 3) fail("light field", "view {} has the wrong size", v);
    sobel(lf.rgb[v], lf.width, lf.height, lf.gradX[v], lf.gradY[v]);
  }
  return lf;
}

LightFieldImages loadLightField(const io::FrameRecord& frame) {
  const LightFieldRig& rig = frame.rig;
  std::vector<std::vector<float>> rgb;
  for (int v = 0; v < rig.viewCount(); ++v) {
    const std::filesystem::path p = frame.viewImage(v);
    const io::Image<uint8_t> img = io::readImage<uint8_t>(p, 3);
    if (img.width != rig.spec().width || img.height != rig.spec().height)
      fail(p.string(), "is {} x {}, the rig says {} x {}", img.width, img.height, rig.spec().width, rig.spec().height);
    std::vector<float> f(img.pixels.size());
    for (size_t i = 0; i < f.size(); ++i) f[i] = img.pixels[i] / 255.0f;
    rgb.push_back(std::move(f));
  }
  return makeLightField(rig, std::move(rgb));
}

double DepthDistribution::mode() const {
  return depth[size_t(std::max_element(prob.begin(), prob.end()) - prob.begin())];
}

DepthDistribution depthLikelihood(const LightFieldImages& lf, int u, int v, const DlvOptions& o) {
  const LightFieldRig& rig = lf.rig;
  const int c = rig.centreView(), w = lf.width, h = lf.height;
  const int rc = rig.rowOf(c), cc = rig.colOf(c);
  const double dMax = rig.disparityFromDepth(o.minDepth), dMin = rig.disparityFromDepth(o.maxDepth);
  DepthDistribution out;
  const int K = std::max(2, o.hypotheses);
  out.depth.resize(K);
  out.cost.assign(K, 0.0);
  std::vector<double> disparity(K);
  for (int k = 0; k < K; ++k) {
    disparity[k] = dMax + (dMin - dMax) * k / double(K - 1);
    out.depth[k] = rig.depthFromDisparity(disparity[k]);
  }
  const double aspect = rig.spec().fy / rig.spec().fx;
  int samples = 0;
  for (int a = 0; a < rig.viewCount(); ++a) {
    if (a == c) continue;
    const int di = rig.rowOf(a) - rc, dj = rig.colOf(a) - cc;
    const double psi = double(std::abs(dj)) / double(std::abs(di) + std::abs(dj));
    for (int dy = -o.windowRadius; dy <= o.windowRadius; ++dy)
      for (int dx = -o.windowRadius; dx <= o.windowRadius; ++dx) {
        const int x = std::clamp(u + dx, 0, w - 1), y = std::clamp(v + dy, 0, h - 1);
        for (int k = 0; k < K; ++k) {
          // a point at disparity d seen at x in the centre view is at x - d * dcol in view a (rig.h);
          // vertically the shift is fy * b / Z, i.e. d * fy / fx
          out.cost[k] += jeonCost(lf, c, a, psi, x, y, x - disparity[k] * dj, y - disparity[k] * aspect * di, o);
        }
        ++samples;
      }
  }
  out.prob.resize(K);
  if (samples == 0) {  // a one-view rig: no depth information
    std::fill(out.prob.begin(), out.prob.end(), 1.0 / K);
    return out;
  }
  double minCost = 1e300;
  for (double& s : out.cost) {
    s /= samples;
    minCost = std::min(minCost, s);
  }
  double sum = 0.0;
  for (int k = 0; k < K; ++k) sum += out.prob[k] = std::exp(-(out.cost[k] - minCost) / o.sigma);
  for (double& p : out.prob) p /= sum;
  return out;
}

float DepthLikelihoodVolume::at(int x, int y, double z) const {
  if (x < roi.x0 || x > roi.x1 || y < roi.y0 || y > roi.y1 || depth.size() < 2) return 0.0f;
  const double step = (depth.back() - depth.front()) / double(depth.size() - 1);
  const double k = std::round((z - depth.front()) / step);
  if (!(k >= 0 && k < double(depth.size()))) return 0.0f;
  const int rw = roi.x1 - roi.x0 + 1;
  return peak[(size_t(y - roi.y0) * rw + size_t(x - roi.x0)) * depth.size() + size_t(k)];
}

DepthLikelihoodVolume depthLikelihoodVolume(const LightFieldImages& lf, const PixelBounds& region, std::vector<double> depths, const DlvOptions& o) {
  const LightFieldRig& rig = lf.rig;
  const int c = rig.centreView(), w = lf.width, h = lf.height, r = std::max(0, o.windowRadius);
  const int rc = rig.rowOf(c), cc = rig.colOf(c);
  if (depths.size() < 2 || !(depths.front() > 0) || !(depths.back() > depths.front()))
    fail("depth likelihood volume", "needs at least two ascending positive depths");
  const double step = (depths.back() - depths.front()) / double(depths.size() - 1);
  for (size_t k = 0; k < depths.size(); ++k)
    if (!(std::abs(depths[k] - (depths.front() + step * double(k))) <= 1e-6 * step))
      fail("depth likelihood volume", "depth planes must be uniformly spaced (plane {} is {} m)", k, depths[k]);
  DepthLikelihoodVolume vol;
  vol.roi = PixelBounds{std::max(0, region.x0), std::max(0, region.y0), std::min(w - 1, region.x1), std::min(h - 1, region.y1)};
  vol.depth = std::move(depths);
  if (vol.roi.empty()) return vol;
  const int rw = vol.roi.x1 - vol.roi.x0 + 1, rh = vol.roi.y1 - vol.roi.y0 + 1, K = int(vol.depth.size());
  if (int64_t(rw) * rh * K > kMaxVolumeCells)
    fail("depth likelihood volume", "{} x {} px x {} planes exceed the limit of {} cells (memory)", rw, rh, K, kMaxVolumeCells);
  // The window's pixels around the region, clamped to the image as depthLikelihood clamps them.
  const int ex0 = std::max(0, vol.roi.x0 - r), ey0 = std::max(0, vol.roi.y0 - r);
  const int ex1 = std::min(w - 1, vol.roi.x1 + r), ey1 = std::min(h - 1, vol.roi.y1 + r);
  const int ew = ex1 - ex0 + 1, eh = ey1 - ey0 + 1;
  const double aspect = rig.spec().fy / rig.spec().fx;
  int views = 0;
  for (int a = 0; a < rig.viewCount(); ++a) views += a != c;
  std::vector<float> cost(size_t(rw) * rh * K, 0.0f);
  // One depth plane per task: the per-pixel cost averaged over the views, then the window mean.
  tbb::parallel_for(0, K, [&](int k) {
    const double d = rig.disparityFromDepth(vol.depth[size_t(k)]);
    std::vector<double> pixel(size_t(ew) * eh, 0.0);
    for (int a = 0; a < rig.viewCount(); ++a) {
      if (a == c) continue;
      const int di = rig.rowOf(a) - rc, dj = rig.colOf(a) - cc;
      const double psi = double(std::abs(dj)) / double(std::abs(di) + std::abs(dj));
      for (int y = ey0; y <= ey1; ++y)
        for (int x = ex0; x <= ex1; ++x) pixel[size_t(y - ey0) * ew + (x - ex0)] += jeonCost(lf, c, a, psi, x, y, x - d * dj, y - d * aspect * di, o);
    }
    for (int y = vol.roi.y0; y <= vol.roi.y1; ++y)
      for (int x = vol.roi.x0; x <= vol.roi.x1; ++x) {
        double sum = 0.0;
        for (int dy = -r; dy <= r; ++dy)
          for (int dx = -r; dx <= r; ++dx) sum += pixel[size_t(std::clamp(y + dy, 0, h - 1) - ey0) * ew + (std::clamp(x + dx, 0, w - 1) - ex0)];
        cost[(size_t(y - vol.roi.y0) * rw + (x - vol.roi.x0)) * K + k] = float(sum / (double(views) * (2 * r + 1) * (2 * r + 1)));
      }
  });
  // Softmin over the planes per pixel (spec 5.5), divided by its largest value.
  vol.peak.resize(cost.size());
  std::vector<float> sorted(static_cast<size_t>(K));
  for (size_t p = 0; p < size_t(rw) * rh; ++p) {
    const float* s = &cost[p * K];
    float* out = &vol.peak[p * K];
    const float lo = *std::min_element(s, s + K);
    double sigma = o.sigma;
    if (o.adaptiveSigma) {
      std::copy(s, s + K, sorted.begin());
      std::nth_element(sorted.begin(), sorted.begin() + K / 2, sorted.end());
      sigma = std::max(0.005, (double(sorted[size_t(K / 2)]) - lo) / 3.0);
    }
    for (int k = 0; k < K; ++k) out[k] = views ? float(std::exp(-(double(s[k]) - lo) / sigma)) : 1.0f;
  }
  return vol;
}

}  // namespace prolit::lit
