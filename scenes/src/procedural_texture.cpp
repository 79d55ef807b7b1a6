#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/scenes/procedural_texture.h>

#include <algorithm>
#include <cmath>
#include <numbers>

namespace prolit {
namespace {

// Lattice value in [0, 1] at integer (x, y), periodic with `period`.
float lattice(int x, int y, int period, uint64_t seed) {
  x = ((x % period) + period) % period;
  y = ((y % period) + period) % period;
  return float(mix64(hashCombine(hashCombine(seed, uint64_t(x)), uint64_t(y))) >> 40) * 0x1p-24f;
}

float smooth(float t) { return t * t * (3.0f - 2.0f * t); }

float valueNoise(float u, float v, int period, uint64_t seed) {
  const float x = u * period, y = v * period;
  const int x0 = int(std::floor(x)), y0 = int(std::floor(y));
  const float fx = smooth(x - x0), fy = smooth(y - y0);
  const float a = lattice(x0, y0, period, seed), b = lattice(x0 + 1, y0, period, seed);
  const float c = lattice(x0, y0 + 1, period, seed), d = lattice(x0 + 1, y0 + 1, period, seed);
  return (a * (1 - fx) + b * fx) * (1 - fy) + (c * (1 - fx) + d * fx) * fy;
}

}  // namespace

float tileableFbm(float u, float v, int period, int octaves, uint64_t seed) {
  float sum = 0.0f, amp = 0.5f, norm = 0.0f;
  for (int o = 0; o < octaves; ++o) {
    sum += amp * valueNoise(u, v, period << o, hashCombine(seed, uint64_t(o)));
    norm += amp;
    amp *= 0.5f;
  }
  return sum / norm;
}

TextureData makeProceduralTexture(TextureKind kind, const Rgb& tint, uint64_t seed, int size) {
  TextureData t;
  t.source = "procedural";
  t.width = t.height = size;
  t.rgb.resize(size_t(size) * size * 3);
  const float twoPi = 2.0f * std::numbers::pi_v<float>;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      float shade = 1.0f;
      Rgb colour = tint;
      switch (kind) {
        case TextureKind::Wood: {  // rings along v distorted by noise; planks every quarter in u
          const float n = tileableFbm(u, v, 4, 4, seed);
          const float rings = 0.5f + 0.5f * std::sin(twoPi * (8.0f * v + 3.0f * n + 0.5f * std::floor(u * 4.0f)));
          const float plankGap = std::fmod(u * 4.0f, 1.0f) < 0.02f ? 0.55f : 1.0f;
          shade = (0.75f + 0.35f * rings * rings) * plankGap * (0.9f + 0.2f * tileableFbm(u, v, 16, 2, seed + 1));
          break;
        }
        case TextureKind::StoneTiles: {  // 4 x 4 tiles with mortar lines, per-tile tone
          const int tx = int(u * 4.0f), ty = int(v * 4.0f);
          const float fu = u * 4.0f - tx, fv = v * 4.0f - ty;
          const bool mortar = fu < 0.03f || fv < 0.03f;
          const float tone = 0.8f + 0.4f * lattice(tx, ty, 4, seed + 7);
          shade = mortar ? 0.45f : tone * (0.8f + 0.4f * tileableFbm(u, v, 8, 3, seed));
          break;
        }
        case TextureKind::Stone:
          shade = 0.7f + 0.6f * tileableFbm(u, v, 4, 4, seed);
          break;
        case TextureKind::Bark: {  // vertical furrows
          const float n = tileableFbm(u, v, 8, 4, seed);
          const float furrow = 0.5f + 0.5f * std::sin(twoPi * (12.0f * u + 2.0f * n));
          shade = 0.55f + 0.6f * furrow * (0.75f + 0.25f * tileableFbm(u, v, 8, 2, seed + 3));
          break;
        }
        case TextureKind::Grass: {  // green with dirt patches
          const float patch = tileableFbm(u, v, 4, 4, seed);
          const float blades = tileableFbm(u, v, 16, 2, seed + 5);
          const Rgb dirt(0.16f, 0.11f, 0.06f);
          const float w = std::clamp((patch - 0.55f) * 5.0f, 0.0f, 1.0f);
          colour = tint * (1.0f - w) + dirt * w;
          shade = 0.8f + 0.4f * blades;
          break;
        }
        case TextureKind::Plaster:
          shade = 0.9f + 0.2f * tileableFbm(u, v, 16, 5, seed);
          break;
        case TextureKind::Fabric: {  // woven checker of threads
          const int tx = int(u * 64.0f), ty = int(v * 64.0f);
          shade = ((tx + ty) & 1 ? 0.85f : 1.1f) * (0.9f + 0.2f * tileableFbm(u, v, 8, 3, seed));
          break;
        }
        case TextureKind::Leaves: {
          const float n = tileableFbm(u, v, 16, 4, seed);
          shade = 0.4f + 1.2f * n * n;
          colour = tint * Rgb(1.0f, 1.0f + 0.3f * (n - 0.5f), 1.0f);
          break;
        }
      }
      const Rgb c = (colour * shade).cwiseMax(0.0f).cwiseMin(1.0f);
      float* p = &t.rgb[(size_t(y) * size + x) * 3];
      p[0] = c.x();
      p[1] = c.y();
      p[2] = c.z();
    }
  return t;
}

