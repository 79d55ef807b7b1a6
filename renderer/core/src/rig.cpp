#include <prolit/core/error.h>
#include <prolit/core/rig.h>

#include <fmt/format.h>

#include <cmath>

namespace prolit {

void RigSpec::resolve(const std::string& where) {
  // Every number is bounded before it is multiplied or reaches Embree: rows * cols must not
  // overflow, and 1e308 or 1e-300 must fail here with the field's name, not abort in the tracer.
  if (rows < 1 || cols < 1 || rows > 1024 || cols > 1024) fail(where, "rig rows and cols must be in [1, 1024] (got {} x {})", rows, cols);
  if (rows * cols > 1024) fail(where, "rig has {} views; at most 1024 are supported", rows * cols);
  if (width < 1 || height < 1 || width > 16384 || height > 16384)
    fail(where, "rig width/height must be in [1, 16384] (got {} x {})", width, height);
  if (int64_t(width) * height * rows * cols > kMaxLightFieldPixels)
    fail(where, "{} views of {} x {} px are {} pixels, more than the limit of {} (memory)", rows * cols, width, height,
         int64_t(width) * height * rows * cols, kMaxLightFieldPixels);
  if (!std::isfinite(baseline) || baseline < 0.0 || baseline > 10.0)
    fail(where, "rig baseline must be in [0, 10] metres (got {})", baseline);
  if (rows * cols > 1 && !(baseline >= 1e-6))
    fail(where, "rig baseline must be >= 1e-6 metres for more than one view (got {}; depth from disparity needs it)", baseline);
  if (!std::isfinite(focusDistance) || !(focusDistance == 0.0 || (focusDistance >= 1e-3 && focusDistance <= 1e6)))
    fail(where, "rig focus_distance must be 0 (parallel) or in [0.001, 1e6] metres (got {})", focusDistance);
  if (fx <= 0.0) {
    if (!(hfovDeg > 0.0 && hfovDeg < 179.0)) fail(where, "rig hfov_deg must be in (0, 179) (got {})", hfovDeg);
    fx = 0.5 * width / std::tan(radiansFromDegrees(0.5 * hfovDeg));
  }
  if (fy <= 0.0) fy = fx;
  if (!std::isfinite(fx) || !std::isfinite(fy) || fx < 1e-2 || fy < 1e-2 || fx > 1e7 || fy > 1e7)
    fail(where, "rig focal lengths must be in [0.01, 1e7] px (got fx {}, fy {})", fx, fy);
  if (cx < 0.0) cx = 0.5 * (width - 1);
  if (cy < 0.0) cy = 0.5 * (height - 1);
  if (!std::isfinite(cx) || !std::isfinite(cy) || cx > 10.0 * width || cy > 10.0 * height)
    fail(where, "rig principal point ({}, {}) is not finite or far outside the {} x {} image", cx, cy, width, height);
}

LightFieldRig::LightFieldRig(const RigSpec& spec, const Mat4d& worldFromCamera)
    : spec_(spec), worldFromCamera_(worldFromCamera) {
  PROLIT_CHECK(spec_.fx > 0.0 && spec_.fy > 0.0, "rig spec must be resolved");
}

std::string LightFieldRig::viewName(int view) const { return fmt::format("view_r{}_c{}", rowOf(view), colOf(view)); }

Vec3d LightFieldRig::viewOffset(int view) const {
  const double cr = 0.5 * (spec_.rows - 1), cc = 0.5 * (spec_.cols - 1);
  return Vec3d((colOf(view) - cc) * spec_.baseline, (rowOf(view) - cr) * spec_.baseline, 0.0);
}

Mat3d LightFieldRig::intrinsics(int view) const {
  const Vec3d o = viewOffset(view);
  double cx = spec_.cx, cy = spec_.cy;
  if (spec_.focusDistance > 0.0) {
    cx += spec_.fx * o.x() / spec_.focusDistance;
    cy += spec_.fy * o.y() / spec_.focusDistance;
  }
  Mat3d k;
  k << spec_.fx, 0.0, cx, 0.0, spec_.fy, cy, 0.0, 0.0, 1.0;
  return k;
}

Mat4d LightFieldRig::worldFromView(int view) const {
  Mat4d cameraFromView = Mat4d::Identity();
  cameraFromView.topRightCorner<3, 1>() = viewOffset(view);
  return worldFromCamera_ * cameraFromView;
}

Vec2d LightFieldRig::project(int view, const Vec3d& p) const {
  const Vec3d q = p - viewOffset(view);
  const Mat3d k = intrinsics(view);
  return Vec2d(k(0, 0) * q.x() / q.z() + k(0, 2), k(1, 1) * q.y() / q.z() + k(1, 2));
}

double LightFieldRig::disparityFromDepth(double z) const {
  const double invFocus = spec_.focusDistance > 0.0 ? 1.0 / spec_.focusDistance : 0.0;
  return spec_.fx * spec_.baseline * (1.0 / z - invFocus);
}

double LightFieldRig::depthFromDisparity(double d) const {
  // A one-view rig may have no baseline (spec.resolve allows 0 only then): no depth from disparity.
  if (!(spec_.baseline > 0.0)) fail("rig", "depth from disparity needs a baseline > 0 (this rig has {} m)", spec_.baseline);
  const double invFocus = spec_.focusDistance > 0.0 ? 1.0 / spec_.focusDistance : 0.0;
  return 1.0 / (d / (spec_.fx * spec_.baseline) + invFocus);
}

Mat4d lookAtWorldFromCamera(const Vec3d& eye, const Vec3d& target, const Vec3d& up) {
  if (!eye.allFinite() || !target.allFinite() || !up.allFinite() || eye.cwiseAbs().maxCoeff() > kMaxWorldCoordinate ||
      target.cwiseAbs().maxCoeff() > kMaxWorldCoordinate)
    fail("look-at", "eye, target and up must be finite and within {} m of the origin", kMaxWorldCoordinate);
  const Vec3d forward = target - eye;
  if (forward.norm() < 1e-12) fail("look-at", "eye and target coincide");
  const Vec3d z = forward.normalized();
  const Vec3d xRaw = z.cross(up);  // right = forward x up; then y = z x x points down
  if (xRaw.norm() < 1e-9) fail("look-at", "up vector is parallel to the viewing direction");
  const Vec3d x = xRaw.normalized();
  const Vec3d y = z.cross(x);
  Mat4d m = Mat4d::Identity();
  m.block<3, 1>(0, 0) = x;
  m.block<3, 1>(0, 1) = y;
  m.block<3, 1>(0, 2) = z;
  m.block<3, 1>(0, 3) = eye;
  return m;
}

Mat4d openCvFromGltfCamera(const Mat4d& worldFromGltfCamera) {
  Mat4d flip = Mat4d::Identity();
  flip(1, 1) = -1.0;
  flip(2, 2) = -1.0;
  return worldFromGltfCamera * flip;
}

}  // namespace prolit
