#include "sampling.h"

#include <fmt/format.h>

namespace prolit::sampling {

namespace {

Rgb lightColour(const LightsSpec& l, Stream& r, json& rec) {
  if (r.chance(l.rgbProbability)) {
    Rgb c{float(r.u()), float(r.u()), float(r.u())};
    c = c / std::max(1e-3f, c.maxCoeff());
    rec["color_rgb"] = rgb(c);
    return c;
  }
  const double k = r.in(l.temperatureK);
  rec["temperature_k"] = k;
  return rgbFromTemperature(k);
}

}  // namespace

std::vector<LightDesc> drawLights(const Scenario& s, uint64_t seed, int64_t index, const SupportSurface& support, const EnvironmentInfo& env,
                                  json& rec) {
  std::vector<LightDesc> out;
    Stream r(seed, index, kLights);
    const LightsSpec& l = s.lights;
    const int count = r.in(l.count);
    json lights = json::array();
    const Vec3d aim = support.topCentre + Vec3d(0, 0.08, 0);
    for (int i = 0; i < count; ++i) {
      json lr;
      LightDesc d;
      d.name = fmt::format("light{}", i);
      const size_t type = r.pick({l.pointWeight, l.spotWeight, l.directionalWeight});
      const double az = rad(r.in(l.azimuthDeg)), el = rad(r.in(l.elevationDeg)), dist = r.in(l.distance);
      const Vec3d dir(std::cos(el) * std::sin(az), std::sin(el), std::cos(el) * std::cos(az));
      const Rgb colour = lightColour(l, r, lr);
      if (type == 2) {
        d.type = LightType::Directional;
        d.direction = (-dir).cast<float>();
        const double e = r.in(l.directionalIrradiance);
        d.intensity = colour * float(e);
        lr["irradiance_w_m2"] = e;
      } else {
        d.type = type == 0 ? LightType::Point : LightType::Spot;
        const Vec3d pos = (aim + dist * dir).cwiseMax(env.boundsMin).cwiseMin(env.boundsMax);
        d.position = pos.cast<float>();
        d.direction = (aim - pos).normalized().cast<float>();
        const double e = r.in(l.pointIntensity);
        d.intensity = colour * float(e);
        lr["intensity_w_sr"] = e;
        lr["position_m"] = vec3(pos);
        if (type == 1) {
          d.outerConeRad = float(rad(r.in(l.spotConeDeg)));
          d.innerConeRad = 0.6f * d.outerConeRad;
          lr["outer_cone_deg"] = degreesFromRadians(d.outerConeRad);
        }
      }
      lr["type"] = type == 0 ? "point" : type == 1 ? "spot" : "directional";
      lr["azimuth_deg"] = degreesFromRadians(az);
      lr["elevation_deg"] = degreesFromRadians(el);
      lights.push_back(lr);
      out.push_back(d);
    }
    rec = lights;
  return out;
}

}  // namespace prolit::sampling
