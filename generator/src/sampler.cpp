#include <prolit/core/color.h>
#include <prolit/core/error.h>
#include <prolit/core/rng.h>
#include <prolit/generator/sampler.h>
#include <prolit/renderer/compiled_scene.h>
#include <prolit/scenes/environments.h>
#include <prolit/scenes/glassware.h>
#include <prolit/scenes/import.h>
#include <prolit/scenes/scene_json.h>
#include <prolit/scenes/shapes.h>

#include <fmt/format.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <map>
#include <numbers>
#include <optional>

namespace prolit {

using json = nlohmann::json;

namespace {

constexpr double kPiD = std::numbers::pi;
double rad(double deg) { return deg * kPiD / 180.0; }

// Independent random streams per aspect of a sample (so one range change does not shift others).
enum Aspect : uint64_t { kEnvironment = 1, kObjects, kDistractors, kMotion, kLights, kSky, kCamera, kRenderSeed, kLookOffset };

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

Mat4d translation(const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.block<3, 1>(0, 3) = t;
  return m;
}

Mat4d rigid(const Mat3d& r, const Vec3d& t) {
  Mat4d m = Mat4d::Identity();
  m.topLeftCorner<3, 3>() = r;
  m.block<3, 1>(0, 3) = t;
  return m;
}

json vec3(const Vec3d& v) { return json{v.x(), v.y(), v.z()}; }
json rgb(const Rgb& c) { return json{c.x(), c.y(), c.z()}; }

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

void measure(Body& b) {
  Vec3f lo = Vec3f::Constant(1e30f), hi = -lo;
  for (const Vec3f& p : b.mesh.positions) {
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  if (b.attachedMesh)
    for (const Vec3f& p : b.attachedMesh->positions) {
      lo = lo.cwiseMin(p);
      hi = hi.cwiseMax(p);
    }
  b.centre = (0.5f * (lo + hi)).cast<double>();
  b.boxMin = lo.cast<double>();
  b.boxMax = hi.cast<double>();
  b.radius = 0.0;
  for (const Vec3f& p : b.mesh.positions) b.radius = std::max(b.radius, (p.cast<double>() - b.centre).norm());
  if (b.attachedMesh)
    for (const Vec3f& p : b.attachedMesh->positions) b.radius = std::max(b.radius, (p.cast<double>() - b.centre).norm());
}

ConvexPiece hullPiece(const MeshData& m, double scale = 1.0) {
  ConvexPiece piece;
  for (const Vec3f& p : m.positions) piece.points.push_back(p.cast<double>() * scale);
  return piece;
}

MaterialDesc glassMaterial(const Scenario& s, Stream& r, const std::string& name, json& rec) {
  MaterialDesc m;
  m.name = name;
  m.type = MaterialType::Dielectric;
  m.ior = float(r.in(s.glass.ior));
  m.mediumPriority = 2;
  rec["ior"] = m.ior;
  if (r.chance(s.glass.tintProbability)) {
    // A slight tint: one random hue whose most absorbed channel keeps 1 - strength.
    const double strength = r.in(s.glass.tintStrength);
    Rgb hue{float(r.u()), float(r.u()), float(r.u())};  // braced: evaluated left to right
    hue = hue / std::max(1e-6f, hue.maxCoeff());
    m.attenuationColor = (Rgb::Ones() - float(strength) * (Rgb::Ones() - hue)).cwiseMax(0.01f);
    m.attenuationDistance = float(r.in(s.glass.attenuationDistance));
    rec["attenuation_color"] = rgb(m.attenuationColor);
    rec["attenuation_distance_m"] = m.attenuationDistance;
  }
  return m;
}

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

// Smooth flight: per axis a sum of three sinusoids with amplitudes summing to the half extent, so
// the centre never leaves the volume; angular frequency set by the sampled speed.
struct Flight {
  Vec3d centre;
  std::array<Vec3d, 3> amp, omega, phase;
  Quatd q0;
  Vec3d spinAxis;
  double spinRate;
  Vec3d at(double t) const {
    Vec3d p = centre;
    for (int k = 0; k < 3; ++k)
      for (int a = 0; a < 3; ++a) p[a] += amp[k][a] * std::sin(omega[k][a] * t + phase[k][a]);
    return p;
  }
  Mat3d rotation(double t) const { return (Eigen::AngleAxisd(spinRate * t, spinAxis) * q0).toRotationMatrix(); }
};

Flight sampleFlight(const Scenario& s, const Vec3d& centre, Stream& r) {
  const FlyingSpec& f = s.motion.flying;
  Flight fl;
  fl.centre = centre;
  const double speed = r.in(f.speed);
  for (int a = 0; a < 3; ++a) {
    double w[3] = {r.u() + 0.2, r.u() + 0.2, r.u() + 0.2};
    const double sum = w[0] + w[1] + w[2];
    for (int k = 0; k < 3; ++k) {
      fl.amp[k][a] = f.halfExtent[a] * w[k] / sum;
      // A sinusoid of amplitude A and angular frequency omega peaks at speed A * omega.
      fl.omega[k][a] = f.halfExtent[a] > 0.0 ? speed / std::max(1e-3, f.halfExtent[a]) * (0.5 + r.u()) : 0.0;
      fl.phase[k][a] = 2.0 * kPiD * r.u();
    }
  }
  fl.q0 = r.rotation();
  fl.spinAxis = r.unitVector();
  fl.spinRate = rad(r.in(f.angularSpeedDeg));
  return fl;
}

double tiltDeg(const Mat4d& worldFromObject) {
  const Vec3d up = worldFromObject.topLeftCorner<3, 3>() * Vec3d::UnitY();
  return std::acos(std::clamp(up.normalized().y(), -1.0, 1.0)) * 180.0 / kPiD;
}

// Lowest world y of a body's mesh under a pose.
double lowestPoint(const Body& b, const Mat4d& pose) {
  double lo = 1e30;
  const Mat3d R = pose.topLeftCorner<3, 3>();
  const Vec3d t = pose.topRightCorner<3, 1>();
  for (const Vec3f& p : b.mesh.positions) lo = std::min(lo, (R * p.cast<double>() + t).y());
  if (b.attachedMesh)
    for (const Vec3f& p : b.attachedMesh->positions) lo = std::min(lo, (R * p.cast<double>() + t).y());
  return lo;
}

}  // namespace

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

namespace {

// True when the rig at `worldFromCamera` keeps clear of geometry: no surface within `clearance` in
// 26 directions, and the first surface seen in each is a front face (not inside a closed solid).
bool clearOfGeometry(const CompiledScene& scene, const Vec3d& eye, double clearance) {
  for (int dx = -1; dx <= 1; ++dx)
    for (int dy = -1; dy <= 1; ++dy)
      for (int dz = -1; dz <= 1; ++dz) {
        if (!dx && !dy && !dz) continue;
        const Vec3f d = Vec3f(float(dx), float(dy), float(dz)).normalized();
        SurfaceHit hit;
        if (!scene.intersect(eye.cast<float>(), d, 1e30f, kMaskAll, hit)) continue;
        if (hit.t < clearance || hit.ng.dot(d) > 0.0f) return false;
      }
  return true;
}

// The rig pose looking from `eye` at `target`, rolled about its axis, then turned so that `target`
// projects `offsetFraction` of the half image away from the image centre in direction `angle`
// (centre-view intrinsics of `spec`). Returns the pose and the target's depth in the rig frame.
std::pair<Mat4d, double> aimRig(const Vec3d& eye, const Vec3d& target, double rollDeg, double offsetFraction, double angle, const RigSpec& spec) {
  Mat4d pose = lookAtWorldFromCamera(eye, target, Vec3d::UnitY());
  pose.topLeftCorner<3, 3>() = pose.topLeftCorner<3, 3>() * Eigen::AngleAxisd(rad(rollDeg), Vec3d::UnitZ()).toRotationMatrix();
  const double dist = (target - eye).norm();
  if (offsetFraction <= 0.0) return {pose, dist};
  const double ox = offsetFraction * std::cos(angle) * 0.5 * spec.width, oy = offsetFraction * std::sin(angle) * 0.5 * spec.height;
  const Vec3d d = Vec3d(ox / spec.fx, oy / spec.fy, 1.0).normalized();  // target direction in the turned frame
  pose.topLeftCorner<3, 3>() = pose.topLeftCorner<3, 3>() * Quatd::FromTwoVectors(d, Vec3d::UnitZ()).toRotationMatrix();
  return {pose, dist * d.z()};
}

bool lineOfSight(const CompiledScene& scene, const Vec3d& eye, const Vec3d& target, double radius) {
  const Vec3d d = target - eye;
  const double len = d.norm() - radius;
  if (len <= 0.0) return false;
  return !scene.occluded(eye.cast<float>(), d.normalized().cast<float>(), float(len), kMaskOpaque);
}


// The camera path of a sequence: the rig orbits the targets' centroid from azimuth az0 (plus
// orbit * time), at a fixed elevation, distance and roll, with a fixed look offset. Degrees,
// metres, degrees per second; offsetAngle in radians.
struct SequenceCamera {
  double az0 = 0, el = 0, dist = 0, roll = 0, orbit = 0;
  double offsetFraction = 0, offsetAngle = 0;
};

// Camera draw `draw` of sequence `index`: draw 0 uses the sequence's own streams, later draws
// streams keyed by the draw, so a redraw never shifts another aspect or another sequence.
SequenceCamera drawCamera(const Scenario& s, uint64_t seed, int64_t index, int draw) {
  Stream r(seed, index, kCamera, uint64_t(draw));
  const CameraSpec& c = s.camera;
  SequenceCamera cam;
  cam.az0 = r.in(c.azimuthDeg);
  cam.el = r.in(c.elevationDeg);
  cam.dist = r.in(c.distance);
  cam.roll = r.in(c.rollDeg);
  cam.orbit = r.in(c.orbitDegPerSecond);
  Stream o(seed, index, kLookOffset, uint64_t(draw));  // its own stream: scenarios without an offset draw what they drew before
  cam.offsetFraction = o.in(c.lookOffset);
  cam.offsetAngle = 2.0 * std::numbers::pi * o.u();
  return cam;
}

// The rig of one frame of a sequence: `cam` at `phase`, aimed at the centroid of the targets'
// bounding-box centres under `poses` (world from object).
struct RigPlacement {
  LightFieldRig rig;
  RigSpec spec;
  Vec3d eye = Vec3d::Zero();
  json record;
};
RigPlacement placeRig(const Scenario& s, const std::vector<Body>& bodies, const std::vector<Mat4d>& poses, const SequenceCamera& cam, int phase) {
  Vec3d centroid = Vec3d::Zero();
  int targets = 0;
  for (size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].target) {
      centroid += (poses[i] * bodies[i].centre.homogeneous()).head<3>();
      ++targets;
    }
  centroid /= std::max(1, targets);
  const double az = cam.az0 + cam.orbit * phase * s.frameInterval;
  const Vec3d dir(std::cos(rad(cam.el)) * std::sin(rad(az)), std::sin(rad(cam.el)), std::cos(rad(cam.el)) * std::cos(rad(az)));
  RigPlacement p;
  p.eye = centroid + cam.dist * dir;
  p.spec = s.rig;
  const auto [pose, targetDepth] = aimRig(p.eye, centroid, cam.roll, cam.offsetFraction, cam.offsetAngle, p.spec);
  p.spec.focusDistance = s.camera.focusAtTarget ? targetDepth : 0.0;
  p.rig = LightFieldRig(p.spec, pose);
  p.record = {{"azimuth_deg", az}, {"elevation_deg", cam.el}, {"distance_m", cam.dist}, {"roll_deg", cam.roll}, {"target_m", vec3(centroid)},
              {"focus_distance_m", p.spec.focusDistance}};
  if (s.camera.lookOffset.max > 0.0) p.record["look_offset"] = {{"fraction", cam.offsetFraction}, {"angle_deg", cam.offsetAngle * 180.0 / kPiD}};
  return p;
}

// Why the rig `p` cannot take this frame, or nullptr when it can: the rig must lie inside the
// environment's bounds, keep clear of geometry, see every target's centre past opaque geometry,
// and hold every labelled part's bounding box (the bottle's cap included) inside every view with
// the scenario's margin.
const char* framingProblem(const Scenario& s, const CompiledScene& env, const EnvironmentInfo& info, const std::vector<Body>& bodies,
                           const std::vector<Mat4d>& poses, const RigPlacement& p) {
  const bool inside = (p.eye.array() >= info.boundsMin.array()).all() && (p.eye.array() <= info.boundsMax.array()).all();
  if (!inside) return "outside the environment";
  if (!clearOfGeometry(env, p.eye, s.camera.clearance + 0.5 * p.spec.baseline * std::max(p.spec.rows, p.spec.cols))) return "too close to geometry";
  for (size_t i = 0; i < bodies.size(); ++i)
    if (bodies[i].target && !lineOfSight(env, p.eye, (poses[i] * bodies[i].centre.homogeneous()).head<3>(), bodies[i].radius))
      return "a target hidden by the environment";
  const Mat4d cameraFromWorld = p.rig.worldFromCamera().inverse();
  const double margin = s.camera.marginPx;
  for (size_t i = 0; i < bodies.size(); ++i) {
    const Body& b = bodies[i];
    if (!b.target) continue;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d pObj(corner & 1 ? b.boxMax.x() : b.boxMin.x(), corner & 2 ? b.boxMax.y() : b.boxMin.y(), corner & 4 ? b.boxMax.z() : b.boxMin.z());
      const Vec3d pCam = (cameraFromWorld * poses[i] * pObj.homogeneous()).head<3>();
      for (int v = 0; v < p.rig.viewCount(); ++v) {
        if (pCam.z() - p.rig.viewOffset(v).z() < 0.02) return "a target behind the rig";
        const Vec2d uv = p.rig.project(v, pCam);
        if (!(uv.x() >= margin - 0.5 && uv.y() >= margin - 0.5 && uv.x() <= p.spec.width - 0.5 - margin && uv.y() <= p.spec.height - 0.5 - margin))
          return "a target outside a view";
      }
    }
  }
  return nullptr;
}


// Motion draw `draw` of a sequence: flying paths or a Bullet drop of `bodies` over `frames`
// frames, into `poses` ([phase][body], world from object) and `rec`. Returns false (with the
// reason in `why`) when this draw does not fit: targets that cannot fly apart, a drop that does
// not settle on the support. Distractors that find no room are left out of `bodies`.
bool drawMotion(const Scenario& s, uint64_t seed, int64_t index, int draw, const SupportSurface& support, std::vector<Body>& bodies,
                std::vector<std::vector<Mat4d>>& poses, json& rec, double& physicsSeconds, std::string& why) {
  const int frames = s.framesPerSequence;
  Stream r(seed, index, kMotion, uint64_t(draw));
  const bool flying = r.pick({s.motion.flyingWeight, s.motion.fallingWeight}) == 0;
  rec = {{"mode", flying ? "flying" : "falling"}};
  if (flying) {
    const Vec3d centre = support.topCentre + Vec3d(0, r.in(s.motion.flying.heightAboveSupport), 0);
    std::vector<Flight> flights;
    std::vector<Body> kept;
    json dropped = json::array();
    for (size_t i = 0; i < bodies.size(); ++i) {
      // Resample a body's flight until it keeps clear of the bodies placed before it at every frame.
      bool ok = false;
      for (int attempt = 0; attempt < 200 && !ok; ++attempt) {
        Flight f = sampleFlight(s, centre, r);
        ok = true;
        for (size_t j = 0; j < kept.size() && ok; ++j)
          for (int k = 0; k < frames && ok; ++k) {
            const double t = k * s.frameInterval;
            ok = (f.at(t) - flights[j].at(t)).norm() > bodies[i].radius + kept[j].radius + 0.005;
          }
        if (ok) flights.push_back(f);
      }
      if (ok) {
        kept.push_back(std::move(bodies[i]));
      } else if (!bodies[i].target) {
        dropped.push_back(bodies[i].name);  // a distractor that does not fit is left out
      } else {
        why = fmt::format("{} flying objects do not keep apart inside the flight volume", bodies.size());
        return false;
      }
    }
    bodies = std::move(kept);
    poses.assign(size_t(frames), std::vector<Mat4d>(bodies.size(), Mat4d::Identity()));
    if (!dropped.empty()) rec["distractors_left_out"] = dropped;
    for (int k = 0; k < frames; ++k)
      for (size_t i = 0; i < bodies.size(); ++i) {
        const double t = k * s.frameInterval;
        poses[k][i] = rigid(flights[i].rotation(t), flights[i].at(t)) * translation(-bodies[i].centre);
      }
    rec["volume_centre_m"] = vec3(centre);
    return true;
  }
  const auto p0 = std::chrono::steady_clock::now();
  DropResult best;
  std::string reasons;
  int attempt = 0;
  for (; attempt < 8; ++attempt) {
    std::vector<DropBody> drop;
    struct Placed {
      Vec3d centre;
      double radius;
    };
    std::vector<Placed> placed;  // release spheres so far: a body whose footprint overlaps one is released above it
    for (size_t i = 0; i < bodies.size(); ++i) {
      const Body& b = bodies[i];
      const FallingSpec& f = s.motion.falling;
      const Vec3d axis = Eigen::AngleAxisd(2.0 * kPiD * r.u(), Vec3d::UnitY()) * Vec3d::UnitX();
      const double tilt = rad(r.in(f.tiltDeg));
      const double yaw = 2.0 * kPiD * r.u();
      const Mat3d R = (Eigen::AngleAxisd(tilt, axis) * Eigen::AngleAxisd(yaw, Vec3d::UnitY())).toRotationMatrix();
      const double reach = std::max(0.0, std::min(f.spread, 0.8 * support.halfExtent.minCoeff() - 0.5 * b.radius));
      // Release spot: redrawn (up to 16 times) while its footprint overlaps a body placed before,
      // since glass landing on glass costs Bullet orders of magnitude more contact work.
      auto overlapsPlaced = [&](const Vec3d& c) {
        for (const Placed& q : placed)
          if (Vec2d(c.x() - q.centre.x(), c.z() - q.centre.z()).norm() < b.radius + q.radius) return true;
        return false;
      };
      Mat4d pose;
      for (int spot = 0; spot < 16; ++spot) {
        const double ax = (2.0 * r.u() - 1.0) * reach;
        const double az = (2.0 * r.u() - 1.0) * reach;
        pose = rigid(R, support.topCentre + Vec3d(ax, 0.0, az) - R * b.centre);
        if (!overlapsPlaced((pose * b.centre.homogeneous()).head<3>())) break;
      }
      // Lowest point at the drop height above the support; a body whose footprint still overlaps
      // one already placed is released above that one instead.
      const double drop0 = r.in(f.dropHeight);
      double releaseY = support.topCentre.y() + drop0 - lowestPoint(b, pose);  // shift that puts the lowest point there
      const Vec3d c0 = (pose * b.centre.homogeneous()).head<3>();
      for (const Placed& q : placed)
        if (Vec2d(c0.x() - q.centre.x(), c0.z() - q.centre.z()).norm() < b.radius + q.radius)
          releaseY = std::max(releaseY, q.centre.y() + q.radius + b.radius + 0.01 - c0.y());
      pose(1, 3) += releaseY;
      placed.push_back({(pose * b.centre.homogeneous()).head<3>(), b.radius});
      DropBody d;
      d.profile = b.profile;
      d.pieces = b.pieces;
      d.sectors = b.sectors;
      d.mass = b.mass;
      d.worldFromObject = pose;
      d.angularVelocity = r.unitVector() * rad(r.in(f.spinDeg));
      drop.push_back(std::move(d));
    }
    DropSettings ds;
    ds.supportTopY = support.topCentre.y();
    ds.maxSteps = int(s.motion.falling.maxSettleSeconds / ds.timeStep);
    ds.captureEvery = 1;
    ds.profileTolerance = 5e-4;
    best = simulateDrop(drop, ds);
    bool onSupport = best.settled;
    if (!best.settled) reasons += fmt::format(" try {}: still moving after {:.1f} s;", attempt + 1, s.motion.falling.maxSettleSeconds);
    for (size_t i = 0; i < bodies.size() && onSupport; ++i) {
      const Vec3d c = (best.finalPoses[i] * bodies[i].centre.homogeneous()).head<3>();
      onSupport = std::abs(c.x() - support.topCentre.x()) < support.halfExtent.x() && std::abs(c.z() - support.topCentre.z()) < support.halfExtent.y();
      if (!onSupport) reasons += fmt::format(" try {}: {} left the support;", attempt + 1, bodies[i].name);
    }
    if (onSupport) break;
  }
  physicsSeconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - p0).count();
  if (attempt == 8) {
    why = fmt::format("falling objects did not come to rest on the support '{}' in 8 drops:{}", support.name, reasons);
    return false;
  }
  poses.assign(size_t(frames), std::vector<Mat4d>(bodies.size(), Mat4d::Identity()));
  for (int k = 0; k < frames; ++k) {
    // Frames spread over the fall: the first at release, the last at rest.
    const int step = frames == 1 ? best.steps : int(std::llround(double(k) / (frames - 1) * best.steps));
    if (step > 0) poses[k] = best.captured[size_t(step - 1)];
  }
  if (frames > 1) {  // frame 0 = release pose: the simulation's first capture is one step in
    for (size_t i = 0; i < bodies.size(); ++i) poses[0][i] = best.captured.front()[i];
  }
  rec["settle_s"] = best.steps * DropSettings().timeStep;
  rec["attempts"] = attempt + 1;
  rec["support"] = support.name;
  return true;
}
}  // namespace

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
  SequenceCamera camera;  // the one camera path that frames every frame of the sequence
  int motionDraws = 1, cameraDraws = 1;  // draws tried until one fitted (1 = the first)
  json record;
  double seconds = 0.0, physicsSeconds = 0.0;
};

