// Rig geometry against hand-derived values: view order, offsets, focus shift and disparity.
#include <prolit/core/error.h>
#include <prolit/core/rig.h>

#include <gtest/gtest.h>

namespace prolit {
namespace {

LightFieldRig makeRig(double focus = 0.0) {
  RigSpec spec;
  spec.focusDistance = focus;
  spec.resolve("test");
  return LightFieldRig(spec, Mat4d::Identity());
}

TEST(LightFieldRig, FocalLengthFromFovMatchesBlenderRig) {
  // 224 px over a 40 degree horizontal FOV: fx = 112 / tan(20 deg) = 307.7175 (Blender sidecar).
  const LightFieldRig rig = makeRig();
  EXPECT_NEAR(rig.spec().fx, 307.7175, 1e-3);
  EXPECT_DOUBLE_EQ(rig.spec().cx, 111.5);  // OpenCV: integer coordinates are pixel centres
}

TEST(LightFieldRig, ViewZeroIsTopLeftAndIndexIsRowMajor) {
  const LightFieldRig rig = makeRig();
  EXPECT_EQ(rig.viewCount(), 25);
  EXPECT_EQ(rig.centreView(), 12);
  EXPECT_EQ(rig.viewIndex(1, 3), 8);
  EXPECT_EQ(rig.viewName(8), "view_r1_c3");
  // Top-left view: left is -x and up is -y in the OpenCV frame.
  const Vec3d o0 = rig.viewOffset(0);
  EXPECT_NEAR(o0.x(), -0.002, 1e-15);
  EXPECT_NEAR(o0.y(), -0.002, 1e-15);
  EXPECT_EQ(rig.viewOffset(12), Vec3d::Zero());
}

TEST(LightFieldRig, AdjacentViewDisparityIsFocalTimesBaselineOverDepth) {
  const LightFieldRig rig = makeRig();
  const Vec3d p(0.01, -0.02, 0.4);
  const double du = rig.project(rig.viewIndex(2, 3), p).x() - rig.project(rig.viewIndex(2, 2), p).x();
  EXPECT_NEAR(-du, rig.spec().fx * 0.001 / 0.4, 1e-9);
  EXPECT_NEAR(rig.disparityFromDepth(0.4), rig.spec().fx * 0.001 / 0.4, 1e-12);
  EXPECT_NEAR(rig.depthFromDisparity(rig.disparityFromDepth(0.37)), 0.37, 1e-12);
}

TEST(LightFieldRig, FocusShiftGivesZeroDisparityAtFocusPlane) {
  const LightFieldRig rig = makeRig(0.5);
  const Vec3d p(0.03, 0.01, 0.5);
  const Vec2d c = rig.project(rig.centreView(), p);
  for (int v = 0; v < rig.viewCount(); ++v) EXPECT_LT((rig.project(v, p) - c).norm(), 1e-9) << "view " << v;
  // Off the focus plane: d = f b (1/Z - 1/Zf).
  const Vec3d q(0.0, 0.0, 0.3);
  const double du = rig.project(rig.viewIndex(2, 3), q).x() - rig.project(rig.viewIndex(2, 2), q).x();
  EXPECT_NEAR(-du, rig.spec().fx * 0.001 * (1 / 0.3 - 1 / 0.5), 1e-9);
}

TEST(LightFieldRig, LookAtPointsZAtTargetWithYDown) {
  const Mat4d m = lookAtWorldFromCamera(Vec3d(0, 0, 1), Vec3d(0, 0, 0), Vec3d(0, 1, 0));
  EXPECT_LT((m.block<3, 1>(0, 2) - Vec3d(0, 0, -1)).norm(), 1e-12);  // forward
  EXPECT_LT((m.block<3, 1>(0, 1) - Vec3d(0, -1, 0)).norm(), 1e-12);  // y down = world -y
  EXPECT_LT((m.block<3, 1>(0, 0) - Vec3d(1, 0, 0)).norm(), 1e-12);   // x right = world +x
  EXPECT_NEAR((m.topLeftCorner<3, 3>().determinant()), 1.0, 1e-12);
  EXPECT_THROW(lookAtWorldFromCamera(Vec3d(0, 1, 0), Vec3d(0, 0, 0), Vec3d(0, 1, 0)), Error);
}

TEST(LightFieldRig, GltfCameraConvertsToOpenCvByFlippingYAndZ) {
  const Mat4d gl = Mat4d::Identity();  // glTF camera looks down -z with +y up
  const Mat4d cv = openCvFromGltfCamera(gl);
  EXPECT_LT((cv.block<3, 1>(0, 2) - Vec3d(0, 0, -1)).norm(), 1e-12);
  EXPECT_LT((cv.block<3, 1>(0, 1) - Vec3d(0, -1, 0)).norm(), 1e-12);
}

TEST(RigSpec, RejectsImpossibleValuesWithTheFieldName) {
  RigSpec s;
  s.rows = 0;
  try {
    s.resolve("scene.json");
    FAIL();
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("scene.json"), std::string::npos);
    EXPECT_NE(std::string(e.what()).find("rows"), std::string::npos);
  }
  RigSpec f;
  f.hfovDeg = 200;
  EXPECT_THROW(f.resolve("x"), Error);
}

}  // namespace
}  // namespace prolit
