#pragma once
// Binary masks and the silhouette of a posed model (estimator-spec 6.3-6.4): the model's coarse
// mesh is projected with the view's intrinsics and its triangles filled by edge functions at pixel
// centres (OpenCV convention: integer (u, v) is a pixel centre), without a z-buffer, because only
// the union silhouette matters; this also fills the interior of see-through objects, as the
// instance labels do. Triangles with a vertex at z <= 1 mm are skipped (behind or at the camera);
// for a closed mesh only one facing is drawn (it alone covers the whole silhouette).
// Thread safety: functions are pure; a Mask is owned by its caller.
#include <prolit/core/math.h>
#include <prolit/estimator/object_model.h>

#include <cstdint>
#include <vector>

namespace prolit::lit {

struct Box {
  int x0 = 0, y0 = 0, x1 = -1, y1 = -1;  ///< inclusive pixel bounds; empty when x1 < x0
  bool empty() const { return x1 < x0 || y1 < y0; }
};

struct Mask {
  int width = 0, height = 0;
  std::vector<uint8_t> pixels;  ///< 0 or 1, row-major
  Mask() = default;
  Mask(int w, int h) : width(w), height(h), pixels(size_t(w) * h, 0) {}
  uint8_t& at(int x, int y) { return pixels[size_t(y) * width + x]; }
  uint8_t at(int x, int y) const { return pixels[size_t(y) * width + x]; }
  int64_t count() const;
  Box bounds() const;
};

/// Fills `mask` (already sized) with the silhouette of `model` at `cameraFromObject` seen through
/// `K`; returns the bounding box of what was drawn.
Box rasteriseSilhouette(const ObjectModel& model, const Mat4d& cameraFromObject, const Mat3d& K, Mask& mask);

/// dilate3x3(m) minus erode3x3(m), restricted to `box` grown by one pixel: the 2-3 px band the
/// training boundary labels use.
Mask boundaryBand(const Mask& m, const Box& box);

/// |a & b| / |a | b| over the pixels of `box` (clipped to the image); 0 when both are empty there.
double iouInBox(const Mask& a, const Mask& b, const Box& box);
/// iouInBox over the whole image.
double iou(const Mask& a, const Mask& b);

}  // namespace prolit::lit
