// FrameSampler: the per-sequence state (environment style, bodies, motion and camera draws,
// liquid, lights), cached, and the per-frame scene assembly. What each aspect draws lives in
// generator/src/sampling/ (sampling.h lists the files).
#include "sampling/sampling.h"

#include <prolit/core/error.h>
#include <prolit/generator/frame_sampler.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/mesh_measure.h>
#include <prolit/scenes/procedural_texture.h>
#include <prolit/scenes/scene_json.h>

#include <fmt/format.h>

#include <chrono>
#include <cmath>
#include <numbers>
#include <map>

namespace prolit {

using namespace sampling;

// A built environment (geometry, textures, supports) and its Embree scene for the rig's placement
// queries; shared by every sequence that draws the same style variant. Immutable once built.
struct FrameSampler::BuiltEnvironment {
  SceneDesc scene;  // finalized, before the sequence's sky intensity and rotation
  EnvironmentInfo info;
  std::unique_ptr<CompiledScene> compiled;
};

struct FrameSampler::Sequence {
  std::shared_ptr<const BuiltEnvironment> built;
  float skyIntensity = 1.0f, skyRotationDeg = 0.0f;  // this sequence's sky (scene.environment)
  const EnvironmentInfo& env() const { return built->info; }
  const CompiledScene& envCompiled() const { return *built->compiled; }
  std::vector<Body> bodies;
  std::vector<std::vector<Mat4d>> poses;  // [phase][body], worldFromObject
  std::vector<LightDesc> lights;
  std::vector<std::pair<int, TextureData>> textureSwaps;  // (environment texture, replacement): texture randomisation
  SequenceCamera camera;  // the one camera path that frames every frame of the sequence
  int objectDraws = 1, motionDraws = 1, cameraDraws = 1;  // draws tried until one fitted (1 = the first)
  int rejectedDraws = 0;  // object, motion and camera draws rejected before one fitted
  json record;
  double seconds = 0.0;
  PhysicsTally physics;  // every drop of the sequence, rejected draws included
};

namespace {

// Refuses, before anything is sampled or rendered, a scenario whose sequences could never be drawn
// whatever the seed (a sample that merely does not fit is redrawn): the smallest labelled object,
// at the farthest camera distance and the narrowest focal length, must fit inside a view with the
// margin; and when objects only fly, the fewest of them must fit pairwise apart (by their bounding
// spheres) inside the flight volume, by the packing bound n (pi/6) d^3 <= prod(2 h + d).
void refuseScenarioThatNeverFits(const Scenario& s) {
  double smallestExtent = 1e30, smallestRadius = 1e30, radiusOfSmallest = 0.0;
  for (const ObjectClassSpec& cls : s.classes) {
    Vec3d size;
    if (cls.meshFile.empty()) {
      const GlasswareInfo& g = glassware(cls.name);
      size = Vec3d(g.width, g.height, g.width);
    } else {
      MeshData m = loadMeshFile(cls.meshFile);
      const Eigen::AlignedBox3f box = pointBounds(m.positions);
      size = (box.max() - box.min()).cast<double>() * cls.scale;
    }
    const double radius = 0.5 * size.norm();
    if (size.minCoeff() < smallestExtent) {
      smallestExtent = size.minCoeff();
      radiusOfSmallest = radius;
    }
    smallestRadius = std::min(smallestRadius, radius);
  }
  if (s.classes.empty()) return;
  const double fMin = 0.5 * s.rig.width / std::tan(radiansFromDegrees(0.5 * s.rigHfovDeg.max));
  const double smallestProjection = fMin * smallestExtent / (s.camera.distance.max + radiusOfSmallest);
  const double room = std::min(s.rig.width, s.rig.height) - 2.0 * s.camera.marginPx;
  if (smallestProjection > room)
    fail(s.source, "can never frame its objects: the smallest spans at least {:.0f} px at the farthest camera distance ({} m) "
         "and the widest field of view ({} deg), more than the {:.0f} px a view leaves inside the margin; widen /camera/distance_m "
         "or /rig/hfov_deg, or lower /camera/margin_px", smallestProjection, s.camera.distance.max, s.rigHfovDeg.max, room);
  if (s.motion.fallingWeight <= 0.0 && s.objectCount.min > 1) {
    const double d = 2.0 * smallestRadius + 0.005;  // the flight's clearance test (motion.cpp)
    const Vec3d h = s.motion.flying.halfExtent;
    const double room3 = (2.0 * h.x() + d) * (2.0 * h.y() + d) * (2.0 * h.z() + d);
    if (s.objectCount.min * std::numbers::pi / 6.0 * d * d * d > room3)
      fail(s.source, "can never fly {} objects apart: their bounding spheres ({:.3f} m across at the least) do not fit in the flight "
           "volume /motion/flying/half_extent_m [{}, {}, {}]; widen it, allow falling, or lower /objects/count",
           s.objectCount.min, d, h.x(), h.y(), h.z());
  }
}

}  // namespace

FrameSampler::FrameSampler(Scenario scenario) : scenario_(std::move(scenario)) { refuseScenarioThatNeverFits(scenario_); }
FrameSampler::~FrameSampler() = default;

std::shared_ptr<const FrameSampler::BuiltEnvironment> FrameSampler::environment(size_t choiceIndex, uint64_t styleSeed, bool shared) const {
  const auto key = std::make_pair(choiceIndex, styleSeed);
  if (shared) {
    std::lock_guard lock(mutex_);
    for (auto& [k, v] : environments_)
      if (k == key) return v;
  }
  const Scenario& s = scenario_;
  const EnvironmentChoice& choice = s.environments.choices[choiceIndex];
  auto built = std::make_shared<BuiltEnvironment>();
  SceneDesc& env = built->scene;
  env.source = s.source;
  if (choice.gltf.empty()) {
    built->info = addBuiltinEnvironment(env, choice.name, EnvironmentStyle{styleSeed, float(s.environments.colorJitter)});
  } else {
    appendScene(env, loadScene(choice.gltf));
    env.cameras.clear();
    built->info.name = choice.name;
    built->info.supports = {choice.support};
    built->info.boundsMin = choice.boundsMin;
    built->info.boundsMax = choice.boundsMax;
  }
  if (!choice.map.empty()) {
    env.textures.push_back(loadTexture(choice.map, /*srgb=*/false));
    env.environment.texture = int(env.textures.size()) - 1;
  }
  for (ObjectDesc& o : env.objects) o.classId = 0;
  finalizeScene(env);
  built->compiled = std::make_unique<CompiledScene>(env, 1);
  if (!shared) return built;
  std::lock_guard lock(mutex_);
  for (auto& [k, v] : environments_)
    if (k == key) return v;  // another thread finished first: keep one copy
  environments_.emplace_back(key, built);
  // Bounded: every variant of every environment fits (the scenario bounds their number), older
  // ones leave first.
  if (environments_.size() > kMaxSharedEnvironments) environments_.erase(environments_.begin());
  return built;
}

std::shared_ptr<const TextureData> FrameSampler::photo(const std::string& path) const {
  {
    std::lock_guard lock(mutex_);
    for (auto& [k, v] : photos_)
      if (k == path) return v;
  }
  auto decoded = std::make_shared<const TextureData>(downsampled(loadTexture(path, /*srgb=*/true), kPhotoSide));
  std::lock_guard lock(mutex_);
  for (auto& [k, v] : photos_)
    if (k == path) return v;
  photos_.emplace_back(path, decoded);
  if (photos_.size() > kMaxPhotos) photos_.erase(photos_.begin());
  return decoded;
}

std::shared_ptr<const FrameSampler::Sequence> FrameSampler::sequence(uint64_t seed, int64_t index) const {
  const auto key = std::make_pair(seed, index);
  {
    std::lock_guard lock(mutex_);
    for (auto& [k, v] : cache_)
      if (k == key) return v;
  }
  const auto t0 = std::chrono::steady_clock::now();
  const Scenario& s = scenario_;
  auto seq = std::make_shared<Sequence>();
  json& rec = seq->record;

  // Environment: a style variant of the drawn environment (with environment.style_variants N > 0,
  // one of N per environment and seed, built once and shared; otherwise a style of its own).
  {
    Stream r(seed, index, kEnvironment);
    std::vector<double> weights;
    for (const EnvironmentChoice& e : s.environments.choices) weights.push_back(e.weight);
    const size_t choiceIndex = r.pick(weights);
    const int variants = s.environments.styleVariants;
    const int variant = variants > 0 ? int(std::min<double>(variants - 1, std::floor(r.u() * variants))) : -1;
    const uint64_t styleSeed = variant >= 0 ? hashCombine(seed, hashCombine(hashCombine(uint64_t(choiceIndex), uint64_t(variant)), 0x76617269ULL))
                                            : hashCombine(seed, hashCombine(uint64_t(index), 0x7374796cULL));
    seq->built = environment(choiceIndex, styleSeed, variant >= 0);
    Stream sky(seed, index, kSky);
    seq->skyIntensity = seq->built->scene.environment.intensity * float(sky.in(s.environments.mapIntensity));
    seq->skyRotationDeg = float(sky.in(s.environments.mapRotationDeg));
    rec["environment"] = {{"name", s.environments.choices[choiceIndex].name}, {"style_seed", styleSeed}, {"map_intensity", seq->skyIntensity},
                          {"map_rotation_deg", seq->skyRotationDeg}};
    if (variant >= 0) rec["environment"]["style_variant"] = variant;
    if (s.textures.enabled) {
      TextureDraw drawn = drawTextures(s, seed, index, seq->built->scene, [this](const std::string& path) { return photo(path); });
      seq->textureSwaps = std::move(drawn.swaps);
      rec["textures"] = std::move(drawn.record);
    }
  }
  const SupportSurface& support = seq->env().supports.front();

  // Bodies (the labelled glass objects, then the distractors), motion and camera. A sequence is
  // kept only when one continuous camera path frames every labelled part in every view of every one
  // of its frames (for a cut camera: cut_min_in_view of its projected box, and some target cut by
  // the centre view's border in some frame; no frame is written with a target out of view, and the
  // camera never jumps inside a sequence). Otherwise the camera is redrawn; after kCameraDraws cameras, the motion; after
  // kMotionDraws motions, the bodies themselves (some sets of objects cannot fly apart, or cannot
  // be framed together, in this scenario's volumes). Every draw has its own stream, keyed by its
  // number, so the first draw of each is what it always was and a redraw shifts nothing else.
  {
    constexpr int kObjectDraws = 4, kMotionDraws = 8, kCameraDraws = 64;
    std::map<std::string, int> problems;  // why draws were rejected, counted
    bool found = false;
    for (int objectDraw = 0; objectDraw < kObjectDraws && !found; ++objectDraw) {
      std::vector<Body> drawnBodies = drawGlassObjects(s, seed, index, objectDraw);
      for (Body& b : drawDistractors(s, seed, index, objectDraw)) drawnBodies.push_back(std::move(b));
      int motionDraw = 0, cameraDraw = 0;
      for (; motionDraw < kMotionDraws && !found; ++motionDraw) {
        const int motionNumber = objectDraw * kMotionDraws + motionDraw;  // the motion stream's key
        seq->bodies = drawnBodies;
        json motionRec;
        std::string why;
        if (!drawMotion(s, seed, index, motionNumber, support, seq->bodies, seq->poses, motionRec, seq->physics, why)) {
          ++problems[why];
          continue;
        }
        for (cameraDraw = 0; cameraDraw < kCameraDraws && !found; ++cameraDraw) {
          const SequenceCamera cam = drawCamera(s, seed, index, motionNumber * kCameraDraws + cameraDraw);
          // Each frame's rig placed once: framed, and for a cut camera, whether it cuts a target
          // at the centre view's border (a cut sequence must cut in some frame).
          const char* problem = nullptr;
          bool cuts = false;
          for (int k = 0; k < s.framesPerSequence && !problem; ++k) {
            const RigPlacement placed = placeRig(s, seq->bodies, seq->poses[size_t(k)], cam, k);
            problem = framingProblem(s, seq->envCompiled(), seq->env(), seq->bodies, seq->poses[size_t(k)], placed);
            for (size_t i = 0; i < seq->bodies.size() && cam.cut && !problem && !cuts; ++i)
              cuts = seq->bodies[i].target && cutByTheBorder(seq->bodies[i], seq->poses[size_t(k)][i], placed.rig);
          }
          if (!problem && cam.cut && !cuts) problem = "a cut camera that cuts no target";
          if (problem) {
            ++problems[problem];
            continue;
          }
          seq->camera = cam;
          found = true;
        }
        if (found) {
          rec["motion"] = motionRec;
          seq->objectDraws = objectDraw + 1;
          seq->motionDraws = motionDraw + 1;  // tried with these bodies, the accepted one included
          seq->cameraDraws = cameraDraw;      // tried with this motion, the accepted one included
        }
      }
    }
    std::string reasons;
    for (const auto& [what, n] : problems) {
      reasons += fmt::format("{}{} x {}", reasons.empty() ? "" : "; ", n, what);
      seq->rejectedDraws += n;
    }
    if (!found)
      fail(s.source, "sequence {}: no draw of objects ({}), motion ({} each) and camera ({} each) keeps every labelled object in every view of "
           "every frame (a cut camera: enough of it, and one cut) ({}); widen /camera/distance_m, /motion/flying/half_extent_m, or lower /objects/count",
           index, kObjectDraws, kMotionDraws, kCameraDraws, reasons);
    rec["draws"] = {{"motion", seq->motionDraws}, {"camera", seq->cameraDraws}};
    // Written only when the first bodies were replaced, so every sequence drawn before this key
    // existed keeps its record (and its frame.json) byte for byte.
    if (seq->objectDraws > 1) rec["draws"]["objects"] = seq->objectDraws;
    if (!reasons.empty()) rec["draws"]["rejected"] = reasons;
  }
  // Liquid, for vessels that stay upright through the sequence.
  addLiquids(s, seq->bodies, seq->poses);

  // Lights around the main support, kept inside the environment's bounds.
  seq->lights = drawLights(s, seed, index, support, seq->env(), rec["lights"]);

  json bodies = json::array();
  for (const Body& b : seq->bodies) bodies.push_back(b.record);
  rec["bodies"] = bodies;
  seq->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::lock_guard lock(mutex_);
  for (auto& [k, v] : cache_)
    if (k == key) return v;  // another thread finished first: keep one copy
  cache_.emplace_back(key, seq);
  if (cache_.size() > 4) cache_.erase(cache_.begin());  // first in, first out (see frame_sampler.h)
  return seq;
}


FrameSample FrameSampler::sample(uint64_t seed, int64_t frame) const {
  if (frame < 0) fail(scenario_.source, "frame index {} is negative", frame);
  const Scenario& s = scenario_;
  FrameSample out;
  out.sequence = frame / s.framesPerSequence;
  out.phase = int(frame % s.framesPerSequence);
  bool cached = false;
  {
    std::lock_guard lock(mutex_);
    for (auto& [k, v] : cache_) cached |= k == std::make_pair(seed, out.sequence);
  }
  const std::shared_ptr<const Sequence> seq = sequence(seed, out.sequence);
  if (!cached) {
    out.sequenceSeconds = seq->seconds;
    out.physics = seq->physics;
    out.redraws = seq->rejectedDraws;
  }
  const auto t0 = std::chrono::steady_clock::now();

  // Scene: the environment plus this frame's bodies and the sequence's lights.
  SceneDesc& scene = out.scene;
  scene = seq->built->scene;
  for (const auto& [index, texture] : seq->textureSwaps) scene.textures[size_t(index)] = texture;
  scene.environment.intensity = seq->skyIntensity;
  scene.environment.rotationDeg = seq->skyRotationDeg;
  scene.source = s.source;
  scene.lights.insert(scene.lights.end(), seq->lights.begin(), seq->lights.end());
  const std::vector<Mat4d>& poses = seq->poses[size_t(out.phase)];
  auto addObject = [&](const MeshData& mesh, const MaterialDesc& mat, const Mat4d& pose, const std::string& name, const std::string& cls, int classId,
                       int labelParent = -1) {
    ObjectDesc o;
    o.labelParent = labelParent;
    o.name = name;
    o.className = cls;
    o.classId = classId;
    o.mesh = int(scene.meshes.size());
    scene.meshes.push_back(mesh);
    o.material = int(scene.materials.size());
    scene.materials.push_back(mat);
    o.worldFromObject = pose.cast<float>();
    scene.objects.push_back(o);
  };
  for (size_t i = 0; i < seq->bodies.size(); ++i) {
    const Body& b = seq->bodies[i];
    if (b.target) out.targets.push_back(int(scene.objects.size()));
    const int self = int(scene.objects.size());
    addObject(b.mesh, b.material, poses[i], b.name, b.target ? b.className : "", b.target ? b.classId : 0);
    // The cap and the liquid are parts of the vessel in the labels (its instance and class id).
    if (b.attachedMesh) addObject(*b.attachedMesh, *b.attachedMaterial, poses[i], b.name + "/cap", "", 0, self);
    if (b.liquidMesh) addObject(*b.liquidMesh, b.liquidMaterial, poses[i], b.name + "/liquid", "", 0, self);
  }
  // The rig: the sequence's camera path at this phase (checked to frame every target when the
  // sequence was drawn).
  const RigPlacement placement = placeRig(s, seq->bodies, poses, seq->camera, out.phase);
  const LightFieldRig& rig = placement.rig;
  const RigSpec& spec = placement.spec;
  json camRec = placement.record;
  camRec["draws"] = seq->cameraDraws;
  if (s.camera.cutProbability > 0.0) {  // per target (scene order): its projected box's smallest share inside a view
    json fractions = json::array();
    for (size_t i = 0; i < seq->bodies.size(); ++i)
      if (seq->bodies[i].target) fractions.push_back(inViewFraction(seq->bodies[i], poses[i], rig));
    camRec["in_view_fraction"] = fractions;
  }
  out.rig = rig;
  scene.rig = spec;
  scene.rigWorldFromCamera = rig.worldFromCamera();
  finalizeScene(scene);

  out.settings = s.render;
  out.settings.seed = hashCombine(hashCombine(seed, uint64_t(frame)), kRenderSeed);
  out.record = seq->record;
  const AppearanceSpec& look = s.appearance;
  if (look.sensor || look.spp || look.glassSpp || look.cacheSamples) {
    const AppearanceDraw drawn = drawAppearance(s, seed, out.sequence);
    if (drawn.spp) out.settings.spp = *drawn.spp;
    if (drawn.glassSpp) out.settings.glassSpp = *drawn.glassSpp;
    if (drawn.cacheSamples) out.settings.cacheSamples = *drawn.cacheSamples;
    out.sensor = drawn.sensor;
    out.sensorNoiseKey = hashCombine(hashCombine(seed, uint64_t(frame)), kSensorNoise);
    out.record["appearance"] = drawn.record;
  }
  out.record["scenario"] = s.source;
  out.record["scenario_hash"] = fmt::format("{:016x}", s.hash);
  out.record["seed"] = seed;
  out.record["frame"] = frame;
  out.record["sequence"] = out.sequence;
  out.record["phase"] = out.phase;
  out.record["camera"] = camRec;
  out.samplingSeconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

}  // namespace prolit
