#include <prolit/estimator/overlay.h>

#include <prolit/core/error.h>
#include <prolit/estimator/silhouette.h>
#include <prolit/io/image_io.h>

namespace prolit::lit {

void drawOutlines(std::vector<uint8_t>& rgb, int width, int height, const Mat3d& K, const std::vector<OverlayOutline>& outlines) {
  if (rgb.size() != size_t(width) * height * 3) fail("overlay", "image buffer holds {} bytes, not {} x {} x 3", rgb.size(), width, height);
  Mask silhouette(width, height);
  for (const OverlayOutline& o : outlines) {
    if (!o.model) continue;
    const Box drawn = rasteriseSilhouette(*o.model, o.cameraFromObject, K, silhouette);
    const Mask band = boundaryBand(silhouette, drawn);
    for (size_t p = 0; p < band.pixels.size(); ++p)
      if (band.pixels[p]) std::copy(o.colour.begin(), o.colour.end(), rgb.begin() + ptrdiff_t(3 * p));
  }
}

void writePoseOverlay(const std::filesystem::path& path, const io::FrameRecord& frame, const std::vector<OverlayOutline>& outlines) {
  const int c = frame.rig.centreView();
  io::Image<uint8_t> view = io::readImage<uint8_t>(frame.viewImage(c), 3);
  if (view.width != frame.rig.spec().width || view.height != frame.rig.spec().height)
    fail(frame.viewImage(c).string(), "is {} x {}, the rig's views are {} x {}", view.width, view.height, frame.rig.spec().width, frame.rig.spec().height);
  drawOutlines(view.pixels, view.width, view.height, frame.rig.intrinsics(c), outlines);
  io::writeImage(path, view.width, view.height, 3, view.pixels.data());
}

}  // namespace prolit::lit
