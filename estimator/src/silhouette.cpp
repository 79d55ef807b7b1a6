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
  const RasterMesh mesh{model.rasterVertices, model.rasterIndices, model.closedRasterMesh};
  return prolit::rasteriseSilhouette(mesh, cameraFromObject, K, mask.width, mask.height, mask.pixels.data());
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

double iouInBox(const Mask& a, const Mask& b, const Box& box, const Mask* ignore) {
  int64_t inter = 0, uni = 0;
  for (int y = std::max(0, box.y0); y <= std::min(a.height - 1, box.y1); ++y) {
    const uint8_t* pa = &a.pixels[size_t(y) * a.width];
    const uint8_t* pb = &b.pixels[size_t(y) * b.width];
    const uint8_t* pi = ignore ? &ignore->pixels[size_t(y) * ignore->width] : nullptr;
    for (int x = std::max(0, box.x0); x <= std::min(a.width - 1, box.x1); ++x) {
      const int keep = pi ? 1 - (pi[x] & 1) : 1;
      inter += (pa[x] & pb[x]) * keep;
      uni += (pa[x] | pb[x]) * keep;
    }
  }
  return uni ? double(inter) / double(uni) : 0.0;
}

double iou(const Mask& a, const Mask& b) { return iouInBox(a, b, Box{0, 0, a.width - 1, a.height - 1}); }

}  // namespace prolit::lit
