#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/generator/frame_pipeline.h>
#include <prolit/generator/scenario.h>
#include <prolit/io/files.h>
#include <prolit/io/image_io.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/json_read.h>

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <set>

namespace prolit {
namespace {

using namespace json_read;
namespace fs = std::filesystem;

// A name as it may be printed: control bytes and non-ASCII shown as \xNN.
std::string escapedName(const std::string& name) {
  std::string out;
  for (const unsigned char ch : name.substr(0, 80)) out += (ch >= 0x20 && ch < 0x7f) ? std::string(1, char(ch)) : fmt::format("\\x{:02x}", ch);
  return out;
}

// [min, max] or a single value, read by `read` (number or integer) and checked against [lo, hi].
template <class R, class T, class Read>
R interval(const json& j, const Ctx& c, T lo, T hi, Read read, const char* single) {
  R r;
  if (j.is_number()) {
    r.min = r.max = read(j, c);
  } else {
    if (!j.is_array() || j.size() != 2) fail(c.where(), "expected [min, max] or {}", single);
    r.min = read(j[0], c.at(0));
    r.max = read(j[1], c.at(1));
    if (r.min > r.max) fail(c.where(), "empty range: min {} > max {}", r.min, r.max);
  }
  if (r.min < lo || r.max > hi) fail(c.where(), "range [{}, {}] outside the allowed [{}, {}]", r.min, r.max, lo, hi);
  return r;
}

Range range(const json& j, const Ctx& c, double lo, double hi) { return interval<Range>(j, c, lo, hi, number, "a number"); }
IntRange intRange(const json& j, const Ctx& c, int lo, int hi) { return interval<IntRange>(j, c, lo, hi, integer, "an integer"); }

double probability(const json& j, const Ctx& c) {
  const double p = number(j, c);
  if (p < 0.0 || p > 1.0) fail(c.where(), "probability {} outside [0, 1]", p);
  return p;
}

double positive(const json& j, const Ctx& c) {
  const double v = number(j, c);
  if (!(v > 0.0)) fail(c.where(), "must be > 0");
  return v;
}

constexpr double kInf = 1e30;

class ScenarioReader {
 public:
  explicit ScenarioReader(Scenario& s) : s_(s) {}

  void read(const json& root) {
    const Ctx c{s_.source, ""};
    checkKeys(root, c, {"prolit_scenario", "description", "rig", "render", "sequence", "objects", "distractors", "environments",
                        "environment", "lights", "motion", "camera", "appearance", "textures"});
    if (!root.contains("prolit_scenario")) fail(c.where(), "missing 'prolit_scenario': 1 (format version)");
    if (root["prolit_scenario"] != 1) fail(c.at("prolit_scenario").where(), "unsupported format version (this build reads 1)");
    if (root.contains("description")) s_.description = string(root["description"], c.at("description"));
    if (root.contains("rig")) readRig(root["rig"], c.at("rig"));
    s_.rig.resolve(c.at("rig").where());
    if (root.contains("render")) readRender(root["render"], c.at("render"));
    if (root.contains("sequence")) readSequence(root["sequence"], c.at("sequence"));
    if (!root.contains("objects")) fail(c.where(), "missing 'objects'");
    readObjects(root["objects"], c.at("objects"));
    if (root.contains("distractors")) readDistractors(root["distractors"], c.at("distractors"));
    if (!root.contains("environments")) fail(c.where(), "missing 'environments'");
    readEnvironments(root["environments"], c.at("environments"));
    if (root.contains("environment")) readEnvironmentRanges(root["environment"], c.at("environment"));
    if (root.contains("lights")) readLights(root["lights"], c.at("lights"));
    if (root.contains("motion")) readMotion(root["motion"], c.at("motion"));
    if (root.contains("camera")) readCamera(root["camera"], c.at("camera"));
    if (root.contains("appearance")) readAppearance(root["appearance"], c.at("appearance"));
    if (root.contains("textures")) readTextures(root["textures"], c.at("textures"));
  }

