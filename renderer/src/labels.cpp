#include <prolit/renderer/labels.h>

#include <algorithm>

namespace prolit {

std::vector<uint8_t> segmentationFromIds(const std::vector<uint16_t>& id, const std::vector<uint8_t>& isDielectric, int width,
                                         int height, int boundaryWidth) {
  std::vector<uint8_t> seg(size_t(width) * height, 0);
  const int r = std::max(0, boundaryWidth);
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t i = size_t(y) * width + x;
      if (!isDielectric[i]) continue;
      seg[i] = 1;
      bool boundary = false;
      for (int dy = -r; dy <= r && !boundary; ++dy)
        for (int dx = -r; dx <= r; ++dx) {
          if (dx * dx + dy * dy > r * r) continue;
          const int qx = x + dx, qy = y + dy;
          if (qx < 0 || qy < 0 || qx >= width || qy >= height) continue;
          if (id[size_t(qy) * width + qx] != id[i]) {
            boundary = true;
            break;
          }
        }
      if (boundary) seg[i] = 2;
    }
  return seg;
}

}  // namespace prolit
