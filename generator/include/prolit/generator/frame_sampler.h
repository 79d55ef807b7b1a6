#pragma once
// FrameSampler: turns (scenario, seed, frame index) into a render-ready ProLIT sample - the scene
// (environment, glass objects with sampled materials and optional liquid, distractors, lights,
// sky), the tracking light-field rig and the render settings - as a pure function of the three.
//
// Frames come in sequences of Scenario::framesPerSequence: frame k belongs to sequence
// k / framesPerSequence, and everything but the motion phase and the camera orbit is drawn per
// sequence, from counter-based streams keyed by (seed, sequence, aspect), so changing one range
// does not reshuffle the others. Flying objects follow smooth sums of sinusoids inside the flight
// volume with constant-rate rotation; falling objects are simulated with Bullet from release to
// rest and the sequence's frames are spread over that time (the last frame is at rest).
//
// Every frame frames its targets: a sequence is kept only when one continuous camera path (the
// orbit at a fixed elevation, distance, roll and look offset) holds every labelled part's bounding
// box inside every view of every frame, clear of geometry, with each target's centre in line of
// sight. A sequence that does not is redrawn (its camera, then its motion, then its objects and
// distractors; draws keyed by their number), and one that cannot be framed in all draws throws,
// naming what failed.
//
// Thread safety: sample() may be called from several threads; the per-sequence state (motion,
// physics, camera path) is computed once and cached (the last four sequences, first in first
// out: frames are asked for in sequence order), shared environment style
// variants once per scenario and seed (bounded), texture photos once per file (bounded), all guarded
// by a mutex.
#include <prolit/core/rig.h>
#include <prolit/generator/physics.h>
#include <prolit/generator/scenario.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/scene_desc.h>
#include <prolit/sensor/camera_sensor.h>

#include <nlohmann/json.hpp>

#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <vector>

namespace prolit {

struct FrameSample {
  SceneDesc scene;  ///< finalized
  LightFieldRig rig;
  RenderSettings settings;   ///< the scenario's render block (with the sequence's drawn quality); seed derived from (seed, frame)
  /// The sequence's camera sensor (Scenario::appearance), applied to the rendered views by
  /// renderFrame with sensorNoiseKey; unset = the renderer's views as they are.
  std::optional<CameraSensor> sensor;
  uint64_t sensorNoiseKey = 0;  ///< derived from (seed, frame): every frame and view has noise of its own
  std::vector<int> targets;  ///< indices into scene.objects of the labelled (glass) objects
  int64_t sequence = 0;
  int phase = 0;  ///< frame = sequence * framesPerSequence + phase
  nlohmann::json record;     ///< every sampled value, for frame.json "sample"
  double samplingSeconds = 0.0;  ///< this frame's scene assembly and rig placement
  double sequenceSeconds = 0.0;  ///< environment build and motion (incl. physics) of the sequence; 0 when cached
  PhysicsTally physics;  ///< the sequence's drops (rejected draws included); seconds: the Bullet part of sequenceSeconds; zero when cached
  int redraws = 0;  ///< motion and camera draws of the sequence rejected before one fitted (over every object draw); 0 when cached (counted once)
};

/// The liquid filling a lathe vessel's cavity up to `fill` (0-1) of its height, as a closed
/// (radius, height) profile that overlaps the glass by `overlap` metres (the glass must then win
/// by medium priority). Throws prolit::Error if the profile has no cavity.
std::vector<Vec2f> liquidProfile(const std::vector<Vec2f>& vesselProfile, double fill, double overlap = 5e-4);

class FrameSampler {
 public:
  /// Throws prolit::Error for a scenario no seed could ever sample: its smallest object cannot fit
  /// in a view at the farthest camera distance, or (flying only) its fewest objects cannot fly
  /// apart in the flight volume. Samples that merely do not fit are redrawn, never refused.
  explicit FrameSampler(Scenario scenario);
  ~FrameSampler();
  FrameSample sample(uint64_t seed, int64_t frame) const;
  const Scenario& scenario() const { return scenario_; }

  struct Sequence;          // per-sequence state (opaque)
  struct BuiltEnvironment;  // one built environment style (opaque)
  /// Shared environment builds kept at most (environment.style_variants x environments is capped
  /// to this by the scenario reader, so with variants every one stays built).
  static constexpr size_t kMaxSharedEnvironments = 64;

 private:
  std::shared_ptr<const Sequence> sequence(uint64_t seed, int64_t index) const;
  /// The environment `choiceIndex` of the scenario built with `styleSeed`; `shared`: kept for
  /// other sequences drawing the same variant.
  std::shared_ptr<const BuiltEnvironment> environment(size_t choiceIndex, uint64_t styleSeed, bool shared) const;
  /// A texture set's photo, decoded and downsampled to kPhotoSide at most; the last kMaxPhotos kept.
  std::shared_ptr<const TextureData> photo(const std::string& path) const;
  static constexpr int kPhotoSide = 1024;
  static constexpr size_t kMaxPhotos = 64;

  Scenario scenario_;
  mutable std::mutex mutex_;
  mutable std::vector<std::pair<std::pair<uint64_t, int64_t>, std::shared_ptr<const Sequence>>> cache_;
  mutable std::vector<std::pair<std::pair<size_t, uint64_t>, std::shared_ptr<const BuiltEnvironment>>> environments_;
  mutable std::vector<std::pair<std::string, std::shared_ptr<const TextureData>>> photos_;
};

}  // namespace prolit