 private:
  void readRig(const json& j, const Ctx& c) {
    checkKeys(j, c, {"rows", "cols", "baseline", "width", "height", "hfov_deg"});
    RigSpec& r = s_.rig;
    if (j.contains("rows")) r.rows = integer(j["rows"], c.at("rows"));
    if (j.contains("cols")) r.cols = integer(j["cols"], c.at("cols"));
    if (j.contains("baseline")) r.baseline = number(j["baseline"], c.at("baseline"));
    if (j.contains("width")) r.width = integer(j["width"], c.at("width"));
    if (j.contains("height")) r.height = integer(j["height"], c.at("height"));
    if (j.contains("hfov_deg")) {
      s_.rigHfovDeg = range(j["hfov_deg"], c.at("hfov_deg"), 1.0, 170.0);
      r.hfovDeg = s_.rigHfovDeg.min;
    } else {
      s_.rigHfovDeg = Range{r.hfovDeg, r.hfovDeg};
    }
  }

  void readRender(const json& j, const Ctx& c) {
    checkKeys(j, c, {"integrator", "spp", "glass_spp", "glass_max_spp", "glass_noise", "max_depth", "split_depth", "boundary_width", "transparent_shadows", "indirect", "cache_spacing",
                     "cache_samples", "texture_filter", "view_sharing", "quality"});
    RenderSettings& r = s_.render;
    // A preset first; the block's own keys then change it.
    if (j.contains("quality")) qualityPreset(string(j["quality"], c.at("quality")), c.at("quality").where()).applyTo(r);
    if (j.contains("integrator")) {
      const std::string i = string(j["integrator"], c.at("integrator"));
      if (i != "specular" && i != "path") fail(c.at("integrator").where(), "must be specular or path");
      r.integrator = i == "path" ? IntegratorType::Path : IntegratorType::Specular;
    }
    auto count = [&](const char* key, int& out, int lo, int hi) {
      if (!j.contains(key)) return;
      out = integer(j[key], c.at(key));
      if (out < lo || out > hi) fail(c.at(key).where(), "{} outside [{}, {}]", out, lo, hi);
    };
    count("spp", r.spp, 1, 1 << 16);
    count("glass_spp", r.glassSpp, 0, 1 << 16);
    count("glass_max_spp", r.glassMaxSpp, 0, 1 << 16);
    if (j.contains("glass_noise")) {
      const double noise = number(j["glass_noise"], c.at("glass_noise"));
      if (!(noise > 0.0) || !(noise <= 1.0)) fail(c.at("glass_noise").where(), "{} outside (0, 1] (sRGB units)", noise);
      r.glassNoise = float(noise);
    }
    count("max_depth", r.maxDepth, 1, 1024);
    count("split_depth", r.splitDepth, 0, 8);
    count("boundary_width", r.boundaryWidth, 0, 64);
    count("cache_spacing", r.cacheSpacing, 1, 64);
    count("cache_samples", r.cacheSamples, 1, 65536);
    if (j.contains("indirect")) {
      const std::string i = string(j["indirect"], c.at("indirect"));
      if (i != "none" && i != "cache") fail(c.at("indirect").where(), "must be none or cache");
      r.indirect = i == "cache" ? IndirectLight::Cache : IndirectLight::None;
    }
    if (j.contains("texture_filter")) {
      const std::string f = string(j["texture_filter"], c.at("texture_filter"));
      if (f != "cone" && f != "point") fail(c.at("texture_filter").where(), "must be cone or point");
      r.textureFilter = f == "point" ? TextureFilter::Point : TextureFilter::Cone;
    }
    if (j.contains("transparent_shadows")) r.transparentShadows = boolean(j["transparent_shadows"], c.at("transparent_shadows"));
    if (j.contains("view_sharing")) r.viewSharing = boolean(j["view_sharing"], c.at("view_sharing"));
    if (j.contains("split_depth") && r.integrator == IntegratorType::Path)
      fail(c.at("split_depth").where(), "{}", kSplitDepthNeedsSpecular);
    validateRenderSettings(r, c.where());
  }

  void readSequence(const json& j, const Ctx& c) {
    checkKeys(j, c, {"frames", "frame_interval_s"});
    if (j.contains("frames")) {
      s_.framesPerSequence = integer(j["frames"], c.at("frames"));
      if (s_.framesPerSequence < 1 || s_.framesPerSequence > 100000) fail(c.at("frames").where(), "must be in [1, 100000]");
    }
    if (j.contains("frame_interval_s")) s_.frameInterval = positive(j["frame_interval_s"], c.at("frame_interval_s"));
  }

