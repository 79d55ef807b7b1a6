#include <prolit/estimator/silhouette.h>

#include <algorithm>
#include <cmath>

namespace prolit::lit {

int64_t Mask::count() const {
  int64_t c = 0;
  for (uint8_t p : pixels) c += p != 0;
  return c;
}

Box Mask::bounds() const {
  Box b{width, height, -1, -1};
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x)
      if (at(x, y)) {
        b.x0 = std::min(b.x0, x);
        b.y0 = std::min(b.y0, y);
        b.x1 = std::max(b.x1, x);
        b.y1 = std::max(b.y1, y);
      }
  return b;
}

Box rasteriseSilhouette(const ObjectModel& model, const Mat4d& cameraFromObject, const Mat3d& K, Mask& mask) {
  std::fill(mask.pixels.begin(), mask.pixels.end(), 0);
  const Mat3d r = cameraFromObject.topLeftCorner<3, 3>();
  const Vec3d t = cameraFromObject.topRightCorner<3, 1>();
  const size_t nv = model.rasterVertices.size();
  thread_local std::vector<Vec2d> uv;
  thread_local std::vector<uint8_t> front;
  uv.resize(nv);
  front.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    const Vec3d p = r * model.rasterVertices[i].cast<double>() + t;
    front[i] = p.z() > 1e-3;
    uv[i] = front[i] ? Vec2d(K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2)) : Vec2d::Zero();
  }
  Box drawn{mask.width, mask.height, -1, -1};
  const double maxCoord = 1e6 + 4.0 * std::max(mask.width, mask.height);
  for (size_t f = 0; f + 2 < model.rasterIndices.size(); f += 3) {
    const uint32_t i0 = model.rasterIndices[f], i1 = model.rasterIndices[f + 1], i2 = model.rasterIndices[f + 2];
    if (!front[i0] || !front[i1] || !front[i2]) continue;
    const Vec2d a = uv[i0], b = uv[i1], c = uv[i2];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0.0 || (model.closedRasterMesh && area < 0.0)) continue;
    // A vertex far outside the image (an object grazing the camera): its triangle is clipped to the
    // image by the box below; coordinates beyond maxCoord are clamped before any int conversion.
    const auto clampCoord = [&](double v) { return std::clamp(v, -maxCoord, maxCoord); };
    const int x0 = std::max(0, int(std::ceil(clampCoord(std::min({a.x(), b.x(), c.x()})))));
    const int x1 = std::min(mask.width - 1, int(std::floor(clampCoord(std::max({a.x(), b.x(), c.x()})))));
    const int y0 = std::max(0, int(std::ceil(clampCoord(std::min({a.y(), b.y(), c.y()})))));
    const int y1 = std::min(mask.height - 1, int(std::floor(clampCoord(std::max({a.y(), b.y(), c.y()})))));
    if (x1 < x0 || y1 < y0) continue;
    const double s = area > 0 ? 1.0 : -1.0;  // either winding: the silhouette is orientation-free
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x, py = y;
        const double w0 = s * ((b.x() - a.x()) * (py - a.y()) - (b.y() - a.y()) * (px - a.x()));
        const double w1 = s * ((c.x() - b.x()) * (py - b.y()) - (c.y() - b.y()) * (px - b.x()));
        const double w2 = s * ((a.x() - c.x()) * (py - c.y()) - (a.y() - c.y()) * (px - c.x()));
        if (w0 >= 0 && w1 >= 0 && w2 >= 0) mask.at(x, y) = 1;
      }
    drawn.x0 = std::min(drawn.x0, x0);
    drawn.y0 = std::min(drawn.y0, y0);
    drawn.x1 = std::max(drawn.x1, x1);
    drawn.y1 = std::max(drawn.y1, y1);
  }
  return drawn;
}

Mask boundaryBand(const Mask& m, const Box& box) {
  Mask band(m.width, m.height);
  if (box.empty()) return band;
  const int x0 = std::max(0, box.x0 - 1), x1 = std::min(m.width - 1, box.x1 + 1);
  const int y0 = std::max(0, box.y0 - 1), y1 = std::min(m.height - 1, box.y1 + 1);
  for (int y = y0; y <= y1; ++y)
    for (int x = x0; x <= x1; ++x) {
      bool any = false, all = true;
      for (int dy = -1; dy <= 1; ++dy)
        for (int dx = -1; dx <= 1; ++dx) {
          const int u = x + dx, v = y + dy;
          const bool on = u >= 0 && v >= 0 && u < m.width && v < m.height && m.at(u, v);
          any |= on;
          all &= on;
        }
      band.at(x, y) = any && !all;
    }
  return band;
}

double iouInBox(const Mask& a, const Mask& b, const Box& box) {
  int64_t inter = 0, uni = 0;
  for (int y = std::max(0, box.y0); y <= std::min(a.height - 1, box.y1); ++y) {
    const uint8_t* pa = &a.pixels[size_t(y) * a.width];
    const uint8_t* pb = &b.pixels[size_t(y) * b.width];
    for (int x = std::max(0, box.x0); x <= std::min(a.width - 1, box.x1); ++x) {
      inter += pa[x] & pb[x];
      uni += pa[x] | pb[x];
    }
  }
  return uni ? double(inter) / double(uni) : 0.0;
}

double iou(const Mask& a, const Mask& b) { return iouInBox(a, b, Box{0, 0, a.width - 1, a.height - 1}); }

}  // namespace prolit::lit