TextureData makeSkyTexture(const Rgb& zenith, const Rgb& horizon, const Rgb& ground, float cloudCover, uint64_t seed, int height) {
  TextureData t;
  t.source = "procedural sky";
  t.height = height;
  t.width = 2 * height;
  t.rgb.resize(size_t(t.width) * t.height * 3);
  for (int y = 0; y < t.height; ++y) {
    const float theta = (y + 0.5f) / t.height * std::numbers::pi_v<float>;
    const float elevation = std::numbers::pi_v<float> / 2 - theta;
    for (int x = 0; x < t.width; ++x) {
      Rgb c;
      if (elevation >= 0.0f) {
        const float s = std::pow(std::sin(elevation), 0.6f);
        c = horizon * (1.0f - s) + zenith * s;
        // Clouds: fBm thresholded by the cover, brighter than the sky, fading at the horizon.
        const float n = tileableFbm(float(x) / t.width, float(y) / t.height * 0.5f, 8, 5, seed);
        const float cloud = std::clamp((n - (1.0f - cloudCover)) * 4.0f, 0.0f, 1.0f) * std::min(1.0f, elevation * 6.0f);
        c = c * (1.0f - cloud) + horizon.cwiseMax(zenith) * 1.3f * cloud;
      } else {
        const float s = std::min(1.0f, -elevation * 4.0f);
        c = horizon * 0.5f * (1.0f - s) + ground * s;
      }
      float* p = &t.rgb[(size_t(y) * t.width + x) * 3];
      p[0] = c.x();
      p[1] = c.y();
      p[2] = c.z();
    }
  }
  return t;
}

TextureData makeBusyTexture(BusyPattern pattern, const std::vector<Rgb>& colours, int frequency, double angleDeg, uint64_t seed, int size) {
  if (colours.size() < 2) fail("busy texture", "needs at least 2 colours, got {}", colours.size());
  if (frequency < 1 || frequency > 256) fail("busy texture", "frequency {} outside 1..256", frequency);
  TextureData t;
  t.source = "procedural busy";
  t.width = t.height = size;
  t.rgb.resize(size_t(size) * size * 3);
  const int n = int(colours.size());
  // Stripes stay tileable when the direction is a whole number of periods along both axes.
  const double a = radiansFromDegrees(angleDeg);
  const int ku = int(std::lround(frequency * std::cos(a))), kv = int(std::lround(frequency * std::sin(a)));
  const int su = (ku == 0 && kv == 0) ? frequency : ku;
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const float u = (x + 0.5f) / size, v = (y + 0.5f) / size;
      Rgb c = Rgb::Zero();  // every pattern sets it; zero keeps the compiler sure of it
      switch (pattern) {
        case BusyPattern::Checker: {
          const int cell = int(u * frequency) + int(v * frequency);
          c = colours[size_t(cell % n)];
          break;
        }
        case BusyPattern::Stripes: {
          const double phase = su * u + kv * v;
          c = colours[size_t(int(std::floor((phase - std::floor(phase)) * n)) % n)];
          break;
        }
        case BusyPattern::ColourNoise: {
          const float f = std::clamp(tileableFbm(u, v, frequency, 4, seed) * 1.6f - 0.3f, 0.0f, 0.9999f) * float(n - 1);
          const int k = int(f);
          const float w = f - float(k);
          c = colours[size_t(k)] * (1.0f - w) + colours[size_t(std::min(k + 1, n - 1))] * w;
          break;
        }
      }
      float* p = &t.rgb[(size_t(y) * size + x) * 3];
      p[0] = c.x();
      p[1] = c.y();
      p[2] = c.z();
    }
  return t;
}

