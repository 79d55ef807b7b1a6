#pragma once
// Internal to the frame sampler (generator/src/sampling/, used by frame_sampler.cpp): the keyed
// random streams, the movable bodies of a sequence and the functions that draw each aspect of a
// sequence, one concern per file:
//   bodies.cpp         glass objects (classes, glass materials, the bottle's cap) and distractors
//   liquid.cpp         liquid volumes in upright vessels (liquidProfile)
//   motion.cpp         flying paths and Bullet drops (the motion draws)
//   lights.cpp         the sequence's lights
//   rig_placement.cpp  the sequence's camera path, the rig of each frame and the framing check
//   appearance.cpp     the sequence's render quality and camera sensor (appearance randomisation)
//   textures.cpp       the sequence's texture swaps on the environment's surfaces (texture randomisation)
// Every function draws from its own stream keyed by (seed, sequence, aspect[, draw]), so a change in
// one aspect's ranges never shifts another's. Units: metres, seconds; angles in degrees unless named.
#include <prolit/core/color.h>
#include <prolit/core/rig.h>
#include <prolit/core/rng.h>
#include <prolit/generator/physics.h>
#include <prolit/generator/scenario.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/scenes/environments.h>
#include <prolit/scenes/scene_desc.h>
#include <prolit/sensor/camera_sensor.h>

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <functional>
#include <memory>
#include <numbers>
#include <optional>
#include <string>
#include <vector>

namespace prolit::sampling {

using json = nlohmann::json;

constexpr double kPiD = std::numbers::pi;
inline double rad(double deg) { return radiansFromDegrees(deg); }

// Independent random streams per aspect of a sample (so one range change does not shift others).
enum Aspect : uint64_t { kEnvironment = 1, kObjects, kDistractors, kMotion, kLights, kSky, kCamera, kRenderSeed, kLookOffset, kFieldOfView, kAppearance, kSensorNoise, kTextures, kCut };

class Stream {
 public:
  Stream(uint64_t seed, int64_t index, Aspect aspect, uint64_t attempt = 0)
      : rng_(hashCombine(hashCombine(hashCombine(seed, uint64_t(index)), aspect), attempt)) {}
  // [0, 1) with 53 random bits. Every draw is its own statement: the order in which operands or
  // function arguments are evaluated is unspecified in C++, and a sample must not depend on it.
  double u() {
    const double hi = double(rng_.nextU32() >> 5);
    const double lo = double(rng_.nextU32() >> 6);
    return (hi * 67108864.0 + lo) * 0x1p-53;
  }
  double in(const Range& r) { return r.lerp(u()); }
  int in(const IntRange& r) { return r.min + int(std::min<double>(r.max - r.min, std::floor(u() * (r.max - r.min + 1)))); }
  bool chance(double p) { return u() < p; }
  size_t pick(const std::vector<double>& weights) {
    double total = 0.0;
    for (double w : weights) total += w;
    double x = u() * total;
    for (size_t i = 0; i < weights.size(); ++i) {
      if (x < weights[i]) return i;
      x -= weights[i];
    }
    for (size_t i = weights.size(); i-- > 0;)
      if (weights[i] > 0.0) return i;
    return 0;
  }
  Vec3d unitVector() {
    const double z = 2.0 * u() - 1.0, phi = 2.0 * kPiD * u(), s = std::sqrt(std::max(0.0, 1.0 - z * z));
    return Vec3d(s * std::cos(phi), z, s * std::sin(phi));
  }
  Quatd rotation() {  // uniform on SO(3) (Shoemake 1992)
    const double a = u(), b = 2.0 * kPiD * u(), c = 2.0 * kPiD * u();
    return Quatd(std::sqrt(a) * std::cos(c), std::sqrt(1 - a) * std::sin(b), std::sqrt(1 - a) * std::cos(b), std::sqrt(a) * std::sin(c));
  }

