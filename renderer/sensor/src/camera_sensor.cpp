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
    const float u1 = (float(rng_.nextU32() >> 8) + 0.5f) * 0x1p-24f, u2 = float(rng_.nextU32() >> 8) * 0x1p-24f;
    const float r = std::sqrt(-2.0f * std::log(u1)), phi = 2.0f * std::numbers::pi_v<float> * u2;
    spare_ = r * std::sin(phi);
    have_ = true;
    return r * std::cos(phi);
  }

 private:
  Pcg32 rng_;
  float spare_ = 0.0f;
  bool have_ = false;
};

// The camera's 8-bit codes of one view of linear pixels `px` (changed on the way).
std::vector<uint8_t> codesOfView(std::vector<float>& px, int w, int h, const CameraSensor& s, uint64_t viewKey, const std::vector<float>& taps) {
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
  // The tone curve as the 255 linear values where the code steps up (code c from
  // curve^-1((c - 0.5) / 255) on): a search instead of a pow per value.
  std::array<double, 255> steps{};
  for (int c = 1; c < 256; ++c) {
    const double display = (c - 0.5) / 255.0;
    steps[size_t(c - 1)] = s.gamma > 0.0 ? std::pow(display, s.gamma) : double(linearFromSrgb(float(display)));
  }
  // Where to start looking: the code at the start of each of kCells equal cells of [0, 1]; a
  // value then needs a step or two at most (several only near 0 on a steep curve).
  constexpr int kCells = 16384;
  std::vector<uint8_t> codeAtCell(kCells + 1);
  for (int k = 0; k <= kCells; ++k)
    codeAtCell[size_t(k)] = uint8_t(std::upper_bound(steps.begin(), steps.end(), double(k) / kCells) - steps.begin());
  auto codeOf = [&](double v) {
    if (!(v > 0.0)) return uint8_t(std::upper_bound(steps.begin(), steps.end(), 0.0) - steps.begin());
    if (v >= 1.0) return uint8_t(255);
    int code = codeAtCell[size_t(v * kCells)];
    while (code < 255 && v >= steps[size_t(code)]) ++code;
    return uint8_t(code);
  };
  std::vector<uint8_t> codes(px.size());
  const bool noisy = s.shotNoise > 0.0 || s.readNoise > 0.0;
  const double readVariance = s.readNoise * s.readNoise;
  for (int y = 0; y < h; ++y) {
    Normal noise(hashCombine(viewKey, uint64_t(y)));
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c) {
        const size_t i = (size_t(y) * w + x) * 3 + c;
        double v = px[i];
        if (noisy) v += std::sqrt(s.shotNoise * std::max(v, 0.0) + readVariance) * noise.next();
        v *= s.whiteBalance[c];
        codes[i] = codeOf(v);
      }
  }
  if (s.jpegQuality > 0) codes = io::jpegRoundTrip(codes, w, h, s.jpegQuality);
  return codes;
}

