#pragma once
// Eigen aliases and small vector helpers shared by every prolit library.
// Units: SI metres for lengths, radians for angles unless a name ends in Deg.
#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cmath>
#include <numbers>

namespace prolit {

using Vec2f = Eigen::Vector2f;
using Vec3f = Eigen::Vector3f;
using Vec4f = Eigen::Vector4f;
using Vec2d = Eigen::Vector2d;
using Vec3d = Eigen::Vector3d;
using Vec4d = Eigen::Vector4d;
using Mat3f = Eigen::Matrix3f;
using Mat4f = Eigen::Matrix4f;
using Mat3d = Eigen::Matrix3d;
using Mat4d = Eigen::Matrix4d;
using Quatd = Eigen::Quaterniond;
/// Linear RGB triple (radiance, reflectance, ...). Component-wise arithmetic.
using Rgb = Eigen::Array3f;

inline constexpr float kPi = std::numbers::pi_v<float>;
inline constexpr float kInvPi = 1.0f / kPi;

inline float degToRad(float deg) { return deg * (kPi / 180.0f); }
/// Double-precision conversions (sampling, rig set-up, records): the one definition of each.
inline double radiansFromDegrees(double deg) { return deg * std::numbers::pi / 180.0; }
inline double degreesFromRadians(double rad) { return rad * 180.0 / std::numbers::pi; }

/// Orthonormal basis around unit vector n (Duff et al. 2017, branchless).
inline void orthonormalBasis(const Vec3f& n, Vec3f& t, Vec3f& b) {
  const float sign = std::copysign(1.0f, n.z());
  const float a = -1.0f / (sign + n.z());
  const float c = n.x() * n.y() * a;
  t = Vec3f(1.0f + sign * n.x() * n.x() * a, sign * c, -sign * n.x());
  b = Vec3f(c, sign + n.y() * n.y() * a, -n.y());
}

inline float luminance(const Rgb& c) { return 0.2126f * c.x() + 0.7152f * c.y() + 0.0722f * c.z(); }

inline bool allFinite(const Rgb& c) { return std::isfinite(c.x()) && std::isfinite(c.y()) && std::isfinite(c.z()); }

/// Transforms a point by a rigid/affine 4x4 (row 3 assumed 0 0 0 1).
inline Vec3f transformPoint(const Mat4f& m, const Vec3f& p) {
  return m.topLeftCorner<3, 3>() * p + m.topRightCorner<3, 1>();
}

}  // namespace prolit