  void readObjects(const json& j, const Ctx& c) {
    checkKeys(j, c, {"classes", "count", "glass", "liquid"});
    if (!j.contains("classes")) fail(c.where(), "missing 'classes'");
    const json& cl = j["classes"];
    const Ctx cc = c.at("classes");
    if (!cl.is_array() || cl.empty()) fail(cc.where(), "expected a non-empty array of class names or {{name, mesh, class_id}}");
    std::set<std::string> names;
    std::set<int> ids;
    for (size_t i = 0; i < cl.size(); ++i) {
      const Ctx ci = cc.at(i);
      ObjectClassSpec o;
      if (cl[i].is_string()) {
        o.name = cl[i].get<std::string>();
      } else {
        checkKeys(cl[i], ci, {"name", "mesh", "class_id", "scale", "mass_kg"});
        if (!cl[i].contains("name")) fail(ci.where(), "missing 'name'");
        o.name = string(cl[i]["name"], ci.at("name"));
        if (cl[i].contains("mesh")) {
          o.meshFile = resolvePath(string(cl[i]["mesh"], ci.at("mesh")), ci.at("mesh"));
          if (!io::isSafeFileName("mesh" + fs::path(o.meshFile).extension().string()))
            fail(ci.at("mesh").where(), "mesh file extension '{}' is not a plain extension", escapedName(fs::path(o.meshFile).extension().string()));
        }
        if (cl[i].contains("class_id")) o.classId = integer(cl[i]["class_id"], ci.at("class_id"));
        if (cl[i].contains("scale")) o.scale = positive(cl[i]["scale"], ci.at("scale"));
        if (cl[i].contains("mass_kg")) o.massKg = positive(cl[i]["mass_kg"], ci.at("mass_kg"));
      }
      if (o.meshFile.empty()) {
        const auto& cat = glasswareCatalogue();
        size_t k = 0;
        while (k < cat.size() && cat[k].name != o.name) ++k;
        if (k == cat.size())
          fail(ci.where(), "'{}' is not a built-in model (wine_cup, tall_cup, glass_jar, champagne_flute, bottle); give 'mesh' for a user class",
               o.name);
        if (o.classId == 0) o.classId = int(k) + 1;  // the catalogue's class ids (models_info.json)
      } else if (o.classId == 0) {
        fail(ci.where(), "user class '{}' needs a 'class_id' (> 5 keeps it apart from the built-in models)", o.name);
      }
      if (o.classId < 1 || o.classId > 65535) fail(ci.where(), "class_id must be in [1, 65535]");
      // The name becomes a file name (DIR/models/<name>.<ext>) and a key in dataset.json: refuse
      // anything that could leave the folder or differ between the two ("../x", "/etc/x", NUL).
      if (!io::isSafeFileName(o.name))
        fail(ci.at("name").where(), "class name '{}' must be 1-64 characters of A-Z a-z 0-9 _ - . and not start with '.'", escapedName(o.name));
      if (!names.insert(o.name).second) fail(ci.where(), "class '{}' listed twice", o.name);
      if (!ids.insert(o.classId).second) fail(ci.where(), "class_id {} used twice", o.classId);
      s_.classes.push_back(o);
    }
    if (j.contains("count")) s_.objectCount = intRange(j["count"], c.at("count"), 1, 16);
    if (j.contains("glass")) {
      const json& g = j["glass"];
      const Ctx gc = c.at("glass");
      checkKeys(g, gc, {"ior", "tint_probability", "tint_strength", "attenuation_distance"});
      if (g.contains("ior")) s_.glass.ior = range(g["ior"], gc.at("ior"), 1.0001, 3.0);
      if (g.contains("tint_probability")) s_.glass.tintProbability = probability(g["tint_probability"], gc.at("tint_probability"));
      if (g.contains("tint_strength")) s_.glass.tintStrength = range(g["tint_strength"], gc.at("tint_strength"), 0.0, 0.99);
      if (g.contains("attenuation_distance"))
        s_.glass.attenuationDistance = range(g["attenuation_distance"], gc.at("attenuation_distance"), 1e-4, kInf);
    }
    if (j.contains("liquid")) {
      const json& l = j["liquid"];
      const Ctx lc = c.at("liquid");
      checkKeys(l, lc, {"probability", "fill", "ior", "tint_strength", "attenuation_distance", "max_tilt_deg"});
      LiquidSpec& q = s_.liquid;
      if (l.contains("probability")) q.probability = probability(l["probability"], lc.at("probability"));
      if (l.contains("fill")) q.fill = range(l["fill"], lc.at("fill"), 0.01, 0.95);
      if (l.contains("ior")) q.ior = range(l["ior"], lc.at("ior"), 1.0001, 3.0);
      if (l.contains("tint_strength")) q.tintStrength = range(l["tint_strength"], lc.at("tint_strength"), 0.0, 0.99);
      if (l.contains("attenuation_distance")) q.attenuationDistance = range(l["attenuation_distance"], lc.at("attenuation_distance"), 1e-4, kInf);
      if (l.contains("max_tilt_deg")) q.maxTiltDeg = range(l["max_tilt_deg"], lc.at("max_tilt_deg"), 0.0, 90.0).max;
    }
  }