template <class T>
void checkViews(const std::vector<std::vector<T>>& views, int width, int height, const CameraSensor& sensor) {
  validateCameraSensor(sensor, "camera sensor");
  if (width <= 0 || height <= 0) fail("camera sensor", "image of {}x{} pixels", width, height);
  for (const std::vector<T>& v : views)
    if (v.size() != size_t(width) * size_t(height) * 3) fail("camera sensor", "a view holds {} values, not {}x{}x3", v.size(), width, height);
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

std::optional<CameraSensor> drawCameraSensor(const CameraSensorRanges& r, const std::function<double()>& uniform) {
  // Every draw its own statement: the order of evaluation of operands is unspecified.
  auto in = [&](const CameraSensorRanges::Span& span) {
    const double u = uniform();
    return span.min + (span.max - span.min) * u;
  };
  const bool on = uniform() < r.probability;
  CameraSensor c;
  c.exposureEv = in(r.exposureEv);
  c.vignetting = in(r.vignetting);
  c.blurSigmaPx = in(r.blurSigmaPx);
  c.shotNoise = in(r.shotNoise);
  c.readNoise = in(r.readNoise);
  c.whiteBalance[0] = in(r.whiteBalance);
  c.whiteBalance[2] = in(r.whiteBalance);
  const bool srgb = uniform() < r.srgbProbability;
  const double gamma = in(r.gamma);
  c.gamma = srgb ? 0.0 : gamma;
  const bool jpeg = uniform() < r.jpegProbability;
  const double uq = uniform();
  const int span = r.jpegQualityMax - r.jpegQualityMin;
  const int quality = r.jpegQualityMin + std::min(span, int(std::floor(uq * (span + 1))));
  c.jpegQuality = jpeg ? quality : 0;
  if (!on || c.isIdentity()) return std::nullopt;
  return c;
}

nlohmann::json cameraSensorRecord(const std::optional<CameraSensor>& sensor) {
  if (!sensor) return nullptr;
  const CameraSensor& c = *sensor;
  return {{"exposure_ev", c.exposureEv},
          {"vignetting", c.vignetting},
          {"blur_sigma_px", c.blurSigmaPx},
          {"shot_noise", c.shotNoise},
          {"read_noise", c.readNoise},
          {"white_balance", {c.whiteBalance[0], c.whiteBalance[1], c.whiteBalance[2]}},
          {"tone", c.gamma > 0.0 ? "gamma" : "srgb"},
          {"gamma", c.gamma > 0.0 ? nlohmann::json(c.gamma) : nlohmann::json(nullptr)},
          {"jpeg_quality", c.jpegQuality > 0 ? nlohmann::json(c.jpegQuality) : nlohmann::json(nullptr)}};
}

nlohmann::json cameraSensorRangesRecord(const CameraSensorRanges& r) {
  auto span = [](const CameraSensorRanges::Span& s) { return nlohmann::json{s.min, s.max}; };
  return {{"probability", r.probability},         {"exposure_ev", span(r.exposureEv)},   {"vignetting", span(r.vignetting)},
          {"blur_sigma_px", span(r.blurSigmaPx)}, {"shot_noise", span(r.shotNoise)},     {"read_noise", span(r.readNoise)},
          {"white_balance", span(r.whiteBalance)}, {"srgb_probability", r.srgbProbability}, {"gamma", span(r.gamma)},
          {"jpeg_probability", r.jpegProbability}, {"jpeg_quality", {r.jpegQualityMin, r.jpegQualityMax}}};
}

void applyCameraSensor(std::vector<std::vector<float>>& views, int width, int height, const CameraSensor& sensor, uint64_t noiseKey) {
  checkViews(views, width, height, sensor);
  const std::vector<float> taps = sensor.blurSigmaPx > 0.0 ? gaussianTaps(sensor.blurSigmaPx) : std::vector<float>{};
  const std::array<float, 256>& linear = linearOfCode();
  tbb::parallel_for(size_t(0), views.size(), [&](size_t v) {
    const std::vector<uint8_t> codes = codesOfView(views[v], width, height, sensor, hashCombine(noiseKey, uint64_t(v)), taps);
    for (size_t i = 0; i < codes.size(); ++i) views[v][i] = linear[codes[i]];
  });
}

void applyCameraSensor(std::vector<std::vector<uint8_t>>& views, int width, int height, const CameraSensor& sensor, uint64_t noiseKey) {
  checkViews(views, width, height, sensor);
  const std::vector<float> taps = sensor.blurSigmaPx > 0.0 ? gaussianTaps(sensor.blurSigmaPx) : std::vector<float>{};
  const std::array<float, 256>& linear = linearOfCode();
  tbb::parallel_for(size_t(0), views.size(), [&](size_t v) {
    std::vector<float> px(views[v].size());
    for (size_t i = 0; i < px.size(); ++i) px[i] = linear[views[v][i]];
    views[v] = codesOfView(px, width, height, sensor, hashCombine(noiseKey, uint64_t(v)), taps);
  });
}

}  // namespace prolit
