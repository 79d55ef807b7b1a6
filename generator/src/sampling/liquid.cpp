#include "sampling.h"

#include <prolit/core/error.h>
#include <prolit/generator/frame_sampler.h>
#include <prolit/scenes/shapes.h>

#include <fmt/format.h>

namespace prolit {

std::vector<Vec2f> liquidProfile(const std::vector<Vec2f>& vessel, double fill, double overlap) {
  // Crossings of the line x = eps with the closed profile give the solid intervals on the axis:
  // the cavity floor is the top of the lowest one.
  auto crossingsAtX = [&](double x) {
    std::vector<double> ys;
    for (size_t i = 0; i < vessel.size(); ++i) {
      const Vec2d a = vessel[i].cast<double>(), b = vessel[(i + 1) % vessel.size()].cast<double>();
      if ((a.x() - x) * (b.x() - x) < 0.0) ys.push_back(a.y() + (b.y() - a.y()) * (x - a.x()) / (b.x() - a.x()));
    }
    std::sort(ys.begin(), ys.end());
    return ys;
  };
  const std::vector<double> axis = crossingsAtX(1e-6);
  if (axis.size() < 2) fail("liquid", "vessel profile has no solid base");
  const double floorY = axis[1];
  double top = -1e30;
  for (const Vec2f& p : vessel) top = std::max(top, double(p.y()));
  // Inner radius at height y: the smallest positive crossing of the horizontal line y.
  auto innerRadius = [&](double y) {
    double r = 1e30;
    for (size_t i = 0; i < vessel.size(); ++i) {
      const Vec2d a = vessel[i].cast<double>(), b = vessel[(i + 1) % vessel.size()].cast<double>();
      if ((a.y() - y) * (b.y() - y) < 0.0) {
        const double x = a.x() + (b.x() - a.x()) * (y - a.y()) / (b.y() - a.y());
        if (x > 1e-9) r = std::min(r, x);
      }
    }
    return r;
  };
  const double level = floorY + std::clamp(fill, 0.0, 0.95) * (top - floorY);
  if (!(innerRadius(0.5 * (floorY + level)) < 1e29) || level <= floorY) fail("liquid", "vessel profile has no cavity");
  std::vector<Vec2f> out = {Vec2f(0.0f, float(floorY - overlap))};
  const int steps = 48;
  for (int i = 0; i <= steps; ++i) {
    const double y = floorY + 1e-5 + (level - floorY - 1e-5) * i / steps;
    const double r = innerRadius(y);
    if (r > 1e29) fail("liquid", "cavity is not open up to the fill level");
    if (i == 0) out.emplace_back(float(r + overlap), float(floorY - overlap));
    out.emplace_back(float(r + overlap), float(y));
  }
  out.emplace_back(0.0f, float(level));
  return out;
}

namespace sampling {

void addLiquids(const Scenario& s, std::vector<Body>& bodies, const std::vector<std::vector<Mat4d>>& poses) {
  for (Body& b : bodies) {
    if (!b.target || b.profile.empty()) continue;
    const json& d = b.record["liquid_draw"];
    if (!(d["u"].get<double>() < s.liquid.probability)) {
      b.record.erase("liquid_draw");
      continue;
    }
    double maxTilt = 0.0;
    const size_t i = size_t(&b - bodies.data());
    for (const auto& frame : poses) maxTilt = std::max(maxTilt, tiltDeg(frame[i]));
    if (maxTilt <= s.liquid.maxTiltDeg) {
      b.liquidMesh = makeLathe(liquidProfile(b.profile, d["fill"].get<double>()), 128);
      b.liquidMesh->name = b.name + "/liquid";
      MaterialDesc& m = b.liquidMaterial;
      m.name = b.name + "/liquid";
      m.type = MaterialType::Dielectric;
      m.ior = float(d["ior"].get<double>());
      m.mediumPriority = 1;  // the glass (2) wins where the liquid overlaps it
      Rgb hue(float(d["hue"][0].get<double>()), float(d["hue"][1].get<double>()), float(d["hue"][2].get<double>()));
      hue = hue / std::max(1e-6f, hue.maxCoeff());
      m.attenuationColor = (Rgb::Ones() - float(d["tint"].get<double>()) * (Rgb::Ones() - hue)).cwiseMax(0.01f);
      m.attenuationDistance = float(d["distance"].get<double>());
      b.record["liquid"] = {{"fill", d["fill"]}, {"ior", m.ior}, {"attenuation_color", rgb(m.attenuationColor)},
                            {"attenuation_distance_m", m.attenuationDistance}};
    } else {
      b.record["liquid"] = {{"skipped", fmt::format("vessel tilts {:.0f} deg > max_tilt_deg", maxTilt)}};
    }
    b.record.erase("liquid_draw");
  }
  for (Body& b : bodies) b.record.erase("liquid_draw");
}

}  // namespace sampling
}  // namespace prolit
