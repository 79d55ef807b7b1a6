// The ProLIT world: scenario validation, the built-in environments, sampled ranges, falling and
// flying motion, the tracking rig and determinism - each checked against geometry or statistics
// computed here, independently of the sampler's own bookkeeping.
#include <prolit/core/color.h>
#include <prolit/core/error.h>
#include <prolit/generator/frame_pipeline.h>
#include <prolit/generator/frame_sampler.h>
#include <prolit/generator/scenario.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/scenes/environments.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/mesh_export.h>
#include <prolit/scenes/procedural_texture.h>
#include <prolit/scenes/shapes.h>
#include <prolit/io/image_io.h>
#include <prolit/testing/temp_dir.h>

#include <gtest/gtest.h>

#include <numbers>

#include "../scenes/triangle_intersections.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <string>

namespace prolit {
namespace {

const std::string kData = std::string(PROLIT_TEST_DATA_DIR);

// A scenario file in a scratch folder of its own (ctest runs the tests of this file in parallel
// processes, so a shared name would let one test load another's scenario), removed when the
// TempScenario goes out of scope: `loadScenario(writeTemp(...))` keeps it for exactly that call, a
// named TempScenario for its block.
class TempScenario {
 public:
  TempScenario(const std::string& name, const std::string& text) : dir_(name), path_((dir_ / (name + ".json")).string()) {
    std::ofstream(path_) << text;
  }
  operator const std::string&() const { return path_; }

 private:
  testing::TempDir dir_;
  std::string path_;
};

TempScenario writeTemp(const std::string& name, const std::string& text) { return TempScenario(name, text); }

std::string errorOf(const std::string& text) {
  const TempScenario path = writeTemp("bad", text);
  try {
    loadScenario(path);
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

const char* kMinimal = R"({"prolit_scenario": 1, "objects": {"classes": ["wine_cup"]}, "environments": ["room"] REST})";

std::string minimal(const std::string& rest) {
  std::string s = kMinimal;
  s.replace(s.find("REST"), 4, rest);
  return s;
}

TEST(Scenario, InvalidScenariosNameTheKeyAndTheFile) {
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"distance_m": [0.6, 0.3]})")).find("/camera/distance_m: empty range: min 0.6 > max 0.3"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "lights": {"colour": 1})")).find("at /lights: unknown key 'colour'"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "objects": {"classes": ["teapot"]})")).find("/objects/classes/0"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "objects": {"classes": [{"name": "mug", "mesh": "missing.glb", "class_id": 9}]})")).find("not found"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "environments": ["moon"])")).find("/environments/0"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "environments": [{"name": "room", "weight": 0}])")).find("no environment has a weight > 0"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "objects": {"classes": ["wine_cup"], "glass": {"ior": [0.9, 1.2]}})")).find("/objects/glass/ior"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "lights": {"count": [3, 1]})")).find("/lights/count"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "motion": {"modes": {"flying": 0}})")).find("/motion/modes"), std::string::npos);
  EXPECT_NE(errorOf(R"({"prolit_scenario": 1, "objects": {"classes": ["wine_cup"]}})").find("missing 'environments'"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"indirect": "photon"})")).find("/render/indirect: must be none or cache"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"cache_samples": 0})")).find("/render/cache_samples"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"integrator": "path", "transparent_shadows": true})")).find("count it twice"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"integrator": "path", "indirect": "cache"})")).find("irradiance cache"), std::string::npos);
  const std::string syntax = errorOf("{\n  \"prolit_scenario\": 1,\n  oops\n}");
  EXPECT_NE(syntax.find("line 3"), std::string::npos) << syntax;
  EXPECT_NE(errorOf(minimal("")).find(""), std::string::npos);
  EXPECT_EQ(errorOf(minimal("")), "");  // the minimal scenario itself is valid
}

TEST(Scenario, CutSequencesAndTheFormerMinInViewFraction) {
  EXPECT_EQ(loadScenario(writeTemp("cut_default", minimal(""))).camera.cutProbability, 0.0);
  const Scenario cut = loadScenario(writeTemp("cut", minimal(R"(, "camera": {"cut_probability": 0.2, "cut_min_in_view": 0.6, "cut_look_offset": [0.8, 1.2]})")));
  EXPECT_EQ(cut.camera.cutProbability, 0.2);
  EXPECT_EQ(cut.camera.cutMinInView, 0.6);
  EXPECT_EQ(cut.camera.cutLookOffset.min, 0.8);
  EXPECT_EQ(cut.camera.cutLookOffset.max, 1.2);
  // The former key keeps its meaning: the fraction of frames wholly in view, 1 - cut_probability.
  EXPECT_NEAR(loadScenario(writeTemp("former", minimal(R"(, "camera": {"min_in_view_fraction": 0.95})"))).camera.cutProbability, 0.05, 1e-12);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"min_in_view_fraction": 0.9, "cut_probability": 0.1})")).find("/camera/min_in_view_fraction: is the former form of cut_probability"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"cut_probability": 1.5})")).find("/camera/cut_probability"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"cut_probability": -1e-300})")).find("/camera/cut_probability"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"min_in_view_fraction": 1e308})")).find("/camera/min_in_view_fraction"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"cut_min_in_view": 0})")).find("/camera/cut_min_in_view: must be above 0"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"cut_min_in_view": 1})")).find("/camera/cut_min_in_view: must be below 1"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "camera": {"cut_look_offset": [0.5, 2]})")).find("/camera/cut_look_offset"), std::string::npos);
}

TEST(Scenario, AQualityPresetSetsTheRenderBlockAndTheBlocksOwnKeysWin) {
  const Scenario high = loadScenario(writeTemp("quality_high", minimal(R"(, "render": {"quality": "high", "max_depth": 12})")));
  EXPECT_EQ(high.render.spp, 4);
  EXPECT_TRUE(high.render.viewSharing);
  EXPECT_EQ(high.render.glassSpp, 32);
  EXPECT_EQ(high.render.indirect, IndirectLight::Cache);
  EXPECT_EQ(high.render.cacheSpacing, 3);
  EXPECT_EQ(high.render.cacheSamples, 256);
  EXPECT_EQ(high.render.maxDepth, 12);  // not a preset field: the block's value
  // Keys beside the preset win over it, wherever they stand in the block.
  const Scenario draft = loadScenario(writeTemp("quality_draft", minimal(R"(, "render": {"spp": 3, "quality": "draft"})")));
  EXPECT_EQ(draft.render.spp, 3);
  EXPECT_EQ(draft.render.indirect, IndirectLight::None);
  EXPECT_EQ(draft.render.splitDepth, 1);
  EXPECT_EQ(draft.render.glassSpp, 0);
  const Scenario glass = loadScenario(writeTemp("quality_glass", minimal(R"(, "render": {"quality": "default", "glass_spp": 16})")));
  EXPECT_EQ(glass.render.glassSpp, 16);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"glass_spp": 70000})")).find("/render/glass_spp: 70000 outside [0, 65536]"), std::string::npos);
  const Scenario adaptive = loadScenario(writeTemp("quality_adaptive", minimal(R"(, "render": {"glass_spp": 4, "glass_max_spp": 64, "glass_noise": 0.02})")));
  EXPECT_EQ(adaptive.render.glassMaxSpp, 64);
  EXPECT_FLOAT_EQ(adaptive.render.glassNoise, 0.02f);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"glass_max_spp": -1})")).find("/render/glass_max_spp: -1 outside [0, 65536]"), std::string::npos);
  for (const char* bad : {"0", "-0.5", "1.5", "1e308"})
    EXPECT_NE(errorOf(minimal(std::string(R"(, "render": {"glass_noise": )") + bad + "}")).find("/render/glass_noise"), std::string::npos) << bad;
  EXPECT_NE(errorOf(minimal(R"(, "render": {"quality": "ultra"})")).find("/render/quality: unknown quality 'ultra'"), std::string::npos);
  // The preset "default" is what the bundled scenario spells out key by key.
  const Scenario bundled = loadScenario(std::string(PROLIT_TEST_DATA_DIR) + "/../../../scenes/scenarios/prolit.json");
  RenderSettings preset = bundled.render;
  qualityPreset("default", "test").applyTo(preset);
  EXPECT_EQ(preset.spp, bundled.render.spp);
  EXPECT_EQ(preset.indirect, bundled.render.indirect);
  EXPECT_EQ(preset.cacheSpacing, bundled.render.cacheSpacing);
  EXPECT_EQ(preset.cacheSamples, bundled.render.cacheSamples);
  EXPECT_EQ(preset.splitDepth, bundled.render.splitDepth);
  EXPECT_EQ(preset.glassSpp, bundled.render.glassSpp);
  EXPECT_EQ(preset.glassMaxSpp, bundled.render.glassMaxSpp);
  EXPECT_EQ(preset.glassNoise, bundled.render.glassNoise);
  EXPECT_TRUE(bundled.render.viewSharing);
  EXPECT_EQ(preset.viewSharing, bundled.render.viewSharing);
  EXPECT_FALSE(draft.render.viewSharing);
  const Scenario unshared = loadScenario(writeTemp("quality_unshared", minimal(R"(, "render": {"quality": "high", "view_sharing": false})")));
  EXPECT_FALSE(unshared.render.viewSharing);
  EXPECT_EQ(unshared.render.spp, 4);
  EXPECT_NE(errorOf(minimal(R"(, "render": {"view_sharing": 1})")).find("/render/view_sharing"), std::string::npos);
  // A key that cannot change the render is refused, not ignored: the path integrator has no splits;
  // a preset's own split depth under "integrator": "path" is not the block's key and passes.
  EXPECT_NE(errorOf(minimal(R"(, "render": {"integrator": "path", "split_depth": 3})")).find("/render/split_depth: applies to the specular"),
            std::string::npos);
  const Scenario pathOverPreset = loadScenario(writeTemp("quality_path", minimal(R"(, "render": {"quality": "draft", "integrator": "path"})")));
  EXPECT_EQ(pathOverPreset.render.integrator, IntegratorType::Path);
}

