#pragma once
// Pose overlays for people to look at: a frame's centre view with the outlines of posed models
// drawn on it (the 2-3 px band that straddles each model's silhouette outline, from the same
// raster the particle filter scores; the filter itself scores the inner band, silhouette.h).
// Thread safety: pure functions; the image buffer is the caller's.
#include <prolit/core/math.h>
#include <prolit/estimator/object_model.h>
#include <prolit/estimator/plot.h>
#include <prolit/io/frame_record.h>

#include <filesystem>
#include <vector>

namespace prolit::lit {

struct OverlayOutline {
  const ObjectModel* model = nullptr;  ///< not owned; must outlive the call
  Mat4d cameraFromObject = Mat4d::Identity();  ///< model origin in the centre view's OpenCV frame, metres
  Rgb colour{255, 0, 0};
};

/// Draws each outline into `rgb` (8-bit RGB, row-major, `width` x `height`) seen through `K`.
void drawOutlines(std::vector<uint8_t>& rgb, int width, int height, const Mat3d& K, const std::vector<OverlayOutline>& outlines);

/// The centre view of `frame` with `outlines` drawn on it, written to `path` (PNG).
void writePoseOverlay(const std::filesystem::path& path, const io::FrameRecord& frame, const std::vector<OverlayOutline>& outlines);

}  // namespace prolit::lit
