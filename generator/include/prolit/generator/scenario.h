#pragma once
// Scenario: every range the ProLIT world samples from - objects, glass and liquid, distractors,
// environments, lights, motion (flying / falling), the tracking rig - read from one JSON file
// (docs/scenario-format.md). Plain data; loadScenario validates everything up front so that an
// invalid scenario fails before anything is rendered, with the file and the JSON pointer of the
// bad key in the message.
//
// Units: metres, seconds, degrees where a key says _deg, kelvin for colour temperature,
// radiometric light units as in SceneDesc (W/sr, W/m^2).
#include <prolit/core/rig.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/environments.h>
#include <prolit/sensor/camera_sensor.h>

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

namespace prolit {

/// Closed interval [min, max]; min == max is a fixed value.
struct Range {
  double min = 0.0, max = 0.0;
  double lerp(double u) const { return min + (max - min) * u; }
  bool contains(double v) const { return v >= min && v <= max; }
};

struct IntRange {
  int min = 0, max = 0;
};

/// One object class: a built-in glass model (profile from the catalogue) or a user mesh file.
struct ObjectClassSpec {
  std::string name;
  int classId = 0;
  std::string meshFile;  ///< empty for built-in models
  double scale = 1.0;    ///< applied to user meshes (e.g. 0.01 for centimetre files)
  double massKg = 0.25;
};

struct GlassSpec {
  Range ior{1.45, 1.55};
  double tintProbability = 0.3;
  Range tintStrength{0.05, 0.4};       ///< 1 - transmittance of the most absorbed channel over attenuationDistance
  Range attenuationDistance{0.05, 0.3};  ///< m
};

struct LiquidSpec {
  double probability = 0.0;
  Range fill{0.2, 0.8};  ///< fraction of the cavity height
  Range ior{1.33, 1.36};
  Range tintStrength{0.0, 0.6};
  Range attenuationDistance{0.02, 0.2};
  double maxTiltDeg = 20.0;  ///< liquid only where the vessel stays this close to upright all sequence
};

struct DistractorSpec {
  IntRange count{0, 0};
  Range size{0.03, 0.08};  ///< m, largest dimension
  double metalProbability = 0.3;
};

struct EnvironmentChoice {
  std::string name;
  double weight = 1.0;
  // User environments (name not built in): a glTF scene, an optional equirect map, the support.
  std::string gltf, map;
  SupportSurface support;
  Vec3d boundsMin = Vec3d::Constant(-5.0), boundsMax = Vec3d::Constant(5.0);
};

struct EnvironmentSpec {
  std::vector<EnvironmentChoice> choices;
  Range mapIntensity{0.7, 1.3};
  Range mapRotationDeg{0.0, 360.0};
  double colorJitter = 0.2;
  /// 0: every sequence builds its environment in a style of its own. N > 0: each environment has N
  /// style variants per seed, built once and shared by the sequences that draw them (building is
  /// then paid N times per environment, not once per sequence). N x environments <= 64.
  int styleVariants = 0;
};

struct LightsSpec {
  IntRange count{1, 3};
  double pointWeight = 1.0, spotWeight = 1.0, directionalWeight = 1.0;
  Range temperatureK{2700.0, 7500.0};
  double rgbProbability = 0.2;  ///< otherwise the colour is a black body at temperatureK
  Range pointIntensity{0.3, 2.0};         ///< W/sr (point and spot)
  Range directionalIrradiance{0.5, 3.0};  ///< W/m^2
  Range distance{0.6, 2.0};               ///< m from the target (point and spot)
  Range elevationDeg{15.0, 80.0};
  Range azimuthDeg{0.0, 360.0};
  Range spotConeDeg{15.0, 45.0};  ///< outer cone half-angle
};

struct FlyingSpec {
  Range heightAboveSupport{0.12, 0.3};  ///< m, centre of the flight volume above the main support
  Vec3d halfExtent = Vec3d(0.12, 0.06, 0.12);  ///< m, the volume the object centres stay inside
  Range speed{0.05, 0.3};                       ///< m/s, typical translation speed
  Range angularSpeedDeg{20.0, 180.0};
};

struct FallingSpec {
  Range dropHeight{0.03, 0.25};  ///< m, lowest point above the support at release
  Range tiltDeg{0.0, 90.0};      ///< initial tilt of the axis from vertical
  Range spinDeg{0.0, 90.0};      ///< deg/s initial angular speed
  double maxSettleSeconds = 6.0;
  /// m: objects are released over a square of this half width around the support's centre (or the
  /// support's own extent when smaller), so that they land near each other, collide, and fit a view.
  double spread = 0.2;
};

struct MotionSpec {
  double flyingWeight = 1.0, fallingWeight = 1.0;
  FlyingSpec flying;
  FallingSpec falling;
};

struct CameraSpec {
  Range azimuthDeg{0.0, 360.0};
  Range elevationDeg{5.0, 60.0};
  Range distance{0.35, 0.6};
  Range rollDeg{0.0, 0.0};
  Range orbitDegPerSecond{-20.0, 20.0};
  /// How far the targets' centroid sits from the image centre, as a fraction of the half image
  /// (0 = centred, 1 = at the border), drawn per sequence in a uniform direction: 2D centres then
  /// cover the image instead of all landing on its middle. Framing still keeps every target in view.
  Range lookOffset{0.0, 0.0};
  bool focusAtTarget = true;
  double marginPx = 4.0;  ///< px every labelled part's box keeps from the border; negative lets it reach past (truncation)
  /// Cut sequences (objects the image border truncates), drawn per sequence with this probability:
  /// the look offset is drawn from cutLookOffset instead (the targets' centroid near the border),
  /// every target keeps at least cutMinInView of its projected bounding box inside every view of
  /// every frame, and some target must reach past the centre view's border in some frame (a draw
  /// that cuts nothing is redrawn). 0 = every target wholly inside every view (with marginPx).
  double cutProbability = 0.0;
  double cutMinInView = 0.4;          ///< of the projected bounding box's area, in every view
  Range cutLookOffset{0.7, 1.0};      ///< fraction of the half image, as lookOffset
  double clearance = 0.05;  ///< m, closest allowed distance from the rig to any geometry
};

/// Appearance randomisation (docs/scenario-format.md "appearance"), drawn per sequence from its own
/// stream so that no render noise level, tone curve or sharpness is the same in every frame (a
/// network would learn it as a label). Unset render ranges keep the render block's value; without a
/// sensor block the views are the renderer's own (only the 8-bit encoding of every PNG).
struct AppearanceSpec {
  std::optional<IntRange> spp, glassSpp, cacheSamples;  ///< over the render block's spp, glass_spp, cache_samples
  bool sensor = false;         ///< the block has a sensor: one is drawn per sequence
  CameraSensorRanges sensorRanges;
};

/// One set of photographs the texture randomisation draws from: every .jpg/.jpeg/.png regular file
/// under `folder` (recursively, sorted; larger than kMaxTexturePhotoSide on a side is left out), from
/// a Debian package, with its licence, both recorded in dataset.json.
struct TextureSetSpec {
  std::string name, package, folder, licence;
  double weight = 1.0;
  std::vector<std::string> files;  ///< resolved by the reader
};
inline constexpr int kMaxTexturePhotoSide = 4096;

/// Texture randomisation (docs/scenario-format.md "textures"): per sequence, each textured surface
/// of the environment (walls, floors, tables, props) keeps its procedural texture or, with
/// `probability`, gets one drawn from the sources by weight: a busy procedural pattern (checker,
/// stripes, colour noise in saturated colours) or a photo of a set, tiled `repeats` times, rotated
/// and re-saturated.
struct TexturesSpec {
  bool enabled = false;
  double probability = 0.5;
  double proceduralWeight = 1.0;
  std::vector<TextureSetSpec> sets;
  Range repeats{1.0, 4.0};
  Range rotationDeg{0.0, 360.0};
  Range saturation{0.6, 1.6};
  IntRange busyFrequency{4, 32};  ///< cells, stripes or noise periods across a tile
};

struct Scenario {
  std::string source;  ///< file it was read from
  uint64_t hash = 0;   ///< of the file's canonical JSON (key order independent)
  std::string description;
  RigSpec rig;  ///< resolved with the smallest field of view of rigHfovDeg
  /// Horizontal field of view (degrees): one value, or a range drawn per sequence (its own stream,
  /// so a scenario with one value draws exactly what it drew before ranges existed).
  Range rigHfovDeg{40.0, 40.0};
  RenderSettings render;
  int framesPerSequence = 8;
  double frameInterval = 1.0 / 15.0;  ///< s between frames of a sequence (flying)
  std::vector<ObjectClassSpec> classes;
  IntRange objectCount{1, 1};
  GlassSpec glass;
  LiquidSpec liquid;
  DistractorSpec distractors;
  EnvironmentSpec environments;
  LightsSpec lights;
  MotionSpec motion;
  CameraSpec camera;
  AppearanceSpec appearance;
  TexturesSpec textures;
};

/// Reads and validates a scenario file. Throws prolit::Error naming the file and the JSON pointer
/// for unknown keys, wrong types, min > max, empty or impossible ranges, and missing mesh/map files.
Scenario loadScenario(const std::string& path);
/// Scenario::hash of a scenario file without validating or resolving it (for checking a dataset's
/// copy DIR/scenario.json against dataset.json). Throws prolit::Error if it is not JSON.
uint64_t scenarioDocumentHash(const std::string& path);

}  // namespace prolit