  void readDistractors(const json& j, const Ctx& c) {
    checkKeys(j, c, {"count", "size", "metal_probability"});
    if (j.contains("count")) s_.distractors.count = intRange(j["count"], c.at("count"), 0, 16);
    if (j.contains("size")) s_.distractors.size = range(j["size"], c.at("size"), 0.005, 0.5);
    if (j.contains("metal_probability")) s_.distractors.metalProbability = probability(j["metal_probability"], c.at("metal_probability"));
  }

  void readEnvironments(const json& j, const Ctx& c) {
    if (!j.is_array() || j.empty()) fail(c.where(), "expected a non-empty array of environments");
    double total = 0.0;
    for (size_t i = 0; i < j.size(); ++i) {
      const Ctx ci = c.at(i);
      EnvironmentChoice e;
      if (j[i].is_string()) {
        e.name = j[i].get<std::string>();
      } else {
        checkKeys(j[i], ci, {"name", "weight", "gltf", "map", "support", "bounds"});
        if (!j[i].contains("name")) fail(ci.where(), "missing 'name'");
        e.name = string(j[i]["name"], ci.at("name"));
        if (j[i].contains("weight")) {
          e.weight = number(j[i]["weight"], ci.at("weight"));
          if (e.weight < 0.0) fail(ci.at("weight").where(), "weight must be >= 0");
        }
        if (j[i].contains("gltf")) e.gltf = resolvePath(string(j[i]["gltf"], ci.at("gltf")), ci.at("gltf"));
        if (j[i].contains("map")) e.map = resolvePath(string(j[i]["map"], ci.at("map")), ci.at("map"));
        if (j[i].contains("support")) {
          const Ctx sc = ci.at("support");
          checkKeys(j[i]["support"], sc, {"top_centre", "half_extent"});
          e.support.name = "support";
          e.support.topCentre = vec<3>(j[i]["support"].at("top_centre"), sc.at("top_centre"));
          e.support.halfExtent = vec<2>(j[i]["support"].at("half_extent"), sc.at("half_extent"));
          if ((e.support.halfExtent.array() <= 0.0).any()) fail(sc.at("half_extent").where(), "half extents must be > 0");
        }
        if (j[i].contains("bounds")) {
          const Ctx bc = ci.at("bounds");
          checkKeys(j[i]["bounds"], bc, {"min", "max"});
          e.boundsMin = vec<3>(j[i]["bounds"].at("min"), bc.at("min"));
          e.boundsMax = vec<3>(j[i]["bounds"].at("max"), bc.at("max"));
          if ((e.boundsMin.array() >= e.boundsMax.array()).any()) fail(bc.where(), "bounds min must be below max on every axis");
        }
      }
      bool builtin = false;
      for (const std::string& n : builtinEnvironmentNames()) builtin |= n == e.name;
      if (builtin && !e.gltf.empty()) fail(ci.where(), "'{}' is a built-in environment; give a user environment another name", e.name);
      if (!builtin && e.gltf.empty())
        fail(ci.where(), "'{}' is not a built-in environment (room, temple, forest); a user environment needs 'gltf' and 'support'", e.name);
      if (!builtin && e.support.name.empty()) fail(ci.where(), "user environment '{}' needs 'support' (top_centre, half_extent)", e.name);
      total += e.weight;
      s_.environments.choices.push_back(e);
    }
    if (!(total > 0.0)) fail(c.where(), "no environment has a weight > 0");
  }