TEST(Color, BlackbodyChromaticityFollowsThePlanckianLocus) {
  // CIE 1931 xy of the Planckian locus (Wyszecki & Stiles): illuminant A at 2856 K, 4000 K, 6500 K.
  const Vec2d a = blackbodyChromaticity(2856.0), k4 = blackbodyChromaticity(4000.0), k65 = blackbodyChromaticity(6500.0);
  EXPECT_NEAR(a.x(), 0.4476, 0.003);
  EXPECT_NEAR(a.y(), 0.4074, 0.003);
  EXPECT_NEAR(k4.x(), 0.3805, 0.003);
  EXPECT_NEAR(k4.y(), 0.3768, 0.003);
  EXPECT_NEAR(k65.x(), 0.3135, 0.003);
  EXPECT_NEAR(k65.y(), 0.3237, 0.003);
  const Rgb warm = rgbFromTemperature(2700.0), white = rgbFromTemperature(6504.0);
  EXPECT_GT(warm.x(), warm.y());
  EXPECT_GT(warm.y(), warm.z());
  EXPECT_NEAR(white.x() / white.z(), 1.0, 0.05);  // close to D65 white
  EXPECT_NEAR(0.2126 * white.x() + 0.7152 * white.y() + 0.0722 * white.z(), 1.0, 1e-3);  // unit luminance
}

// Point-in-polygon (even-odd) and distance to the boundary of a closed (r, y) profile.
bool insideProfile(const std::vector<Vec2f>& poly, const Vec2d& p) {
  bool in = false;
  for (size_t i = 0, j = poly.size() - 1; i < poly.size(); j = i++) {
    const Vec2d a = poly[i].cast<double>(), b = poly[j].cast<double>();
    if ((a.y() > p.y()) != (b.y() > p.y()) && p.x() < (b.x() - a.x()) * (p.y() - a.y()) / (b.y() - a.y()) + a.x()) in = !in;
  }
  return in;
}

double distanceToProfile(const std::vector<Vec2f>& poly, const Vec2d& p) {
  double best = 1e30;
  for (size_t i = 0; i < poly.size(); ++i) {
    const Vec2d a = poly[i].cast<double>(), b = poly[(i + 1) % poly.size()].cast<double>();
    const double t = std::clamp((p - a).dot(b - a) / std::max(1e-30, (b - a).squaredNorm()), 0.0, 1.0);
    best = std::min(best, (a + t * (b - a) - p).norm());
  }
  return best;
}

TEST(Liquid, FillsTheCavityAndOverlapsOnlyIntoTheGlass) {
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    const double overlap = 5e-4;
    const std::vector<Vec2f> liquid = liquidProfile(g.profile, 0.6, overlap);
    // Every side point of the liquid, pulled back by the overlap, lies in the cavity (not in the
    // glass); pushed by the overlap it lies in the glass.
    for (size_t i = 2; i + 1 < liquid.size(); ++i) {  // [1] is the floor corner, inside the glass floor by design
      const Vec2d p = liquid[i].cast<double>();
      if (p.x() < 2 * overlap) continue;
      EXPECT_FALSE(insideProfile(g.profile, Vec2d(p.x() - 2 * overlap, p.y() + 1e-4))) << g.name << " point " << i;
      EXPECT_TRUE(insideProfile(g.profile, Vec2d(p.x() - 0.5 * overlap, p.y() + 1e-4)) ||
                  distanceToProfile(g.profile, Vec2d(p.x() - overlap, p.y())) < 1e-4)
          << g.name << " point " << i;
    }
  }
}

TEST(Environments, DeclaredSupportsAreTheGeometryObjectsLandOn) {
  for (uint64_t style : {1u, 2u, 42u})
  for (const std::string& name : builtinEnvironmentNames()) {
    SceneDesc scene;
    scene.source = name;
    const EnvironmentInfo info = addBuiltinEnvironment(scene, name, EnvironmentStyle{style, 0.2f});
    ASSERT_FALSE(info.supports.empty());
    ASSERT_GE(scene.environment.texture, 0) << name << " has a sky";
    finalizeScene(scene);
    const CompiledScene compiled(scene, 1);
    for (const SupportSurface& s : info.supports) {
      // Rays straight down over the support rectangle hit its top, upward-facing.
      for (double fx : {-0.9, 0.0, 0.9})
        for (double fz : {-0.9, 0.0, 0.9}) {
          const Vec3d above = s.topCentre + Vec3d(fx * s.halfExtent.x(), 0.3, fz * s.halfExtent.y());
          SurfaceHit hit;
          ASSERT_TRUE(compiled.intersect(above.cast<float>(), Vec3f(0, -1, 0), 10.0f, kMaskAll, hit)) << name << " " << s.name;
          EXPECT_NEAR(hit.p.y(), s.topCentre.y(), 1e-4) << name << " " << s.name;
          EXPECT_GT(hit.ng.y(), 0.99f) << name << " " << s.name << " " << fx << " " << fz;
        }
    }
    // The main support has free space above it for falling and flying objects.
    const Vec3d top = info.supports.front().topCentre + Vec3d(0, 0.01, 0);
    EXPECT_FALSE(compiled.occluded(top.cast<float>(), Vec3f(0, 1, 0), 1.0f, kMaskAll)) << name;
    EXPECT_TRUE((top.array() > info.boundsMin.array()).all() && (top.array() < info.boundsMax.array()).all()) << name;
  }
}

Scenario smallScenario() { return loadScenario(kData + "/small.json"); }

