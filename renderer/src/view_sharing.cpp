#include "view_sharing.h"

#include <tbb/parallel_for.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>

namespace prolit::detail {
namespace {

// A target pixel as the pass sees it: the object its own samples saw and their inverse-depth band,
// or kClosed when it keeps its own samples (one of them is not shareable, they saw different
// objects, or another view's sample of something else has landed in it).
constexpr int32_t kClosed = std::numeric_limits<int32_t>::min();
struct PixelKey {
  int32_t object = kClosed;
  float inverseDepthLo = 0.0f, inverseDepthHi = 0.0f;
};
struct PixelSum {
  float rgb[3] = {0.0f, 0.0f, 0.0f};
  uint32_t count = 0;
};

}  // namespace

uint64_t shareAcrossViews(const LightFieldRig& rig, int spp, const SharedSample* samples,
                          std::vector<std::vector<float>>& images) {
  const int w = rig.spec().width, h = rig.spec().height, views = rig.viewCount();
  const size_t pixels = size_t(w) * h, perView = pixels * size_t(spp);
  std::atomic<uint64_t> replaced{0};
  tbb::parallel_for(0, views, [&, w, h, views, pixels, perView](int k) {  // sizes by value: no reloads in the loop
    std::vector<PixelKey> key(pixels);
    const SharedSample* own = samples + size_t(k) * perView;
    for (size_t p = 0; p < pixels; ++p) {
      const SharedSample* s = own + p * size_t(spp);
      bool open = s[0].object != kNotShareable;
      float lo = s[0].inverseDepth, hi = s[0].inverseDepth;
      for (int i = 1; i < spp && open; ++i) {
        open = s[i].object == s[0].object;
        lo = std::min(lo, s[i].inverseDepth);
        hi = std::max(hi, s[i].inverseDepth);
      }
      if (!open) continue;
      // z within [z_min / (1 + t), z_max (1 + t)]; the environment's band is [0, 0] and matches only itself.
      key[p] = PixelKey{s[0].object, lo / (1.0f + kDepthTolerance), hi * (1.0f + kDepthTolerance)};
    }
    std::vector<PixelSum> sum(pixels);
    const Mat3d intrinsicsK = rig.intrinsics(k);
    const Vec3d offsetK = rig.viewOffset(k);
    const float width = float(w), height = float(h);
    for (int j = 0; j < views; ++j) {
      if (j == k) continue;
      const Mat3d intrinsicsJ = rig.intrinsics(j);
      const Vec3d offsetJ = rig.viewOffset(j);
      // u_k = u_j + (cx_k - cx_j) + fx (x_j - x_k) / z, likewise v: the rig's views differ by a
      // translation in the camera's xy plane only. The + 0.5 turns pixel coordinates into pixel
      // indices by truncation (pixel x spans [x - 0.5, x + 0.5]).
      const float du = float(intrinsicsK(0, 2) - intrinsicsJ(0, 2)) + 0.5f, dv = float(intrinsicsK(1, 2) - intrinsicsJ(1, 2)) + 0.5f;
      const float ex = float(intrinsicsK(0, 0) * (offsetJ.x() - offsetK.x())), ey = float(intrinsicsK(1, 1) * (offsetJ.y() - offsetK.y()));
      const SharedSample* source = samples + size_t(j) * perView;
      for (size_t i = 0; i < perView; ++i) {
        const SharedSample& s = source[i];
        const float col = s.u + du + ex * s.inverseDepth, row = s.v + dv + ey * s.inverseDepth;
        if (!(col >= 0.0f && col < width && row >= 0.0f && row < height)) continue;
        const size_t p = size_t(row) * size_t(w) + size_t(col);
        PixelKey& target = key[p];
        if (target.object == kClosed) continue;
        if (s.object == target.object && s.inverseDepth >= target.inverseDepthLo && s.inverseDepth <= target.inverseDepthHi) {
          PixelSum& acc = sum[p];
          acc.rgb[0] += s.radiance[0];
          acc.rgb[1] += s.radiance[1];
          acc.rgb[2] += s.radiance[2];
          ++acc.count;
        } else {
          target.object = kClosed;
        }
      }
    }
    float* img = images[size_t(k)].data();
    uint64_t local = 0;
    for (size_t p = 0; p < pixels; ++p) {
      if (key[p].object == kClosed || sum[p].count == 0) continue;
      const float n = float(spp), total = float(spp) + float(sum[p].count);
      for (int c = 0; c < 3; ++c) img[3 * p + c] = (img[3 * p + c] * n + sum[p].rgb[c]) / total;
      ++local;
    }
    replaced += local;
  });
  return replaced;
}

}  // namespace prolit::detail