  void readEnvironmentRanges(const json& j, const Ctx& c) {
    checkKeys(j, c, {"map_intensity", "map_rotation_deg", "color_jitter", "style_variants"});
    EnvironmentSpec& e = s_.environments;
    if (j.contains("style_variants")) {
      e.styleVariants = int(integerIn(j["style_variants"], c.at("style_variants"), 0, 64));
      if (size_t(e.styleVariants) * e.choices.size() > 64)
        fail(c.at("style_variants").where(), "{} variants x {} environments is more than the 64 builds kept", e.styleVariants, e.choices.size());
    }
    if (j.contains("map_intensity")) e.mapIntensity = range(j["map_intensity"], c.at("map_intensity"), 0.0, 1e6);
    if (j.contains("map_rotation_deg")) e.mapRotationDeg = range(j["map_rotation_deg"], c.at("map_rotation_deg"), -360.0, 720.0);
    if (j.contains("color_jitter")) e.colorJitter = range(j["color_jitter"], c.at("color_jitter"), 0.0, 0.9).max;
  }

  void readLights(const json& j, const Ctx& c) {
    checkKeys(j, c, {"count", "types", "temperature_k", "rgb_probability", "point_intensity_w_sr", "directional_irradiance_w_m2",
                     "distance_m", "elevation_deg", "azimuth_deg", "spot_cone_deg"});
    LightsSpec& l = s_.lights;
    if (j.contains("count")) l.count = intRange(j["count"], c.at("count"), 0, 16);
    if (j.contains("types")) {
      const Ctx tc = c.at("types");
      checkKeys(j["types"], tc, {"point", "spot", "directional"});
      auto weight = [&](const char* key, double& out) {
        if (!j["types"].contains(key)) return (void)(out = 0.0);
        out = number(j["types"][key], tc.at(key));
        if (out < 0.0) fail(tc.at(key).where(), "weight must be >= 0");
      };
      weight("point", l.pointWeight);
      weight("spot", l.spotWeight);
      weight("directional", l.directionalWeight);
      if (!(l.pointWeight + l.spotWeight + l.directionalWeight > 0.0)) fail(tc.where(), "no light type has a weight > 0");
    }
    if (j.contains("temperature_k")) l.temperatureK = range(j["temperature_k"], c.at("temperature_k"), 1000.0, 40000.0);
    if (j.contains("rgb_probability")) l.rgbProbability = probability(j["rgb_probability"], c.at("rgb_probability"));
    if (j.contains("point_intensity_w_sr")) l.pointIntensity = range(j["point_intensity_w_sr"], c.at("point_intensity_w_sr"), 0.0, 1e6);
    if (j.contains("directional_irradiance_w_m2"))
      l.directionalIrradiance = range(j["directional_irradiance_w_m2"], c.at("directional_irradiance_w_m2"), 0.0, 1e6);
    if (j.contains("distance_m")) l.distance = range(j["distance_m"], c.at("distance_m"), 0.01, 1e4);
    if (j.contains("elevation_deg")) l.elevationDeg = range(j["elevation_deg"], c.at("elevation_deg"), -90.0, 90.0);
    if (j.contains("azimuth_deg")) l.azimuthDeg = range(j["azimuth_deg"], c.at("azimuth_deg"), -360.0, 720.0);
    if (j.contains("spot_cone_deg")) l.spotConeDeg = range(j["spot_cone_deg"], c.at("spot_cone_deg"), 1.0, 89.0);
  }