 private:
  Pcg32 rng_;
};

inline Mat4d translation(const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.block<3, 1>(0, 3) = t;
  return m;
}

inline Mat4d rigid(const Mat3d& r, const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.block<3, 1>(0, 3) = t;
  return m;
}

inline json vec3(const Vec3d& v) { return json{v.x(), v.y(), v.z()}; }
inline json rgb(const Rgb& c) { return json{c.x(), c.y(), c.z()}; }

// A movable body of the sample: a labelled glass object or an opaque distractor.
struct Body {
  std::string name, className;
  int classId = 0;
  bool target = false;
  MeshData mesh;
  MaterialDesc material;
  std::optional<MeshData> attachedMesh;  // e.g. the bottle's cap (opaque, moves with the body)
  std::optional<MaterialDesc> attachedMaterial;
  std::optional<MeshData> liquidMesh;
  MaterialDesc liquidMaterial;
  std::vector<Vec2f> profile;  // lathe bodies
  std::vector<ConvexPiece> pieces;
  int sectors = 16;  // 128-segment glass meshes: 8 segments per sector; chord sag 0.96 mm at r = 5 cm
  Vec3d centre = Vec3d::Zero();  // bounding-box centre, object frame
  Vec3d boxMin = Vec3d::Zero(), boxMax = Vec3d::Zero();  // bounding box of every labelled part (mesh and attached cap), object frame
  double radius = 0.0;           // bounding sphere about centre
  double mass = 0.25;
  json record;
};

/// Sets b.centre, b.boxMin/boxMax (every labelled part: mesh and attached cap) and b.radius.
void measure(Body& b);
/// The convex hull piece of a mesh's vertices (scaled), for Bullet.
ConvexPiece hullPiece(const MeshData& m, double scale = 1.0);

/// Object draw `draw` of a sequence's labelled glass objects (stream kObjects keyed by the draw;
/// draw 0 is the sequence's first), measured, with their liquid draws recorded (the liquid itself
/// is decided after the motion: addLiquids).
std::vector<Body> drawGlassObjects(const Scenario& s, uint64_t seed, int64_t index, int draw);
/// Object draw `draw` of the sequence's opaque distractors (stream kDistractors keyed by the
/// draw), measured.
std::vector<Body> drawDistractors(const Scenario& s, uint64_t seed, int64_t index, int draw);

/// Degrees between the object's +y axis and world up under `worldFromObject`.
double tiltDeg(const Mat4d& worldFromObject);

/// Liquid for the glass bodies whose liquid draw came up and that stay upright (tilt <= the
/// scenario's max_tilt_deg) in every pose of `poses` ([phase][body]); records it in each body.
void addLiquids(const Scenario& s, std::vector<Body>& bodies, const std::vector<std::vector<Mat4d>>& poses);

/// Motion draw `draw` of a sequence: flying paths or a Bullet drop of `bodies` over the sequence's
/// frames, into `poses` ([phase][body], world from object) and `rec`. Returns false (with the
/// reason in `why`) when this draw does not fit: targets that cannot fly apart, a drop that does
/// not settle on the support. Distractors that find no room are left out of `bodies`.
bool drawMotion(const Scenario& s, uint64_t seed, int64_t index, int draw, const SupportSurface& support, std::vector<Body>& bodies,
                std::vector<std::vector<Mat4d>>& poses, json& rec, PhysicsTally& physics, std::string& why);

/// The sequence's lights (stream kLights) around the main support, inside the environment's
/// bounds; their record in `rec`.
std::vector<LightDesc> drawLights(const Scenario& s, uint64_t seed, int64_t index, const SupportSurface& support, const EnvironmentInfo& env,
                                  json& rec);

// The camera path of a sequence: the rig orbits the targets' centroid from azimuth az0 (plus
// orbit * time), at a fixed elevation, distance and roll, with a fixed look offset. Degrees,
// metres, degrees per second; offsetAngle in radians.
struct SequenceCamera {
  double az0 = 0, el = 0, dist = 0, roll = 0, orbit = 0;
  double offsetFraction = 0, offsetAngle = 0;
  double hfovDeg = 0;  ///< drawn field of view; 0 = the scenario's single value (its rig as resolved)
  bool cut = false;    ///< a cut sequence (CameraSpec::cutProbability): offsetFraction from cutLookOffset
};

/// Camera draw `draw` of sequence `index`: draw 0 uses the sequence's own streams, later draws
/// streams keyed by the draw, so a redraw never shifts another aspect or another sequence.
SequenceCamera drawCamera(const Scenario& s, uint64_t seed, int64_t index, int draw);

// The rig of one frame of a sequence: `cam` at `phase`, aimed at the centroid of the targets'
// bounding-box centres under `poses` (world from object).
struct RigPlacement {
  LightFieldRig rig;
  RigSpec spec;
  Vec3d eye = Vec3d::Zero();
  bool cut = false;  ///< the sequence's camera is a cut one: targets need only CameraSpec::cutMinInView inside each view
  json record;
};
RigPlacement placeRig(const Scenario& s, const std::vector<Body>& bodies, const std::vector<Mat4d>& poses, const SequenceCamera& cam, int phase);

/// The smallest fraction, over the views of `rig`, of a body's projected bounding box (the image
/// box of its labelled parts' 3D box's eight corners, posed by `worldFromObject`) that lies inside
/// the image (0 when the box is wholly outside a view); -1 when a corner is within 2 cm of a
/// view's plane or behind it.
double inViewFraction(const Body& b, const Mat4d& worldFromObject, const LightFieldRig& rig);
/// True when some vertex of the body's labelled meshes (the glass and its cap) projects outside
/// the centre view of `rig` (the view every dataset labels): the border truncates the object
/// itself, not only its bounding box.
bool cutByTheBorder(const Body& b, const Mat4d& worldFromObject, const LightFieldRig& rig);

/// Why the rig `p` cannot take this frame, or nullptr when it can: the rig must lie inside the
/// environment's bounds, keep clear of geometry, see every target's centre past opaque geometry,
/// and hold every labelled part's bounding box (the bottle's cap included) inside every view with
/// the scenario's margin; for a cut camera (p.cut), at least CameraSpec::cutMinInView of it.
const char* framingProblem(const Scenario& s, const CompiledScene& env, const EnvironmentInfo& info, const std::vector<Body>& bodies,
                           const std::vector<Mat4d>& poses, const RigPlacement& p);

/// The appearance of a sequence (stream kAppearance): its render quality over the scenario's render
/// block and its camera sensor, with the record of both for frame.json "sample" "appearance".
/// Every value is drawn whether or not it is used, so one range's change never shifts another's.
struct AppearanceDraw {
  std::optional<int> spp, glassSpp, cacheSamples;
  std::optional<CameraSensor> sensor;  ///< unset: no sensor block, or this sequence drew the identity
  json record;
};
AppearanceDraw drawAppearance(const Scenario& s, uint64_t seed, int64_t index);

/// The texture swaps of a sequence (stream kTextures): for each texture a diffuse material of `env`
/// uses (in index order; the sky is not one), kept or replaced by a busy pattern or a set's photo
/// (Scenario::textures), with the record of every swap. `photo(path)` gives a set's photo decoded
/// (the caller caches). Every value is drawn for every texture whether it is used or not.
struct TextureDraw {
  std::vector<std::pair<int, TextureData>> swaps;  ///< (index into env.textures, its replacement)
  json record = json::array();
};
TextureDraw drawTextures(const Scenario& s, uint64_t seed, int64_t index, const SceneDesc& env,
                         const std::function<std::shared_ptr<const TextureData>(const std::string&)>& photo);

}  // namespace prolit::sampling
