#include <prolit/renderer/mip_texture.h>

#include <algorithm>
#include <cmath>

namespace prolit {
namespace {

TextureData halve(const TextureData& t) {
  TextureData h;
  h.source = t.source;
  h.width = std::max(1, t.width / 2);
  h.height = std::max(1, t.height / 2);
  h.rgb.resize(size_t(h.width) * h.height * 3);
  // A 1-texel axis stays 1 texel: its two "neighbours" are the same texel.
  const int dx = t.width > 1 ? 1 : 0, dy = t.height > 1 ? 1 : 0;
  for (int y = 0; y < h.height; ++y)
    for (int x = 0; x < h.width; ++x)
      for (int c = 0; c < 3; ++c) {
        auto at = [&](int xx, int yy) { return t.rgb[(size_t(yy) * t.width + xx) * 3 + c]; };
        const int x0 = 2 * x * dx, y0 = 2 * y * dy;
        h.rgb[(size_t(y) * h.width + x) * 3 + c] = 0.25f * (at(x0, y0) + at(x0 + dx, y0) + at(x0, y0 + dy) + at(x0 + dx, y0 + dy));
      }
  return h;
}

}  // namespace

MipTexture::MipTexture(TextureData level0, bool withMips) {
  texelsPerUv_ = std::sqrt(float(level0.width) * float(level0.height));
  levels_.push_back(std::move(level0));
  if (!withMips) return;
  while (levels_.back().width > 1 || levels_.back().height > 1) levels_.push_back(halve(levels_.back()));
}

Rgb MipTexture::bilinear(int level, const Vec2f& uv) const {
  const TextureData& t = levels_[size_t(level)];
  const float x = (uv.x() - std::floor(uv.x())) * float(t.width) - 0.5f;
  const float y = (uv.y() - std::floor(uv.y())) * float(t.height) - 0.5f;
  const float fx = std::floor(x), fy = std::floor(y);
  const float ax = x - fx, ay = y - fy;
  // x, y lie in [-0.5, size - 0.5): the neighbours wrap by at most one period.
  int x0 = int(fx), y0 = int(fy);
  int x1 = x0 + 1, y1 = y0 + 1;
  if (x0 < 0) x0 += t.width;
  if (y0 < 0) y0 += t.height;
  if (x1 >= t.width) x1 -= t.width;
  if (y1 >= t.height) y1 -= t.height;
  const float* row0 = &t.rgb[size_t(y0) * t.width * 3];
  const float* row1 = &t.rgb[size_t(y1) * t.width * 3];
  const Rgb c00 = Eigen::Map<const Rgb>(row0 + 3 * x0), c10 = Eigen::Map<const Rgb>(row0 + 3 * x1);
  const Rgb c01 = Eigen::Map<const Rgb>(row1 + 3 * x0), c11 = Eigen::Map<const Rgb>(row1 + 3 * x1);
  return (1 - ay) * ((1 - ax) * c00 + ax * c10) + ay * ((1 - ax) * c01 + ax * c11);
}

Rgb MipTexture::eval(const Vec2f& uv, float lod) const {
  const int last = levelCount() - 1;
  if (!(lod > 0.0f) || last == 0) return bilinear(0, uv);  // also NaN: a point lookup
  if (lod >= float(last)) return bilinear(last, uv);
  const int k = int(lod);
  const float a = lod - float(k);
  return (1.0f - a) * bilinear(k, uv) + a * bilinear(k + 1, uv);
}

}  // namespace prolit
