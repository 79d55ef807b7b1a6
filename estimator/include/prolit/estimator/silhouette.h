#pragma once
// Binary masks and the silhouette of a posed model (estimator-spec 6.3-6.4). The silhouette is the
// one object raster of prolit::scenes (silhouette_raster.h: pixel centres, no z-buffer, one facing
// and the outline fill for closed meshes) over the model's raster mesh (the built-ins' silhouette
// solids).
// Thread safety: functions are pure; a Mask is owned by its caller.
#include <prolit/core/math.h>
#include <prolit/estimator/object_model.h>
#include <prolit/scenes/silhouette_raster.h>

#include <cstdint>
#include <vector>

namespace prolit::lit {

using Box = PixelBounds;  ///< inclusive pixel bounds; empty when x1 < x0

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

/// dilate3x3(m) minus erode3x3(m), restricted to `box` grown by one pixel: a 2-3 px band that
/// straddles the outline (for drawing outlines).
Mask boundaryBand(const Mask& m, const Box& box);
/// The same into `band` (resized to m's size when it differs), so a caller can reuse one buffer.
void boundaryBandInto(const Mask& m, const Box& box, Mask& band);

/// The boundary class's own rule (renderer/labels.h) applied to a silhouette: the pixels of m
/// (within `box`) with a pixel q at Euclidean distance <= width (pixel centres), inside the image,
/// that is not in m. So it lies inside the outline, as the labels do: a band straddling the
/// outline matches the labels best on a silhouette one pixel too small, which biased depths far.
void innerBoundaryBandInto(const Mask& m, const Box& box, int width, Mask& band);
Mask innerBoundaryBand(const Mask& m, const Box& box, int width);

/// |a & b| / |a | b| over the pixels of `box` (clipped to the image); 0 when both are empty there.
/// Pixels set in `ignore` (same size, or null) count in neither: where something nearer may hide
/// the object, its silhouette there is neither confirmed nor contradicted.
double iouInBox(const Mask& a, const Mask& b, const Box& box, const Mask* ignore = nullptr);
/// iouInBox over the whole image.
double iou(const Mask& a, const Mask& b);

}  // namespace prolit::lit
