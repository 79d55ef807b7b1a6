#include <prolit/core/color.h>
#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/io/image_io.h>
#include <prolit/sensor/camera_sensor.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <numbers>

namespace prolit {
namespace {

void check(bool ok, const std::string& where, const char* key, double value, const char* allowed) {
  if (!ok) fail(where, "{} = {} outside {}", key, value, allowed);
}

// The linear value of each 8-bit code under the sRGB curve, so that encodeSrgb8 gives the code back.
const std::array<float, 256>& linearOfCode() {
  static const std::array<float, 256> table = [] {
    std::array<float, 256> t{};
    for (int c = 0; c < 256; ++c) t[size_t(c)] = linearFromSrgb(float(c) / 255.0f);
    return t;
  }();
  return table;
}

// Normalised Gaussian taps at offsets -radius..radius.
std::vector<float> gaussianTaps(double sigma) {
  const int radius = std::max(1, int(std::ceil(3.0 * sigma)));
  std::vector<float> taps(size_t(2 * radius + 1));
  double total = 0.0;
  for (int i = -radius; i <= radius; ++i) total += std::exp(-0.5 * i * i / (sigma * sigma));
  for (int i = -radius; i <= radius; ++i) taps[size_t(i + radius)] = float(std::exp(-0.5 * i * i / (sigma * sigma)) / total);
  return taps;
}

// Separable blur with the border pixels repeated (what a lens sees past the sensor's edge is not
// rendered; repeating keeps a flat field flat).
void blur(std::vector<float>& px, int w, int h, const std::vector<float>& taps) {
  const int radius = int(taps.size() / 2);
  std::vector<float> tmp(px.size());
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        float sum = 0.0f;
        for (int i = -radius; i <= radius; ++i) sum += taps[size_t(i + radius)] * px[(size_t(y) * w + std::clamp(x + i, 0, w - 1)) * 3 + c];
        tmp[(size_t(y) * w + x) * 3 + c] = sum;
      }
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        float sum = 0.0f;
        for (int i = -radius; i <= radius; ++i) sum += taps[size_t(i + radius)] * tmp[(size_t(std::clamp(y + i, 0, h - 1)) * w + x) * 3 + c];
        px[(size_t(y) * w + x) * 3 + c] = sum;
      }
}

// Standard normal deviates, two per Box-Muller step.
class Normal {
 public:
  explicit Normal(uint64_t key) : rng_(key) {}
  float next() {
    if (have_) {
      have_ = false;
      return spare_;
    }
    const double u1 = (double(rng_.nextU32()) + 0.5) * 0x1p-32, u2 = double(rng_.nextU32()) * 0x1p-32;
    const double r = std::sqrt(-2.0 * std::log(u1)), phi = 2.0 * std::numbers::pi * u2;
    spare_ = float(r * std::sin(phi));
    have_ = true;
    return float(r * std::cos(phi));
  }

 private:
  Pcg32 rng_;
  float spare_ = 0.0f;
  bool have_ = false;
};

void applyToView(std::vector<float>& px, int w, int h, const CameraSensor& s, uint64_t viewKey, const std::vector<float>& taps) {
  const double gain = std::exp2(s.exposureEv);
  const double cx = 0.5 * w, cy = 0.5 * h, cornerSq = cx * cx + cy * cy;
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const double dx = x + 0.5 - cx, dy = y + 0.5 - cy;
      const float g = float(gain * (1.0 - s.vignetting * (dx * dx + dy * dy) / cornerSq));
      for (int c = 0; c < 3; ++c) {
        float& v = px[(size_t(y) * w + x) * 3 + c];
        v = std::isfinite(v) ? v * g : 0.0f;
      }
    }
  if (s.blurSigmaPx > 0.0) blur(px, w, h, taps);
  std::vector<uint8_t> codes(px.size());
  for (int y = 0; y < h; ++y) {
    Normal noise(hashCombine(viewKey, uint64_t(y)));
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const size_t i = (size_t(y) * w + x) * 3 + c;
        double v = px[i];
        if (s.shotNoise > 0.0 || s.readNoise > 0.0) v += std::sqrt(s.shotNoise * std::max(v, 0.0) + s.readNoise * s.readNoise) * noise.next();
        v = std::clamp(v * s.whiteBalance[c], 0.0, 1.0);
        const double toned = s.gamma > 0.0 ? std::pow(v, 1.0 / s.gamma) : double(srgbFromLinear(float(v)));
        codes[i] = uint8_t(std::lround(std::clamp(toned, 0.0, 1.0) * 255.0));
      }
  }
  if (s.jpegQuality > 0) codes = io::jpegRoundTrip(codes, w, h, s.jpegQuality);
  const std::array<float, 256>& linear = linearOfCode();
  for (size_t i = 0; i < px.size(); ++i) px[i] = linear[codes[i]];
}

}  // namespace

bool CameraSensor::isIdentity() const {
  return exposureEv == 0.0 && vignetting == 0.0 && blurSigmaPx == 0.0 && shotNoise == 0.0 && readNoise == 0.0 && whiteBalance[0] == 1.0 &&
         whiteBalance[1] == 1.0 && whiteBalance[2] == 1.0 && gamma == 0.0 && jpegQuality == 0;
}

void validateCameraSensor(const CameraSensor& s, const std::string& where) {
  // Written as "inside" tests, so that NaN fails every one of them.
  check(s.exposureEv >= -16.0 && s.exposureEv <= 16.0, where, "exposure_ev", s.exposureEv, "[-16, 16]");
  check(s.vignetting >= 0.0 && s.vignetting < 1.0, where, "vignetting", s.vignetting, "[0, 1)");
  check(s.blurSigmaPx >= 0.0 && s.blurSigmaPx <= 16.0, where, "blur_sigma_px", s.blurSigmaPx, "[0, 16]");
  check(s.shotNoise >= 0.0 && s.shotNoise <= 1.0, where, "shot_noise", s.shotNoise, "[0, 1]");
  check(s.readNoise >= 0.0 && s.readNoise <= 1.0, where, "read_noise", s.readNoise, "[0, 1]");
  for (double g : s.whiteBalance) check(g >= 0.05 && g <= 20.0, where, "white_balance gain", g, "[0.05, 20]");
  check(s.gamma == 0.0 || (s.gamma >= 0.2 && s.gamma <= 10.0), where, "gamma", s.gamma, "0 (sRGB) or [0.2, 10]");
  check(s.jpegQuality >= 0 && s.jpegQuality <= 100, where, "jpeg_quality", s.jpegQuality, "0 (none) or [1, 100]");
}

void applyCameraSensor(std::vector<std::vector<float>>& views, int width, int height, const CameraSensor& sensor, uint64_t noiseKey) {
  validateCameraSensor(sensor, "camera sensor");
  if (width <= 0 || height <= 0) fail("camera sensor", "image of {}x{} pixels", width, height);
  for (const std::vector<float>& v : views)
    if (v.size() != size_t(width) * size_t(height) * 3) fail("camera sensor", "a view holds {} values, not {}x{}x3", v.size(), width, height);
  const std::vector<float> taps = sensor.blurSigmaPx > 0.0 ? gaussianTaps(sensor.blurSigmaPx) : std::vector<float>{};
  tbb::parallel_for(size_t(0), views.size(),
                    [&](size_t v) { applyToView(views[v], width, height, sensor, hashCombine(noiseKey, uint64_t(v)), taps); });
}

}  // namespace prolit
