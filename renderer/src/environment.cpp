#include <prolit/renderer/environment.h>
#include <prolit/renderer/shading.h>

#include <algorithm>

namespace prolit {

EnvironmentLight::EnvironmentLight(const EnvironmentDesc& desc, const TextureData* map)
    : uniform_(desc.color), intensity_(desc.intensity), rotationRad_(degToRad(desc.rotationDeg)) {
  if (!map || map->width == 0) {
    black_ = (uniform_ * intensity_ == 0.0f).all();
    return;
  }
  width_ = map->width;
  height_ = map->height;
  rgb_ = map->rgb;
  // Piecewise-constant distribution proportional to luminance * sin(theta): the Jacobian of the
  // equirectangular map, so sampled directions follow the radiance in solid angle.
  std::vector<double> w(size_t(width_) * height_);
  for (int y = 0; y < height_; ++y) {
    const double sinTheta = std::sin(kPi * (y + 0.5) / height_);
    for (int x = 0; x < width_; ++x) w[size_t(y) * width_ + x] = std::max(0.0f, luminance(texel(x, y))) * sinTheta;
  }
  colCdf_.assign(size_t(height_) * (width_ + 1), 0.0f);
  rowCdf_.assign(height_ + 1, 0.0f);
  std::vector<double> rowSum(height_, 0.0);
  double total = 0.0;
  for (int y = 0; y < height_; ++y) {
    double acc = 0.0;
    for (int x = 0; x < width_; ++x) acc += w[size_t(y) * width_ + x];
    rowSum[y] = acc;
    total += acc;
  }
  black_ = total <= 0.0 || intensity_ == 0.0f;
  if (black_) return;
  double accRows = 0.0;
  for (int y = 0; y < height_; ++y) {
    double acc = 0.0;
    float* cdf = &colCdf_[size_t(y) * (width_ + 1)];
    for (int x = 0; x < width_; ++x) {
      acc += w[size_t(y) * width_ + x];
      cdf[x + 1] = rowSum[y] > 0.0 ? float(acc / rowSum[y]) : float(x + 1) / width_;
    }
    cdf[width_] = 1.0f;
    accRows += rowSum[y];
    rowCdf_[y + 1] = float(accRows / total);
  }
  rowCdf_[height_] = 1.0f;
  // About one bucket per cell, at most 4,096 for the rows and 256 per row's columns (the column
  // guides cost height * 257 ints, a fraction of the map itself, even for an 8k map).
  auto bucketsFor = [](int cells, int cap) {
    int b = 1;
    while (b < cells && b < cap) b *= 2;
    return b;
  };
  rowBuckets_ = bucketsFor(height_, 4096);
  rowGuide_.resize(size_t(rowBuckets_) + 1);
  buildCdfGuide(rowCdf_.data(), height_ + 1, rowBuckets_, rowGuide_.data());
  colBuckets_ = bucketsFor(width_, 256);
  colGuide_.resize(size_t(height_) * (colBuckets_ + 1));
  for (int y = 0; y < height_; ++y)
    buildCdfGuide(&colCdf_[size_t(y) * (width_ + 1)], width_ + 1, colBuckets_, &colGuide_[size_t(y) * (colBuckets_ + 1)]);
  cellPdf_.resize(w.size());
  for (size_t i = 0; i < w.size(); ++i) cellPdf_[i] = float(w[i] / total * double(width_) * height_);
}

Rgb EnvironmentLight::texel(int x, int y) const {
  const float* p = &rgb_[(size_t(y) * width_ + x) * 3];
  return Rgb(p[0], p[1], p[2]);
}

Vec2f EnvironmentLight::uvFromDir(const Vec3f& d) const {
  const float theta = std::acos(std::clamp(d.y(), -1.0f, 1.0f));
  float phi = std::atan2(d.x(), -d.z()) - rotationRad_;
  float u = phi / (2.0f * kPi);
  u -= std::floor(u);
  return Vec2f(u, theta / kPi);
}

Vec3f EnvironmentLight::dirFromUv(float u, float v) const {
  const float theta = v * kPi, phi = u * 2.0f * kPi + rotationRad_;
  const float s = std::sin(theta);
  return Vec3f(s * std::sin(phi), std::cos(theta), -s * std::cos(phi));
}

Rgb EnvironmentLight::eval(const Vec3f& d) const {
  if (width_ == 0) return uniform_ * intensity_;
  const Vec2f uv = uvFromDir(d);
  const int x = std::min(width_ - 1, int(uv.x() * width_)), y = std::min(height_ - 1, int(uv.y() * height_));
  return texel(x, y) * intensity_;
}

Rgb EnvironmentLight::sample(float u1, float u2, Vec3f& d, float& pdfOut) const {
  if (width_ == 0 || black_) {
    d = sampleUniformSphere(u1, u2);
    pdfOut = 1.0f / (4.0f * kPi);
    return eval(d);
  }
  const int y = std::clamp(guidedUpperBound(rowCdf_.data(), height_ + 1, rowGuide_.data(), rowBuckets_, u2) - 1, 0, height_ - 1);
  const float* cdf = &colCdf_[size_t(y) * (width_ + 1)];
  const int x = std::clamp(guidedUpperBound(cdf, width_ + 1, &colGuide_[size_t(y) * (colBuckets_ + 1)], colBuckets_, u1) - 1, 0, width_ - 1);
  const float du = (cdf[x + 1] > cdf[x]) ? (u1 - cdf[x]) / (cdf[x + 1] - cdf[x]) : 0.5f;
  const float dv = (rowCdf_[y + 1] > rowCdf_[y]) ? (u2 - rowCdf_[y]) / (rowCdf_[y + 1] - rowCdf_[y]) : 0.5f;
  const float u = (x + std::clamp(du, 0.0f, 1.0f)) / width_, v = (y + std::clamp(dv, 0.0f, 1.0f)) / height_;
  d = dirFromUv(u, v);
  const float sinTheta = std::sin(v * kPi);
  pdfOut = sinTheta > 0.0f ? cellPdf_[size_t(y) * width_ + x] / (2.0f * kPi * kPi * sinTheta) : 0.0f;
  return texel(x, y) * intensity_;
}

float EnvironmentLight::pdf(const Vec3f& d) const {
  if (width_ == 0 || black_) return 1.0f / (4.0f * kPi);
  const Vec2f uv = uvFromDir(d);
  const int x = std::min(width_ - 1, int(uv.x() * width_)), y = std::min(height_ - 1, int(uv.y() * height_));
  const float sinTheta = std::sin(uv.y() * kPi);
  return sinTheta > 0.0f ? cellPdf_[size_t(y) * width_ + x] / (2.0f * kPi * kPi * sinTheta) : 0.0f;
}

}  // namespace prolit