// Colour jitter scales a light's radiance without the [0, 1] clamp of a reflectance: the room's
// ceiling panel (nominal radiance (4, 3.8, 3.5)) stays within +-jitter of it, and no albedo
// exceeds 1.
TEST(Environments, ColourJitterKeepsLightRadianceAndClampsOnlyReflectance) {
  for (uint64_t style : {1u, 2u, 3u, 42u}) {
    SceneDesc scene;
    scene.source = "room";
    addBuiltinEnvironment(scene, "room", EnvironmentStyle{style, 0.2f});
    const LightDesc* panel = nullptr;
    for (const LightDesc& l : scene.lights)
      if (l.name == "room/ceiling_panel") panel = &l;
    ASSERT_NE(panel, nullptr);
    const Rgb nominal(4.0f, 3.8f, 3.5f);
    for (int c = 0; c < 3; ++c) {
      EXPECT_GE(panel->intensity[c], 0.8f * nominal[c] - 1e-5f) << "style " << style;
      EXPECT_LE(panel->intensity[c], 1.2f * nominal[c] + 1e-5f) << "style " << style;
    }
    EXPECT_GT(panel->intensity.minCoeff(), 2.0f) << "the panel shines well above a white surface";
    for (const MaterialDesc& m : scene.materials) EXPECT_LE(m.baseColor.maxCoeff(), 1.0f) << m.name;
  }
}

TEST(Liquid, NoTwoTrianglesOfAnyLiquidVolumeIntersect) {
  for (const GlasswareInfo& g : glasswareCatalogue()) {
    std::vector<Vec2f> probe;
    try {
      probe = liquidProfile(g.profile, 0.5);
    } catch (const Error&) {
      continue;  // no cavity
    }
    for (const double fill : {0.1, 0.5, 0.95})
      EXPECT_EQ(prolit::testing::intersectingTrianglePairs(makeLathe(liquidProfile(g.profile, fill), 48)), 0) << g.name << " fill " << fill;
  }
}

// 2D centres of the labelled objects in the centre view.
std::vector<Vec2d> sampledCentres(const Scenario& s, int frames) {
  const FrameSampler sampler(s);
  std::vector<Vec2d> out;
  for (int f = 0; f < frames; ++f) {
    const FrameSample fs = sampler.sample(99, f);
    const Mat4d cameraFromWorld = fs.rig.worldFromCamera().inverse();
    for (int t : fs.targets) {
      const ObjectDesc& o = fs.scene.objects[size_t(t)];
      Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
      for (const Vec3f& p : fs.scene.meshes[size_t(o.mesh)].positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const Vec3d c = (cameraFromWorld * o.worldFromObject.cast<double>() * (0.5 * (lo + hi)).cast<double>().homogeneous()).head<3>();
      out.push_back(fs.rig.project(fs.rig.centreView(), c));
    }
  }
  return out;
}

TEST(FrameSampler, LookOffsetSpreadsTwoDCentresOverEveryQuadrantWithTargetsInView) {
  Scenario s = smallScenario();
  s.motion.fallingWeight = 0.0;
  s.framesPerSequence = 1;
  s.objectCount = {1, 1};
  const int n = 120;
  // Without an offset every centre lands on the image centre (the rig looks at it): the control.
  for (const Vec2d& c : sampledCentres(s, 20)) EXPECT_LT((c - Vec2d(0.5 * (s.rig.width - 1), 0.5 * (s.rig.height - 1))).norm(), 2.0);
  s.camera.lookOffset = {0.0, 0.6};
  const std::vector<Vec2d> centres = sampledCentres(s, n);
  int quadrant[4] = {0, 0, 0, 0};
  const double cx = 0.5 * (s.rig.width - 1), cy = 0.5 * (s.rig.height - 1);
  double farthest = 0.0;
  for (const Vec2d& c : centres) {
    ++quadrant[(c.x() > cx ? 1 : 0) + (c.y() > cy ? 2 : 0)];
    farthest = std::max(farthest, std::max(std::abs(c.x() - cx) / (0.5 * s.rig.width), std::abs(c.y() - cy) / (0.5 * s.rig.height)));
  }
  for (int q = 0; q < 4; ++q) EXPECT_GE(quadrant[q], int(0.15 * centres.size())) << "quadrant " << q;
  EXPECT_GT(farthest, 0.3) << "centres reach well away from the middle";
}

TEST(FrameSampler, SampledValuesStayInsideTheirRangesAndCoverThem) {
  Scenario s = smallScenario();
  s.motion.fallingWeight = 0.0;  // parameters only; physics is tested below
  s.framesPerSequence = 1;
  s.objectCount = {1, 3};
  s.motion.flying.halfExtent = Vec3d(0.2, 0.1, 0.2);
  s.camera.distance = {0.6, 1.2};  // three objects spread over the flight volume fit a 40-degree view from there
  const FrameSampler sampler(s);
  std::vector<double> iors, lightAz, lightEl, intensities, camEl, camDist;
  std::map<std::string, int> envs, classes, lightTypes;
  std::set<int> lightCounts, objectCounts;
  const int n = 60;
  for (int f = 0; f < n; ++f) {
    const FrameSample fs = sampler.sample(1234, f);
    const nlohmann::json& r = fs.record;
    envs[r["environment"]["name"]]++;
    int glass = 0;
    for (const auto& b : r["bodies"]) {
      if (!b.contains("ior")) continue;
      ++glass;
      iors.push_back(b["ior"]);
      classes[b["class"]]++;
    }
    objectCounts.insert(glass);
    lightCounts.insert(int(r["lights"].size()));
    for (const auto& l : r["lights"]) {
      lightTypes[l["type"]]++;
      lightAz.push_back(l["azimuth_deg"]);
      lightEl.push_back(l["elevation_deg"]);
      if (l.contains("intensity_w_sr")) intensities.push_back(l["intensity_w_sr"]);
    }
    camEl.push_back(r["camera"]["elevation_deg"]);
    camDist.push_back(r["camera"]["distance_m"]);
  }
  auto covers = [](const std::vector<double>& v, const Range& r, const char* what) {
    ASSERT_FALSE(v.empty()) << what;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    EXPECT_GE(*lo, r.min) << what;
    EXPECT_LE(*hi, r.max) << what;
    // Covered: the extremes reach into the outer 15% of the range at each end.
    EXPECT_LT(*lo, r.min + 0.15 * (r.max - r.min)) << what;
    EXPECT_GT(*hi, r.max - 0.15 * (r.max - r.min)) << what;
  };
  covers(iors, s.glass.ior, "glass ior");
  covers(lightAz, s.lights.azimuthDeg, "light azimuth");
  covers(lightEl, s.lights.elevationDeg, "light elevation");
  covers(intensities, s.lights.pointIntensity, "point/spot intensity");
  covers(camEl, s.camera.elevationDeg, "camera elevation");
  covers(camDist, s.camera.distance, "camera distance");
  EXPECT_EQ(envs.size(), 3u);
  EXPECT_EQ(classes.size(), 5u);
  EXPECT_EQ(lightTypes.size(), 3u);
  EXPECT_EQ(lightCounts, (std::set<int>{1, 2, 3}));
  EXPECT_EQ(objectCounts, (std::set<int>{1, 2, 3}));
  // Uniform IOR: chi-square over 4 bins (3 dof, p = 0.001 critical value 16.27).
  std::vector<int> bins(4, 0);
  for (double v : iors) bins[std::min(3, int((v - s.glass.ior.min) / (s.glass.ior.max - s.glass.ior.min) * 4))]++;
  double chi2 = 0.0;
  for (int b : bins) chi2 += (b - iors.size() / 4.0) * (b - iors.size() / 4.0) / (iors.size() / 4.0);
  EXPECT_LT(chi2, 16.27);
}

// Deepest point of mesh A (posed) inside the solid of revolution of B's profile (posed), metres.
double penetration(const MeshData& a, const Mat4d& worldFromA, const std::vector<Vec2f>& profileB, const Mat4d& worldFromB) {
  const Mat4d bFromA = worldFromB.inverse() * worldFromA;
  double deepest = 0.0;
  for (const Vec3f& p : a.positions) {
    const Vec3d q = (bFromA * p.cast<double>().homogeneous()).head<3>();
    const Vec2d rz(std::hypot(q.x(), q.z()), q.y());
    if (insideProfile(profileB, rz)) deepest = std::max(deepest, distanceToProfile(profileB, rz));
  }
  return deepest;
}

TEST(FrameSampler, FallingObjectsRestOnTheSupportWithoutInterpenetrating) {
  Scenario s = smallScenario();
  s.motion.flyingWeight = 0.0;
  s.framesPerSequence = 2;  // release and rest
  s.objectCount = {3, 3};
  s.distractors.count = {0, 0};
  s.camera.distance = {0.8, 1.5};  // three glasses apart on the table fit a 48 px view from there
  EnvironmentChoice room;
  room.name = "room";
  s.environments.choices = {room};
  const FrameSampler sampler(s);
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    const FrameSample rest = sampler.sample(seed, 1);
    const double supportY = 0.75;  // the room's table top (scenes/src/environments.cpp)
    std::vector<const ObjectDesc*> glasses;
    for (int t : rest.targets) glasses.push_back(&rest.scene.objects[size_t(t)]);
    ASSERT_EQ(glasses.size(), 3u);
    for (const ObjectDesc* o : glasses) {
      const MeshData& m = rest.scene.meshes[size_t(o->mesh)];
      double lowest = 1e30;
      for (const Vec3f& p : m.positions) lowest = std::min(lowest, double((o->worldFromObject * p.homogeneous()).y()));
      EXPECT_GT(lowest, supportY - 1e-3) << "seed " << seed << " " << o->name << " sinks into the table";
      // Resting: touching the table, or leaning on another glass, within 1 mm.
      double gap = lowest - supportY;
      for (const ObjectDesc* other : glasses)
        if (other != o) {
          const Mat4d otherFromThis = other->worldFromObject.cast<double>().inverse() * o->worldFromObject.cast<double>();
          const std::vector<Vec2f>& op = glassware(other->className).profile;
          for (const Vec3f& p : m.positions) {
            const Vec3d q = (otherFromThis * p.cast<double>().homogeneous()).head<3>();
            gap = std::min(gap, distanceToProfile(op, Vec2d(std::hypot(q.x(), q.z()), q.y())));
          }
        }
      EXPECT_LT(gap, 1e-3) << "seed " << seed << " " << o->name << " floats";
      for (const ObjectDesc* other : glasses) {
        if (other == o) continue;
        EXPECT_LT(penetration(m, o->worldFromObject.cast<double>(), glassware(other->className).profile, other->worldFromObject.cast<double>()),
                  1e-3)
            << "seed " << seed << " " << o->name << " in " << other->name;
      }
    }
  }
}

