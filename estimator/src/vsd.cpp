#include <prolit/core/error.h>
#include <prolit/estimator/vsd.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace prolit::lit {

std::vector<float> renderModelDepth(const std::vector<Vec3d>& vertices, const std::vector<uint32_t>& indices, const Mat4d& cameraFromObject,
                                    const Mat3d& K, int width, int height) {
  if (width <= 0 || height <= 0) throw Error("", "renderModelDepth: the image is empty");
  if (indices.size() % 3 != 0) throw Error("", "renderModelDepth: the index count is not a multiple of 3");
  std::vector<double> zbuffer(size_t(width) * height, std::numeric_limits<double>::infinity());
  std::vector<Vec3d> cam(vertices.size());
  for (size_t i = 0; i < vertices.size(); ++i) cam[i] = cameraFromObject.topLeftCorner<3, 3>() * vertices[i] + cameraFromObject.topRightCorner<3, 1>();
  const double fx = K(0, 0), fy = K(1, 1), cx = K(0, 2), cy = K(1, 2);
  for (size_t t = 0; t + 2 < indices.size(); t += 3) {
    if (indices[t] >= cam.size() || indices[t + 1] >= cam.size() || indices[t + 2] >= cam.size())
      throw Error("", "renderModelDepth: a triangle names a vertex that does not exist");
    const Vec3d& a = cam[indices[t]];
    const Vec3d& b = cam[indices[t + 1]];
    const Vec3d& c = cam[indices[t + 2]];
    if (a.z() <= 1e-3 || b.z() <= 1e-3 || c.z() <= 1e-3) continue;
    const Vec2d pa(fx * a.x() / a.z() + cx, fy * a.y() / a.z() + cy), pb(fx * b.x() / b.z() + cx, fy * b.y() / b.z() + cy),
        pc(fx * c.x() / c.z() + cx, fy * c.y() / c.z() + cy);
    const double area = (pb - pa).x() * (pc - pa).y() - (pb - pa).y() * (pc - pa).x();
    if (area == 0.0) continue;  // seen edge-on: covers no pixel centre
    const Vec3d n = (b - a).cross(c - a);
    const double nDotA = n.dot(a);
    const int x0 = std::max(0, int(std::ceil(std::min({pa.x(), pb.x(), pc.x()})))), x1 = std::min(width - 1, int(std::floor(std::max({pa.x(), pb.x(), pc.x()}))));
    const int y0 = std::max(0, int(std::ceil(std::min({pa.y(), pb.y(), pc.y()})))), y1 = std::min(height - 1, int(std::floor(std::max({pa.y(), pb.y(), pc.y()}))));
    const double s = area > 0.0 ? 1.0 : -1.0;  // either facing
    auto edge = [](const Vec2d& p, const Vec2d& q, double x, double y) { return (q.x() - p.x()) * (y - p.y()) - (q.y() - p.y()) * (x - p.x()); };
    for (int y = y0; y <= y1; ++y)
      for (int x = x0; x <= x1; ++x) {
        // Inside or on an edge (a centre on a shared edge is drawn by both triangles, at the same depth).
        if (s * edge(pa, pb, x, y) < 0.0 || s * edge(pb, pc, x, y) < 0.0 || s * edge(pc, pa, x, y) < 0.0) continue;
        // The ray through the centre, d = ((x - cx) / fx, (y - cy) / fy, 1), meets the plane n.p = n.a at z = n.a / n.d.
        const double nDotD = n.x() * (x - cx) / fx + n.y() * (y - cy) / fy + n.z();
        if (nDotD == 0.0) continue;
        const double z = nDotA / nDotD;
        double& zb = zbuffer[size_t(y) * width + x];
        if (z > 0.0 && z < zb) zb = z;
      }
  }
  std::vector<float> depth(zbuffer.size(), 0.0f);
  for (size_t i = 0; i < zbuffer.size(); ++i)
    if (std::isfinite(zbuffer[i])) depth[i] = float(zbuffer[i]);
  return depth;
}

std::vector<double> vsdErrors(const std::vector<float>& depthEst, const std::vector<float>& depthGt, const std::vector<float>& depthTest,
                              int width, int height, const Mat3d& K, double delta, const std::vector<double>& taus, double diameter) {
  const size_t n = size_t(std::max(0, width)) * size_t(std::max(0, height));
  if (depthEst.size() != n || depthGt.size() != n || depthTest.size() != n)
    throw Error("", "vsdErrors: the depth images are not all width x height");
  // Distance along the ray of pixel (x, y) per unit of depth (bop_toolkit misc.depth_im_to_dist_im_fast).
  auto rayScale = [&](int x, int y) {
    const double u = (x - K(0, 2)) / K(0, 0), v = (y - K(1, 2)) / K(1, 1);
    return std::sqrt(u * u + v * v + 1.0);
  };
  int64_t unionCount = 0, complementCount = 0;
  std::vector<double> dists;  // |dist_gt - dist_est| over the intersection
  for (int y = 0; y < height; ++y)
    for (int x = 0; x < width; ++x) {
      const size_t i = size_t(y) * width + x;
      const double r = rayScale(x, y);
      const double test = depthTest[i] * r, gt = depthGt[i] * r, est = depthEst[i] * r;
      // bop19: visible where the model is drawn and not behind the scene by more than delta, or
      // where the scene has no measurement; the estimate is also visible wherever the truth is and
      // the estimate is drawn (Hodan et al. 2016, eq. 14).
      const bool visibleGt = gt > 0.0 && (gt - test <= delta || depthTest[i] == 0.0f);
      const bool visibleEst = est > 0.0 && (est - test <= delta || depthTest[i] == 0.0f || visibleGt);
      if (!visibleGt && !visibleEst) continue;
      ++unionCount;
      if (visibleGt && visibleEst) {
        double d = std::abs(gt - est);
        if (diameter > 0.0) d /= diameter;
        dists.push_back(d);
      } else {
        ++complementCount;
      }
    }
  std::vector<double> errors;
  for (double tau : taus) {
    if (unionCount == 0) {
      errors.push_back(1.0);
      continue;
    }
    int64_t costs = 0;
    for (double d : dists) costs += d >= tau;
    errors.push_back(double(costs + complementCount) / double(unionCount));
  }
  return errors;
}

}  // namespace prolit::lit