TextureData downsampled(const TextureData& image, int maxSide) {
  const int factor = std::max(1, (std::max(image.width, image.height) + maxSide - 1) / std::max(1, maxSide));
  if (factor == 1) return image;
  TextureData out;
  out.source = image.source;
  out.width = std::max(1, image.width / factor);
  out.height = std::max(1, image.height / factor);
  out.rgb.assign(size_t(out.width) * out.height * 3, 0.0f);
  const float norm = 1.0f / float(factor * factor);
  for (int y = 0; y < out.height; ++y)
    for (int x = 0; x < out.width; ++x)
      for (int dy = 0; dy < factor; ++dy)
        for (int dx = 0; dx < factor; ++dx)
          for (int c = 0; c < 3; ++c)
            out.rgb[(size_t(y) * out.width + x) * 3 + c] +=
                norm * image.rgb[(size_t(y * factor + dy) * image.width + size_t(x * factor + dx)) * 3 + c];
  return out;
}

TextureData remixPhoto(const TextureData& photo, double repeats, double rotationDeg, double offsetU, double offsetV, double saturation,
                       int size) {
  if (photo.width <= 0 || photo.height <= 0 || photo.rgb.size() != size_t(photo.width) * photo.height * 3)
    fail(photo.source, "empty or mis-sized image");
  if (!(repeats > 0.0 && repeats <= 64.0)) fail(photo.source, "repeats {} outside (0, 64]", repeats);
  // The photo's longer side spans 1 / repeats of the tile: one output texel covers `step` photo texels.
  const int longer = std::max(photo.width, photo.height);
  const double step = longer * repeats / size;
  const TextureData src = downsampled(photo, std::max(1, int(std::ceil(longer / std::max(1.0, step)))));
  const double scale = double(std::max(src.width, src.height)) * repeats;  // source texels per tile
  const double ca = std::cos(radiansFromDegrees(rotationDeg)), sa = std::sin(radiansFromDegrees(rotationDeg));
  auto texel = [&](int x, int y, int c) {
    x = ((x % src.width) + src.width) % src.width;
    y = ((y % src.height) + src.height) % src.height;
    return src.rgb[(size_t(y) * src.width + x) * 3 + c];
  };
  TextureData t;
  t.source = photo.source;
  t.width = t.height = size;
  t.rgb.resize(size_t(size) * size * 3);
  for (int y = 0; y < size; ++y)
    for (int x = 0; x < size; ++x) {
      const double u = (x + 0.5) / size - 0.5, v = (y + 0.5) / size - 0.5;
      const double ru = ca * u - sa * v + offsetU, rv = sa * u + ca * v + offsetV;
      const double sx = ru * scale - 0.5, sy = rv * scale - 0.5;
      const int x0 = int(std::floor(sx)), y0 = int(std::floor(sy));
      const float fx = float(sx - x0), fy = float(sy - y0);
      float rgb[3];
      for (int c = 0; c < 3; ++c)
        rgb[c] = (texel(x0, y0, c) * (1 - fx) + texel(x0 + 1, y0, c) * fx) * (1 - fy) + (texel(x0, y0 + 1, c) * (1 - fx) + texel(x0 + 1, y0 + 1, c) * fx) * fy;
      const float luma = 0.2126f * rgb[0] + 0.7152f * rgb[1] + 0.0722f * rgb[2];
      for (int c = 0; c < 3; ++c) t.rgb[(size_t(y) * size + x) * 3 + c] = std::clamp(luma + float(saturation) * (rgb[c] - luma), 0.0f, 1.0f);
    }
  return t;
}

}  // namespace prolit
