// The camera sensor model against analytic values: noise variance = shot * x + read^2 (+ the
// quantisation's 1/12 code^2), a Gaussian blur's second moment sigma^2, the vignetting and
// exposure gains, the tone curves; the PNG writer's bytes for an identity sensor; determinism
// per key and thread count; refusal of values outside the documented ranges.
#include <prolit/core/color.h>
#include <prolit/core/error.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/sensor/camera_sensor.h>

#include <gtest/gtest.h>
#include <tbb/global_control.h>

#include <cmath>
#include <limits>
#include <vector>

namespace prolit {
namespace {

using Views = std::vector<std::vector<float>>;

Views flat(int views, int w, int h, float value) { return Views(size_t(views), std::vector<float>(size_t(w) * h * 3, value)); }

// The camera's 8-bit code of a value the sensor wrote (what the PNG writer stores).
int code(float linear) { return encodeSrgb8(linear); }

CameraSensor linearResponse() {
  CameraSensor s;
  s.gamma = 1.0;  // code = 255 x: the statistics below are read in linear units
  return s;
}

TEST(CameraSensor, EveryCodeSurvivesTheWriterAndAnIdentitySensorKeepsThePngBytes) {
  for (int c = 0; c < 256; ++c) EXPECT_EQ(code(linearFromSrgb(float(c) / 255.0f)), c) << c;
  const int w = 37, h = 23;
  Views views = flat(2, w, h, 0.0f);
  for (size_t i = 0; i < views[0].size(); ++i) views[0][i] = views[1][i] = float(i % 997) / 800.0f;  // past 1 too
  const Views before = views;
  CameraSensor identity;
  ASSERT_TRUE(identity.isIdentity());
  applyCameraSensor(views, w, h, identity, 7);
  for (size_t v = 0; v < views.size(); ++v)
    for (size_t i = 0; i < views[v].size(); ++i) ASSERT_EQ(code(views[v][i]), code(before[v][i])) << i;
}

TEST(CameraSensor, NoiseVarianceIsShotTimesSignalPlusReadSquared) {
  const int w = 256, h = 256;
  const double x = 0.25;
  CameraSensor s = linearResponse();
  s.shotNoise = 0.004;
  s.readNoise = 0.02;
  Views views = flat(2, w, h, float(x));
  applyCameraSensor(views, w, h, s, 42);
  const double expected = s.shotNoise * x + s.readNoise * s.readNoise + 1.0 / (12.0 * 255.0 * 255.0);
  for (const std::vector<float>& view : views) {
    double sum = 0.0, sumSq = 0.0;
    for (float v : view) {
      const double y = code(v) / 255.0;
      sum += y;
      sumSq += y * y;
    }
    const double n = double(view.size()), mean = sum / n, var = sumSq / n - mean * mean;
    EXPECT_NEAR(mean, x, 1e-3);
    EXPECT_NEAR(var, expected, 0.03 * expected);  // the estimate's own spread is sqrt(2 / n) = 0.3 %
  }
  // Independent sensors: the two views' noise is uncorrelated.
  double cov = 0.0, var0 = 0.0, var1 = 0.0;
  for (size_t i = 0; i < views[0].size(); ++i) {
    const double a = code(views[0][i]) / 255.0 - x, b = code(views[1][i]) / 255.0 - x;
    cov += a * b;
    var0 += a * a;
    var1 += b * b;
  }
  EXPECT_LT(std::abs(cov / std::sqrt(var0 * var1)), 0.01);
}

TEST(CameraSensor, SameKeySameBytesForAnyThreadCountOtherKeyOtherNoise) {
  const int w = 64, h = 48;
  CameraSensor s;
  s.shotNoise = 0.01;
  s.readNoise = 0.01;
  s.blurSigmaPx = 0.8;
  s.jpegQuality = 70;
  Views input = flat(25, w, h, 0.3f);
  for (size_t v = 0; v < input.size(); ++v)
    for (size_t i = 0; i < input[v].size(); ++i) input[v][i] = float((i * 7 + v) % 31) / 40.0f;
  Views many = input, one = input, other = input;
  applyCameraSensor(many, w, h, s, 5);
  {
    tbb::global_control single(tbb::global_control::max_allowed_parallelism, 1);
    applyCameraSensor(one, w, h, s, 5);
  }
  applyCameraSensor(other, w, h, s, 6);
  EXPECT_EQ(many, one);
  EXPECT_NE(many, other);
}

TEST(CameraSensor, BlurOfAnEdgeHasTheGaussiansSecondMoment) {
  const int w = 64, h = 8, edge = 32;
  CameraSensor s = linearResponse();
  s.blurSigmaPx = 2.0;
  Views views = flat(1, w, h, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = edge; x < w; ++x)
      for (int c = 0; c < 3; ++c) views[0][(size_t(y) * w + x) * 3 + c] = 1.0f;
  applyCameraSensor(views, w, h, s, 1);
  // The profile's differences are the kernel: they sum to the step (1) and their variance about
  // the edge is sigma^2.
  double total = 0.0, mean = 0.0, second = 0.0;
  const int row = 4;
  for (int x = 1; x < w; ++x) {
    const double d = (code(views[0][(size_t(row) * w + x) * 3]) - code(views[0][(size_t(row) * w + x - 1) * 3])) / 255.0;
    const double at = x - 0.5;
    total += d;
    mean += d * at;
    second += d * at * at;
  }
  mean /= total;
  EXPECT_NEAR(total, 1.0, 1e-9);
  EXPECT_NEAR(mean, edge - 0.5, 0.05);
  EXPECT_NEAR(second / total - mean * mean, s.blurSigmaPx * s.blurSigmaPx, 0.1);
}

TEST(CameraSensor, VignettingExposureWhiteBalanceAndGammaAreTheirGains) {
  const int w = 40, h = 30;
  {
    CameraSensor s = linearResponse();
    s.vignetting = 0.4;
    Views views = flat(1, w, h, 0.5f);
    applyCameraSensor(views, w, h, s, 1);
    const double cornerSq = 20.0 * 20.0 + 15.0 * 15.0;
    for (const auto& [x, y] : {std::pair{0, 0}, std::pair{20, 15}, std::pair{39, 10}}) {
      const double dx = x + 0.5 - 20.0, dy = y + 0.5 - 15.0;
      const double expected = 0.5 * (1.0 - 0.4 * (dx * dx + dy * dy) / cornerSq);
      EXPECT_EQ(code(views[0][(size_t(y) * w + x) * 3 + 1]), std::lround(expected * 255.0)) << x << "," << y;
    }
  }
  {
    CameraSensor s = linearResponse();
    s.exposureEv = 1.0;
    s.whiteBalance[0] = 1.2;
    s.whiteBalance[2] = 0.8;
    Views views = flat(1, w, h, 0.2f);
    applyCameraSensor(views, w, h, s, 1);
    EXPECT_EQ(code(views[0][0]), std::lround(0.48 * 255.0));
    EXPECT_EQ(code(views[0][1]), std::lround(0.40 * 255.0));
    EXPECT_EQ(code(views[0][2]), std::lround(0.32 * 255.0));
  }
  {
    CameraSensor s;
    s.gamma = 2.2;
    Views views = flat(1, w, h, 0.25f);
    applyCameraSensor(views, w, h, s, 1);
    EXPECT_EQ(code(views[0][0]), std::lround(255.0 * std::pow(0.25, 1.0 / 2.2)));
  }
}

TEST(CameraSensor, JpegLosesMoreAtLowerQualityOnSizesThatAreNotBlocks) {
  const int w = 50, h = 37;
  Views input = flat(1, w, h, 0.0f);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x)
      for (int c = 0; c < 3; ++c)  // a grey checker over a grey ramp: no chroma, so 4:2:0 loses nothing
        input[0][(size_t(y) * w + x) * 3 + c] = (((x / 3 + y / 2) % 2) ? 0.5f : 0.05f) + 0.3f * float(x) / float(w);
  auto error = [&](int quality) {
    CameraSensor s;
    s.jpegQuality = quality;
    Views views = input;
    applyCameraSensor(views, w, h, s, 1);
    double se = 0.0;
    for (size_t i = 0; i < views[0].size(); ++i) se += std::pow(code(views[0][i]) - code(input[0][i]), 2.0);
    return se / double(views[0].size());
  };
  const double e100 = error(100), e90 = error(90), e30 = error(30);
  EXPECT_GT(e90, e100);
  EXPECT_GT(e30, 2.0 * e90);
  EXPECT_LT(e100, 1.0);  // the colour conversion's rounding alone
}

TEST(CameraSensor, EightBitViewsGiveTheCodesTheLinearViewsEncodeTo) {
  const int w = 31, h = 17;
  CameraSensor s;
  s.shotNoise = 0.002;
  s.blurSigmaPx = 0.6;
  s.gamma = 2.0;
  s.jpegQuality = 80;
  std::vector<std::vector<uint8_t>> codes(3, std::vector<uint8_t>(size_t(w) * h * 3));
  Views linear(3, std::vector<float>(codes[0].size()));
  for (size_t v = 0; v < codes.size(); ++v)
    for (size_t i = 0; i < codes[v].size(); ++i) {
      codes[v][i] = uint8_t((i * 13 + v * 7) % 256);
      linear[v][i] = linearFromSrgb(float(codes[v][i]) / 255.0f);
    }
  applyCameraSensor(codes, w, h, s, 9);
  applyCameraSensor(linear, w, h, s, 9);
  for (size_t v = 0; v < codes.size(); ++v)
    for (size_t i = 0; i < codes[v].size(); ++i) ASSERT_EQ(int(codes[v][i]), code(linear[v][i])) << v << " " << i;
}

TEST(CameraSensor, ADrawUsesAFixedNumberOfValuesAndTheIdentityRangesDrawNone) {
  int calls = 0;
  double next = 0.0;
  auto uniform = [&] {
    ++calls;
    next = std::fmod(next + 0.37, 1.0);
    return next;
  };
  CameraSensorRanges identity;
  EXPECT_FALSE(drawCameraSensor(identity, uniform).has_value());
  EXPECT_EQ(calls, kCameraSensorDraws);
  CameraSensorRanges r;
  r.shotNoise = {0.001, 0.002};
  r.jpegProbability = 1.0;
  r.jpegQualityMin = 40;
  r.jpegQualityMax = 60;
  r.srgbProbability = 0.0;
  r.gamma = {2.0, 2.0};
  calls = 0;
  const std::optional<CameraSensor> c = drawCameraSensor(r, uniform);
  EXPECT_EQ(calls, kCameraSensorDraws);
  ASSERT_TRUE(c.has_value());
  EXPECT_GE(c->shotNoise, 0.001);
  EXPECT_LE(c->shotNoise, 0.002);
  EXPECT_GE(c->jpegQuality, 40);
  EXPECT_LE(c->jpegQuality, 60);
  EXPECT_EQ(c->gamma, 2.0);
  EXPECT_EQ(cameraSensorRecord(c)["tone"], "gamma");
  EXPECT_TRUE(cameraSensorRecord(std::nullopt).is_null());
  r.probability = 0.0;
  EXPECT_FALSE(drawCameraSensor(r, uniform).has_value());
}

TEST(CameraSensor, RefusesValuesOutsideTheirRangesNaNAndInfinityIncluded) {
  const double nan = std::numeric_limits<double>::quiet_NaN(), inf = std::numeric_limits<double>::infinity();
  auto refused = [](CameraSensor s) {
    try {
      validateCameraSensor(s, "test");
    } catch (const Error&) {
      return true;
    }
    return false;
  };
  for (double v : {nan, inf, -inf, 17.0}) {
    CameraSensor s;
    s.exposureEv = v;
    EXPECT_TRUE(refused(s)) << v;
  }
  for (double v : {nan, -0.1, 1.0}) {
    CameraSensor s;
    s.vignetting = v;
    EXPECT_TRUE(refused(s)) << v;
  }
  for (double v : {nan, -1e-300, 1e308}) {
    CameraSensor s;
    s.shotNoise = v;
    EXPECT_TRUE(refused(s)) << v;
    s = CameraSensor{};
    s.readNoise = v;
    EXPECT_TRUE(refused(s)) << v;
    s = CameraSensor{};
    s.blurSigmaPx = v;
    EXPECT_TRUE(refused(s)) << v;
  }
  for (double v : {nan, 0.0, 0.01, 21.0}) {
    CameraSensor s;
    s.whiteBalance[1] = v;
    EXPECT_TRUE(refused(s)) << v;
  }
  for (double v : {nan, -2.2, 0.1}) {
    CameraSensor s;
    s.gamma = v;
    EXPECT_TRUE(refused(s)) << v;
  }
  for (int q : {-1, 101}) {
    CameraSensor s;
    s.jpegQuality = q;
    EXPECT_TRUE(refused(s)) << q;
  }
  Views wrong = flat(2, 10, 10, 0.5f);
  wrong[1].pop_back();
  EXPECT_THROW(applyCameraSensor(wrong, 10, 10, CameraSensor{}, 1), Error);
}

}  // namespace
}  // namespace prolit