FrameSampler::FrameSampler(Scenario scenario) : scenario_(std::move(scenario)) {}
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
  }
  const SupportSurface& support = seq->env().supports.front();

  // Objects and their materials.
  {
    Stream r(seed, index, kObjects);
    const int count = r.in(s.objectCount);
    for (int i = 0; i < count; ++i) {
      const ObjectClassSpec& cls = s.classes[size_t(r.u() * double(s.classes.size())) % s.classes.size()];
      Body b;
      b.name = fmt::format("{}_{}", cls.name, i);
      b.className = cls.name;
      b.classId = cls.classId;
      b.target = true;
      b.mass = cls.massKg;
      b.record = {{"name", b.name}, {"class", cls.name}, {"class_id", cls.classId}};
      b.material = glassMaterial(s, r, b.name + "/glass", b.record);
      if (cls.meshFile.empty()) {
        b.profile = glassware(cls.name).profile;
        b.mesh = makeGlassware(cls.name);
        if (cls.name == "bottle") {
          b.attachedMesh = makeBottleCap();
          MaterialDesc cap;
          cap.name = b.name + "/cap";
          cap.baseColor = Rgb(0.05f, 0.05f, 0.06f);
          b.attachedMaterial = cap;
          for (const ConvexPiece& p : latheCollisionPieces(b.profile, b.sectors, 5e-4)) b.pieces.push_back(p);
          b.pieces.push_back(hullPiece(*b.attachedMesh));
        }
        // Liquid is decided after the motion (it needs the vessel to stay upright).
        b.record["liquid_draw"] = {{"u", r.u()}, {"fill", r.in(s.liquid.fill)}, {"ior", r.in(s.liquid.ior)},
                                   {"tint", r.in(s.liquid.tintStrength)}, {"distance", r.in(s.liquid.attenuationDistance)},
                                   {"hue", {r.u(), r.u(), r.u()}}};
      } else {
        b.mesh = loadMeshFile(cls.meshFile);
        for (Vec3f& p : b.mesh.positions) p *= float(cls.scale);
        b.pieces = {hullPiece(b.mesh)};
      }
      b.mesh.name = b.name;
      measure(b);
      seq->bodies.push_back(std::move(b));
    }
  }
  // Distractors: opaque solids of revolution (cylinder, square prism, sphere, cone).
  {
    Stream r(seed, index, kDistractors);
    const int count = r.in(s.distractors.count);
    for (int i = 0; i < count; ++i) {
      Body b;
      const double size = r.in(s.distractors.size);
      const int shape = int(r.u() * 4.0) % 4;
      const float rad0 = float(size * 0.5 * (0.5 + 0.5 * r.u())), h = float(size * (0.4 + 0.6 * r.u()));
      static const char* names[] = {"cylinder", "prism", "sphere", "cone"};
      b.name = fmt::format("distractor_{}_{}", names[shape], i);
      int segments = 32;
      b.sectors = 16;
      if (shape == 0) b.profile = {{0, 0}, {rad0, 0}, {rad0, h}, {0, h}};
      if (shape == 1) {
        b.profile = {{0, 0}, {rad0, 0}, {rad0, h}, {0, h}};
        segments = b.sectors = 4;
      }
      if (shape == 2)
        for (int k = 0; k <= 12; ++k) {
          const float a = float(kPiD) * k / 12.0f;
          b.profile.emplace_back(k == 0 || k == 12 ? 0.0f : float(size * 0.5) * std::sin(a), float(size * 0.5) * (1.0f - std::cos(a)));
        }
      if (shape == 3) b.profile = {{0, 0}, {rad0, 0}, {0, h}};
      b.mesh = makeLathe(b.profile, segments);
      b.mesh.name = b.name;
      b.pieces = {hullPiece(b.mesh)};  // every distractor shape is convex: one hull, exact
      b.material.name = b.name;
      const Rgb colour{float(0.1 + 0.8 * r.u()), float(0.1 + 0.8 * r.u()), float(0.1 + 0.8 * r.u())};
      if (r.chance(s.distractors.metalProbability)) {
        b.material.type = MaterialType::Conductor;
        b.material.roughness = float(0.05 + 0.4 * r.u());
      }
      b.material.baseColor = colour;
      b.mass = 0.1 + 0.3 * r.u();
      b.record = {{"name", b.name}, {"shape", names[shape]}, {"size_m", size}, {"color", rgb(colour)},
                  {"material", b.material.type == MaterialType::Conductor ? "conductor" : "diffuse"}};
      measure(b);
      seq->bodies.push_back(std::move(b));
    }
  }

  // Motion and camera. A sequence is kept only when one continuous camera path frames every
  // labelled part in every view of every one of its frames (no frame is written with a target out
  // of view, and the camera never jumps inside a sequence). Otherwise the camera is redrawn, and
  // after kCameraDraws cameras the motion; every draw has its own stream, keyed by its number.
  {
    constexpr int kMotionDraws = 8, kCameraDraws = 64;
    const std::vector<Body> drawnBodies = std::move(seq->bodies);
    std::map<std::string, int> problems;  // why draws were rejected, counted
    bool found = false;
    int motionDraw = 0, cameraDraw = 0;
    for (; motionDraw < kMotionDraws && !found; ++motionDraw) {
      seq->bodies = drawnBodies;
      json motionRec;
      std::string why;
      if (!drawMotion(s, seed, index, motionDraw, support, seq->bodies, seq->poses, motionRec, seq->physicsSeconds, why)) {
        ++problems[why];
        continue;
      }
      for (cameraDraw = 0; cameraDraw < kCameraDraws && !found; ++cameraDraw) {
        const SequenceCamera cam = drawCamera(s, seed, index, motionDraw * kCameraDraws + cameraDraw);
        const char* problem = nullptr;
        for (int k = 0; k < s.framesPerSequence && !problem; ++k)
          problem = framingProblem(s, seq->envCompiled(), seq->env(), seq->bodies, seq->poses[size_t(k)], placeRig(s, seq->bodies, seq->poses[size_t(k)], cam, k));
        if (problem) {
          ++problems[problem];
          continue;
        }
        seq->camera = cam;
        found = true;
      }
      if (found) {
        rec["motion"] = motionRec;
        seq->motionDraws = motionDraw + 1;
        seq->cameraDraws = cameraDraw;  // tried with this motion, the accepted one included
      }
    }
    std::string reasons;
    for (const auto& [what, n] : problems) reasons += fmt::format("{}{} x {}", reasons.empty() ? "" : "; ", n, what);
    if (!found)
      fail(s.source, "sequence {}: no draw of motion ({}) and camera ({} each) keeps every labelled object in every view of every frame ({}); "
           "widen /camera/distance_m, /motion/flying/half_extent_m, or lower /objects/count",
           index, kMotionDraws, kCameraDraws, reasons);
    rec["draws"] = {{"motion", seq->motionDraws}, {"camera", seq->cameraDraws}};
    if (!reasons.empty()) rec["draws"]["rejected"] = reasons;
  }
  // Liquid, for vessels that stay upright through the sequence.
  for (Body& b : seq->bodies) {
    if (!b.target || b.profile.empty()) continue;
    const json& d = b.record["liquid_draw"];
    if (!(d["u"].get<double>() < s.liquid.probability)) {
      b.record.erase("liquid_draw");
      continue;
    }
    double maxTilt = 0.0;
    const size_t i = size_t(&b - seq->bodies.data());
    for (const auto& frame : seq->poses) maxTilt = std::max(maxTilt, tiltDeg(frame[i]));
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
  for (Body& b : seq->bodies) b.record.erase("liquid_draw");

  // Lights around the main support, kept inside the environment's bounds.
  {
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
        const Vec3d pos = (aim + dist * dir).cwiseMax(seq->env().boundsMin).cwiseMin(seq->env().boundsMax);
        d.position = pos.cast<float>();
        d.direction = (aim - pos).normalized().cast<float>();
        const double e = r.in(l.pointIntensity);
        d.intensity = colour * float(e);
        lr["intensity_w_sr"] = e;
        lr["position_m"] = vec3(pos);
        if (type == 1) {
          d.outerConeRad = float(rad(r.in(l.spotConeDeg)));
          d.innerConeRad = 0.6f * d.outerConeRad;
          lr["outer_cone_deg"] = d.outerConeRad * 180.0 / kPiD;
        }
      }
      lr["type"] = type == 0 ? "point" : type == 1 ? "spot" : "directional";
      lr["azimuth_deg"] = az * 180.0 / kPiD;
      lr["elevation_deg"] = el * 180.0 / kPiD;
      lights.push_back(lr);
      seq->lights.push_back(d);
    }
    rec["lights"] = lights;
  }

  json bodies = json::array();
  for (const Body& b : seq->bodies) bodies.push_back(b.record);
  rec["bodies"] = bodies;
  seq->seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();

  std::lock_guard lock(mutex_);
  for (auto& [k, v] : cache_)
    if (k == key) return v;  // another thread finished first: keep one copy
  cache_.emplace_back(key, seq);
  if (cache_.size() > 4) cache_.erase(cache_.begin());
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
    out.physicsSeconds = seq->physicsSeconds;
    out.redraws = seq->motionDraws - 1 + seq->cameraDraws - 1;
  }
  const auto t0 = std::chrono::steady_clock::now();

  // Scene: the environment plus this frame's bodies and the sequence's lights.
  SceneDesc& scene = out.scene;
  scene = seq->built->scene;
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
  out.rig = rig;
  scene.rig = spec;
  scene.rigWorldFromCamera = rig.worldFromCamera();
  finalizeScene(scene);

  out.settings = s.render;
  out.settings.seed = hashCombine(hashCombine(seed, uint64_t(frame)), kRenderSeed);
  out.record = seq->record;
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
