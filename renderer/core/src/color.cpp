#include <prolit/core/color.h>

#include <algorithm>

namespace prolit {
namespace {

double lobe(double x, double mu, double sigmaLow, double sigmaHigh) {
  const double t = (x - mu) / (x < mu ? sigmaLow : sigmaHigh);
  return std::exp(-0.5 * t * t);
}

Vec3d blackbodyXyz(double kelvin) {
  constexpr double h = 6.62607015e-34, c = 2.99792458e8, k = 1.380649e-23;
  Vec3d xyz = Vec3d::Zero();
  for (double nm = 360.0; nm <= 830.0; nm += 1.0) {
    const double lambda = nm * 1e-9;
    const double planck = 2.0 * h * c * c / (std::pow(lambda, 5) * (std::exp(h * c / (lambda * k * kelvin)) - 1.0));
    xyz += planck * cieXyzMatching(nm);
  }
  return xyz;
}

}  // namespace

Vec3d cieXyzMatching(double nm) {
  const double x = 1.056 * lobe(nm, 599.8, 37.9, 31.0) + 0.362 * lobe(nm, 442.0, 16.0, 26.7) - 0.065 * lobe(nm, 501.1, 20.4, 26.2);
  const double y = 0.821 * lobe(nm, 568.8, 46.9, 40.5) + 0.286 * lobe(nm, 530.9, 16.3, 31.1);
  const double z = 1.217 * lobe(nm, 437.0, 11.8, 36.0) + 0.681 * lobe(nm, 459.0, 26.0, 13.8);
  return Vec3d(x, y, z);
}

Vec2d blackbodyChromaticity(double kelvin) {
  const Vec3d xyz = blackbodyXyz(kelvin);
  return xyz.head<2>() / xyz.sum();
}

Rgb rgbFromTemperature(double kelvin) {
  const Vec3d xyz = blackbodyXyz(kelvin);
  Mat3d m;
  m << 3.2404542, -1.5371385, -0.4985314, -0.9692660, 1.8760108, 0.0415560, 0.0556434, -0.2040259, 1.0572252;
  const Vec3d rgb = (m * (xyz / xyz.y())).cwiseMax(0.0);
  return rgb.cast<float>().array();
}

}  // namespace prolit
