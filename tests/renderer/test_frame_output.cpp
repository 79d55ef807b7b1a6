// The written frame read back with independent readers (nlohmann-json, OpenImageIO): poses and
// intrinsics in frame.json project the object's own mesh onto the pixels its instance id labels,
// and the view geometry in the file is the 5x5, 1 mm grid it claims to be.
#include "test_scenes.h"

#include <prolit/core/error.h>
#include <prolit/renderer/frame_writer.h>
#include <prolit/renderer/render.h>
#include <prolit/scenes/glassware.h>
#include <prolit/testing/temp_dir.h>

#include <OpenImageIO/imageio.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include <filesystem>
#include <fstream>
#include <string>

namespace prolit {
namespace {

using namespace prolit::testing;
namespace fs = std::filesystem;

template <typename T>
std::vector<T> readImage(const fs::path& p, OIIO::TypeDesc type, int& w, int& h) {
  auto in = OIIO::ImageInput::open(p.string());
  EXPECT_TRUE(in) << p;
  if (!in) return {};
  w = in->spec().width;
  h = in->spec().height;
  std::vector<T> data(size_t(w) * h * in->spec().nchannels);
  EXPECT_TRUE(in->read_image(0, 0, 0, in->spec().nchannels, type, data.data()));
  return data;
}

Mat3d mat3(const nlohmann::json& j) {
  Mat3d m;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) m(r, c) = j[r][c].get<double>();
  return m;
}

// A tall cup (class 2) standing on a 2 m grey plane under a uniform sky: both tests' scene.
SceneDesc cupOnPlane(const Mat4f& cupPose, int segments) {
  SceneDesc s;
  s.textures.push_back(smoothTexture(128));
  addObject(s, makeGlassware("tall_cup", segments), addMaterial(s, glass()), cupPose, 2);
  addObject(s, makeQuad(Vec2f(2, 2)), addMaterial(s, diffuse(Rgb::Ones(), 0)), Mat4f::Identity());
  s.environment.color = Rgb::Constant(0.5f);
  finalizeScene(s);
  return s;
}

// `spec` resolved and looking at the cup from above and in front (both tests' camera).
LightFieldRig rigLookingAtCup(RigSpec spec) {
  spec.resolve("test");
  return LightFieldRig(spec, lookAtWorldFromCamera(Vec3d(0.05, 0.2, 0.3), Vec3d(0, 0.06, 0), Vec3d(0, 1, 0)));
}

TEST(FrameOutput, PosesAndIntrinsicsProjectTheMeshOntoItsInstanceMask) {
  Mat4f cupPose = translation(0.01f, 0.0005f, -0.02f);
  cupPose.topLeftCorner<3, 3>() = Eigen::AngleAxisf(0.3f, Vec3f(0.2f, 1.0f, 0.1f).normalized()).toRotationMatrix();
  const SceneDesc s = cupOnPlane(cupPose, 64);
  const CompiledScene scene(s, 0);
  RigSpec spec;
  spec.width = 96;
  spec.height = 80;
  spec.focusDistance = 0.35;
  const LightFieldRig rig = rigLookingAtCup(spec);
  RenderSettings st;
  st.spp = 1;
  const LightFieldImage img = renderLightField(scene, rig, st);
  const testing::TempDir scratch("frame_output");
  const fs::path dir = scratch / "frame";
  writeFrame(dir.string(), s, rig, img, st, FrameWriteOptions{});

  nlohmann::json frame;
  std::ifstream(dir / "frame.json") >> frame;
  ASSERT_EQ(frame["views"].size(), 25u);
  const nlohmann::json& cup = frame["objects"][0];
  ASSERT_EQ(cup["class_id"], 2);
  const nlohmann::json& pose = cup["pose_camera_from_object"];
  const Mat3d R = mat3(pose["R"]);
  const Vec3d t(pose["t_m"][0].get<double>(), pose["t_m"][1].get<double>(), pose["t_m"][2].get<double>());
  const nlohmann::json& centreView = frame["views"][12];
  ASSERT_EQ(centreView["name"], "view_r2_c2");
  const Mat3d K = mat3(centreView["K"]);

  int w, h;
  const auto ids = readImage<uint16_t>(dir / "labels/view_r2_c2_instance.png", OIIO::TypeDesc::UINT16, w, h);
  const auto depth = readImage<float>(dir / "labels/view_r2_c2_depth.exr", OIIO::TypeDesc::FLOAT, w, h);
  ASSERT_EQ(w, 96);
  ASSERT_EQ(h, 80);
  int visible = 0, mismatched = 0;
  for (const Vec3f& v : s.meshes[0].positions) {  // the object's own geometry, object frame
    if (v.y() < 0.004f) continue;  // the base touches the floor: depth cannot tell them apart there
    const Vec3d pc = R * v.cast<double>() + t;
    const Vec3d uvw = K * pc;
    const int u = int(std::lround(uvw.x() / uvw.z())), vv = int(std::lround(uvw.y() / uvw.z()));
    if (u < 0 || vv < 0 || u >= w || vv >= h) continue;
    const size_t i = size_t(vv) * w + u;
    if (std::abs(depth[i] - pc.z()) > 0.002) continue;  // hidden or at a silhouette: not checkable
    ++visible;
    mismatched += ids[i] != cup["instance_id"].get<int>();
  }
  EXPECT_GT(visible, 200);
  EXPECT_LT(mismatched, visible / 50) << mismatched << " of " << visible << " visible vertices land off the mask";

  // The centre point is the projection of the bounding-box centre in every view.
  const Vec3d cObj(cup["centre_object_m"][0].get<double>(), cup["centre_object_m"][1].get<double>(), cup["centre_object_m"][2].get<double>());
  const Vec3d cCam = R * cObj + t;
  const Vec3d proj = K * cCam;
  EXPECT_NEAR(cup["centre_2d_per_view"][12][0].get<double>(), proj.x() / proj.z(), 1e-6);
  EXPECT_NEAR(cup["centre_2d_per_view"][12][1].get<double>(), proj.y() / proj.z(), 1e-6);

  // View geometry: one rotation, optical centres on a 1 mm grid, row 0 above row 1 (camera -y).
  auto pose4 = [&](int k) {
    Mat4d m;
    for (int r = 0; r < 4; ++r)
      for (int c = 0; c < 4; ++c) m(r, c) = frame["views"][k]["world_from_camera"][r][c].get<double>();
    return m;
  };
  const Mat4d c12 = pose4(12);
  for (int k = 0; k < 25; ++k) {
    const Mat4d m = pose4(k);
    EXPECT_LT((m.topLeftCorner<3, 3>() - c12.topLeftCorner<3, 3>()).norm(), 1e-12);
    const Vec3d offset = c12.topLeftCorner<3, 3>().transpose() * (m.topRightCorner<3, 1>() - c12.topRightCorner<3, 1>());
    EXPECT_NEAR(offset.x(), 0.001 * (k % 5 - 2), 1e-9);
    EXPECT_NEAR(offset.y(), 0.001 * (k / 5 - 2), 1e-9);
    EXPECT_NEAR(offset.z(), 0.0, 1e-9);
  }
  // A point on the focus plane projects to the same pixel in every view.
  const Vec3d onFocus(0.01, -0.02, 0.35);
  const Vec3d world = c12.topLeftCorner<3, 3>() * onFocus + c12.topRightCorner<3, 1>();
  for (int k = 0; k < 25; ++k) {
    const Mat4d m = pose4(k);
    const Vec3d q = mat3(frame["views"][k]["K"]) * (m.topLeftCorner<3, 3>().transpose() * (world - m.topRightCorner<3, 1>()));
    EXPECT_NEAR(q.x() / q.z(), (K * onFocus).x() / onFocus.z(), 1e-6) << k;
    EXPECT_NEAR(q.y() / q.z(), (K * onFocus).y() / onFocus.z(), 1e-6) << k;
  }
}

// --png-level: zlib's level changes the PNG bytes, never the pixels. Independent truths: the
// pixels as OpenImageIO decodes them, and level 0's "stored" deflate, which cannot be smaller than
// the raw rows it stores.
TEST(FrameOutput, PngLevelChangesTheBytesNotThePixels) {
  const SceneDesc s = cupOnPlane(translation(0.0f, 0.0f, -0.02f), 32);
  const CompiledScene scene(s, 0);
  RigSpec spec;
  spec.rows = spec.cols = 3;
  spec.width = 40;
  spec.height = 32;
  const LightFieldRig rig = rigLookingAtCup(spec);
  RenderSettings st;
  st.spp = 2;
  const LightFieldImage img = renderLightField(scene, rig, st);
  const testing::TempDir scratch("png_level");
  const fs::path& root = scratch.path();
  auto written = [&](int level) {
    FrameWriteOptions o;
    o.pngLevel = level;
    const fs::path dir = root / std::to_string(level);
    writeFrame(dir.string(), s, rig, img, st, o);
    return dir;
  };
  const fs::path stored = written(0), usual = written(io::kDefaultPngLevel), smallest = written(9);
  const std::vector<std::string> files{"view_r0_c0.png", "view_r1_c1.png", "labels/view_r1_c1_segmentation.png"};
  for (const std::string& f : files) {
    int w = 0, h = 0;
    const auto a = readImage<uint8_t>(stored / f, OIIO::TypeDesc::UINT8, w, h);
    EXPECT_EQ(a, readImage<uint8_t>(usual / f, OIIO::TypeDesc::UINT8, w, h)) << f;
    EXPECT_EQ(a, readImage<uint8_t>(smallest / f, OIIO::TypeDesc::UINT8, w, h)) << f;
  }
  int w = 0, h = 0;
  const auto ids = readImage<uint16_t>(stored / "labels/view_r1_c1_instance.png", OIIO::TypeDesc::UINT16, w, h);
  EXPECT_EQ(ids, readImage<uint16_t>(smallest / "labels/view_r1_c1_instance.png", OIIO::TypeDesc::UINT16, w, h));
  const auto size = [](const fs::path& p) { return fs::file_size(p); };
  EXPECT_GE(size(stored / "view_r1_c1.png"), uintmax_t(40 * 32 * 3));  // every byte of every row, plus filter bytes
  EXPECT_LT(size(smallest / "view_r1_c1.png"), size(stored / "view_r1_c1.png"));
  EXPECT_NE(size(stored / "labels/view_r1_c1_segmentation.png"), size(usual / "labels/view_r1_c1_segmentation.png"));
  // Outside zlib's range: an error naming the file, and no frame folder left behind.
  FrameWriteOptions bad;
  bad.pngLevel = 10;
  try {
    writeFrame((root / "bad").string(), s, rig, img, st, bad);
    ADD_FAILURE() << "level 10 was accepted";
  } catch (const Error& e) {
    EXPECT_NE(std::string(e.what()).find("PNG compression level 10 outside [0, 9]"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find(".png"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(root / "bad"));
}

}  // namespace
}  // namespace prolit
