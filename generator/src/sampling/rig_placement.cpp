#include "sampling.h"

#include <prolit/core/error.h>

#include <fmt/format.h>

namespace prolit::sampling {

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




}  // namespace

double inViewFraction(const Body& b, const Mat4d& worldFromObject, const LightFieldRig& rig) {
  const Mat4d cameraFromObject = rig.worldFromCamera().inverse() * worldFromObject;
  const double w = rig.spec().width, h = rig.spec().height;
  double smallest = 1.0;
  for (int v = 0; v < rig.viewCount(); ++v) {
    Vec2d lo = Vec2d::Constant(1e300), hi = Vec2d::Constant(-1e300);
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d pObj(corner & 1 ? b.boxMax.x() : b.boxMin.x(), corner & 2 ? b.boxMax.y() : b.boxMin.y(), corner & 4 ? b.boxMax.z() : b.boxMin.z());
      const Vec3d pCam = (cameraFromObject * pObj.homogeneous()).head<3>();
      if (!(pCam.z() - rig.viewOffset(v).z() >= 0.02)) return -1.0;
      const Vec2d uv = rig.project(v, pCam);
      lo = lo.cwiseMin(uv);
      hi = hi.cwiseMax(uv);
    }
    // The image is [-0.5, w - 0.5] x [-0.5, h - 0.5] in pixel-centre coordinates.
    const double area = (hi - lo).prod();
    const double ix = std::max(0.0, std::min(hi.x(), w - 0.5) - std::max(lo.x(), -0.5));
    const double iy = std::max(0.0, std::min(hi.y(), h - 0.5) - std::max(lo.y(), -0.5));
    smallest = std::min(smallest, area > 0.0 ? ix * iy / area : 0.0);
  }
  return smallest;
}

bool cutByTheBorder(const Body& b, const Mat4d& worldFromObject, const LightFieldRig& rig) {
  const Mat4d cameraFromObject = rig.worldFromCamera().inverse() * worldFromObject;
  const double w = rig.spec().width, h = rig.spec().height;
  const int centre = rig.centreView();
  for (const MeshData* m : {&b.mesh, b.attachedMesh ? &*b.attachedMesh : nullptr}) {
    if (!m) continue;
    for (const Vec3f& p : m->positions) {
      const Vec2d uv = rig.project(centre, (cameraFromObject * p.cast<double>().homogeneous()).head<3>());
      if (!(uv.x() >= -0.5 && uv.y() >= -0.5 && uv.x() <= w - 0.5 && uv.y() <= h - 0.5)) return true;
    }
  }
  return false;
}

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
  if (c.cutProbability > 0.0) {  // its own stream: scenarios without cuts draw what they drew before
    Stream t(seed, index, kCut, uint64_t(draw));
    cam.cut = t.chance(c.cutProbability);
    const double offset = t.in(c.cutLookOffset);  // drawn either way: one range never shifts the other
    if (cam.cut) cam.offsetFraction = offset;
  }
  if (s.rigHfovDeg.max > s.rigHfovDeg.min) {  // its own stream again: a single value draws nothing
    Stream f(seed, index, kFieldOfView, uint64_t(draw));
    cam.hfovDeg = f.in(s.rigHfovDeg);
  }
  return cam;
}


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
  if (cam.hfovDeg > 0.0) {  // the sequence's own field of view: focal lengths from it, principal point as resolved
    p.spec.hfovDeg = cam.hfovDeg;
    p.spec.fx = p.spec.fy = 0.0;
    p.spec.resolve(s.source + " /rig/hfov_deg");
  }
  const auto [pose, targetDepth] = aimRig(p.eye, centroid, cam.roll, cam.offsetFraction, cam.offsetAngle, p.spec);
  p.spec.focusDistance = s.camera.focusAtTarget ? targetDepth : 0.0;
  p.rig = LightFieldRig(p.spec, pose);
  p.cut = cam.cut;
  p.record = {{"azimuth_deg", az}, {"elevation_deg", cam.el}, {"distance_m", cam.dist}, {"roll_deg", cam.roll}, {"target_m", vec3(centroid)},
              {"focus_distance_m", p.spec.focusDistance}};
  if (cam.hfovDeg > 0.0) p.record["hfov_deg"] = cam.hfovDeg;
  if (s.camera.cutProbability > 0.0) p.record["cut"] = cam.cut;
  if (s.camera.lookOffset.max > 0.0 || cam.cut) p.record["look_offset"] = {{"fraction", cam.offsetFraction}, {"angle_deg", degreesFromRadians(cam.offsetAngle)}};
  return p;
}

// Why the rig `p` cannot take this frame, or nullptr when it can: the rig must lie inside the
// environment's bounds, keep clear of geometry, see every target's centre past opaque geometry,
// and hold every labelled part's bounding box (the bottle's cap included) inside every view with
// the scenario's margin; for a cut camera (p.cut), at least CameraSpec::cutMinInView of it.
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
    if (p.cut) {
      const double f = inViewFraction(b, poses[i], p.rig);
      if (f < 0.0) return "a target behind the rig";
      if (f < s.camera.cutMinInView) return "a cut target less than camera.cut_min_in_view inside a view";
      continue;
    }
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

}  // namespace prolit::sampling
