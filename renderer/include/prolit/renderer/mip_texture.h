#pragma once
// MipTexture: a colour texture and its mip pyramid, for prefiltered lookups over a ray cone's
// footprint (Akenine-Moeller et al. 2019, "Texture Level of Detail Strategies for Real-Time Ray
// Tracing"; pbrt-v4's MIPMap). Values are linear RGB (sRGB textures are decoded when loaded, before
// any filtering, as GPUs, pbrt-v4 and Mitsuba 3 do).
//
// Level 0 is the texture as loaded. Level k+1 has floor(size/2) texels per axis (at least 1), each
// the mean of a 2x2 block of level k; an odd last row or column of level k is left out of level k+1.
// Coordinates: texel centres at (i + 0.5) / size, repeat wrapping, row 0 = top (v = 0), as glTF.
//
// Ownership: copies the TextureData. Thread safety: const methods are safe from any thread.
#include <prolit/scenes/scene_desc.h>

#include <vector>

namespace prolit {

class MipTexture {
 public:
  MipTexture() = default;
  /// `withMips` false keeps level 0 only (environment maps, which are looked up unfiltered).
  MipTexture(TextureData level0, bool withMips);

  /// Trilinear lookup at level of detail `lod` (log2 of the footprint's width in level-0 texels):
  /// lod <= 0 is a bilinear lookup of level 0, lod >= the last level a bilinear lookup of that.
  Rgb eval(const Vec2f& uv, float lod) const;
  /// Bilinear lookup of one level.
  Rgb bilinear(int level, const Vec2f& uv) const;

  const TextureData& level(int k) const { return levels_[size_t(k)]; }
  int levelCount() const { return int(levels_.size()); }
  /// sqrt(width * height) of level 0: texels per unit of uv, isotropically.
  float texelsPerUv() const { return texelsPerUv_; }

 private:
  std::vector<TextureData> levels_;
  float texelsPerUv_ = 0.0f;
};

}  // namespace prolit
