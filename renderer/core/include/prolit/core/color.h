#pragma once
// sRGB transfer functions (IEC 61966-2-1, the exact piecewise curve), used by every image reader
// and writer so that decoding and encoding stay inverse to each other.
#include <cmath>

namespace prolit {

inline float srgbFromLinear(float x) {
  if (!(x > 0.0f)) return 0.0f;
  if (x >= 1.0f) return 1.0f;
  return x <= 0.0031308f ? 12.92f * x : 1.055f * std::pow(x, 1.0f / 2.4f) - 0.055f;
}
inline float linearFromSrgb(float x) { return x <= 0.04045f ? x / 12.92f : std::pow((x + 0.055f) / 1.055f, 2.4f); }

}  // namespace prolit
