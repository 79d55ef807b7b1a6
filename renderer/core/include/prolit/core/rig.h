#pragma once
// LightFieldRig: the single definition of light-field view geometry, used by the renderer, the
// label builder, the writers and the estimator.
//
// Conventions (docs/conventions.md):
//  - Camera frames are OpenCV: x right, y down, z forward. Lengths in metres.
//  - Views form a rows x cols grid with parallel optical axes and identical rotation. View
//    k = row * cols + col; row 0 is the top row, col 0 the left column as seen by the camera.
//    View (row, col) sits at offset ((col - (cols-1)/2) * b, (row - (rows-1)/2) * b, 0) in the
//    centre-camera frame (so row 0 is at negative y, i.e. up). The centre view defines the rig frame.
//  - Pixel coordinates are OpenCV's: integer (u, v) is the centre of pixel column u, row v; the
//    image spans [-0.5, W-0.5] x [-0.5, H-0.5].
//  - With a focus distance Z_f > 0 each view's principal point is shifted by fx * offset / Z_f
//    (HCI shifted sensor), so points at depth Z_f have zero disparity. Z_f = 0 means plain parallel.
//  - Disparity d(Z) = fx * b * (1/Z - 1/Z_f) px: a point at depth Z moves by -d px in u per +1 col.
// Thread safety: immutable after construction; safe to share.
#include <prolit/core/math.h>

#include <cstdint>
#include <string>

namespace prolit {

/// Largest light field (views x width x height) a rig may have: more would not fit in memory.
inline constexpr int64_t kMaxLightFieldPixels = int64_t(1) << 28;
/// Largest world coordinate (metres) accepted for a camera: beyond it float rays lose all precision.
inline constexpr double kMaxWorldCoordinate = 1e6;

struct RigSpec {
  int rows = 5;
  int cols = 5;
  double baseline = 0.001;  ///< metres between adjacent views
  int width = 224;
  int height = 224;
  double fx = 0.0, fy = 0.0;  ///< focal lengths in pixels; 0 = derive from hfovDeg
  double cx = -1.0, cy = -1.0;  ///< centre-view principal point; < 0 = image centre ((W-1)/2)
  double hfovDeg = 40.0;       ///< horizontal field of view, used when fx == 0
  double focusDistance = 0.0;  ///< metres; 0 = parallel (no shift)

  /// Fills derived fields (fx/fy from the FOV, cx/cy) and validates; throws prolit::Error naming
  /// `where` and the bad field.
  void resolve(const std::string& where);
};

class LightFieldRig {
 public:
  LightFieldRig() = default;
  /// `spec` must be resolved; `worldFromCamera` is the centre view's pose (OpenCV frame, rigid).
  LightFieldRig(const RigSpec& spec, const Mat4d& worldFromCamera);

  const RigSpec& spec() const { return spec_; }
  int viewCount() const { return spec_.rows * spec_.cols; }
  int viewIndex(int row, int col) const { return row * spec_.cols + col; }
  int rowOf(int view) const { return view / spec_.cols; }
  int colOf(int view) const { return view % spec_.cols; }
  int centreView() const { return viewIndex(spec_.rows / 2, spec_.cols / 2); }
  /// "view_r{row}_c{col}".
  std::string viewName(int view) const;

  /// Optical centre of view k in the centre-camera frame (metres).
  Vec3d viewOffset(int view) const;
  /// Intrinsic matrix of view k (OpenCV pixel convention), including the focus shift.
  Mat3d intrinsics(int view) const;
  const Mat4d& worldFromCamera() const { return worldFromCamera_; }
  /// Pose of view k: same rotation as the centre view, translated by viewOffset(k).
  Mat4d worldFromView(int view) const;

  /// Projects a point given in the centre-camera frame into view k; returns pixel (u, v).
  /// Requires p.z() > 0.
  Vec2d project(int view, const Vec3d& pCentreCamera) const;
  /// Disparity in pixels between adjacent views for depth z (metres), HCI sign.
  double disparityFromDepth(double z) const;
  double depthFromDisparity(double d) const;  ///< throws prolit::Error for a rig without baseline

 private:
  RigSpec spec_;
  Mat4d worldFromCamera_ = Mat4d::Identity();
};

/// Camera pose looking from `eye` at `target` (OpenCV frame: z towards the target, y down, x
/// right), with `up` the world up direction. Throws prolit::Error if eye == target or up is
/// parallel to the view direction.
Mat4d lookAtWorldFromCamera(const Vec3d& eye, const Vec3d& target, const Vec3d& up);

/// glTF/OpenGL cameras look down -z with y up; OpenCV = glTF * diag(1, -1, -1).
Mat4d openCvFromGltfCamera(const Mat4d& worldFromGltfCamera);

}  // namespace prolit