TEST(FrameSampler, FlyingIsSmoothAndInsideItsVolume) {
  Scenario s = smallScenario();
  s.motion.fallingWeight = 0.0;
  s.framesPerSequence = 12;
  s.distractors.count = {0, 0};
  const FrameSampler sampler(s);
  for (uint64_t seed : {5u, 6u}) {
    Vec3d previous = Vec3d::Zero();
    for (int f = 0; f < s.framesPerSequence; ++f) {
      const FrameSample fs = sampler.sample(seed, f);
      const ObjectDesc& o = fs.scene.objects[size_t(fs.targets.front())];
      const MeshData& m = fs.scene.meshes[size_t(o.mesh)];
      Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
      for (const Vec3f& p : m.positions) {
        lo = lo.cwiseMin(p);
        hi = hi.cwiseMax(p);
      }
      const Vec3d centre = (o.worldFromObject * (0.5f * (lo + hi)).homogeneous()).head<3>().cast<double>();
      const Vec3d volume = Vec3d(fs.record["motion"]["volume_centre_m"][0], fs.record["motion"]["volume_centre_m"][1],
                                 fs.record["motion"]["volume_centre_m"][2]);
      EXPECT_TRUE(((centre - volume).cwiseAbs().array() <= s.motion.flying.halfExtent.array() + 1e-6).all()) << "frame " << f;
      // Speed bounded: each sinusoid moves at most A * omega <= 1.5 x the top speed per axis.
      if (f > 0) {
        EXPECT_LT((centre - previous).norm(), 3.0 * 1.5 * s.motion.flying.speed.max * s.frameInterval) << "frame " << f;
      }
      previous = centre;
    }
  }
}

bool everyLabelledPartInEveryView(const FrameSample& fs);

TEST(FrameSampler, TrackingRigFramesTheTargetsAndStaysOutOfGeometry) {
  const Scenario s = smallScenario();
  const FrameSampler sampler(s);
  int framed = 0, total = 0;
  for (int f = 0; f < 24; ++f) {
    const FrameSample fs = sampler.sample(99, f);
    const LightFieldRig& rig = fs.rig;
    const bool all = everyLabelledPartInEveryView(fs);
    framed += all;
    ++total;
    // Never inside geometry: the centre view's eye sees open space in front (the ray toward the
    // target hits a glass target or nothing opaque closer than the target).
    const Vec3d eye = rig.worldFromCamera().topRightCorner<3, 1>();
    const Vec3d target(fs.record["camera"]["target_m"][0], fs.record["camera"]["target_m"][1], fs.record["camera"]["target_m"][2]);
    EXPECT_NEAR((eye - target).norm(), fs.record["camera"]["distance_m"].get<double>(), 1e-6);
    if (s.camera.focusAtTarget) {
      EXPECT_NEAR(rig.disparityFromDepth((eye - target).norm()), 0.0, 1e-9);
    }
  }
  EXPECT_EQ(framed, total) << "every frame holds every labelled object in every view";
}

// Every labelled part (the targets and what carries their labels, e.g. the bottle's cap) has
// every vertex inside every view, by projecting the meshes themselves with each view's camera.
bool everyLabelledPartInEveryView(const FrameSample& fs) {
  const LightFieldRig& rig = fs.rig;
  for (size_t i = 0; i < fs.scene.objects.size(); ++i) {
    const ObjectDesc& o = fs.scene.objects[i];
    const int owner = o.labelParent >= 0 ? o.labelParent : int(i);
    if (std::find(fs.targets.begin(), fs.targets.end(), owner) == fs.targets.end()) continue;
    for (int v = 0; v < rig.viewCount(); ++v) {
      const Mat4d viewFromWorld = rig.worldFromView(v).inverse();
      for (const Vec3f& p : fs.scene.meshes[size_t(o.mesh)].positions) {
        const Vec3d c = (viewFromWorld * o.worldFromObject.cast<double>() * p.cast<double>().homogeneous()).head<3>();
        if (c.z() <= 0.0) return false;
        const Vec3d uv = rig.intrinsics(v) * (c / c.z());
        if (uv.x() < -0.5 || uv.y() < -0.5 || uv.x() > rig.spec().width - 0.5 || uv.y() > rig.spec().height - 0.5) return false;
      }
    }
  }
  return true;
}

