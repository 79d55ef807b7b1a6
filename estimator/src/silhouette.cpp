#include <prolit/estimator/silhouette.h>

#include <prolit/core/error.h>

#include <fmt/format.h>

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
  const RasterMesh mesh{model.rasterVertices, model.rasterIndices, model.closedRasterMesh, model.rasterEdges.sides.empty() ? nullptr : &model.rasterEdges};
  return prolit::rasteriseSilhouette(mesh, cameraFromObject, K, mask.width, mask.height, mask.pixels.data());
}

void boundaryBandInto(const Mask& m, const Box& box, Mask& band) {
  if (band.width != m.width || band.height != m.height) band = Mask(m.width, m.height);
  std::fill(band.pixels.begin(), band.pixels.end(), 0);
  if (box.empty()) return;
  const int w = m.width, h = m.height;
  const int x0 = std::max(0, box.x0 - 1), x1 = std::min(w - 1, box.x1 + 1);
  const int y0 = std::max(0, box.y0 - 1), y1 = std::min(h - 1, box.y1 + 1);
  if (x1 < x0 || y1 < y0) return;
  // Separable 3 x 3 dilation (any) and erosion (all): first across each row (rows y0 - 1 .. y1 + 1,
  // pixels outside the image off), then down the columns.
  const int cols = x1 - x0 + 1;
  thread_local std::vector<uint8_t> rowAny, rowAll;
  rowAny.assign(size_t(cols) * (y1 - y0 + 3), 0);
  rowAll.assign(rowAny.size(), 0);
  for (int r = y0 - 1; r <= y1 + 1; ++r) {
    if (r < 0 || r >= h) continue;  // off: any 0, all 0
    const uint8_t* row = &m.pixels[size_t(r) * w];
    uint8_t* any = &rowAny[size_t(r - y0 + 1) * cols];
    uint8_t* all = &rowAll[size_t(r - y0 + 1) * cols];
    for (int x = x0; x <= x1; ++x) {
      const uint8_t l = x > 0 ? row[x - 1] : 0, c = row[x], rr = x + 1 < w ? row[x + 1] : 0;
      any[x - x0] = l | c | rr;
      all[x - x0] = l & c & rr;
    }
  }
  for (int y = y0; y <= y1; ++y) {
    const size_t up = size_t(y - y0) * cols, mid = up + cols, down = mid + cols;
    uint8_t* out = &band.pixels[size_t(y) * w + x0];
    for (int i = 0; i < cols; ++i) {
      const uint8_t any = rowAny[up + i] | rowAny[mid + i] | rowAny[down + i];
      const uint8_t all = rowAll[up + i] & rowAll[mid + i] & rowAll[down + i];
      out[i] = any & uint8_t(all ^ 1);
    }
  }
}