  void readMotion(const json& j, const Ctx& c) {
    checkKeys(j, c, {"modes", "flying", "falling"});
    MotionSpec& m = s_.motion;
    if (j.contains("modes")) {
      const Ctx mc = c.at("modes");
      checkKeys(j["modes"], mc, {"flying", "falling"});
      m.flyingWeight = j["modes"].contains("flying") ? number(j["modes"]["flying"], mc.at("flying")) : 0.0;
      m.fallingWeight = j["modes"].contains("falling") ? number(j["modes"]["falling"], mc.at("falling")) : 0.0;
      if (m.flyingWeight < 0.0 || m.fallingWeight < 0.0 || !(m.flyingWeight + m.fallingWeight > 0.0))
        fail(mc.where(), "mode weights must be >= 0 with a positive sum");
    }
    if (j.contains("flying")) {
      const json& f = j["flying"];
      const Ctx fc = c.at("flying");
      checkKeys(f, fc, {"height_above_support_m", "half_extent_m", "speed_m_s", "angular_speed_deg_s"});
      if (f.contains("height_above_support_m")) m.flying.heightAboveSupport = range(f["height_above_support_m"], fc.at("height_above_support_m"), 0.0, 100.0);
      if (f.contains("half_extent_m")) {
        m.flying.halfExtent = vec<3>(f["half_extent_m"], fc.at("half_extent_m"));
        if ((m.flying.halfExtent.array() < 0.0).any()) fail(fc.at("half_extent_m").where(), "half extents must be >= 0");
      }
      if (f.contains("speed_m_s")) m.flying.speed = range(f["speed_m_s"], fc.at("speed_m_s"), 0.0, 100.0);
      if (f.contains("angular_speed_deg_s")) m.flying.angularSpeedDeg = range(f["angular_speed_deg_s"], fc.at("angular_speed_deg_s"), 0.0, 10000.0);
    }
    if (j.contains("falling")) {
      const json& f = j["falling"];
      const Ctx fc = c.at("falling");
      checkKeys(f, fc, {"drop_height_m", "tilt_deg", "spin_deg_s", "max_settle_s", "spread_m"});
      if (f.contains("drop_height_m")) m.falling.dropHeight = range(f["drop_height_m"], fc.at("drop_height_m"), 0.0, 10.0);
      if (f.contains("tilt_deg")) m.falling.tiltDeg = range(f["tilt_deg"], fc.at("tilt_deg"), 0.0, 180.0);
      if (f.contains("spin_deg_s")) m.falling.spinDeg = range(f["spin_deg_s"], fc.at("spin_deg_s"), 0.0, 10000.0);
      if (f.contains("max_settle_s")) m.falling.maxSettleSeconds = range(f["max_settle_s"], fc.at("max_settle_s"), 0.1, 60.0).max;
      if (f.contains("spread_m")) m.falling.spread = range(f["spread_m"], fc.at("spread_m"), 0.0, 100.0).max;
    }
  }

  void readCamera(const json& j, const Ctx& c) {
    checkKeys(j, c, {"azimuth_deg", "elevation_deg", "distance_m", "roll_deg", "orbit_deg_s", "look_offset", "focus_at_target",
                     "min_in_view_fraction", "margin_px", "clearance_m", "cut_probability", "cut_min_in_view", "cut_look_offset"});
    CameraSpec& k = s_.camera;
    if (j.contains("azimuth_deg")) k.azimuthDeg = range(j["azimuth_deg"], c.at("azimuth_deg"), -360.0, 720.0);
    if (j.contains("elevation_deg")) k.elevationDeg = range(j["elevation_deg"], c.at("elevation_deg"), -89.0, 89.0);
    if (j.contains("distance_m")) k.distance = range(j["distance_m"], c.at("distance_m"), 0.01, 1e4);
    if (j.contains("roll_deg")) k.rollDeg = range(j["roll_deg"], c.at("roll_deg"), -180.0, 180.0);
    if (j.contains("look_offset")) k.lookOffset = range(j["look_offset"], c.at("look_offset"), 0.0, 0.95);
    if (j.contains("orbit_deg_s")) k.orbitDegPerSecond = range(j["orbit_deg_s"], c.at("orbit_deg_s"), -3600.0, 3600.0);
    if (j.contains("focus_at_target")) k.focusAtTarget = boolean(j["focus_at_target"], c.at("focus_at_target"));
    if (j.contains("cut_probability")) k.cutProbability = probability(j["cut_probability"], c.at("cut_probability"));
    // The former key: the fraction of frames with every labelled object wholly inside every view.
    // It reads as cut sequences of probability 1 - fraction (a cut sequence cuts some of its frames;
    // redraws shift the share a little, docs/scenario-format.md); both keys at once are ambiguous.
    if (j.contains("min_in_view_fraction")) {
      if (j.contains("cut_probability"))
        fail(c.at("min_in_view_fraction").where(), "is the former form of cut_probability (1 - min_in_view_fraction); give one of the two");
      k.cutProbability = 1.0 - probability(j["min_in_view_fraction"], c.at("min_in_view_fraction"));
    }
    if (j.contains("cut_min_in_view")) {
      k.cutMinInView = probability(j["cut_min_in_view"], c.at("cut_min_in_view"));
      if (k.cutMinInView <= 0.0) fail(c.at("cut_min_in_view").where(), "must be above 0 (a target wholly outside a view has no labels there)");
      // A whole projected box inside the view holds every vertex: a cut would then be impossible.
      if (k.cutMinInView >= 1.0) fail(c.at("cut_min_in_view").where(), "must be below 1 (a target with all of its box inside every view cannot be cut)");
    }
    if (j.contains("cut_look_offset")) k.cutLookOffset = range(j["cut_look_offset"], c.at("cut_look_offset"), 0.0, 1.5);
    // Negative: labelled parts may reach that many pixels past the border (truncated objects).
    if (j.contains("margin_px")) k.marginPx = range(j["margin_px"], c.at("margin_px"), -1000.0, 1000.0).max;
    if (j.contains("clearance_m")) k.clearance = range(j["clearance_m"], c.at("clearance_m"), 0.0, 10.0).max;
  }