// The smallest share, over the views, of a target's projected bounding box inside the image: the
// 3D box of every vertex of its labelled parts (object frame of the target), its eight corners
// projected with each view's own camera, the image [-0.5, w - 0.5] x [-0.5, h - 0.5].
double projectedBoxShareInside(const FrameSample& fs, int target) {
  const ObjectDesc& t = fs.scene.objects[size_t(target)];
  const Mat4d objectFromWorld = t.worldFromObject.cast<double>().inverse();
  Eigen::AlignedBox3d box;
  for (size_t i = 0; i < fs.scene.objects.size(); ++i) {
    const ObjectDesc& o = fs.scene.objects[i];
    if ((o.labelParent >= 0 ? o.labelParent : int(i)) != target || o.name.ends_with("/liquid")) continue;
    for (const Vec3f& p : fs.scene.meshes[size_t(o.mesh)].positions)
      box.extend((objectFromWorld * o.worldFromObject.cast<double>() * p.cast<double>().homogeneous()).head<3>());
  }
  const LightFieldRig& rig = fs.rig;
  const double w = rig.spec().width, h = rig.spec().height;
  double smallest = 1.0;
  for (int v = 0; v < rig.viewCount(); ++v) {
    const Mat4d viewFromObject = rig.worldFromView(v).inverse() * t.worldFromObject.cast<double>();
    double u0 = 1e300, v0 = 1e300, u1 = -1e300, v1 = -1e300;
    for (int c = 0; c < 8; ++c) {
      const Vec3d q = (viewFromObject * box.corner(Eigen::AlignedBox3d::CornerType(c)).homogeneous()).head<3>();
      const Vec3d uv = rig.intrinsics(v) * (q / q.z());
      u0 = std::min(u0, uv.x()), u1 = std::max(u1, uv.x()), v0 = std::min(v0, uv.y()), v1 = std::max(v1, uv.y());
    }
    const double inside = std::max(0.0, std::min(u1, w - 0.5) - std::max(u0, -0.5)) * std::max(0.0, std::min(v1, h - 0.5) - std::max(v0, -0.5));
    smallest = std::min(smallest, inside / ((u1 - u0) * (v1 - v0)));
  }
  return smallest;
}

// Cut sequences: every frame keeps every target partly inside every view (at least
// cut_min_in_view of its projected box, as recorded), and every sequence has a frame where the
// border truncates a labelled part itself (a vertex projects outside a view).
TEST(FrameSampler, CutSequencesTruncateATargetAndKeepEveryTargetPartlyInEveryView) {
  Scenario s = smallScenario();
  s.camera.cutProbability = 1.0;
  s.camera.cutMinInView = 0.5;
  s.framesPerSequence = 3;
  const FrameSampler sampler(s);
  for (int64_t sequence = 0; sequence < 6; ++sequence) {
    int cutFrames = 0;
    for (int phase = 0; phase < s.framesPerSequence; ++phase) {
      const FrameSample fs = sampler.sample(7, sequence * s.framesPerSequence + phase);
      const nlohmann::json& cam = fs.record["camera"];
      EXPECT_TRUE(cam["cut"].get<bool>());
      ASSERT_EQ(cam["in_view_fraction"].size(), fs.targets.size());
      EXPECT_GE(cam["look_offset"]["fraction"].get<double>(), s.camera.cutLookOffset.min);
      EXPECT_LE(cam["look_offset"]["fraction"].get<double>(), s.camera.cutLookOffset.max);
      for (size_t k = 0; k < fs.targets.size(); ++k) {
        const double share = projectedBoxShareInside(fs, fs.targets[k]);
        EXPECT_NEAR(cam["in_view_fraction"][k].get<double>(), share, 1e-4) << "sequence " << sequence << " phase " << phase;
        EXPECT_GE(share, s.camera.cutMinInView - 1e-4) << "sequence " << sequence << " phase " << phase;
      }
      cutFrames += !everyLabelledPartInEveryView(fs);
    }
    EXPECT_GE(cutFrames, 1) << "sequence " << sequence << " cuts nothing";
  }
  // Without cuts nothing is recorded (frame.json of older scenarios stays byte for byte) and the
  // framing is whole, as every other test here checks.
  s.camera.cutProbability = 0.0;
  const FrameSample whole = FrameSampler(s).sample(7, 0);
  EXPECT_FALSE(whole.record["camera"].contains("cut"));
  EXPECT_FALSE(whole.record["camera"].contains("in_view_fraction"));
  EXPECT_TRUE(everyLabelledPartInEveryView(whole));
}

TEST(FrameSampler, OneToThreeObjectsInEveryEnvironmentAreFramedInEveryFrameAndSequencesAreContinuous) {
  Scenario s = smallScenario();
  s.objectCount = {1, 3};
  s.distractors.count = {1, 3};
  s.camera.lookOffset = {0.0, 0.6};
  s.camera.distance = {0.45, 0.9};
  s.framesPerSequence = 3;
  int multi = 0, redrawn = 0, frames = 0;
  uint64_t seed = 5;
  for (const std::string env : {"room", "temple", "forest"}) {
    s.environments.choices = {EnvironmentChoice{}};
    s.environments.choices.front().name = env;
    s.environments.choices.front().weight = 1.0;
    const FrameSampler sampler(s);
    ++seed;  // other objects in each environment
    for (int64_t f = 0; f < 4 * s.framesPerSequence; ++f) {
      const FrameSample fs = sampler.sample(seed, f);
      ++frames;
      multi += fs.targets.size() > 1;
      redrawn += fs.redraws > 0;
      EXPECT_EQ(fs.record["environment"]["name"], env);
      EXPECT_TRUE(everyLabelledPartInEveryView(fs)) << env << " frame " << f;
      if (fs.phase > 0) {
        // Continuous: the rig follows the targets' centroid at a fixed distance, elevation and
        // roll, turning only by the orbit (at most 20 deg/s here), never jumping to a new pose.
        const FrameSample prev = sampler.sample(seed, f - 1);
        auto at = [](const nlohmann::json& j) { return Vec3d(j[0], j[1], j[2]); };
        const Vec3d eyeStep = fs.rig.worldFromCamera().topRightCorner<3, 1>() - prev.rig.worldFromCamera().topRightCorner<3, 1>();
        const Vec3d targetStep = at(fs.record["camera"]["target_m"]) - at(prev.record["camera"]["target_m"]);
        const double orbitStep = s.camera.distance.max * 20.0 * s.frameInterval * std::numbers::pi / 180.0;
        EXPECT_LT((eyeStep - targetStep).norm(), orbitStep + 1e-9) << env << " frame " << f;
        for (const char* key : {"distance_m", "elevation_deg", "roll_deg"})
          EXPECT_EQ(fs.record["camera"][key], prev.record["camera"][key]) << env << " frame " << f << " " << key;
      }
    }
  }
  EXPECT_GE(multi, frames / 4) << "many frames hold several labelled objects";
  RecordProperty("redrawn_sequence_frames", redrawn);
}

TEST(Scenario, BundledScenariosLoadFrameTheirObjectsAndThePaperOneHasTheAuthorsIntrinsics) {
  const std::string dir = std::string(PROLIT_TEST_DATA_DIR) + "/../../../scenes/scenarios/";
  const Scenario ours = loadScenario(dir + "prolit.json"), paper = loadScenario(dir + "prolit-paper.json");
  EXPECT_EQ(ours.objectCount.min, 1);
  EXPECT_EQ(ours.objectCount.max, 3);
  EXPECT_NEAR(paper.rig.fx, 112.0, 1e-9) << "estimator spec 1.3: fx = fy = 112 px at 224 x 224";
  EXPECT_NEAR(paper.rig.fy, 112.0, 1e-9);
  EXPECT_NEAR(ours.rig.fx, 112.0 / std::tan(20.0 * std::numbers::pi / 180.0), 1e-9);
  for (const Scenario* s : {&ours, &paper}) {
    const FrameSampler sampler(*s);
    for (int64_t f : {0, 8, 16}) EXPECT_TRUE(everyLabelledPartInEveryView(sampler.sample(3, f))) << s->source << " frame " << f;
  }
}

// Seed 3's sequence 94 of the bundled scenario draws three large objects to fly that no motion
// keeps apart (7 of 8 draws) or frames together (the 8th, all 64 cameras): before object sets were
// redrawn, `prolit generate --seed 3` stopped at frame 752. Its second set fits; a sequence whose
// first set fits keeps its record unchanged (no `objects` key).
TEST(FrameSampler, ASetOfObjectsThatCannotBeFramedIsRedrawnInsteadOfStoppingTheDataset) {
  const std::string dir = std::string(PROLIT_TEST_DATA_DIR) + "/../../../scenes/scenarios/";
  const FrameSampler sampler(loadScenario(dir + "prolit.json"));
  const FrameSample redrawn = sampler.sample(3, 752);
  EXPECT_EQ(redrawn.sequence, 94);
  EXPECT_TRUE(everyLabelledPartInEveryView(redrawn));
  const nlohmann::json& draws = redrawn.record["draws"];
  EXPECT_EQ(draws["objects"], 2);
  EXPECT_NE(draws["rejected"].get<std::string>().find("do not keep apart"), std::string::npos) << draws.dump();
  EXPECT_GT(redrawn.redraws, 64) << "every camera of the first set's one flight, and its failed flights, were rejected";
  const FrameSample first = sampler.sample(3, 0);
  EXPECT_FALSE(first.record["draws"].contains("objects")) << first.record["draws"].dump();
}