void innerBoundaryBandInto(const Mask& m, const Box& box, int width, Mask& band) {
  if (band.width != m.width || band.height != m.height) band = Mask(m.width, m.height);
  std::fill(band.pixels.begin(), band.pixels.end(), 0);
  if (box.empty() || width <= 0) return;
  if (width > 64) fail("boundary band", "width {} px is beyond the 64 px the labels allow", width);
  const int w = m.width, h = m.height, R = width;
  const int x0 = std::max(0, box.x0), x1 = std::min(w - 1, box.x1), y0 = std::max(0, box.y0), y1 = std::min(h - 1, box.y1);
  if (x1 < x0 || y1 < y0) return;
  // band = m minus its erosion by the disc |d| <= R (pixel centres), the disc being the union of its
  // rows dy with half-widths floor(sqrt(R^2 - dy^2)); pixels beyond the image count as inside m
  // (the image border is not a contour). The erosion is separable by rows: first each row eroded
  // by every half-width the disc uses (running ANDs of shifted rows), then ANDed down the disc's
  // rows. Byte-wise ANDs of whole rows, which the compiler vectorises.
  int halfWidth[2 * 64 + 1];
  for (int dy = -R; dy <= R; ++dy) halfWidth[dy + R] = int(std::floor(std::sqrt(double(R * R - dy * dy)) + 1e-9));
  const int cols = x1 - x0 + 1, padded = cols + 2 * R;
  const int ry0 = std::max(0, y0 - R), ry1 = std::min(h - 1, y1 + R), rows = ry1 - ry0 + 1;
  thread_local std::vector<uint8_t> pad, eroded, interior;
  pad.assign(size_t(padded), 1);
  eroded.resize(size_t(R + 1) * rows * cols);  // [halfWidth][row - ry0][x - x0]
  for (int y = ry0; y <= ry1; ++y) {
    const uint8_t* row = &m.pixels[size_t(y) * w];
    const int from = std::max(0, x0 - R), to = std::min(w - 1, x1 + R);
    std::fill(pad.begin(), pad.end(), uint8_t(1));
    std::copy(row + from, row + to + 1, pad.begin() + (from - (x0 - R)));
    uint8_t* e0 = &eroded[size_t(y - ry0) * cols];
    std::copy(pad.begin() + R, pad.begin() + R + cols, e0);
    for (int hw = 1; hw <= R; ++hw) {
      const uint8_t* prev = &eroded[(size_t(hw - 1) * rows + (y - ry0)) * cols];
      uint8_t* e = &eroded[(size_t(hw) * rows + (y - ry0)) * cols];
      const uint8_t* left = pad.data() + R - hw;
      const uint8_t* right = pad.data() + R + hw;
      for (int i = 0; i < cols; ++i) e[i] = prev[i] & left[i] & right[i];
    }
  }
  interior.resize(size_t(cols));
  for (int y = y0; y <= y1; ++y) {
    std::fill(interior.begin(), interior.end(), uint8_t(1));
    for (int dy = -R; dy <= R; ++dy) {
      const int yy = y + dy;
      if (yy < 0 || yy >= h) continue;  // beyond the image: inside
      const uint8_t* e = &eroded[(size_t(halfWidth[dy + R]) * rows + (yy - ry0)) * cols];
      for (int i = 0; i < cols; ++i) interior[i] &= e[i];
    }
    const uint8_t* in = &m.pixels[size_t(y) * w + x0];
    uint8_t* out = &band.pixels[size_t(y) * w + x0];
    for (int i = 0; i < cols; ++i) out[i] = in[i] & uint8_t(interior[i] ^ 1);
  }
}

Mask innerBoundaryBand(const Mask& m, const Box& box, int width) {
  Mask band(m.width, m.height);
  innerBoundaryBandInto(m, box, width, band);
  return band;
}

Mask boundaryBand(const Mask& m, const Box& box) {
  Mask band(m.width, m.height);
  boundaryBandInto(m, box, band);
  return band;
}

double iouInBox(const Mask& a, const Mask& b, const Box& box, const Mask* ignore) {
  if (b.width != a.width || b.height != a.height || (ignore && (ignore->width != a.width || ignore->height != a.height)))
    fail("iou", "masks of different sizes ({} x {}, {} x {}{})", a.width, a.height, b.width, b.height,
         ignore ? fmt::format(", ignore {} x {}", ignore->width, ignore->height) : std::string());
  int64_t inter = 0, uni = 0;
  const int x0 = std::max(0, box.x0), x1 = std::min(a.width - 1, box.x1);
  for (int y = std::max(0, box.y0); y <= std::min(a.height - 1, box.y1); ++y) {
    const uint8_t* pa = &a.pixels[size_t(y) * a.width];
    const uint8_t* pb = &b.pixels[size_t(y) * b.width];
    uint32_t rowInter = 0, rowUnion = 0;  // a row has < 2^32 pixels; 32-bit sums vectorise
    if (ignore) {
      const uint8_t* pi = &ignore->pixels[size_t(y) * ignore->width];
      for (int x = x0; x <= x1; ++x) {
        const uint8_t keep = uint8_t((pi[x] & 1) ^ 1);
        rowInter += uint32_t(pa[x] & pb[x] & keep);
        rowUnion += uint32_t((pa[x] | pb[x]) & keep);
      }
    } else {
      for (int x = x0; x <= x1; ++x) {
        rowInter += uint32_t(pa[x] & pb[x]);
        rowUnion += uint32_t(pa[x] | pb[x]);
      }
    }
    inter += rowInter;
    uni += rowUnion;
  }
  return uni ? double(inter) / double(uni) : 0.0;
}

double iou(const Mask& a, const Mask& b) { return iouInBox(a, b, Box{0, 0, a.width - 1, a.height - 1}); }

}  // namespace prolit::lit
