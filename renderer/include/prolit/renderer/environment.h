#pragma once
// EnvironmentLight: radiance arriving from infinity, either a uniform colour or an
// equirectangular map importance-sampled by luminance * sin(theta) (piecewise-constant 2D).
// Direction convention (world frame, +y up): theta = acos(d.y), phi = atan2(d.x, -d.z) (0 towards
// -z, pi/2 towards +x); world direction d shows map column u = (phi - rotation) / 2pi (wrapped) and
// row v = theta / pi (row 0 = straight up). So a feature at column u appears at azimuth
// 2pi u + rotation: a positive rotation turns the sky from -z towards +x, which is a right-handed
// rotation by -rotation about +y (clockwise seen from above).
// Thread safety: immutable after construction.
#include <prolit/core/math.h>
#include <prolit/scenes/scene_desc.h>

#include <vector>

namespace prolit {

class EnvironmentLight {
 public:
  /// `map` may be null (uniform colour). Takes a copy of the map.
  EnvironmentLight(const EnvironmentDesc& desc, const TextureData* map);

  /// Radiance arriving along -d, i.e. seen when looking in direction d.
  Rgb eval(const Vec3f& d) const;
  /// Samples a direction with probability density pdf (solid angle); returns eval(d).
  Rgb sample(float u1, float u2, Vec3f& d, float& pdf) const;
  float pdf(const Vec3f& d) const;
  bool isBlack() const { return black_; }
  bool isUniform() const { return width_ == 0; }

 private:
  Vec2f uvFromDir(const Vec3f& d) const;
  Vec3f dirFromUv(float u, float v) const;
  Rgb texel(int x, int y) const;

  Rgb uniform_ = Rgb::Zero();
  float intensity_ = 1.0f;
  float rotationRad_ = 0.0f;
  bool black_ = true;
  int width_ = 0, height_ = 0;
  std::vector<float> rgb_;
  std::vector<float> rowCdf_;   // (height+1): marginal over rows
  std::vector<float> colCdf_;   // height * (width+1): conditional per row
  std::vector<float> cellPdf_;  // width*height: pdf in (u,v) space
  // Guide tables of the two CDFs (shading.h, guidedUpperBound): rowBuckets_ + 1 entries for
  // rowCdf_, height * (colBuckets_ + 1) for colCdf_'s rows.
  int rowBuckets_ = 0, colBuckets_ = 0;
  std::vector<int> rowGuide_, colGuide_;
};

}  // namespace prolit