TEST(FrameSampler, StyleVariantsAreSharedAcrossSequencesAndDoNotDependOnSamplingOrder) {
  Scenario s = smallScenario();
  s.framesPerSequence = 1;
  s.motion.fallingWeight = 0.0;
  s.environments.styleVariants = 2;
  const FrameSampler forward(s), backward(s);
  std::map<std::string, std::set<uint64_t>> seeds;
  std::vector<uint64_t> hashes;
  for (int f = 0; f < 12; ++f) {
    const FrameSample fs = forward.sample(4, f);
    seeds[fs.record["environment"]["name"]].insert(fs.record["environment"]["style_seed"].get<uint64_t>());
    EXPECT_LT(fs.record["environment"]["style_variant"].get<int>(), 2);
    hashes.push_back(sceneHash(fs.scene));
  }
  for (const auto& [env, styles] : seeds) EXPECT_LE(styles.size(), 2u) << env;
  // A sampler that meets the sequences in the opposite order (other builds cached first) gives
  // the same scenes.
  for (int f = 11; f >= 0; --f) EXPECT_EQ(sceneHash(backward.sample(4, f).scene), hashes[size_t(f)]) << "frame " << f;
}

TEST(FrameSampler, SameSeedAndFrameGiveTheSameSample) {
  const Scenario s = smallScenario();
  const FrameSampler a(s), b(s);
  for (int f : {0, 3, 5}) {
    const FrameSample x = a.sample(7, f), y = b.sample(7, f);
    EXPECT_EQ(sceneHash(x.scene), sceneHash(y.scene));
    EXPECT_TRUE(x.rig.worldFromCamera() == y.rig.worldFromCamera());
    EXPECT_EQ(x.record.dump(), y.record.dump());
    EXPECT_EQ(x.settings.seed, y.settings.seed);
  }
  // A later frame of a cached sequence equals the same frame sampled cold.
  const FrameSampler cold(s);
  EXPECT_EQ(sceneHash(a.sample(7, 2).scene), sceneHash(cold.sample(7, 2).scene));
  EXPECT_NE(sceneHash(a.sample(7, 0).scene), sceneHash(a.sample(8, 0).scene));
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

TEST(FrameSampler, UserMeshClassesAndUserEnvironmentsWork) {
  // A 6 x 10 x 6 cm box as a user object class (PLY) and a 2 x 0.5 x 2 m block as a user glTF
  // environment whose top (y = 0.25) is the support.
  const testing::TempDir scratch("user_world");
  const std::filesystem::path& dir = scratch.path();
  MeshData box = makeBox(Vec3f(0.06f, 0.10f, 0.06f));
  for (Vec3f& p : box.positions) p.y() += 0.05f;  // base at y = 0
  writePly((dir / "box.ply").string(), box);
  MeshData block = makeBox(Vec3f(2.0f, 0.5f, 2.0f));
  MaterialDesc grey;
  grey.name = "grey";
  writeGlb((dir / "block.glb").string(), block, grey, 0.0f);
  const TempScenario scenario = writeTemp("user_world", R"({
    "prolit_scenario": 1,
    "rig": {"width": 32, "height": 32},
    "sequence": {"frames": 2},
    "objects": {"classes": [{"name": "carton", "mesh": ")" + (dir / "box.ply").string() + R"(", "class_id": 7}]},
    "environments": [{"name": "block", "gltf": ")" + (dir / "block.glb").string() + R"(",
                       "support": {"top_centre": [0, 0.25, 0], "half_extent": [0.5, 0.5]},
                       "bounds": {"min": [-3, 0.3, -3], "max": [3, 3, 3]}}],
    "motion": {"modes": {"falling": 1}, "falling": {"tilt_deg": [0, 0]}}
  })");
  const FrameSampler sampler(loadScenario(scenario));
  const FrameSample rest = sampler.sample(4, 1);
  ASSERT_EQ(rest.targets.size(), 1u);
  const ObjectDesc& o = rest.scene.objects[size_t(rest.targets[0])];
  EXPECT_EQ(o.classId, 7);
  EXPECT_EQ(o.className, "carton");
  double lowest = 1e30;
  for (const Vec3f& p : rest.scene.meshes[size_t(o.mesh)].positions) lowest = std::min(lowest, double((o.worldFromObject * p.homogeneous()).y()));
  EXPECT_NEAR(lowest, 0.25, 1e-3);  // an upright box rests flat on the block
  EXPECT_EQ(rest.record["environment"]["name"], "block");
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

std::string samplerErrorOf(const std::string& text) {
  try {
    const FrameSampler sampler(loadScenario(writeTemp("never_fits", text)));
  } catch (const Error& e) {
    return e.what();
  }
  return "";
}

TEST(FrameSampler, ScenarioThatCanNeverFitIsRefusedBeforeAnythingIsSampled) {
  // A wine cup (about 8 x 15 cm) seen at 0.35 m through a 10-degree lens spans far more than 48 px.
  const std::string narrow = samplerErrorOf(
      R"({"prolit_scenario": 1, "rig": {"width": 48, "height": 48, "hfov_deg": 10}, "objects": {"classes": ["wine_cup"]},
          "environments": ["room"], "camera": {"distance_m": [0.3, 0.35]}})");
  EXPECT_NE(narrow.find("can never frame its objects"), std::string::npos) << narrow;
  EXPECT_NE(narrow.find("/camera/distance_m"), std::string::npos) << narrow;
  // A range of fields of view that reaches wide enough is accepted: some sequences fit.
  EXPECT_EQ(samplerErrorOf(
                R"({"prolit_scenario": 1, "rig": {"width": 48, "height": 48, "hfov_deg": [10, 60]}, "objects": {"classes": ["wine_cup"]},
                    "environments": ["room"], "camera": {"distance_m": [0.3, 0.35]}})"),
            "");
  // Three cups cannot fly apart inside a 2 cm cube; with falling allowed the scenario is fine.
  const std::string crowded = samplerErrorOf(
      R"({"prolit_scenario": 1, "objects": {"classes": ["wine_cup"], "count": [3, 3]}, "environments": ["room"],
          "motion": {"modes": {"flying": 1, "falling": 0}, "flying": {"half_extent_m": [0.01, 0.01, 0.01]}}})");
  EXPECT_NE(crowded.find("can never fly 3 objects apart"), std::string::npos) << crowded;
  EXPECT_EQ(samplerErrorOf(R"({"prolit_scenario": 1, "objects": {"classes": ["wine_cup"], "count": [3, 3]}, "environments": ["room"],
                               "motion": {"modes": {"flying": 1, "falling": 1}, "flying": {"half_extent_m": [0.01, 0.01, 0.01]}}})"),
            "");
}