  void readAppearance(const json& j, const Ctx& c) {
    checkKeys(j, c, {"render", "sensor"});
    AppearanceSpec& a = s_.appearance;
    if (j.contains("render")) {
      const json& r = j["render"];
      const Ctx rc = c.at("render");
      checkKeys(r, rc, {"spp", "glass_spp", "cache_samples"});
      if (r.contains("spp")) a.spp = intRange(r["spp"], rc.at("spp"), 1, 1 << 16);
      if (r.contains("glass_spp")) a.glassSpp = intRange(r["glass_spp"], rc.at("glass_spp"), 0, 1 << 16);
      if (r.contains("cache_samples")) {
        if (s_.render.indirect != IndirectLight::Cache)
          fail(rc.at("cache_samples").where(), "applies to the irradiance cache; this scenario's render block has \"indirect\": \"none\"");
        a.cacheSamples = intRange(r["cache_samples"], rc.at("cache_samples"), 1, 65536);
      }
    }
    if (j.contains("sensor")) {
      const json& r = j["sensor"];
      const Ctx sc = c.at("sensor");
      checkKeys(r, sc, {"probability", "exposure_ev", "vignetting", "blur_sigma_px", "shot_noise", "read_noise", "white_balance",
                        "srgb_probability", "gamma", "jpeg_probability", "jpeg_quality"});
      a.sensor = true;
      // The limits are validateCameraSensor's, so that every value drawn can be applied.
      CameraSensorRanges& g = a.sensorRanges;
      auto span = [&](const char* key, CameraSensorRanges::Span& out, double lo, double hi) {
        if (!r.contains(key)) return;
        const Range v = range(r[key], sc.at(key), lo, hi);
        out = {v.min, v.max};
      };
      if (r.contains("probability")) g.probability = probability(r["probability"], sc.at("probability"));
      span("exposure_ev", g.exposureEv, -16.0, 16.0);
      span("vignetting", g.vignetting, 0.0, 0.99);
      span("blur_sigma_px", g.blurSigmaPx, 0.0, 16.0);
      span("shot_noise", g.shotNoise, 0.0, 1.0);
      span("read_noise", g.readNoise, 0.0, 1.0);
      span("white_balance", g.whiteBalance, 0.05, 20.0);
      if (r.contains("srgb_probability")) g.srgbProbability = probability(r["srgb_probability"], sc.at("srgb_probability"));
      span("gamma", g.gamma, 0.2, 10.0);
      if (r.contains("jpeg_probability")) g.jpegProbability = probability(r["jpeg_probability"], sc.at("jpeg_probability"));
      if (r.contains("jpeg_quality")) {
        const IntRange q = intRange(r["jpeg_quality"], sc.at("jpeg_quality"), 1, 100);
        g.jpegQualityMin = q.min;
        g.jpegQualityMax = q.max;
      }
    }
  }

