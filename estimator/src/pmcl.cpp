#include <prolit/estimator/pmcl.h>

#include <prolit/core/error.h>

#include <algorithm>
#include <chrono>
#include <cmath>

namespace prolit::lit {

void PmclOptions::check() const {
  if (!(searchSize >= 0.01 && searchSize <= 5.0)) fail("pmcl", "search size {} m is outside [0.01, 5] m", searchSize);
  if (!(depthStep >= 0.001 && depthStep <= 0.5 * searchSize))
    fail("pmcl", "depth step {} m is outside [0.001 m, half the {} m search size]", depthStep, searchSize);
}

SurfacePoints surfacePoints(const ObjectModel& model, int targetPoints) {
  SurfacePoints s;
  const std::vector<Vec3f>& v = model.surfaceVertices;
  const std::vector<uint32_t>& index = model.surfaceIndices;
  auto corner = [&](size_t i) { return v[index[i]].cast<double>(); };
  double signedVolume = 0.0, area = 0.0;
  for (size_t i = 0; i + 2 < index.size(); i += 3) {
    area += 0.5 * (corner(i + 1) - corner(i)).cross(corner(i + 2) - corner(i)).norm();
    signedVolume += corner(i).dot(corner(i + 1).cross(corner(i + 2))) / 6.0;
  }
  // Each triangle split into m x m equal sub-triangles with m = its longest edge / spacing, the
  // spacing chosen for about `targetPoints` points: their centroids sample the surface uniformly.
  const double spacing = std::sqrt(std::max(area, 1e-12) / std::max(1, targetPoints));
  for (size_t i = 0; i + 2 < index.size(); i += 3) {
    const Vec3d a = corner(i), b = corner(i + 1), c = corner(i + 2);
    const Vec3d n = (b - a).cross(c - a);
    if (!(n.norm() > 0.0)) continue;
    const double edge = std::max({(b - a).norm(), (c - b).norm(), (a - c).norm()});
    const int m = std::clamp(int(std::ceil(edge / spacing)), 1, 64);
    const double subArea = 0.5 * n.norm() / double(m * m);
    auto add = [&](double u, double w) {
      s.point.push_back(a + u * (b - a) + w * (c - a));
      s.normal.push_back(n.normalized());
      s.weight.push_back(subArea);
    };
    for (int p = 0; p < m; ++p)
      for (int q = 0; p + q < m; ++q) {
        add((p + 1.0 / 3) / m, (q + 1.0 / 3) / m);                   // upward sub-triangle
        if (p + q < m - 1) add((p + 2.0 / 3) / m, (q + 2.0 / 3) / m);  // downward one
      }
  }
  s.twoSided = !model.closedSurfaceMesh;
  if (!s.twoSided && signedVolume < 0.0)  // wound inwards: flip to outward normals
    for (Vec3d& n : s.normal) n = -n;
  return s;
}

double pmclScore(const SurfacePoints& surface, const DepthLikelihoodVolume& vol, const Mat3d& K, const Mat4d& cameraFromObject) {
  const Mat3d R = cameraFromObject.topLeftCorner<3, 3>();
  const Vec3d t = cameraFromObject.topRightCorner<3, 1>();
  double sum = 0.0, facing = 0.0;
  for (size_t i = 0; i < surface.point.size(); ++i) {
    const Vec3d p = R * surface.point[i] + t;
    // The camera sits at the origin: a point faces it when its normal points against the ray.
    if (!(p.z() > 1e-6) || (!surface.twoSided && (R * surface.normal[i]).dot(p) >= 0.0)) continue;
    facing += surface.weight[i];
    sum += surface.weight[i] * vol.at(int(std::lround(K(0, 0) * p.x() / p.z() + K(0, 2))), int(std::lround(K(1, 1) * p.y() / p.z() + K(1, 2))), p.z());
  }
  return facing > 0.0 ? sum / facing : 0.0;
}

std::vector<ObjectEstimate> estimateFramePmcl(const io::FrameRecord& frame, int64_t frameIndex, const std::vector<Detection>& detections,
                                              const ModelSet& models, const EstimatorOptions& options, const PmclOptions& pmcl) {
  pmcl.check();
  // PMCL scores poses by the light field's depth likelihood, which parallax alone gives: one view
  // has none, and every pose would score the same (1.0 was reported).
  if (frame.rig.viewCount() < 2)
    fail(frame.dir.string(), "PMCL needs a light field of at least two views (its depth likelihood comes from parallax); this one has {}",
         frame.rig.viewCount());
  std::vector<ObjectEstimate> out;
  if (detections.empty()) return out;
  const LightFieldImages lf = loadLightField(frame);
  const Mat3d K = frame.rig.intrinsics(frame.rig.centreView());
  const int w = lf.width, h = lf.height;
  for (size_t i = 0; i < detections.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    const Detection& d = detections[i];
    const auto truth = std::find_if(frame.objects.begin(), frame.objects.end(), [&](const io::FrameObject& o) { return o.instanceId == d.instanceId; });
    if (d.instanceId == 0 || truth == frame.objects.end())
      fail((frame.dir / "frame.json").string(), "PMCL needs each object's ground-truth label and location (--stage1 oracle)");
    const ObjectModel& model = models.get(d.className);
    const Vec3d centre = truth->cameraRotationFromObject * truth->centreObject + truth->cameraFromObjectT;
    const double half = 0.5 * pmcl.searchSize;
    // The cube's image region (its corners projected; corners behind the camera give the whole width).
    Box roi{w, h, -1, -1};
    bool behind = false;
    for (int corner = 0; corner < 8; ++corner) {
      const Vec3d p = centre + half * Vec3d(corner & 1 ? 1 : -1, corner & 2 ? 1 : -1, corner & 4 ? 1 : -1);
      if (p.z() < 1e-3) {
        behind = true;
        continue;
      }
      const double u = K(0, 0) * p.x() / p.z() + K(0, 2), v = K(1, 1) * p.y() / p.z() + K(1, 2);
      roi.x0 = std::min(roi.x0, int(std::floor(std::clamp(u, -1.0, double(w))))), roi.x1 = std::max(roi.x1, int(std::ceil(std::clamp(u, -1.0, double(w)))));
      roi.y0 = std::min(roi.y0, int(std::floor(std::clamp(v, -1.0, double(h))))), roi.y1 = std::max(roi.y1, int(std::ceil(std::clamp(v, -1.0, double(h)))));
    }
    if (behind) roi = Box{0, 0, w - 1, h - 1};
    std::vector<double> depths;
    const double z0 = std::max(0.01, centre.z() - half);
    const int planes = std::max(2, int(std::floor((centre.z() + half - z0) / pmcl.depthStep + 1e-9)) + 1);
    for (int k = 0; k < planes; ++k) depths.push_back(z0 + pmcl.depthStep * k);  // uniform, as the volume requires
    DlvOptions dlv = options.dlv;
    dlv.adaptiveSigma = pmcl.adaptiveSigma;
    const DepthLikelihoodVolume vol = depthLikelihoodVolume(lf, roi, depths, dlv);
    PoseFilterOptions fo = options.filter;
    fo.seed = detectionSeed(options.filter.seed, frameIndex, i);
    ObjectEstimate e;
    e.detection = d;
    const SurfacePoints surface = surfacePoints(model);
    e.pose = runPoseFilter(model, particlesInBox(centre, Vec3d::Constant(half), fo), fo,
                           [&](const Mat4d& pose) { return pmclScore(surface, vol, K, pose); });
    e.depthFromDlv = (e.pose.cameraFromObject * model.centre().homogeneous()).z();  // PMCL's depth is the pose's
    e.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    out.push_back(std::move(e));
  }
  return out;
}

}  // namespace prolit::lit