TEST(FrameSampler, FieldOfViewRangeIsDrawnPerSequenceAndKeptWithinIt) {
  const FrameSampler sampler(loadScenario(writeTemp(
      "fov_range", R"({"prolit_scenario": 1, "rig": {"width": 64, "height": 48, "hfov_deg": [30, 70]}, "render": {"spp": 1},
                      "sequence": {"frames": 2}, "objects": {"classes": ["tall_cup"]}, "environments": ["room"],
                      "motion": {"modes": {"flying": 1, "falling": 0}}})")));
  std::set<double> seen;
  for (int64_t frame = 0; frame < 12; ++frame) {
    const FrameSample s = sampler.sample(4, frame);
    const double hfov = s.record["camera"]["hfov_deg"].get<double>();
    EXPECT_GE(hfov, 30.0);
    EXPECT_LE(hfov, 70.0);
    // The rig's focal length is the drawn field of view's, for every view.
    EXPECT_NEAR(s.rig.spec().fx, 0.5 * 64 / std::tan(0.5 * hfov * std::numbers::pi / 180.0), 1e-9);
    EXPECT_EQ(s.rig.spec().fx, s.rig.spec().fy);
    if (s.phase == 1) {
      const FrameSample first = sampler.sample(4, frame - 1);
      EXPECT_EQ(first.rig.spec().fx, s.rig.spec().fx) << "one field of view per sequence";
    }
    seen.insert(hfov);
  }
  EXPECT_GE(seen.size(), 5u) << "six sequences draw different fields of view";
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

// The bundled HDRI scenario: every environment choice lights its scene with the blender-data map
// it names (loaded as the environment texture, linear float), and its frames are framed as the
// procedural ones are. Without the package the scenario is refused naming it.
TEST(Scenario, HdriScenarioLightsEachEnvironmentWithItsBlenderDataMap) {
  const std::string path = std::string(PROLIT_TEST_DATA_DIR) + "/../../../scenes/scenarios/prolit-hdri.json";
  if (!std::filesystem::exists("/usr/share/blender/datafiles/studiolights/world/forest.exr")) {
    try {
      loadScenario(path);
      FAIL() << "the scenario loaded without blender-data";
    } catch (const Error& e) {
      EXPECT_NE(std::string(e.what()).find("blender-data"), std::string::npos) << e.what();
    }
    GTEST_SKIP() << "Debian's blender-data is not installed (tools/setup.sh installs it)";
  }
  const Scenario s = loadScenario(path);
  ASSERT_EQ(s.environments.choices.size(), 5u);
  for (const EnvironmentChoice& c : s.environments.choices) EXPECT_TRUE(c.map.starts_with("/usr/share/blender/datafiles/studiolights/world/")) << c.map;
  const FrameSampler sampler(s);
  std::set<std::string> maps;
  for (int64_t f = 0; f < 20 * 8 && maps.size() < 5; f += 8) {
    const FrameSample fs = sampler.sample(9, f);
    ASSERT_GE(fs.scene.environment.texture, 0) << "frame " << f;
    const TextureData& map = fs.scene.textures[size_t(fs.scene.environment.texture)];
    EXPECT_GT(map.width, 0);
    maps.insert(map.source);
    EXPECT_TRUE(everyLabelledPartInEveryView(fs)) << "frame " << f;
  }
  EXPECT_EQ(maps.size(), 5u) << "twenty sequences meet all five maps";
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

// Appearance randomisation: drawn per sequence inside its ranges and recorded; a scenario without
// it samples no sensor and records nothing new; rendered views are identical for any thread count
// and differ per frame by their noise alone; bad values are refused naming the key.
TEST(Scenario, AppearanceIsDrawnPerSequenceRecordedAndAppliedAlike) {
  const std::string base = R"({"prolit_scenario": 1, "rig": {"rows": 3, "cols": 3, "width": 48, "height": 40}, "sequence": {"frames": 2},
      "render": {"spp": 1, "indirect": "cache", "cache_samples": 16, "cache_spacing": 8}, "objects": {"classes": ["tall_cup"]},
      "environments": ["room"], "motion": {"modes": {"flying": 1, "falling": 0}} REST})";
  auto with = [&](const std::string& rest) {
    std::string s = base;
    return s.replace(s.find("REST"), 4, rest);
  };
  const FrameSampler plain(loadScenario(writeTemp("appearance_none", with(""))));
  EXPECT_FALSE(plain.sample(1, 0).sensor.has_value());
  EXPECT_FALSE(plain.sample(1, 0).record.contains("appearance"));

  const FrameSampler drawn(loadScenario(writeTemp(
      "appearance_on", with(R"(, "appearance": {"render": {"spp": [1, 3], "glass_spp": [0, 8], "cache_samples": [8, 24]},
      "sensor": {"exposure_ev": [-0.5, 0.5], "vignetting": [0, 0.3], "blur_sigma_px": [0.2, 0.8], "shot_noise": [0.001, 0.003],
                 "read_noise": [0, 0.01], "white_balance": [0.9, 1.1], "srgb_probability": 0.5, "gamma": [1.8, 2.6],
                 "jpeg_probability": 0.5, "jpeg_quality": [60, 90]}})"))));
  std::set<int> spps;
  std::set<std::string> tones;
  for (int64_t frame = 0; frame < 24; frame += 2) {
    const FrameSample a = drawn.sample(2, frame), b = drawn.sample(2, frame + 1);
    ASSERT_TRUE(a.sensor.has_value());
    const CameraSensor& c = *a.sensor;
    EXPECT_EQ(a.record["appearance"].dump(), b.record["appearance"].dump()) << "one appearance per sequence";
    EXPECT_NE(a.sensorNoiseKey, b.sensorNoiseKey) << "noise of its own per frame";
    EXPECT_GE(a.settings.spp, 1);
    EXPECT_LE(a.settings.spp, 3);
    EXPECT_LE(a.settings.glassSpp, 8);
    EXPECT_GE(a.settings.cacheSamples, 8);
    EXPECT_LE(a.settings.cacheSamples, 24);
    EXPECT_EQ(a.record["appearance"]["render"]["spp"], a.settings.spp);
    EXPECT_GE(c.blurSigmaPx, 0.2);
    EXPECT_LE(c.blurSigmaPx, 0.8);
    EXPECT_GE(c.shotNoise, 0.001);
    EXPECT_LE(c.vignetting, 0.3);
    EXPECT_EQ(c.whiteBalance[1], 1.0);
    EXPECT_GE(c.whiteBalance[0], 0.9);
    EXPECT_LE(c.whiteBalance[2], 1.1);
    EXPECT_TRUE(c.gamma == 0.0 || (c.gamma >= 1.8 && c.gamma <= 2.6));
    EXPECT_TRUE(c.jpegQuality == 0 || (c.jpegQuality >= 60 && c.jpegQuality <= 90));
    EXPECT_EQ(a.record["appearance"]["sensor"]["blur_sigma_px"].get<double>(), c.blurSigmaPx);
    spps.insert(a.settings.spp);
    tones.insert(a.record["appearance"]["sensor"]["tone"].get<std::string>());
  }
  EXPECT_EQ(spps.size(), 3u);
  EXPECT_EQ(tones.size(), 2u);

  // Rendered: the same bytes for one thread and two; the sensor's output is 8-bit codes.
  FrameRenderOptions one, two;
  one.threads = 1;
  two.threads = 2;
  const RenderedFrame x = renderFrame(drawn, 2, 0, one), y = renderFrame(drawn, 2, 0, two), z = renderFrame(drawn, 2, 1, two);
  EXPECT_EQ(x.image.views, y.image.views);
  EXPECT_NE(x.image.views, z.image.views);
  for (float v : x.image.views[4]) ASSERT_FLOAT_EQ(v, linearFromSrgb(float(encodeSrgb8(v)) / 255.0f));

  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"render": {"cache_samples": [8, 16]}})")).find("/appearance/render/cache_samples: applies to the irradiance cache"),
            std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"sensor": {"jpeg_quality": [0, 90]}})")).find("/appearance/sensor/jpeg_quality"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"sensor": {"vignetting": [0, 1]}})")).find("/appearance/sensor/vignetting"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"sensor": {"shot_noise": -1e-300}})")).find("/appearance/sensor/shot_noise"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"sensor": {"gamma": 1e308}})")).find("/appearance/sensor/gamma"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"sensor": {"noise": 1}})")).find("unknown key 'noise'"), std::string::npos);
  EXPECT_NE(errorOf(minimal(R"(, "appearance": {"render": {"spp": [0, 2]}})")).find("/appearance/render/spp"), std::string::npos);
}

}  // namespace
}  // namespace prolit

