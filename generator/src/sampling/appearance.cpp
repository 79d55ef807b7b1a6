#include "sampling.h"

namespace prolit::sampling {

AppearanceDraw drawAppearance(const Scenario& s, uint64_t seed, int64_t index) {
  const AppearanceSpec& a = s.appearance;
  AppearanceDraw d;
  Stream r(seed, index, kAppearance);
  const int spp = r.in(a.spp.value_or(IntRange{1, 1}));
  const int glassSpp = r.in(a.glassSpp.value_or(IntRange{0, 0}));
  const int cacheSamples = r.in(a.cacheSamples.value_or(IntRange{1, 1}));
  json render = json::object();
  if (a.spp) render["spp"] = *(d.spp = spp);
  if (a.glassSpp) render["glass_spp"] = *(d.glassSpp = glassSpp);
  if (a.cacheSamples) render["cache_samples"] = *(d.cacheSamples = cacheSamples);
  d.record["render"] = render;
  const std::optional<CameraSensor> sensor = drawCameraSensor(a.sensorRanges, [&r] { return r.u(); });
  if (a.sensor) d.sensor = sensor;
  d.record["sensor"] = cameraSensorRecord(d.sensor);
  return d;
}

}  // namespace prolit::sampling
