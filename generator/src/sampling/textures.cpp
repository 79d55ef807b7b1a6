#include "sampling.h"

#include <prolit/scenes/procedural_texture.h>

#include <set>

namespace prolit::sampling {
namespace {

// A saturated colour (HSV with saturation 0.5-1 and value 0.25-1 in display space), linear RGB.
Rgb saturatedColour(double h, double s, double v) {
  s = 0.5 + 0.5 * s;
  v = 0.25 + 0.75 * v;
  const double hh = h * 6.0, c = v * s, x = c * (1.0 - std::abs(std::fmod(hh, 2.0) - 1.0)), m = v - c;
  double r = 0, g = 0, b = 0;
  switch (int(hh) % 6) {
    case 0: r = c, g = x; break;
    case 1: r = x, g = c; break;
    case 2: g = c, b = x; break;
    case 3: g = x, b = c; break;
    case 4: r = x, b = c; break;
    default: r = c, b = x; break;
  }
  return Rgb(linearFromSrgb(float(r + m)), linearFromSrgb(float(g + m)), linearFromSrgb(float(b + m)));
}

}  // namespace

TextureDraw drawTextures(const Scenario& s, uint64_t seed, int64_t index, const SceneDesc& env,
                         const std::function<std::shared_ptr<const TextureData>(const std::string&)>& photo) {
  const TexturesSpec& t = s.textures;
  TextureDraw d;
  std::set<int> surfaces;
  for (const MaterialDesc& m : env.materials)
    if (m.type == MaterialType::Diffuse && m.baseColorTexture >= 0 && m.baseColorTexture != env.environment.texture)
      surfaces.insert(m.baseColorTexture);
  std::vector<double> weights{t.proceduralWeight};
  for (const TextureSetSpec& set : t.sets) weights.push_back(set.weight);
  Stream r(seed, index, kTextures);
  for (const int tex : surfaces) {
    const bool replace = r.chance(t.probability);
    const size_t source = r.pick(weights);
    const double fileU = r.u();
    const double repeats = r.in(t.repeats), rotation = r.in(t.rotationDeg);
    const double offsetU = r.u(), offsetV = r.u();
    const double saturation = r.in(t.saturation);
    const int pattern = std::min(kBusyPatterns - 1, int(r.u() * kBusyPatterns));
    const int colourCount = 2 + std::min(2, int(r.u() * 3));
    std::vector<Rgb> colours;
    for (int k = 0; k < 4; ++k) {
      const double h = r.u(), sat = r.u(), v = r.u();
      if (k < colourCount) colours.push_back(saturatedColour(h, sat, v));
    }
    const int frequency = r.in(t.busyFrequency);
    const double angle = r.in(Range{0.0, 180.0});
    const uint64_t patternSeed = hashCombine(hashCombine(seed, uint64_t(index)), uint64_t(tex));
    if (!replace) continue;
    json rec = {{"texture", tex}, {"was", env.textures[size_t(tex)].source}};
    if (source == 0) {
      static const char* kNames[kBusyPatterns] = {"checker", "stripes", "colour_noise"};
      d.swaps.emplace_back(tex, makeBusyTexture(BusyPattern(pattern), colours, frequency, angle, patternSeed));
      rec["source"] = "procedural";
      rec["pattern"] = kNames[pattern];
      rec["frequency"] = frequency;
      rec["colours"] = json::array();
      for (const Rgb& c : colours) rec["colours"].push_back(rgb(c));
      if (pattern == int(BusyPattern::Stripes)) rec["angle_deg"] = angle;
    } else {
      const TextureSetSpec& set = t.sets[source - 1];
      const std::string& file = set.files[std::min(set.files.size() - 1, size_t(fileU * double(set.files.size())))];
      d.swaps.emplace_back(tex, remixPhoto(*photo(file), repeats, rotation, offsetU, offsetV, saturation));
      rec["source"] = set.name;
      rec["file"] = file;
      rec["package"] = set.package;
      rec["repeats"] = repeats;
      rec["rotation_deg"] = rotation;
      rec["offset"] = {offsetU, offsetV};
      rec["saturation"] = saturation;
    }
    d.record.push_back(rec);
  }
  return d;
}

}  // namespace prolit::sampling