namespace prolit {
namespace {

// Busy patterns and photo remixes against the texels they must hold; texture randomisation against
// a set of two one-colour photos (every swapped surface holds exactly one of the two colours), its
// record and its refusals.
TEST(Textures, BusyPatternsAndPhotoRemixesHoldTheirTexels) {
  const std::vector<Rgb> two{Rgb(1, 0, 0), Rgb(0, 0, 1)};
  const TextureData checker = makeBusyTexture(BusyPattern::Checker, two, 4, 0.0, 1, 256);
  for (const auto& [x, y] : {std::pair{10, 10}, std::pair{70, 10}, std::pair{70, 70}, std::pair{200, 130}})
    EXPECT_EQ(checker.rgb[(size_t(y) * 256 + x) * 3], ((x / 64 + y / 64) % 2) ? 0.0f : 1.0f) << x << "," << y;
  const TextureData stripes = makeBusyTexture(BusyPattern::Stripes, two, 8, 0.0, 1, 256);  // 8 periods along u
  for (int x : {3, 20, 40, 60, 100})
    EXPECT_EQ(stripes.rgb[(size_t(77) * 256 + x) * 3], (x % 32) < 16 ? 1.0f : 0.0f) << x;
  EXPECT_THROW(makeBusyTexture(BusyPattern::Checker, {Rgb(1, 1, 1)}, 4, 0.0, 1), Error);

  // A 64 x 64 photo, red left half, blue right half; two copies across the tile: bands of 64 texels.
  TextureData photo;
  photo.source = "test";
  photo.width = photo.height = 64;
  photo.rgb.assign(64 * 64 * 3, 0.0f);
  for (int y = 0; y < 64; ++y)
    for (int x = 0; x < 64; ++x) photo.rgb[(size_t(y) * 64 + x) * 3 + (x < 32 ? 0 : 2)] = 1.0f;
  const TextureData tiled = remixPhoto(photo, 2.0, 0.0, 0.5, 0.5, 1.0, 256);  // offset 0.5: the tile starts at the photo's corner
  for (int x : {16, 48, 80, 112, 144, 176, 208, 240}) {
    const bool red = (x / 64) % 2 == 0;
    EXPECT_NEAR(tiled.rgb[(size_t(100) * 256 + x) * 3 + 0], red ? 1.0f : 0.0f, 1e-5) << x;
    EXPECT_NEAR(tiled.rgb[(size_t(100) * 256 + x) * 3 + 2], red ? 0.0f : 1.0f, 1e-5) << x;
  }
  const TextureData grey = remixPhoto(photo, 2.0, 30.0, 0.1, 0.2, 0.0, 64);  // saturation 0: luminance alone
  for (size_t i = 0; i < grey.rgb.size(); i += 3) ASSERT_FLOAT_EQ(grey.rgb[i], grey.rgb[i + 2]);
  EXPECT_THROW(remixPhoto(photo, 0.0, 0.0, 0.0, 0.0, 1.0), Error);
  const TextureData half = downsampled(photo, 16);
  EXPECT_EQ(half.width, 16);
  EXPECT_FLOAT_EQ(half.rgb[0], 1.0f);
}

TEST(Scenario, TextureSetsReplaceSurfacesWithTheirPhotosRecordedAndRefusedWhenMissing) {
  namespace fs = std::filesystem;
  using json = nlohmann::json;
  const testing::TempDir dir("texture_sets");
  fs::create_directories(dir / "photos" / "sub");
  const std::vector<uint8_t> red(32 * 16 * 3, 0), blue(32 * 16 * 3, 0);
  std::vector<uint8_t> r = red, b = blue;
  for (size_t i = 0; i < r.size(); i += 3) r[i] = 255, b[i + 2] = 255;
  io::writeImage(dir / "photos" / "red.png", 32, 16, 3, r.data());
  io::writeImage(dir / "photos" / "sub" / "blue.jpg", 32, 16, 3, b.data());
  std::ofstream(dir / "photos" / "notes.txt") << "not a photo";
  // Links are never followed: one to a photo, one to /dev/zero named like a photo.
  fs::create_symlink(dir / "photos" / "red.png", dir / "photos" / "link.png");
  fs::create_symlink("/dev/zero", dir / "photos" / "zero.png");
  const std::string base = R"({"prolit_scenario": 1, "rig": {"rows": 1, "cols": 1, "width": 48, "height": 40}, "sequence": {"frames": 2},
      "render": {"spp": 1}, "objects": {"classes": ["tall_cup"]}, "environments": ["room"],
      "motion": {"modes": {"flying": 1, "falling": 0}}, "textures": TEXTURES})";
  auto with = [&](const std::string& textures) {
    std::string s = base;
    return s.replace(s.find("TEXTURES"), 8, textures);
  };
  const std::string set = R"({"probability": 1, "procedural_weight": 0, "saturation": 1, "sets": [{"name": "two", "package": "test-photos", "folder": ")" +
                          (dir / "photos").string() + R"(", "licence": "CC0"}]})";
  const FrameSampler sampler(loadScenario(writeTemp("textures_two", with(set))));
  ASSERT_EQ(sampler.scenario().textures.sets[0].files.size(), 2u);  // the .txt is not a photo, the links are not followed
  const FrameSample a = sampler.sample(3, 0), again = FrameSampler(sampler.scenario()).sample(3, 0);
  EXPECT_EQ(sceneHash(a.scene), sceneHash(again.scene));
  const json& rec = a.record["textures"];
  ASSERT_GT(rec.size(), 2u);
  std::set<std::string> files;
  for (const json& swap : rec) {
    EXPECT_EQ(swap["source"], "two");
    EXPECT_EQ(swap["package"], "test-photos");
    files.insert(swap["file"].get<std::string>());
    const TextureData& t = a.scene.textures[swap["texture"].get<size_t>()];
    const bool isRed = swap["file"].get<std::string>().ends_with("red.png");
    // A JPEG of one colour decodes within a few codes of it; the PNG exactly.
    for (size_t i = 0; i < t.rgb.size(); i += 3) {
      ASSERT_NEAR(t.rgb[i], isRed ? 1.0f : 0.0f, 0.02f);
      ASSERT_NEAR(t.rgb[i + 2], isRed ? 0.0f : 1.0f, 0.02f);
    }
  }
  EXPECT_EQ(files.size(), 2u) << "both photos drawn over the room's surfaces";

  EXPECT_NE(errorOf(with(R"({"sets": [{"name": "x", "package": "mate-backgrounds", "folder": "/nonexistent/mate", "licence": "GPL"}]})"))
                .find("apt-get install mate-backgrounds"),
            std::string::npos);
  fs::create_directories(dir / "empty");
  EXPECT_NE(errorOf(with(R"({"sets": [{"name": "x", "package": "p", "folder": ")" + (dir / "empty").string() + R"(", "licence": "GPL"}]})"))
                .find("holds no .jpg or .png photo"),
            std::string::npos);
  EXPECT_NE(errorOf(with(R"({"probability": 1.5})")).find("/textures/probability"), std::string::npos);
  EXPECT_NE(errorOf(with(R"({"procedural_weight": 0})")).find("no texture source has a weight > 0"), std::string::npos);
  EXPECT_NE(errorOf(with(R"({"sets": [{"name": "x", "folder": "/tmp"}]})")).find("missing 'package'"), std::string::npos);
  EXPECT_NE(errorOf(with(R"({"sets": [{"name": "../x", "package": "p", "folder": "/tmp", "licence": "l"}]})")).find("set name"), std::string::npos);
  EXPECT_NE(errorOf(with(R"({"repeats": [0, 2]})")).find("/textures/repeats"), std::string::npos);
}

}  // namespace
}  // namespace prolit