  void readTextures(const json& j, const Ctx& c) {
    checkKeys(j, c, {"probability", "procedural_weight", "sets", "repeats", "rotation_deg", "saturation", "busy_frequency"});
    TexturesSpec& t = s_.textures;
    t.enabled = true;
    if (j.contains("probability")) t.probability = probability(j["probability"], c.at("probability"));
    if (j.contains("procedural_weight")) {
      t.proceduralWeight = number(j["procedural_weight"], c.at("procedural_weight"));
      if (!(t.proceduralWeight >= 0.0 && t.proceduralWeight <= 1e6)) fail(c.at("procedural_weight").where(), "weight must be in [0, 1e6]");
    }
    if (j.contains("repeats")) t.repeats = range(j["repeats"], c.at("repeats"), 0.05, 64.0);
    if (j.contains("rotation_deg")) t.rotationDeg = range(j["rotation_deg"], c.at("rotation_deg"), -360.0, 720.0);
    if (j.contains("saturation")) t.saturation = range(j["saturation"], c.at("saturation"), 0.0, 4.0);
    if (j.contains("busy_frequency")) t.busyFrequency = intRange(j["busy_frequency"], c.at("busy_frequency"), 1, 256);
    double total = t.proceduralWeight;
    if (j.contains("sets")) {
      const Ctx sc = c.at("sets");
      if (!j["sets"].is_array()) fail(sc.where(), "expected an array of {{name, folder, package, licence, weight}}");
      std::set<std::string> names;
      for (size_t i = 0; i < j["sets"].size(); ++i) {
        const json& e = j["sets"][i];
        const Ctx ec = sc.at(i);
        checkKeys(e, ec, {"name", "folder", "package", "licence", "weight"});
        TextureSetSpec set;
        for (const char* key : {"name", "folder", "package", "licence"})
          if (!e.contains(key)) fail(ec.where(), "missing '{}'", key);
        set.name = string(e["name"], ec.at("name"));
        if (!io::isSafeFileName(set.name)) fail(ec.at("name").where(), "set name '{}' must be 1-64 characters of A-Z a-z 0-9 _ - .", escapedName(set.name));
        if (!names.insert(set.name).second) fail(ec.at("name").where(), "set '{}' listed twice", set.name);
        set.package = string(e["package"], ec.at("package"));
        set.licence = string(e["licence"], ec.at("licence"));
        if (e.contains("weight")) {
          set.weight = number(e["weight"], ec.at("weight"));
          if (!(set.weight >= 0.0 && set.weight <= 1e6)) fail(ec.at("weight").where(), "weight must be in [0, 1e6]");
        }
        set.folder = string(e["folder"], ec.at("folder"));
        set.files = texturePhotos(set, ec.at("folder"));
        total += set.weight;
        t.sets.push_back(std::move(set));
      }
    }
    if (!(total > 0.0)) fail(c.where(), "no texture source has a weight > 0 (procedural_weight and the sets' weights)");
  }

  // The set's photos: regular .jpg/.jpeg/.png files under the folder (links and special files are
  // not followed), sorted so every machine draws the same file for the same number.
  static std::vector<std::string> texturePhotos(const TextureSetSpec& set, const Ctx& c) {
    const fs::path folder = fs::path(set.folder).is_absolute() ? fs::path(set.folder) : fs::path(c.file).parent_path() / set.folder;
    std::error_code ec;
    if (!fs::is_directory(fs::symlink_status(folder, ec)))
      fail(c.where(), "{} is not a folder (texture set '{}' comes with Debian's {} package: apt-get install {}, or bash tools/setup.sh, which installs it)",
           folder.string(), set.name, set.package, set.package);
    std::vector<std::string> files;
    for (fs::recursive_directory_iterator it(folder, fs::directory_options::none, ec), end; !ec && it != end; it.increment(ec)) {
      if (!it->is_regular_file(ec) || it->is_symlink(ec)) continue;
      std::string ext = it->path().extension().string();
      for (char& ch : ext) ch = char(std::tolower(static_cast<unsigned char>(ch)));
      if (ext != ".jpg" && ext != ".jpeg" && ext != ".png") continue;
      const io::ImageShape shape = io::readImageShape(it->path());
      if (std::max(shape.width, shape.height) > kMaxTexturePhotoSide) continue;
      files.push_back(it->path().lexically_normal().string());
    }
    if (ec) fail(c.where(), "cannot list {}: {}", folder.string(), ec.message());
    std::sort(files.begin(), files.end());
    if (files.empty())
      fail(c.where(), "{} holds no .jpg or .png photo of at most {} px a side (texture set '{}', package {})", folder.string(), kMaxTexturePhotoSide,
           set.name, set.package);
    return files;
  }

  Scenario& s_;
};

// Hash of the parsed document (nlohmann's object keys are sorted, so key order does not matter).
uint64_t documentHash(const json& j) {
  uint64_t h = 0x70726f6c6974ULL;
  for (unsigned char ch : j.dump()) h = hashCombine(h, ch);
  return h;
}

}  // namespace

Scenario loadScenario(const std::string& path) {
  Scenario s;
  s.source = path;
  const json root = parseFile(path);
  try {
    ScenarioReader(s).read(root);
  } catch (const json::exception& e) {
    fail(path, "{}", e.what());
  }
  s.hash = documentHash(root);
  return s;
}

uint64_t scenarioDocumentHash(const std::string& path) { return documentHash(parseFile(path)); }

}  // namespace prolit
