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
  const RasterMesh mesh{model.rasterVertices, model.rasterIndices, model.closedRasterMesh};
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
  // The disc |d| <= R is the union of its rows dy with half-widths floor(sqrt(R^2 - dy^2)); a pixel
  // is interior when, in every row y + dy, its nearest pixel outside m (along that row, capped at
  // R + 1; beyond the image nothing counts) is farther than that half-width.
  const int cx0 = std::max(0, x0 - R), cx1 = std::min(w - 1, x1 + R), cols = cx1 - cx0 + 1;
  const int ry0 = std::max(0, y0 - R), ry1 = std::min(h - 1, y1 + R);
  thread_local std::vector<uint8_t> gap;  // [row - ry0][x - cx0]: distance to the nearest 0 in the row
  gap.assign(size_t(cols) * (ry1 - ry0 + 1), uint8_t(R + 1));
  const uint8_t cap = uint8_t(R + 1);
  for (int y = ry0; y <= ry1; ++y) {
    const uint8_t* row = &m.pixels[size_t(y) * w];
    uint8_t* g = &gap[size_t(y - ry0) * cols];
    uint8_t run = cap;  // from the left; pixels left of cx0 within R are read directly
    for (int x = std::max(0, cx0 - R); x < cx0; ++x) run = row[x] ? uint8_t(std::min<int>(cap, run + 1)) : 0;
    for (int x = cx0; x <= cx1; ++x) g[x - cx0] = run = row[x] ? uint8_t(std::min<int>(cap, run + 1)) : 0;
    run = cap;
    for (int x = std::min(w - 1, cx1 + R); x > cx1; --x) run = row[x] ? uint8_t(std::min<int>(cap, run + 1)) : 0;
    for (int x = cx1; x >= cx0; --x) {
      run = row[x] ? uint8_t(std::min<int>(cap, run + 1)) : 0;
      g[x - cx0] = std::min(g[x - cx0], run);
    }
  }
  // A row's gap counts the pixel itself as 1: "a 0 within half-width hw" is gap <= hw.
  int halfWidth[2 * 64 + 1];
  for (int dy = -R; dy <= R; ++dy) halfWidth[dy + R] = int(std::floor(std::sqrt(double(R * R - dy * dy)) + 1e-9));
  for (int y = y0; y <= y1; ++y) {
    const uint8_t* in = &m.pixels[size_t(y) * w];
    uint8_t* out = &band.pixels[size_t(y) * w];
    for (int x = x0; x <= x1; ++x) {
      if (!in[x]) continue;
      bool edge = false;
      for (int dy = -R; dy <= R && !edge; ++dy) {
        const int yy = y + dy;
        if (yy < 0 || yy >= h) continue;  // the image border is not a contour
        edge = gap[size_t(yy - ry0) * cols + (x - cx0)] <= halfWidth[dy + R];
      }
      out[x] = edge;
    }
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
