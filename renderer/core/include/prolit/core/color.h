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

#include <prolit/core/math.h>

namespace prolit {

/// CIE 1931 2-degree colour matching functions at wavelength `nm`, the multi-lobe Gaussian fit of
/// Wyman, Sloan and Shirley (JCGT 2013), accurate to about 1% of the tabulated functions.
Vec3d cieXyzMatching(double nm);

/// CIE xy chromaticity of a black body (Planck's law) at `kelvin`, integrated over 360-830 nm.
Vec2d blackbodyChromaticity(double kelvin);

/// Linear sRGB (Rec. 709 primaries, D65) colour of a black body at `kelvin`, scaled to luminance
/// Y = 1; negative components (outside the gamut, below ~1000 K) are clamped to 0.
Rgb rgbFromTemperature(double kelvin);

}  // namespace prolit
