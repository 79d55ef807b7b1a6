#include <prolit/core/error.h>
#include <prolit/scenes/silhouette_raster.h>

#include <algorithm>
#include <cmath>
#include <vector>

namespace prolit {

PixelBounds rasteriseSilhouette(const RasterMesh& mesh, const Mat4d& cameraFromObject, const Mat3d& K, int width, int height, uint8_t* mask,
                                uint8_t value) {
  const Mat3d r = cameraFromObject.topLeftCorner<3, 3>();
  const Vec3d t = cameraFromObject.topRightCorner<3, 1>();
  const size_t nv = mesh.vertices.size();
  thread_local std::vector<Vec2d> uv;
  thread_local std::vector<uint8_t> front;
  uv.resize(nv);
  front.resize(nv);
  for (size_t i = 0; i < nv; ++i) {
    const Vec3d p = r * mesh.vertices[i].cast<double>() + t;
    front[i] = p.z() > 1e-3;
    uv[i] = front[i] ? Vec2d(K(0, 0) * p.x() / p.z() + K(0, 2), K(1, 1) * p.y() / p.z() + K(1, 2)) : Vec2d::Zero();
  }
  PixelBounds drawn{width, height, -1, -1};
  const double maxCoord = 1e6 + 4.0 * std::max(width, height);
  for (size_t f = 0; f + 2 < mesh.indices.size(); f += 3) {
    const uint32_t i0 = mesh.indices[f], i1 = mesh.indices[f + 1], i2 = mesh.indices[f + 2];
    PROLIT_CHECK(i0 < nv && i1 < nv && i2 < nv);
    if (!front[i0] || !front[i1] || !front[i2]) continue;
    const Vec2d a = uv[i0], b = uv[i1], c = uv[i2];
    const double area = (b - a).x() * (c - a).y() - (b - a).y() * (c - a).x();
    if (area == 0.0 || (mesh.closed && area < 0.0)) continue;
    // A vertex far outside the image (an object grazing the camera): its triangle is clipped to the
    // image by the box below; coordinates beyond maxCoord are clamped before any int conversion.
    const auto clampCoord = [&](double v) { return std::clamp(v, -maxCoord, maxCoord); };
    const int x0 = std::max(0, int(std::ceil(clampCoord(std::min({a.x(), b.x(), c.x()})))));
    const int x1 = std::min(width - 1, int(std::floor(clampCoord(std::max({a.x(), b.x(), c.x()})))));
    const int y0 = std::max(0, int(std::ceil(clampCoord(std::min({a.y(), b.y(), c.y()})))));
    const int y1 = std::min(height - 1, int(std::floor(clampCoord(std::max({a.y(), b.y(), c.y()})))));
    if (x1 < x0 || y1 < y0) continue;
    const double s = area > 0 ? 1.0 : -1.0;  // either winding: the silhouette is orientation-free
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        const double px = x, py = y;
        const double w0 = s * ((b.x() - a.x()) * (py - a.y()) - (b.y() - a.y()) * (px - a.x()));
        const double w1 = s * ((c.x() - b.x()) * (py - b.y()) - (c.y() - b.y()) * (px - b.x()));
        const double w2 = s * ((a.x() - c.x()) * (py - c.y()) - (a.y() - c.y()) * (px - c.x()));
        if (w0 >= 0 && w1 >= 0 && w2 >= 0) mask[size_t(y) * width + x] = value;
      }
    drawn.x0 = std::min(drawn.x0, x0);
    drawn.y0 = std::min(drawn.y0, y0);
    drawn.x1 = std::max(drawn.x1, x1);
    drawn.y1 = std::max(drawn.y1, y1);
  }
  return drawn;
}

}  // namespace prolit
