#include "sampling.h"

#include <prolit/core/error.h>

#include <fmt/format.h>

#include <array>
#include <chrono>

namespace prolit::sampling {

namespace {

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

double tiltDeg(const Mat4d& worldFromObject) {
  const Vec3d up = worldFromObject.topLeftCorner<3, 3>() * Vec3d::UnitY();
  return degreesFromRadians(std::acos(std::clamp(up.normalized().y(), -1.0, 1.0)));
}

// Motion draw `draw` of a sequence: flying paths or a Bullet drop of `bodies` over `frames`
// frames, into `poses` ([phase][body], world from object) and `rec`. Returns false (with the
// reason in `why`) when this draw does not fit: targets that cannot fly apart, a drop that does
// not settle on the support. Distractors that find no room are left out of `bodies`.
bool drawMotion(const Scenario& s, uint64_t seed, int64_t index, int draw, const SupportSurface& support, std::vector<Body>& bodies,
                std::vector<std::vector<Mat4d>>& poses, json& rec, PhysicsTally& physics, std::string& why) {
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
    physics.add(best);
    bool onSupport = best.settled;
    if (best.overBudget)
      reasons += fmt::format(" try {}: more than {} contact-pair steps of simulation (glass resting on glass);", attempt + 1,
                             ds.maxContactPairSteps);
    else if (!best.settled) reasons += fmt::format(" try {}: still moving after {:.1f} s;", attempt + 1, s.motion.falling.maxSettleSeconds);
    for (size_t i = 0; i < bodies.size() && onSupport; ++i) {
      const Vec3d c = (best.finalPoses[i] * bodies[i].centre.homogeneous()).head<3>();
      onSupport = std::abs(c.x() - support.topCentre.x()) < support.halfExtent.x() && std::abs(c.z() - support.topCentre.z()) < support.halfExtent.y();
      if (!onSupport) reasons += fmt::format(" try {}: {} left the support;", attempt + 1, bodies[i].name);
    }
    if (onSupport) break;
  }
  physics.seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - p0).count();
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

}  // namespace prolit::sampling
